"""Velocity commands: legged_gym's per-world x, y velocity and yaw-rate targets (and heading)."""

from __future__ import annotations

import torch

from legged_lab.utils.config import ConfigError
from legged_lab.utils.math import quat_rotate, where_into, wrap_to_pi


class VelocityCommands:
    """``commands`` (num_envs, commands.num_commands): lin_vel_x, lin_vel_y, ang_vel_yaw and heading, drawn
    uniformly in ``commands.ranges`` at a world's reset and every ``commands.resampling_time``; xy commands
    shorter than ``commands.small_command_threshold`` become zero. With ``commands.heading_command`` the yaw
    rate is ``heading_stiffness`` x the heading error, clipped to the ang_vel_yaw range."""

    def __init__(self, env) -> None:
        cfg, n, dev, self.env = env.cfg.commands, env.num_envs, env.device, env
        if cfg.heading_command and cfg.num_commands != 4:
            raise ConfigError(f"commands.heading_command=True needs commands.num_commands=4 (the heading is the 4th "
                              f"column), not {cfg.num_commands}: set num_commands=4 or heading_command=False")
        self.cfg = cfg
        self.commands = torch.zeros(n, cfg.num_commands, device=dev)
        # low, span of each command column, and the yaw-rate range the heading command is clipped to
        self._ranges = self._range_tensors()
        self._low, self._span, self._yaw_rate_low, self._yaw_rate_high = self._ranges
        self.resampling_interval = max(1, int(round(cfg.resampling_time / env.dt)))
        self._forward = torch.tensor([1.0, 0.0, 0.0], device=dev).repeat(n, 1)

    def _range_tensors(self) -> tuple[torch.Tensor, ...]:
        r = self.cfg.ranges
        bounds = torch.tensor([r.lin_vel_x, r.lin_vel_y, r.ang_vel_yaw, r.heading], device=self.commands.device)
        used = bounds[: self.cfg.num_commands]
        return used[:, 0], used[:, 1] - used[:, 0], bounds[2, 0].clone(), bounds[2, 1].clone()

    def declare_live(self, live) -> None:
        """commands.ranges stays live: a change refreshes the device tensors the step reads."""
        live.watch(("commands.ranges",), self._refresh_ranges)

    def _refresh_ranges(self) -> None:
        for tensor, value in zip(self._ranges, self._range_tensors(), strict=True):
            tensor.copy_(value)

    def resample(self, mask: torch.Tensor) -> None:
        """New commands for the worlds in ``mask``. (Every world draws and the mask selects: this runs every
        step, so it is kept to a few kernels.)"""
        if not self.commands.shape[1]:  # a task without commands (cubebot)
            return
        new = torch.addcmul(self._low, torch.rand_like(self.commands), self._span)
        xy = new[:, :2]
        xy *= (torch.linalg.vector_norm(xy, dim=1, keepdim=True) >= self.cfg.small_command_threshold)
        where_into(mask.unsqueeze(1), new, self.commands)

    def update(self) -> None:
        """A step's change: resampling where the interval is due, the heading's yaw rate."""
        env = self.env
        self.resample((env.episode_length_buf % self.resampling_interval) == 0)
        if self.cfg.heading_command:
            forward = quat_rotate(env.base_quat, self._forward)
            heading = torch.atan2(forward[:, 1], forward[:, 0])
            self.commands[:, 2] = torch.clamp(self.cfg.heading_stiffness * wrap_to_pi(
                self.commands[:, 3] - heading), self._yaw_rate_low, self._yaw_rate_high)
