"""What an observation term's plain-MuJoCo definition reads: the robot's state at one control step, in numpy.

``MujocoRobot.state()`` fills a ``RobotState`` from plain MuJoCo; the observation terms' ``plain_mujoco``
definitions (legged_lab.terms.declare) turn it into their raw quantities. Quaternions are (w, x, y, z).
"""

from __future__ import annotations

import dataclasses

import numpy as np

GRAVITY_DIRECTION = np.array([0.0, 0.0, -1.0])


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
    """The robot at one control step, as the env's tensors of one world hold it."""

    root_pos: np.ndarray  # (3,) world frame
    root_quat: np.ndarray  # (4,) w, x, y, z
    lin_vel_w: np.ndarray  # (3,) root linear velocity, world frame
    ang_vel_b: np.ndarray  # (3,) root angular velocity, base frame
    dof_pos: np.ndarray  # (joints,) action order
    dof_vel: np.ndarray
    default_dof_pos: np.ndarray
    last_actions: np.ndarray  # the previous policy output, clipped (zeros after a reset): the env's ``actions``
    command: np.ndarray  # (3,) lin_vel_x, lin_vel_y, ang_vel_yaw
    friction: float
    added_mass: float
    episode_time: float = 0.0  # s since the reset: control steps x the policy dt (the env's episode_length_buf x dt)
    body_names: list[str] = dataclasses.field(default_factory=list)  # the scene's bodies, "world" first (env order)
    body_pos_w: np.ndarray | None = None  # (bodies, 3) world-frame positions of the body frames (the env's body_pos)
    body_quat_w: np.ndarray | None = None  # (bodies, 4) world-frame orientations
    body_lin_vel_w: np.ndarray | None = None  # (bodies, 3) linear velocities of the body frames, world frame
    body_ang_vel_w: np.ndarray | None = None  # (bodies, 3) angular velocities, world frame
    ground_heights: np.ndarray | None = None  # (points,) under the height-scan points

    def bodies(self, pattern: str) -> list[int]:
        """Indices of the bodies whose name contains ``pattern`` (the config's convention, e.g. asset.foot_name)."""
        return [i for i, name in enumerate(self.body_names) if pattern in name]


def scan_points_world(state: RobotState, points: np.ndarray) -> np.ndarray:
    """The height-scan points (P, 2) of the base frame, turned by the base's yaw, in world xy."""
    yaw = yaw_of(state.root_quat)
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = points[:, 0], points[:, 1]
    return np.stack((c * x - s * y, s * x + c * y), axis=1) + state.root_pos[:2]
