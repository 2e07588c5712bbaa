"""Reward terms (legged_gym's definitions, unscaled), and ``Rewards``: the env's weighted sum of those in use.

A term is used when ``rewards.scales.<name>`` is non-zero; the scale is multiplied by the policy dt once, and
each term's episode sum is logged as ``Episode_Reward/<name>``. Declarations: legged_lab.terms.declare.
"""

from __future__ import annotations

import functools

import torch

from legged_lab.terms.declare import Buffer, Term, evaluate, reward
from legged_lab.utils.config import ConfigError, class_to_dict
from legged_lab.utils.math import where_into


@reward()
def lin_vel_z(env):
    return torch.square(env.base_lin_vel[:, 2])


@reward()
def ang_vel_xy(env):
    return torch.sum(torch.square(env.base_ang_vel[:, :2]), dim=1)


@reward()
def orientation(env):
    return torch.sum(torch.square(env.projected_gravity[:, :2]), dim=1)


@reward(params=("base_height_target",))
def base_height(env, base_height_target):
    if env.heightfield:
        height = torch.mean(env.root_pos[:, 2:3] - env.measured_heights, dim=1)
        return torch.square(height - base_height_target)
    return torch.square(env.root_pos[:, 2] - base_height_target)


@reward()
def torques(env):
    return torch.sum(torch.square(env.torques), dim=1)


@reward()
def dof_vel(env):
    return torch.sum(torch.square(env.dof_vel), dim=1)


@reward()
def dof_acc(env):
    return torch.sum(torch.square((env.last_dof_vel - env.dof_vel) / env.dt), dim=1)


@reward()
def action_rate(env):
    return torch.sum(torch.square(env.last_actions - env.actions), dim=1)


@reward()
def collision(env):
    forces = env.contact_forces[:, env.penalised_contact_indices, :]
    return torch.sum((torch.norm(forces, dim=-1) > 0.1).float(), dim=1)


@reward()
def termination(env):
    return (env.reset_buf.bool() & ~env.time_out_buf).float()


@reward()
def dof_pos_limits(env):
    below = -(env.dof_pos - env.dof_pos_limits[:, 0]).clip(max=0.0)
    above = (env.dof_pos - env.dof_pos_limits[:, 1]).clip(min=0.0)
    return torch.sum(below + above, dim=1)


@reward(params=("soft_dof_vel_limit",))
def dof_vel_limits(env, soft_dof_vel_limit):
    excess = torch.abs(env.dof_vel) - env.dof_vel_limits * soft_dof_vel_limit
    return torch.sum(excess.clip(min=0.0, max=1.0), dim=1)


@reward(params=("soft_torque_limit",))
def torque_limits(env, soft_torque_limit):
    excess = torch.abs(env.torques) - env.torque_limits * soft_torque_limit
    return torch.sum(excess.clip(min=0.0), dim=1)


@reward(params=("tracking_sigma",))
def tracking_lin_vel(env, tracking_sigma):
    error = torch.sum(torch.square(env.commands[:, :2] - env.base_lin_vel[:, :2]), dim=1)
    return torch.exp(-error / tracking_sigma)


@reward(params=("tracking_sigma",))
def tracking_ang_vel(env, tracking_sigma):
    error = torch.square(env.commands[:, 2] - env.base_ang_vel[:, 2])
    return torch.exp(-error / tracking_sigma)


# air time per foot, and each foot's contact of the previous step
@reward(feet=True, buffers={"feet_air_time": Buffer("num_feet"), "last_contacts": Buffer("num_feet", torch.bool)})
def feet_air_time(env):
    # Reward steps of more than 0.5 s, paid once at touch-down. PhysX-era contact filtering:
    # a foot counts as in contact if it was in contact now or in the previous step.
    contact = env.contact_forces[:, env.feet_indices, 2] > 1.0
    contact_filt = contact | env.last_contacts
    env.last_contacts[:] = contact
    first_contact = (env.feet_air_time > 0.0) & contact_filt
    env.feet_air_time += env.dt
    rew = torch.sum((env.feet_air_time - 0.5) * first_contact, dim=1)
    rew *= torch.norm(env.commands[:, :2], dim=1) > 0.1  # no reward for standing commands
    env.feet_air_time *= ~contact_filt
    return rew


@reward(feet=True)
def stumble(env):
    forces = env.contact_forces[:, env.feet_indices, :]
    return torch.any(torch.norm(forces[:, :, :2], dim=2) > 5.0 * torch.abs(forces[:, :, 2]), dim=1).float()


@reward()
def stand_still(env):
    still = torch.norm(env.commands[:, :2], dim=1) < 0.1
    return torch.sum(torch.abs(env.dof_pos - env.default_dof_pos), dim=1) * still


@reward(params=("max_contact_force",), feet=True)
def feet_contact_forces(env, max_contact_force):
    forces = torch.norm(env.contact_forces[:, env.feet_indices, :], dim=-1)
    return torch.sum((forces - max_contact_force).clip(min=0.0), dim=1)


