"""The observation terms in numpy, from a plain MuJoCo state: what a deployment computes on the robot.

Every term here is the raw quantity of the env's ``_obs_<name>`` method of the same name; the policy sees
``scale * raw`` (the scales come from the bundle's contract), then the whole vector clipped to
``observations.clip``. ``TERMS`` also gives the description that the contract writes beside each term.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate ``v`` (3,) by the unit quaternion ``q`` (w, x, y, z)."""
    w, u = q[0], q[1:]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def quat_rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate ``v`` (3,) by the inverse of the unit quaternion ``q`` (w, x, y, z)."""
    return quat_rotate(np.array([q[0], -q[1], -q[2], -q[3]]), v)


def yaw_of(q: np.ndarray) -> float:
    w, x, y, z = q
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@dataclasses.dataclass
class RobotState:
    """What the terms read, at one control step."""

    root_pos: np.ndarray  # (3,) world frame
    root_quat: np.ndarray  # (4,) w, x, y, z
    lin_vel_w: np.ndarray  # (3,) root linear velocity, world frame
    ang_vel_b: np.ndarray  # (3,) root angular velocity, base frame
    dof_pos: np.ndarray  # (joints,) action order
    dof_vel: np.ndarray
    default_dof_pos: np.ndarray
    last_actions: np.ndarray  # the previous policy output, clipped
    command: np.ndarray  # (3,) lin_vel_x, lin_vel_y, ang_vel_yaw
    friction: float
    added_mass: float
    ground_heights: np.ndarray | None = None  # (points,) under the height-scan points


@dataclasses.dataclass(frozen=True)
class Term:
    description: str
    raw: Callable[[RobotState], np.ndarray]


GRAVITY_DIRECTION = np.array([0.0, 0.0, -1.0])

TERMS: dict[str, Term] = {
    "base_lin_vel": Term("base linear velocity, base frame (m/s)",
                         lambda s: quat_rotate_inverse(s.root_quat, s.lin_vel_w)),
    "base_ang_vel": Term("base angular velocity, base frame (rad/s; MuJoCo's free-joint qvel[3:6])",
                         lambda s: s.ang_vel_b),
    "projected_gravity": Term("unit gravity direction in the base frame ((0, 0, -1) when level)",
                              lambda s: quat_rotate_inverse(s.root_quat, GRAVITY_DIRECTION)),
    "commands": Term("velocity command: lin_vel_x, lin_vel_y (m/s, base frame), ang_vel_yaw (rad/s)",
                     lambda s: s.command[:3]),
    "dof_pos": Term("joint positions minus the default positions (rad), action order",
                    lambda s: s.dof_pos - s.default_dof_pos),
    "dof_vel": Term("joint velocities (rad/s), action order", lambda s: s.dof_vel),
    "actions": Term("the previous policy output, clipped to control.clip_actions (zeros after a reset)",
                    lambda s: s.last_actions),
    "friction": Term("ground friction coefficient", lambda s: np.array([s.friction])),
    "added_mass": Term("mass added to the base (kg)", lambda s: np.array([s.added_mass])),
    "base_height": Term("base height, world z (m)", lambda s: s.root_pos[2:3]),
    "height_scan": Term("base z - 0.5 m - ground height at each scan point, clipped to [-1, 1] m; points "
                        "(x, y) of observations.height_scan_points, in the base frame turned by yaw only",
                        lambda s: np.clip(s.root_pos[2] - 0.5 - s.ground_heights, -1.0, 1.0)),
    "root_pos": Term("root position, world frame (m)", lambda s: s.root_pos),
    "root_quat": Term("root orientation quaternion w, x, y, z (world frame)", lambda s: s.root_quat),
    "root_lin_vel": Term("root linear velocity, world frame (m/s)", lambda s: s.lin_vel_w),
    "root_ang_vel": Term("root angular velocity, world frame (rad/s)",
                         lambda s: quat_rotate(s.root_quat, s.ang_vel_b)),
    "wheel_vel": Term("joint (wheel) velocities (rad/s), action order", lambda s: s.dof_vel),
}


def scan_points_world(state: RobotState, points: np.ndarray) -> np.ndarray:
    """The height-scan points (P, 2) of the base frame, turned by the base's yaw, in world xy."""
    yaw = yaw_of(state.root_quat)
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = points[:, 0], points[:, 1]
    return np.stack((c * x - s * y, s * x + c * y), axis=1) + state.root_pos[:2]
