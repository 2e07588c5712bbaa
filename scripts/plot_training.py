"""Plot training curves from tensorboard logs and print a short summary of each run.

    python scripts/plot_training.py logs/flat_anymal_c/<run> --tags Episode_Reward/tracking_lin_vel
    python scripts/plot_training.py m0=logs/cubebot_penalty_0/<run> m1=logs/cubebot_penalty_1/<run> -o curves.png
"""

from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np

from legged_lab.algorithms.rsl_rl_compat import TAGS
from legged_lab.utils.cli import FIGURE_SUFFIXES, ArgumentParser, fail, output_file
from legged_lab.utils.plots import plot_training, read_scalars

DEFAULT_TAGS = [TAGS["mean_reward"], "Episode_Reward/tracking_lin_vel", TAGS["fps"]]


def summarize_run(run_dir: Path, scalars: dict, tags: list[str]) -> dict:
    out = {"run": str(run_dir)}
    if TAGS["fps"] in scalars:
        steps, fps = scalars[TAGS["fps"]]
        out["iterations"] = int(steps.max()) + 1
        out["mean_steps_per_s"] = float(np.mean(fps))
    if TAGS["collection_time"] in scalars and TAGS["learning_time"] in scalars:
        total = scalars[TAGS["collection_time"]][1].sum() + scalars[TAGS["learning_time"]][1].sum()
        out["train_seconds"] = float(total)
        out["iterations_per_s"] = out.get("iterations", 0) / float(total) if total else 0.0
    for tag in tags:
        if tag in scalars:
            out[f"{tag} (last)"] = float(scalars[tag][1][-1])
            out[f"{tag} (max)"] = float(scalars[tag][1].max())
    return out


def main(argv=None) -> None:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="run folders, optionally as label=folder")
    p.add_argument("--tags", nargs="+", default=DEFAULT_TAGS)
    p.add_argument("-o", "--output", type=output_file(*FIGURE_SUFFIXES),
                   help="PNG (PDF, SVG) path (default: <first run>/plots/training.png)")
    args = p.parse_args(argv)
    runs = {}
    for item in args.runs:
        label, _, folder = item.rpartition("=")
        folder = Path(folder)
        if not folder.is_dir():
            fail(f"run folder not found: {folder}")
        runs[label or folder.name] = folder
    scalars = {label: read_scalars(folder) for label, folder in runs.items()}  # event files read once
    for label, folder in runs.items():
        if not scalars[label]:
            fail(f"{folder} holds no training curves (tensorboard events): pass a run folder, logs/<experiment>/<run>")
    known = set().union(*scalars.values())
    for tag in args.tags:
        if tag not in known:
            near = difflib.get_close_matches(tag, sorted(known), n=1, cutoff=0.85)
            if near:  # a typo, not a tag that a short run has not logged yet (episode means need finished episodes)
                fail(f"no run logs the tag '{tag}'; did you mean {near[0]}?")
            print(f"note: no run logs '{tag}' (yet): its panel stays empty")
    output = Path(args.output) if args.output else next(iter(runs.values())) / "plots" / "training.png"
    plot_training(scalars, args.tags, output)
    for label, folder in runs.items():
        summary = summarize_run(folder, scalars[label], args.tags)
        print(f"[{label}]")
        for key, value in summary.items():
            print(f"  {key}: {value:.4g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"plot: {output}")


if __name__ == "__main__":
    main()
