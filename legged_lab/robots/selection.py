"""A robot's joints and bodies picked by the config's name patterns (legged_gym's convention: a key or pattern is
a substring of the name), and the joint drive built from them."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from legged_lab.actuators import CONTROL_TYPES, JointDrive
from legged_lab.robots.model import RobotModel
from legged_lab.utils.config import ConfigError, choice

if TYPE_CHECKING:
    from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg

# The config field of each per-joint table match_by_name reads, for its messages.
JOINT_TABLES = {"angle": "init_state.default_joint_angles", "stiffness": "control.stiffness",
                "damping": "control.damping"}


def match_by_name(names: list[str], table: dict, what: str, required: bool) -> np.ndarray:
    """Per-joint values from a {name substring: value} table (legged_gym's convention; the first matching key
    wins). ``what`` names the table (JOINT_TABLES); a key that matches no joint is a ConfigError, and so is a
    joint no key matches when ``required`` (else it gets 0)."""
    field = JOINT_TABLES[what]
    unmatched = [key for key in table if not any(key in name for name in names)]
    if unmatched:
        raise ConfigError(f"{field} key {unmatched[0]!r} matches no joint of the robot; joint names: "
                          f"{', '.join(names)}")
    values = np.zeros(len(names))
    for i, name in enumerate(names):
        hits = [v for key, v in table.items() if key in name]
        if hits:
            values[i] = hits[0]
        elif required:
            raise ConfigError(f"no {what} given for joint '{name}'; add a key matching it to {field} "
                              f"(keys: {list(table)})")
    return values


def joint_drive(cfg: LeggedRobotCfg, robot: RobotModel, device: torch.device) -> JointDrive:
    """The actuated joints of ``robot`` with ``cfg.control``'s control type and gains (matched by name), the
    file's torque limits and the physics step: what the env's actuator (and the DOF test's) is built from."""
    joints = robot.joints
    names = joints.names
    control_type = choice("control.control_type", cfg.control.control_type, CONTROL_TYPES)
    gains_required = control_type in ("P", "V")
    f = lambda a: torch.tensor(np.asarray(a), dtype=torch.float32, device=device)  # noqa: E731
    index = lambda a: torch.tensor(np.asarray(a), dtype=torch.long, device=device)  # noqa: E731
    return JointDrive(
        names=list(names), control_type=control_type,
        kp=f(match_by_name(names, cfg.control.stiffness, "stiffness", gains_required)),
        kd=f(match_by_name(names, cfg.control.damping, "damping", gains_required)),
        torque_limit=f(np.where(np.isfinite(joints.effort), joints.effort, 1e9)), physics_dt=float(cfg.sim.dt),
        qpos_adr=index(joints.qpos_adr), dof_adr=index(joints.dof_adr),
    )


def bodies_matching(body_names: list[str], patterns: list[str], field: str) -> list[int]:
    """Indices of the bodies whose name contains one of ``patterns``; a pattern that matches no body is a
    ConfigError naming ``field`` (an empty list selects no body)."""
    for pattern in patterns:
        if not any(pattern in name for name in body_names):
            raise ConfigError(f"{field} pattern {pattern!r} matches no body of the robot; body names: "
                              f"{', '.join(body_names)}")
    return [i for i, name in enumerate(body_names) if any(p in name for p in patterns)]
