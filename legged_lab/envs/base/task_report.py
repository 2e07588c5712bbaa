"""What a task is judged and shown by, apart from its training: the env class names a ``TaskReport`` class
(``LeggedRobot.report_class``) and the env builds one as ``env.report``.

evaluate.py and time_to_walk.py read ``task_metrics``, ``episode_summary`` and ``evaluation_measure``
(legged_lab.runs.evaluation), play.py ``play_traces``, sim2sim.py ``judged_bodies``; play and evaluation build
their env after ``without_training_aids``.
"""

from __future__ import annotations

import torch

from legged_lab.utils.config import ConfigError


class TaskReport:
    """A task tracking nothing in particular: no metrics, no judged bodies, no traces. A task subclasses it."""

    # What scripts/time_to_walk.py judges a task that tracks no velocity command by: (a per-episode quantity of
    # episode_quantities(), its unit, the default threshold of its mean over the evaluated episodes).
    evaluation_measure: tuple[str, str, float] | None = None

    def __init__(self, env) -> None:
        self.env = env

    @classmethod
    def without_training_aids(cls, cfg) -> None:
        """Turn ``cfg`` into the task as it is judged. Observation noise and pushes only help training; a
        subclass with more such aids extends this."""
        cfg.noise.add_noise = False
        cfg.domain_rand.push_robots = False

    def task_metrics(self) -> dict[str, torch.Tensor]:
        """Per-step, per-env quantities that evaluation averages over episodes (taken before the step's resets)."""
        return {}

    def episode_summary(self, episode: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Task-level per-episode results derived from evaluation's per-episode metrics."""
        return {}

    def judged_bodies(self) -> dict[str, str]:
        """Bodies whose height the task is judged by ({label: body name}); sim2sim.py reports each one's height
        in both simulators."""
        return {}

    def play_traces(self, num_worlds: int = 1) -> dict[str, dict[str, torch.Tensor]]:
        """Values that play.py records every step and plots ({plot title: {line label: scalar tensor}})."""
        return {}

    def episode_quantities(self) -> list[str]:
        """The names of evaluation's per-episode results, in its order (legged_lab.runs.evaluation)."""
        env = self.env
        names = ["reward/total", "reward/sum_of_terms", *(f"reward/{name}" for name in env.step_rewards)]
        names += [f"{metric}/{aggregate}" for metric in self.task_metrics()
                  for aggregate in ("sum", "second_half_mean")]
        names += list(self.episode_summary({name: torch.zeros(1, device=env.device) for name in names}))
        return names

    def check(self) -> None:
        """``evaluation_measure`` names a quantity that evaluation reports: a misspelling fails when the env is
        built, not after the training that time_to_walk.py then evaluates."""
        if self.evaluation_measure is None:
            return
        quantity, known = self.evaluation_measure[0], self.episode_quantities()
        if quantity not in known:
            raise ConfigError(f"{type(self).__name__}.evaluation_measure names {quantity!r}, which evaluation does "
                              f"not report; it reports: {', '.join(known)}")


class VelocityTrackingReport(TaskReport):
    """legged_gym's locomotion task: how well the base follows the velocity command."""

    def task_metrics(self) -> dict[str, torch.Tensor]:
        env = self.env
        return {
            "lin_vel_error": torch.norm(env.commands[:, :2] - env.base_lin_vel[:, :2], dim=1),
            "yaw_rate_error": torch.abs(env.commands[:, 2] - env.base_ang_vel[:, 2]),
        }

    def play_traces(self, num_worlds: int = 1) -> dict[str, dict[str, torch.Tensor]]:
        env = self.env
        return {
            "base velocity x (m/s)": {"cmd": env.commands[0, 0], "measured": env.base_lin_vel[0, 0]},
            "base velocity y (m/s)": {"cmd": env.commands[0, 1], "measured": env.base_lin_vel[0, 1]},
            "yaw rate (rad/s)": {"cmd": env.commands[0, 2], "measured": env.base_ang_vel[0, 2]},
            "base height (m)": {"measured": env.root_pos[0, 2]},
            "joint positions (rad)": {n: env.dof_pos[0, i] for i, n in enumerate(env.dof_names)},
            "joint torques (N m)": {n: env.torques[0, i] for i, n in enumerate(env.dof_names)},
        }
