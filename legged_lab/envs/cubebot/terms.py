"""CubeBot's observation and reward terms (no observation noise: the write-up adds none)."""

from __future__ import annotations

import torch

from legged_lab.deploy.state import quat_rotate as np_quat_rotate
from legged_lab.terms.declare import observation, reward
from legged_lab.utils.math import quat_rotate


@observation(scale="root_pos", description="root position, world frame (m)")
def root_pos(env):
    return env.root_pos


@root_pos.plain_mujoco
def _(s):
    return s.root_pos


@observation(description="root orientation quaternion w, x, y, z (world frame)")
def root_quat(env):
    return env.root_quat


@root_quat.plain_mujoco
def _(s):
    return s.root_quat


@observation(scale="lin_vel", description="root linear velocity, world frame (m/s)")
def root_lin_vel(env):
    return env.root_lin_vel_w


@root_lin_vel.plain_mujoco
def _(s):
    return s.lin_vel_w


@observation(scale="ang_vel", description="root angular velocity, world frame (rad/s)")
def root_ang_vel(env):
    return quat_rotate(env.root_quat, env.root_ang_vel_b)


@root_ang_vel.plain_mujoco
def _(s):
    return np_quat_rotate(s.root_quat, s.ang_vel_b)


@observation(scale="wheel_vel", description="joint (wheel) velocities (rad/s), action order")
def wheel_vel(env):
    return env.dof_vel


@wheel_vel.plain_mujoco
def _(s):
    return s.dof_vel


@reward()
def corner_height(env):
    """Height of the rewarded corner's bumper (asset.reward_corner), m."""
    return env.corner_height


@reward()
def wheel_speed(env):
    """Mean squared wheel speed, as a fraction of the largest commanded one."""
    return torch.mean(torch.square(env.wheel_speed_normalized), dim=1)
