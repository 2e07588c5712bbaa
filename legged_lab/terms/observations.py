"""Observation terms, each with its plain-MuJoCo definition beside it, and ``Observations``: the env's groups.

A term returns the raw quantity, (num_envs, k); its declaration names its scale and noise entries
(``normalization.obs_scales``, ``noise.noise_scales``) and says what it is; ``@<term>.plain_mujoco`` computes the
same quantity for one robot from a ``RobotState`` (legged_lab.deploy.state), for the deploy bundle and sim2sim.
The groups (``observations.policy`` / ``critic``) are the terms concatenated in their listed order, scaled,
noised (policy only) and clipped to ``normalization.clip_observations``. Declarations: legged_lab.terms.declare.
"""

from __future__ import annotations

import functools

import numpy as np
import torch
from tensordict import TensorDict

from legged_lab.deploy.state import GRAVITY_DIRECTION, quat_rotate_inverse
from legged_lab.terms.declare import Term, column_values, evaluate, observation
from legged_lab.terrains import HeightLookup
from legged_lab.utils.config import ConfigError
from legged_lab.utils.math import yaw_from_quat

GROUPS = ("policy", "critic")


@observation(scale="lin_vel", noise="lin_vel", description="base linear velocity, base frame (m/s)")
def base_lin_vel(env):
    return env.base_lin_vel


@base_lin_vel.plain_mujoco
def _(s):
    return quat_rotate_inverse(s.root_quat, s.lin_vel_w)


@observation(scale="ang_vel", noise="ang_vel",
             description="base angular velocity, base frame (rad/s; MuJoCo's free-joint qvel[3:6])")
def base_ang_vel(env):
    return env.base_ang_vel


@base_ang_vel.plain_mujoco
def _(s):
    return s.ang_vel_b


@observation(noise="gravity", description="unit gravity direction in the base frame ((0, 0, -1) when level)")
def projected_gravity(env):
    return env.projected_gravity


@projected_gravity.plain_mujoco
def _(s):
    return quat_rotate_inverse(s.root_quat, GRAVITY_DIRECTION)


# x, y velocity and yaw rate; the heading is not observed
@observation(scale=("lin_vel", "lin_vel", "ang_vel"),
             description="velocity command: lin_vel_x, lin_vel_y (m/s, base frame), ang_vel_yaw (rad/s)")
def commands(env):
    return env.commands[:, :3]


@commands.plain_mujoco
def _(s):
    return s.command[:3]


@observation(scale="dof_pos", noise="dof_pos", description="joint positions minus the default positions (rad), "
                                                          "action order")
def dof_pos(env):
    return env.dof_pos - env.default_dof_pos


@dof_pos.plain_mujoco
def _(s):
    return s.dof_pos - s.default_dof_pos


@observation(scale="dof_vel", noise="dof_vel", description="joint velocities (rad/s), action order")
def dof_vel(env):
    return env.dof_vel


@dof_vel.plain_mujoco
def _(s):
    return s.dof_vel


@observation(description="the previous policy output, clipped to control.clip_actions (zeros after a reset)")
def actions(env):
    return env.actions


@actions.plain_mujoco
def _(s):
    return s.last_actions


@observation(description="ground friction coefficient")
def friction(env):
    return env.friction_coeffs


@friction.plain_mujoco
def _(s):
    return np.array([s.friction])


@observation(description="mass added to the base (kg)")
def added_mass(env):
    return env.added_mass


@added_mass.plain_mujoco
def _(s):
    return np.array([s.added_mass])


@observation(description="base height, world z (m)")
def base_height(env):
    return env.root_pos[:, 2:3]


@base_height.plain_mujoco
def _(s):
    return s.root_pos[2:3]


@observation(scale="height_measurements", noise="height_measurements",
             description="base z - 0.5 m - ground height at each scan point, clipped to [-1, 1] m; points (x, y) of "
                         "observations.height_scan_points, in the base frame turned by yaw only")
def height_scan(env):
    heights = env.height_scan.measure()
    return torch.clip(env.root_pos[:, 2:3] - 0.5 - heights, -1.0, 1.0)


@height_scan.plain_mujoco
def _(s):
    return np.clip(s.root_pos[2] - 0.5 - s.ground_heights, -1.0, 1.0)


