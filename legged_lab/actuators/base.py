"""The actuator contract: what turns the policy's joint targets into joint torques.

The env owns one actuator. Once per control step it writes ``actuator.target`` (num_worlds, num_joints; joint
positions for "P", velocities for "V", torques for "T"); before every physics substep it calls
``actuator.apply(sim)``, which writes the torques into ``sim.ctrl`` and ``actuator.torques``. ``apply`` and
``reset`` are device work only (no host reads, no Python branches on tensor values): they run inside the
captured CUDA graph of the env step.

Actuators are registered by name (``control.actuator``); ``make_actuator`` builds the configured one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import torch

from legged_lab.actuators.control_law import CONTROL_TYPES, clip
from legged_lab.utils.config import ConfigError

__all__ = ["ACTUATORS", "CONTROL_TYPES", "Actuator", "JointDrive", "TorchActuator", "make_actuator",
           "register_actuator"]


@dataclass
class JointDrive:
    """What every actuator knows about the joints it drives, in action order (tensors on the env's device)."""

    names: list[str]
    control_type: str  # one of CONTROL_TYPES: what actuator.target holds (joint positions, velocities, torques)
    kp: torch.Tensor  # (num_joints,)
    kd: torch.Tensor  # (num_joints,)
    torque_limit: torch.Tensor  # (num_joints,), finite (unlimited joints carry a large value)
    physics_dt: float  # s, one physics substep
    qpos_adr: torch.Tensor  # (num_joints,) long: each joint's column of sim.qpos
    dof_adr: torch.Tensor  # (num_joints,) long: each joint's column of sim.qvel


class Actuator:
    """Base class of every actuator; subclasses implement ``apply`` (and ``reset`` if they keep state)."""

    def __init__(self, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> None:
        self.drive = drive
        self.num_worlds = num_worlds
        self.device = device
        self.cfg = cfg  # the env config's ``control`` section
        shape = (num_worlds, len(drive.names))
        self.target = torch.zeros(shape, device=device)
        self.torques = torch.zeros(shape, device=device)  # applied in the last physics substep

    def apply(self, sim) -> None:
        """Write this substep's torques into ``sim.ctrl`` and ``self.torques`` (device work only)."""
        raise NotImplementedError

    def reset(self, mask: torch.Tensor) -> None:
        """Forget the state of the worlds where ``mask`` (num_worlds,) bool is True (device work only)."""
        self.target.masked_fill_(mask.unsqueeze(1), 0.0)


class TorchActuator(Actuator):
    """An actuator written in torch: ``compute(target, q, qd)`` returns the torques, which ``apply`` clips to the
    limits as the control law does."""

    def compute(self, target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def apply(self, sim) -> None:
        q = sim.qpos.index_select(1, self.drive.qpos_adr)
        qd = sim.qvel.index_select(1, self.drive.dof_adr)
        tau = clip(self.compute(self.target, q, qd), self.drive.torque_limit)
        self.torques.copy_(tau)
        sim.ctrl.copy_(tau)


ACTUATORS: dict[str, type[Actuator]] = {}


def register_actuator(name: str) -> Callable[[type[Actuator]], type[Actuator]]:
    """Class decorator: make an actuator selectable as ``control.actuator = name``."""

    def add(cls: type[Actuator]) -> type[Actuator]:
        ACTUATORS[name] = cls
        return cls

    return add


def make_actuator(name: str, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> Actuator:
    if name not in ACTUATORS:
        raise ConfigError(f"control.actuator={name!r} is not an actuator; known: {', '.join(sorted(ACTUATORS))}")
    return ACTUATORS[name](drive, num_worlds, device, cfg)