# ---------------------------------------------------------------------------------------------
class Rewards:
    """The terms of ``terms`` with a non-zero ``rewards.scales`` entry, weighted and summed into ``env.rew_buf``.

    Every term's scaled value of the step is a column of ``step_matrix`` (termination last, kept even at scale
    0), summed over the episode in ``episode_matrix`` and, when a world's episode ends, kept in
    ``last_episode_matrix``; ``step``, ``episode`` and ``last_episode`` are their columns by term name (views)."""

    def __init__(self, env, terms: dict[str, Term]) -> None:
        cfg, self.env = env.cfg, env
        named = class_to_dict(cfg.rewards.scales)
        given = {k: v for k, v in named.items() if v != 0}
        self.scales = {k: float(v) * env.dt for k, v in given.items()}
        for name in self.scales:
            if name not in terms:
                raise ConfigError(f"unknown reward term '{name}' in rewards.scales; known terms: "
                                  f"{', '.join(sorted(terms))}")
            for param in terms[name].params:
                if not hasattr(cfg.rewards, param):
                    raise ConfigError(f"reward term '{name}' reads rewards.{param}, which the config does not have: "
                                      f"add {param} to the rewards section")
            if terms[name].feet and not env.num_feet:  # it would pay nothing, silently
                raise ConfigError(f"rewards.scales.{name}={given[name]} reads the feet, but asset.foot_name is "
                                  f"{cfg.asset.foot_name!r} (no feet): name the foot bodies, or set the scale to 0")
        self.terms = terms
        self.names = [k for k in self.scales if k != "termination"]
        self.functions = [functools.partial(evaluate, terms[k], env) for k in self.names]
        self.termination = functools.partial(evaluate, terms["termination"], env) if "termination" in terms else None
        names = self.names + ["termination"]
        dev, shape = env.device, (env.num_envs, len(names))
        self._scale_vec = torch.tensor([self.scales[k] for k in self.names], device=dev)
        self._termination_scale = torch.tensor(self.scales.get("termination", 0.0), device=dev)
        self._zero_scales = [k for k in named if k not in given]
        self.step_matrix = torch.zeros(shape, device=dev)
        self.episode_matrix = torch.zeros(shape, device=dev)
        self.last_episode_matrix = torch.zeros(shape, device=dev)  # each world's last finished episode
        self._log_means = torch.zeros(len(names), device=dev)  # legged_gym's: over the worlds that ended this step
        self._logged = [(i, f"Episode_Reward/{k}") for i, k in enumerate(names) if k in self.scales]

        def columns(matrix):  # the terms in use, as in legged_gym
            return {k: matrix[:, i] for i, k in enumerate(names) if k in self.scales}

        self.step, self.episode, self.last_episode = (columns(m) for m in (self.step_matrix, self.episode_matrix,
                                                                           self.last_episode_matrix))

    def declare_live(self, live) -> None:
        """The parameters and scales of the terms in use stay live; a scale that was 0 is fixed (the step does not
        compute its term)."""
        for name in self.scales:
            for param in self.terms[name].params:  # every scaled term is known (checked above)
                live.value(f"rewards.{param}")  # a float becomes a device scalar; any other value stays fixed
        live.watch([f"rewards.scales.{name}" for name in self.scales], self._refresh_scales)
        for name in self._zero_scales:
            live.fix(f"rewards.scales.{name}", "it was 0, so the step does not compute the term")

    def _refresh_scales(self) -> None:
        scales, dt = self.env.cfg.rewards.scales, self.env.dt
        for name in self.scales:
            self.scales[name] = float(getattr(scales, name)) * dt
        self._scale_vec.copy_(torch.tensor([self.scales[k] for k in self.names]))
        self._termination_scale.fill_(self.scales.get("termination", 0.0))

    def compute(self) -> None:
        """The step's scaled terms (zero in unstable worlds) into ``step_matrix``, their sum into ``env.rew_buf``
        (clipped at 0 with ``rewards.only_positive_rewards``, termination added after), and into the episode's."""
        env, n_terms = self.env, len(self.functions)
        if n_terms:
            terms = torch.stack([fn() for fn in self.functions], dim=1) * self._scale_vec
            terms.masked_fill_(env.unstable.unsqueeze(1), 0.0)
            self.step_matrix[:, :n_terms] = terms
            env.rew_buf[:] = terms.sum(dim=1)
        else:
            env.rew_buf.zero_()
        if env.cfg.rewards.only_positive_rewards:
            env.rew_buf.clamp_(min=0.0)
        if "termination" in self.scales:
            rew = self.termination() * self._termination_scale
            env.rew_buf += rew
            self.step_matrix[:, n_terms] = rew
        self.episode_matrix += self.step_matrix

    def end_episodes(self, mask: torch.Tensor, episode_length_s: float) -> dict[str, torch.Tensor]:
        """Keep the sums of the worlds in ``mask`` as their last episode's and restart them; returns legged_gym's
        log: mean(episode sum of the worlds that ended) / episode length in s, the previous value when none
        ended (a masked sum: no host sync to find the worlds)."""
        col = mask.unsqueeze(1)
        where_into(col, self.episode_matrix, self.last_episode_matrix)
        ended = mask.sum()
        ended_mean = (self.episode_matrix * col).sum(dim=0) / ended.clamp(min=1) / episode_length_s
        # A new tensor each step: rsl-rl keeps every step's log.
        means = torch.where(ended > 0, ended_mean, self._log_means)
        self._log_means.copy_(means)
        self.episode_matrix.masked_fill_(col, 0.0)
        return {key: means[i] for i, key in self._logged}
