"""When a run first did what its task asks. A velocity-tracking task: the first iteration at which its logged
``Episode_Reward/tracking_lin_vel`` reaches a share of the term's scale (rsl-rl logs the episode sum per
second of episode, so perfect tracking logs the scale), its wall time and the env steps taken until then. A
task judged in evaluation (the ``evaluation_measure`` of its env class's report, e.g. CubeBot's corner height): every
checkpoint of the run evaluated in turn, and the first whose mean over the episodes reaches a threshold, timed
by when it was written. scripts/time_to_walk.py measures either for fresh trainings and draws it with ``plot``."""

from __future__ import annotations

import gc
import json
from pathlib import Path

import numpy as np

from legged_lab.runs.folders import RunError, checkpoint_iteration, checkpoints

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


def steps_per_iteration(run_dir: Path) -> int:
    """Env steps of one of the run's iterations (its worlds x steps per env), from its saved configs."""
    env_cfg = json.loads((run_dir / "env_cfg.json").read_text())
    train_cfg = json.loads((run_dir / "train_cfg.json").read_text())
    return int(env_cfg["env"]["num_envs"]) * int(train_cfg["runner"]["num_steps_per_env"])


def first_reaching(points: list[tuple[int, float, float]], thresholds: list[float], iteration_steps: int) -> dict:
    """For each threshold, the first of ``points`` ((iteration, wall s, value), in order) whose value reaches it:
    {"<threshold>": {"iteration", "wall_s", "env_steps"} or None}."""
    out = {}
    for threshold in thresholds:
        hit = next((point for point in points if point[2] >= threshold), None)
        out[f"{threshold:g}"] = None if hit is None else {
            "iteration": hit[0], "wall_s": hit[1], "env_steps": (hit[0] + 1) * iteration_steps}
    return out


def first_crossings(run_dir: Path, start: float, thresholds: list[float]) -> dict:
    """For each threshold: the first iteration at or above it, its wall time from ``start`` and env steps."""
    env_cfg = json.loads((run_dir / "env_cfg.json").read_text())
    scale = float(env_cfg["rewards"]["scales"]["tracking_lin_vel"])
    iterations, values, wall = read_tracking(run_dir)
    fraction = values / scale
    points = [(int(it), float(w - start), float(f)) for it, w, f in zip(iterations, wall, fraction, strict=True)]
    out = {"final_fraction": float(fraction[-1]), "iterations": int(iterations[-1]) + 1}
    out.update(first_reaching(points, thresholds, steps_per_iteration(run_dir)))
    return out


def tracking_curve(result: dict) -> tuple[np.ndarray, np.ndarray]:
    """(seconds since the command, tracking as a fraction of its scale) of one seed's run."""
    run_dir = Path(result["run"])
    scale = float(json.loads((run_dir / "env_cfg.json").read_text())["rewards"]["scales"]["tracking_lin_vel"])
    _, values, wall = read_tracking(run_dir)
    return wall - result["started_at"], values / scale


def evaluated_crossings(task: str, run_dir: Path, start: float, thresholds: list[float], quantity: str,
                        episodes: int, device: str, overrides: tuple[str, ...] = ()) -> dict:
    """Evaluate every checkpoint of ``run_dir`` as scripts/evaluate.py does (each in a freshly built and seeded
    env, the task's judged configuration, ``overrides`` applied as in its training) and, for each threshold,
    give the first checkpoint whose mean ``quantity`` over ``episodes`` episodes reaches it: its iteration, wall
    time from ``start`` (when the checkpoint was written) and env steps. ``curve`` lists every checkpoint's
    (iteration, wall s, mean)."""
    from legged_lab.runs.evaluation import evaluate_policy, load_for_evaluation
    from legged_lab.task_registry import TaskOptions

    paths = checkpoints(run_dir)
    if not paths:
        raise RunError(f"run {run_dir} has no model_*.pt checkpoint to evaluate")
    curve = []
    for path in paths:
        iteration = checkpoint_iteration(path)
        options = TaskOptions(device=device, load_run=str(run_dir), checkpoint=iteration, overrides=tuple(overrides))
        trained = load_for_evaluation(task, options, episodes)
        value = float(evaluate_policy(trained.env, trained.policy, episodes)[quantity].double().mean())
        curve.append((iteration, path.stat().st_mtime - start, value))
        print(f"  checkpoint {path.name}: {quantity} {value:.3f}", flush=True)
        del trained
        gc.collect()  # the env's graph of references: free its device memory before the next one is built
    out = {"quantity": quantity, "final": curve[-1][2], "iterations": curve[-1][0] + 1, "curve": curve}
    out.update(first_reaching(curve, thresholds, steps_per_iteration(run_dir)))
    return out


def plot(results: list[dict], thresholds: list[float], title: str, path: Path, ylabel: str | None = None) -> None:
    """Each seed's measure against the seconds since its command: the tracking term (a fraction of its scale)
    or, for a task judged in evaluation, its checkpoints' evaluated means (``ylabel`` names it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for r in results:
        if "curve" in r:
            _, seconds, values = zip(*r["curve"], strict=True)
            ax.plot(np.array(seconds), np.array(values), marker="o", ms=3, label=f"seed {r['seed']}")
        else:
            ax.plot(*tracking_curve(r), label=f"seed {r['seed']}")
    for t in thresholds:
        ax.axhline(t, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("seconds since the command")
    ax.set_ylabel(ylabel or "tracking_lin_vel / its scale")
    if ylabel is None:
        ax.set_ylim(0, 1)
    ax.set_title(title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