# ---------------------------------------------------------------------------------------------
class HeightScan:
    """The terrain height under the scan points ``terrain.measured_points_x/y`` (a grid in the base frame turned
    by yaw; legged_gym's _get_heights), sampled from the terrain's height grid; zeros on a plane."""

    def __init__(self, env) -> None:
        t, dev, self.env = env.cfg.terrain, env.device, env
        gx, gy = torch.meshgrid(torch.tensor(t.measured_points_x, device=dev),
                                torch.tensor(t.measured_points_y, device=dev), indexing="ij")
        self.points = torch.stack((gx.flatten(), gy.flatten()), dim=1)  # (P, 2) base frame
        self.heights = torch.zeros(env.num_envs, self.points.shape[0], device=dev)
        self.lookup = HeightLookup(env.terrain, dev) if env.heightfield else None

    def measure(self) -> torch.Tensor:
        """``heights`` for the current base poses (in place: a captured step keeps the buffer)."""
        if self.lookup is None:
            return self.heights
        env = self.env
        yaw = yaw_from_quat(env.root_quat)
        cos, sin = torch.cos(yaw).unsqueeze(1), torch.sin(yaw).unsqueeze(1)
        px, py = self.points[:, 0], self.points[:, 1]
        xy = torch.stack((cos * px - sin * py, sin * px + cos * py), dim=-1) + env.root_pos[:, None, :2]
        self.heights[:] = self.lookup(xy)
        return self.heights


class Observations:
    """The observation groups of ``env`` from ``terms`` (see the module docstring). Each term is computed once
    per step, also when both groups use it; per column of each group ``scales`` holds the term's scale and
    ``noise_scale_vec`` the policy group's noise amplitude (noise entry x scale x ``noise.noise_level``)."""

    def __init__(self, env, terms: dict[str, Term]) -> None:
        cfg, self.env = env.cfg, env
        for group in GROUPS:
            for name in getattr(cfg.observations, group):
                if name not in terms:
                    raise ConfigError(f"unknown observation term '{name}' in observations.{group}; "
                                      f"known terms: {', '.join(sorted(terms))}")
        self.names = {g: list(getattr(cfg.observations, g)) for g in GROUPS}
        self.terms = {name: terms[name] for names in self.names.values() for name in names}
        self._fns = {name: functools.partial(evaluate, term, env) for name, term in self.terms.items()}
        self.shared = self.names["critic"] == self.names["policy"]
        obs_scales, noise_scales = cfg.normalization.obs_scales, cfg.noise.noise_scales
        self.widths, scales, noise = {}, {}, {}
        for name, fn in self._fns.items():
            value = fn()
            if value.dim() != 2 or value.shape[0] != env.num_envs:
                raise ValueError(f"observation term '{name}' returned shape {tuple(value.shape)}; an observation "
                                 f"term returns (num_envs, k) = ({env.num_envs}, k)")
            term, self.widths[name] = self.terms[name], int(value.shape[1])
            scales[name] = column_values(obs_scales, term.scale, value.shape[1], name, "normalization.obs_scales")
            amplitude = 0.0 if term.noise is None else column_values(noise_scales, term.noise, 1, name,
                                                                     "noise.noise_scales")[0]
            noise[name] = [amplitude * scale for scale in scales[name]]  # in observation (scaled) units

        def columns(table, group):
            return torch.tensor([v for name in self.names[group] for v in table[name]], device=env.device)

        self.scales = {group: columns(scales, group) for group in GROUPS}  # the deploy bundle reads them too
        self._noise_amplitudes = columns(noise, "policy")  # before noise.noise_level
        self.noise_scale_vec = self._noise_amplitudes * cfg.noise.noise_level
        self.add_noise = cfg.noise.add_noise
        self.num_obs = int(self.noise_scale_vec.shape[0])

    def declare_live(self, live) -> None:
        """Noise on/off and its level stay live when the env was built with noise (off: 0 amplitude); without
        noise the step adds none, so turning it on later is refused."""
        if self.add_noise:
            live.watch(("noise.add_noise", "noise.noise_level"), self._refresh_noise)
        else:
            live.fix("noise.add_noise", "it was False, so the step adds no noise")

    def _refresh_noise(self) -> None:
        noise = self.env.cfg.noise
        self.noise_scale_vec.copy_(self._noise_amplitudes * (noise.noise_level if noise.add_noise else 0.0))

    def compute(self) -> TensorDict:
        """The groups of the current state: {"policy", "critic"} (one tensor when both are the same, noise off)."""
        env = self.env
        clip = env.cfg.normalization.clip_observations
        terms = {name: fn() for name, fn in self._fns.items()}  # raw quantities
        policy = torch.cat([terms[name] for name in self.names["policy"]], dim=-1) * self.scales["policy"]
        critic = policy if self.shared else (
            torch.cat([terms[name] for name in self.names["critic"]], dim=-1) * self.scales["critic"])
        if self.add_noise:  # the policy's observations only: the critic sees them clean
            policy = policy + (2.0 * torch.rand_like(policy) - 1.0) * self.noise_scale_vec
        policy = torch.clamp(policy, -clip, clip)
        critic = policy if self.shared and not self.add_noise else torch.clamp(critic, -clip, clip)
        return TensorDict({"policy": policy, "critic": critic}, batch_size=[env.num_envs], device=env.device)

