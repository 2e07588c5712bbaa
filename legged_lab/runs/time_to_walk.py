"""When a run first tracked its velocity commands: the first iteration at which its logged
``Episode_Reward/tracking_lin_vel`` reaches a share of the term's scale (rsl-rl logs the episode sum per
second of episode, so perfect tracking logs the scale), its wall time and the env steps taken until then.
scripts/time_to_walk.py measures it for fresh trainings and draws it with ``plot``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from legged_lab.runs.folders import RunError

TAG = "Episode_Reward/tracking_lin_vel"


def read_tracking(run_dir: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(iterations, values, wall times) of the run's tracking term, from its tensorboard events."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
    acc.Reload()
    if TAG not in acc.Tags().get("scalars", []):
        raise RunError(f"{run_dir} logged no {TAG}: time_to_walk needs a velocity-tracking task")
    events = acc.Scalars(TAG)
    return (np.array([e.step for e in events]), np.array([e.value for e in events]),
            np.array([e.wall_time for e in events]))


def first_crossings(run_dir: Path, start: float, thresholds: list[float]) -> dict:
    """For each threshold: the first iteration at or above it, its wall time from ``start`` and env steps."""
    env_cfg = json.loads((run_dir / "env_cfg.json").read_text())
    train_cfg = json.loads((run_dir / "train_cfg.json").read_text())
    scale = float(env_cfg["rewards"]["scales"]["tracking_lin_vel"])
    steps_per_iteration = int(env_cfg["env"]["num_envs"]) * int(train_cfg["runner"]["num_steps_per_env"])
    iterations, values, wall = read_tracking(run_dir)
    fraction = values / scale
    out = {"final_fraction": float(fraction[-1]), "iterations": int(iterations[-1]) + 1}
    for threshold in thresholds:
        hit = np.nonzero(fraction >= threshold)[0]
        if len(hit):
            i = hit[0]
            out[f"{threshold:g}"] = {"iteration": int(iterations[i]), "wall_s": float(wall[i] - start),
                                     "env_steps": (int(iterations[i]) + 1) * steps_per_iteration}
        else:
            out[f"{threshold:g}"] = None
    return out


def tracking_curve(result: dict) -> tuple[np.ndarray, np.ndarray]:
    """(seconds since the command, tracking as a fraction of its scale) of one seed's run."""
    run_dir = Path(result["run"])
    scale = float(json.loads((run_dir / "env_cfg.json").read_text())["rewards"]["scales"]["tracking_lin_vel"])
    _, values, wall = read_tracking(run_dir)
    return wall - result["started_at"], values / scale


def plot(results: list[dict], thresholds: list[float], title: str, path: Path) -> None:
    """Each seed's tracking (fraction of the term's scale) against the seconds since its command."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for r in results:
        ax.plot(*tracking_curve(r), label=f"seed {r['seed']}")
    for t in thresholds:
        ax.axhline(t, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("seconds since the command")
    ax.set_ylabel("tracking_lin_vel / its scale")
    ax.set_ylim(0, 1)
    ax.set_title(title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
