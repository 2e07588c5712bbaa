"""legged_gym's domain randomization of the model: per-world friction and base mass, drawn once at the build."""

from __future__ import annotations

import torch

from legged_lab.robots.model import ROOT_BODY


def randomize_model(env) -> None:
    """Draw ``env``'s per-world ground friction (``friction_coeffs``) and added base mass (``added_mass``) as
    ``domain_rand`` asks, into the simulator's per-world model fields."""
    dr, n, dev = env.cfg.domain_rand, env.num_envs, env.device
    if dr.randomize_friction:
        lo, hi = dr.friction_range
        friction = torch.rand(n, 1, device=dev) * (hi - lo) + lo
        if dr.friction_average_with_ground:
            # PhysX (legged_gym) averages the robot's sampled friction with the ground's.
            friction = 0.5 * (friction + env.cfg.terrain.static_friction)
        env.friction_coeffs = friction
        # MuJoCo combines two geoms' friction with max(): floor and robot get the same value.
        env.sim.model_fields["geom_friction"][:, :, 0] = env.friction_coeffs
    if dr.randomize_base_mass:
        lo, hi = dr.added_mass_range
        env.added_mass = torch.rand(n, 1, device=dev) * (hi - lo) + lo
        mass = env.sim.model_fields["body_mass"]
        mass[:, ROOT_BODY] = float(env.mj_model.body_mass[ROOT_BODY]) + env.added_mass[:, 0]
