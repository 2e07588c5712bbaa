"""What every description loader returns: the robot as its file describes it, and the errors of reading one."""

from __future__ import annotations

import dataclasses

import mujoco

from legged_lab.utils.errors import UserError


class RobotDescriptionError(UserError, RuntimeError):
    """A robot file is missing or cannot be read. The message names the file and the fix."""


class UnlimitedJointWarning(UserWarning):
    """A joint the description gives no position range, effort or velocity limit (asset.unlimited_joints="warn")."""


@dataclasses.dataclass
class JointLimits:
    """A movable joint's limits as the file gives them; a limit it does not give is infinite."""

    lower: float  # position range (rad, or m for a slide)
    upper: float
    velocity: float  # rad/s (m/s)
    effort: float  # N m (N)


@dataclasses.dataclass
class Description:
    """A robot file read into MuJoCo: only what the file says. The floating base, motors, joint dynamics and
    collision groups are the config's (legged_lab.robots.model); the ground, lights and camera the scene's."""

    spec: mujoco.MjSpec  # links as bodies, joints, inertias, geoms (visuals included) and meshes
    joints: dict[str, JointLimits]  # movable joint name -> its limits
    name: str  # the robot's name in the file ("" when it gives none)
    source: str  # the file, for messages
