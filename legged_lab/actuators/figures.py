"""PNG figures of actuator logs: a fitted network against the log it was fitted to, and logs side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from legged_lab.actuators.fitting import Fit, rms
from legged_lab.actuators.log import ActuatorLog
from legged_lab.utils.plots import pyplot, save_figure


def plot_fit(log: ActuatorLog, fit: Fit, path: str | Path, seconds: float = 2.0, columns: int = 3) -> Path:
    """Predicted vs measured torque on the validation rows: a few columns over ``seconds``, and all rows as a
    scatter plot."""
    plt = pyplot()
    fig, axes = plt.subplots(columns + 1, 1, figsize=(9, 2.2 * (columns + 1) + 1.5),
                             gridspec_kw={"height_ratios": [1] * columns + [2]})
    rows = slice(fit.split, min(log.num_steps, fit.split + max(2, int(round(seconds / log.dt)))))
    time = np.arange(rows.stop - rows.start) * log.dt
    # the columns that work hardest on the validation rows
    picked = np.argsort(-np.abs(log.tau[fit.split:]).mean(axis=0))[:columns]
    for ax, j in zip(axes[:columns], picked, strict=False):
        ax.plot(time, log.tau[rows, j], label="measured", linewidth=1.4)
        ax.plot(time, fit.predicted[rows, j], "--", label=f"{fit.kind} network", linewidth=1.2)
        ax.set_title(log.joint_names[j], fontsize=9)
        ax.set_ylabel("torque (N m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[columns - 1].set_xlabel("time (s, validation rows)")
    ax = axes[columns]
    measured, predicted = log.tau[fit.split:].ravel(), fit.predicted[fit.split:].ravel()
    shown = np.random.default_rng(0).choice(measured.size, size=min(measured.size, 20000), replace=False)
    ax.scatter(measured[shown], predicted[shown], s=1, alpha=0.3)
    low, high = float(measured.min()), float(measured.max())
    ax.plot([low, high], [low, high], "k--", linewidth=0.8)
    ax.set_xlabel("measured torque (N m)")
    ax.set_ylabel("predicted torque (N m)")
    ax.set_title(f"validation rows: RMS error {fit.validation_rms:.2f} N m (train {fit.train_rms:.2f} N m), "
                 f"torque RMS {rms(measured):.1f} N m", fontsize=9)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def plot_joint_positions(logs: dict[str, ActuatorLog], path: str | Path, seconds: float = 4.0,
                         columns: tuple[int, ...] = (0, 1, 2)) -> Path:
    """Joint positions of a few columns of logs of the same rows (one line per log), over their first seconds."""
    plt = pyplot()
    fig, axes = plt.subplots(len(columns), 1, figsize=(9, 2.3 * len(columns) + 0.5), squeeze=False)
    first = next(iter(logs.values()))
    rows = min(first.num_steps, max(2, int(round(seconds / first.dt))))
    time = np.arange(rows) * first.dt
    for ax, j in zip(axes[:, 0], columns, strict=False):
        for (label, log), style in zip(logs.items(), ("-", "--", ":", "-."), strict=False):
            ax.plot(time, log.q[:rows, j], style, label=label, linewidth=1.3)
        ax.set_title(first.joint_names[j], fontsize=9)
        ax.set_ylabel("joint position (rad)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    return save_figure(fig, path)
