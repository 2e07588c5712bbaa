"""PNG plots of recorded state traces (play.py) and of training curves (tensorboard logs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Lay out, write (creating the folder) and close a matplotlib figure."""
    plt = pyplot()
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_traces(traces: dict[str, dict[str, np.ndarray]], dt: float, path: str | Path, title: str = "") -> Path:
    """One subplot per panel; each panel maps a line label to a 1-D series sampled every dt."""
    plt = pyplot()
    n = len(traces)
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 2.8 * rows), squeeze=False)
    for ax, (panel, lines) in zip(axes.flat, traces.items(), strict=False):
        for label, series in lines.items():
            series = np.asarray(series)
            style = "--" if label.startswith("cmd") else "-"
            ax.plot(np.arange(len(series)) * dt, series, style, label=label, linewidth=1.2)
        ax.set_title(panel)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        if len(lines) <= 12:
            ax.legend(fontsize=7, ncol=2)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def read_scalars(run_dir: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """All scalar series of a run's tensorboard events: {tag: (steps, values)}. A series that rsl-rl 5.5 and 6.1
    name differently is there under both names, whichever version logged it."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from legged_lab.algorithms.rsl_rl_compat import RENAMED_TAGS

    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
    acc.Reload()
    out = {}
    for tag in acc.Tags().get("scalars", []):
        events = acc.Scalars(tag)
        out[tag] = (np.array([e.step for e in events]), np.array([e.value for e in events]))
    for old, new in RENAMED_TAGS:
        if old in out and new not in out:
            out[new] = out[old]
        elif new in out and old not in out:
            out[old] = out[new]
    return out


def plot_training(runs: dict[str, dict], tags: list[str], path: str | Path, title: str = "") -> Path:
    """Training curves of one or more runs (label -> the run's ``read_scalars``), one subplot per tag."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(tags), figsize=(5.0 * len(tags), 3.4), squeeze=False)
    for label, scalars in runs.items():
        for ax, tag in zip(axes.flat, tags, strict=False):
            if tag in scalars:
                steps, values = scalars[tag]
                ax.plot(steps, values, label=label)
    for ax, tag in zip(axes.flat, tags, strict=False):
        ax.set_title(tag)
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


# Ground this far below 0 is drawn black (the holes between stepping stones, gaps), so that the colours resolve
# the walkable heights.
HOLE_DEPTH = 2.0  # m


def plot_terrain(terrain, path: str | Path, title: str = "") -> Path:
    """Top view of a curriculum terrain's height grid (legged_lab.terrains.Terrain), coloured by height, each
    tile labelled by its type and level."""
    plt = pyplot()
    from matplotlib import patheffects

    heights = terrain.heights  # rows along y, columns along x
    rows, cols = terrain.env_origins.shape[:2]
    length, width = 2 * terrain.env_origins[0, 0, :2]  # tile sides: origins sit at the tile centres
    (x0, y0), (sx, sy) = terrain.origin, terrain.size_xy
    walkable = heights[heights > -HOLE_DEPTH]
    cmap = plt.get_cmap("terrain").with_extremes(under="black")
    fig_height = 1.0 * cols * width / length + 1.2
    fig, ax = plt.subplots(figsize=(1.15 * rows + 2.4, fig_height))
    image = ax.imshow(heights, origin="lower", extent=(x0, x0 + sx, y0, y0 + sy), cmap=cmap,
                      vmin=walkable.min(), vmax=max(walkable.max(), walkable.min() + 1e-3), interpolation="nearest")
    outline = [patheffects.withStroke(linewidth=2.0, foreground="white")]
    for i in range(rows):
        for j in range(cols):
            x, y = terrain.env_origins[i, j, :2]
            label = f"{terrain.tile_types[j].replace('_', chr(10))}\nlevel {i}"
            ax.text(x, y, label, ha="center", va="center", fontsize=6.5, linespacing=1.1, path_effects=outline)
    ax.set_xticks(np.arange(rows + 1) * length)
    ax.set_yticks(np.arange(cols + 1) * width)
    ax.tick_params(labelsize=7)
    ax.grid(color="black", alpha=0.35, linewidth=0.6)
    ax.set_xlim(-length / 4, rows * length + length / 4)
    ax.set_ylim(-width / 4, cols * width + width / 4)
    ax.set_xlabel("x (m): difficulty levels")
    ax.set_ylabel("y (m): terrain types")
    holes = bool((heights <= -HOLE_DEPTH).any())
    bar = fig.colorbar(image, ax=ax, extend="min" if holes else "neither", pad=0.02,
                       shrink=min(0.9, 10.0 / fig_height))
    bar.set_label(f"height (m); black: holes deeper than {HOLE_DEPTH:g} m" if holes else "height (m)")
    if title:
        ax.set_title(title)
    return save_figure(fig, path)
