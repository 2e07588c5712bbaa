"""A simulated drive ("motor_model"): the stand-in for a real robot's actuators when recording actuator logs.

Per physics substep and joint, in this order:

1. latency: the drive acts on the target it received ``latency`` physics steps ago;
2. the drive's position PD, ``kp (target - q) - kd qd`` (control.stiffness / damping);
3. bandwidth: a first-order lag, ``tau += a (tau_pd - tau)`` with ``a = 1 - exp(-2 pi bandwidth dt)``;
4. torque-speed limit: in the direction of motion the torque falls linearly from the joint's effort limit at
   standstill to 0 at ``no_load_speed``, ``-limit <= tau <= limit (1 - qd / no_load_speed)`` for qd > 0 (and
   mirrored for qd < 0); braking torque stays available up to the limit;
5. friction: ``tau - coulomb tanh(qd / COULOMB_SPEED) - viscous qd``.

Its parameters are ``control.motor_model``. The learned actuators ("mlp", "lstm") are fitted to logs of it.
"""

from __future__ import annotations

import math

import torch

from legged_lab.actuators.base import JointDrive, TorchActuator, register_actuator
from legged_lab.actuators.torch_pd import position_pd, require_position_control

# rad/s over which Coulomb friction ramps up (tanh): a sign() would flip its full value from one substep to the next
# around standstill, which an explicit torque input turns into chatter
COULOMB_SPEED = 0.5


@register_actuator("motor_model")
class MotorModel(TorchActuator):
    """Latency, bandwidth, torque-speed limit and friction on top of a position PD (see the module docstring)."""

    def __init__(self, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> None:
        super().__init__(drive, num_worlds, device, cfg)
        require_position_control(drive, "motor_model")
        m = cfg.motor_model
        self.latency = int(m.latency)
        self.lag = 1.0 - math.exp(-2.0 * math.pi * m.bandwidth * drive.physics_dt)
        self.no_load_speed = float(m.no_load_speed)
        self.coulomb = float(m.coulomb_friction)
        self.viscous = float(m.viscous_friction)
        shape = (num_worlds, len(drive.names))
        self._targets = torch.zeros((self.latency + 1, *shape), device=device)  # received targets, newest first
        self._fresh = torch.ones(num_worlds, 1, dtype=torch.bool, device=device)  # reset: no target received yet
        self._lagged = torch.zeros(shape, device=device)  # output of the first-order lag

    def compute(self, target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        # A world after a reset holds its first target for the whole latency instead of a stale one.
        self._targets[1:] = torch.where(self._fresh, target, self._targets[:-1])
        self._targets[0] = target
        self._fresh.fill_(False)
        tau_pd = position_pd(self._targets[self.latency], q, qd, self.drive)
        self._lagged.add_(self.lag * (tau_pd - self._lagged))
        limit = self.drive.torque_limit
        speed_share = qd / self.no_load_speed
        upper = limit * torch.clamp(1.0 - speed_share, 0.0, 1.0)
        lower = -limit * torch.clamp(1.0 + speed_share, 0.0, 1.0)
        tau = torch.minimum(torch.maximum(self._lagged, lower), upper)
        return tau - self.coulomb * torch.tanh(qd / COULOMB_SPEED) - self.viscous * qd

    def reset(self, mask: torch.Tensor) -> None:
        super().reset(mask)
        self._fresh |= mask.unsqueeze(1)
        self._lagged.masked_fill_(mask.unsqueeze(1), 0.0)
