"""legged_gym's control law (P / V / T, ``control_law.TORQUES``) on torch tensors: "pd_torch".

It computes what the default warp kernel ("pd") computes, from the same definitions, and is the template of an
actuator of your own: subclass ``TorchActuator``, preallocate per-world state in ``__init__``, update it in place
in ``compute`` and zero it for the masked worlds in ``reset``, then ``@register_actuator`` it and select it with
``control.actuator``.
"""

from __future__ import annotations

import torch

from legged_lab.actuators import control_law
from legged_lab.actuators.base import JointDrive, TorchActuator, register_actuator
from legged_lab.utils.config import ConfigError


def position_pd(target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor, drive: JointDrive) -> torch.Tensor:
    """The control law's position PD torque (unclipped), per world and joint."""
    return control_law.position_pd(target, q, qd, qd, drive.kp, drive.kd, drive.physics_dt)  # (reads no qd_last)


def require_position_control(drive: JointDrive, actuator: str) -> None:
    """Actuators that model a position-controlled drive read position targets."""
    if drive.control_type != "P":
        raise ConfigError(f"control.actuator={actuator!r} drives joints to position targets, but "
                          f"control.control_type={drive.control_type!r}: set control.control_type='P'")


@register_actuator("pd_torch")
class TorchPD(TorchActuator):
    """The control law of ``drive.control_type`` (P, V or T), clipped to the joints' torque limits
    (TorchActuator.apply)."""

    def __init__(self, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> None:
        super().__init__(drive, num_worlds, device, cfg)
        self._law = control_law.TORQUES[drive.control_type]
        self._last_qvel = torch.zeros_like(self.target)  # the V law's velocity of the last substep

    def compute(self, target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        drive = self.drive
        tau = self._law(target, q, qd, self._last_qvel, drive.kp, drive.kd, drive.physics_dt)
        self._last_qvel.copy_(qd)
        return tau

    def reset(self, mask: torch.Tensor) -> None:
        super().reset(mask)
        self._last_qvel.masked_fill_(mask.unsqueeze(1), 0.0)
