"""Per-world domain randomization (friction, base mass) and pushes."""

from __future__ import annotations

import torch

from legged_lab.envs.base.legged_robot import LeggedRobot


def test_friction_and_base_mass_differ_per_world(make_anymal_cfg):
    cfg = make_anymal_cfg(6)
    cfg.domain_rand.randomize_friction = True
    cfg.domain_rand.friction_range = [0.2, 1.4]
    cfg.domain_rand.randomize_base_mass = True
    cfg.domain_rand.added_mass_range = [-5.0, 5.0]
    torch.manual_seed(1)
    env = LeggedRobot(cfg, device="cpu")
    friction = env.sim.model_fields["geom_friction"][..., 0]  # (worlds, geoms)
    assert friction.shape == (6, env.mj_model.ngeom)
    # Every geom of a world (floor and robot) carries that world's sample; worlds differ.
    torch.testing.assert_close(friction, env.friction_coeffs.expand_as(friction))
    assert float(env.friction_coeffs.min()) >= 0.2 and float(env.friction_coeffs.max()) <= 1.4
    assert len(torch.unique(env.friction_coeffs)) == 6
    base_mass = float(env.mj_model.body_mass[1])
    mass = env.sim.model_fields["body_mass"]
    torch.testing.assert_close(mass[:, 1], base_mass + env.added_mass[:, 0])
    assert float(env.added_mass.abs().max()) <= 5.0 and float(env.added_mass.std()) > 0.5
    # Other bodies keep their URDF mass.
    torch.testing.assert_close(mass[:, 2:], torch.tensor(env.mj_model.body_mass[2:], dtype=torch.float32).expand(6, -1))
    # The critic's privileged terms expose them.
    torch.testing.assert_close(env.observation_term("friction"), env.friction_coeffs)
    torch.testing.assert_close(env.observation_term("added_mass"), env.added_mass)

    # A heavier base presses harder on the ground: after settling, foot forces follow each world's mass.
    zeros = torch.zeros(6, 12)
    totals = []
    for _ in range(60):
        env.step(zeros)
        totals.append(env.contact_forces[:, env.feet_indices, 2].sum(1))
    measured = torch.stack(totals[-25:]).mean(0)
    expected = (float(env.mj_model.body_mass.sum()) + env.added_mass[:, 0]) * 9.81
    low_friction = env.friction_coeffs[:, 0] < 0.4  # may slide and sit down: not a weighing
    torch.testing.assert_close(measured[~low_friction], expected[~low_friction], rtol=0.05, atol=0.0)


def test_friction_average_with_ground(make_anymal_cfg):
    cfg = make_anymal_cfg(3)
    cfg.domain_rand.randomize_friction = True
    cfg.domain_rand.friction_range = [0.0, 1.5]
    cfg.domain_rand.friction_average_with_ground = True
    env = LeggedRobot(cfg, device="cpu")
    assert float(env.friction_coeffs.min()) >= 0.5 and float(env.friction_coeffs.max()) <= 1.25


def test_pushes_set_base_velocity_at_the_interval(make_anymal_cfg):
    cfg = make_anymal_cfg(4)
    cfg.domain_rand.push_robots = True
    cfg.domain_rand.push_interval_s = 0.1  # every 5 control steps
    cfg.domain_rand.max_push_vel_xy = 2.0
    env = LeggedRobot(cfg, device="cpu")
    zeros = torch.zeros(4, 12)
    assert env.push_interval == 5
    for _ in range(4):
        env.step(zeros)
        assert float(env.root_lin_vel_w[:, :2].abs().max()) < 0.5  # settling only
    env.step(zeros)  # step 5: pushed after the physics, so the velocity is exactly the push
    pushed = env.root_lin_vel_w[:, :2]
    assert float(pushed.abs().max()) <= 2.0 and float(pushed.abs().max()) > 0.5
