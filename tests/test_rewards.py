"""legged_gym's reward terms on crafted states, against values computed by hand.

The state is written straight into the shared env's buffers (or the simulator views behind them) and
each term is evaluated directly (``env.reward_term(name)``); no physics step runs, so the crafted values stay put.
"""

from __future__ import annotations

import math

import pytest
import torch
from conftest import DEFAULT_POSE, T, clean, close, load_benchmark

from legged_lab.utils.config import ConfigError

DT = 0.02  # control.decimation 4 x sim.dt 0.005


def body(env, name):
    return env.robot.body_names.index(name)


def set_contact(env, world, name, force):
    env.sim.cfrc_ext[world, body(env, name), 3:6] = T(force)


@pytest.fixture
def env(clean_anymal):
    return clean_anymal


# ------------------------------------------------------------------------------------------------
def test_env_layout(env):
    """The indices the rewards rely on (checked once so the tests below can use plain numbers)."""
    assert env.num_envs == 4
    assert env.dt == pytest.approx(DT)
    assert env.dof_names == ["LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE",
                             "LH_HAA", "LH_HFE", "LH_KFE", "RH_HAA", "RH_HFE", "RH_KFE"]
    close(env.default_dof_pos, DEFAULT_POSE)
    names = env.robot.body_names
    assert [names[i] for i in env.feet_indices] == ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]
    assert sorted(names[i] for i in env.penalised_contact_indices) == sorted(
        f"{leg}_{part}" for leg in ("LF", "RF", "LH", "RH") for part in ("THIGH", "SHANK"))
    assert [names[i] for i in env.termination_contact_indices] == ["base"]
    close(env.dof_pos_limits, [[-0.72, 0.72], [-1.5, 1.5], [-2.5, 2.5]] * 4)
    close(env.torque_limits, [80.0] * 12)
    close(env.dof_vel_limits, [20.0] * 12)


def test_lin_vel_z(env):
    env.base_lin_vel[:] = T([[0, 0, 0.5], [0, 0, -2], [1, 1, 0], [3, -3, 0.1]])
    close(env.reward_term("lin_vel_z"), [0.25, 4.0, 0.0, 0.01])


def test_ang_vel_xy(env):
    env.base_ang_vel[:] = T([[1, 2, 3], [0, -0.5, 9], [0, 0, 5], [-0.3, 0.4, 0]])
    close(env.reward_term("ang_vel_xy"), [5.0, 0.25, 0.0, 0.25])


def test_orientation(env):
    env.projected_gravity[:] = T([[0, 0, -1], [0.6, 0, -0.8], [0.3, 0.4, -0.866], [0, -1, 0]])
    close(env.reward_term("orientation"), [0.0, 0.36, 0.25, 1.0])


def test_base_height(env):
    assert env.cfg.rewards.base_height_target == 0.5
    env.root_pos[:, 2] = T([0.5, 0.3, 0.8, 0.0])
    close(env.reward_term("base_height"), [0.0, 0.04, 0.09, 0.25])


def test_torques(env):
    env.torques[:] = 0.0
    env.torques[0] = 2.0
    env.torques[1, 4] = 10.0
    env.torques[3] = torch.arange(1, 13, dtype=torch.float32)  # 1^2 + ... + 12^2 = 650
    close(env.reward_term("torques"), [48.0, 100.0, 0.0, 650.0])


def test_dof_vel(env):
    env.dof_vel[:] = 0.0
    env.dof_vel[0] = -1.0
    env.dof_vel[1, 0] = 3.0
    env.dof_vel[1, 11] = 4.0
    env.dof_vel[2] = 0.5
    close(env.reward_term("dof_vel"), [12.0, 25.0, 3.0, 0.0])
    assert float(env.sim.qvel[1, 6]) == 3.0  # dof_vel is a view of the simulator's qvel


def test_dof_acc(env):
    env.dof_vel[:] = 0.0
    env.last_dof_vel[:] = 0.0
    env.dof_vel[0, 0] = 0.1  # (0.1 / 0.02)^2 = 25
    env.dof_vel[1] = 1.0
    env.last_dof_vel[1] = 1.02  # 12 x (0.02 / 0.02)^2 = 12
    env.dof_vel[2] = 5.0
    env.last_dof_vel[2] = 5.0
    env.last_dof_vel[3, 3] = -0.2  # (0.2 / 0.02)^2 = 100
    close(env.reward_term("dof_acc"), [25.0, 12.0, 0.0, 100.0], atol=1e-3)


def test_action_rate(env):
    env.actions[:] = 0.0
    env.last_actions[:] = 0.0
    env.actions[0, 0] = 1.0
    env.actions[1] = 0.5
    env.actions[2] = 0.7
    env.last_actions[2] = 0.7
    env.last_actions[3, 5] = -3.0
    close(env.reward_term("action_rate"), [1.0, 3.0, 0.0, 9.0])


def test_collision(env):
    set_contact(env, 0, "LF_THIGH", [0, 0, 1.0])
    set_contact(env, 1, "LF_SHANK", [0.05, 0, 0])  # below the 0.1 N threshold
    set_contact(env, 1, "LF_FOOT", [0, 0, 300.0])  # feet are not penalised
    set_contact(env, 1, "base", [0, 0, 50.0])  # the base neither (it terminates)
    for leg in ("LF", "RF", "LH", "RH"):
        for part in ("THIGH", "SHANK"):
            set_contact(env, 2, f"{leg}_{part}", [0.12, 0.16, 0])  # norm 0.2
    set_contact(env, 3, "RH_SHANK", [0, -0.2, 0])
    set_contact(env, 3, "LH_THIGH", [0, 0, 0.2])
    close(env.reward_term("collision"), [1.0, 0.0, 8.0, 2.0])


def test_termination(env):
    env.reset_buf[:] = torch.tensor([1, 1, 0, 0])
    env.time_out_buf[:] = torch.tensor([False, True, False, True])
    close(env.reward_term("termination"), [1.0, 0.0, 0.0, 0.0])


def test_dof_pos_limits(env):
    env.dof_pos[:] = T(DEFAULT_POSE)  # inside the limits: 0
    env.dof_pos[1, 0] = 0.82  # HAA above 0.72 by 0.1
    env.dof_pos[1, 2] = -2.7  # KFE below -2.5 by 0.2
    env.dof_pos[2, 4] = 1.5  # exactly at the limit: 0
    env.dof_pos[3, 7] = -2.0  # HFE below -1.5 by 0.5
    env.dof_pos[3, 9] = -1.0  # HAA below -0.72 by 0.28
    close(env.reward_term("dof_pos_limits"), [0.0, 0.3, 0.0, 0.78])


def test_dof_vel_limits(env):
    env.dof_vel[:] = 0.0
    env.dof_vel[0, 0] = 20.5  # 0.5 over the 20 rad/s limit
    env.dof_vel[0, 1] = -25.0  # 5 over, clipped to 1
    env.dof_vel[1] = 19.0  # under the limit everywhere
    env.dof_vel[2] = -20.25  # 12 x 0.25
    close(env.reward_term("dof_vel_limits"), [1.5, 0.0, 3.0, 0.0])


def test_torque_limits(env):
    env.torques[:] = 0.0
    env.torques[0, 0] = 85.0
    env.torques[0, 1] = -90.0
    env.torques[1] = 80.0  # at the limit: 0
    env.torques[2, 11] = 100.0
    close(env.reward_term("torque_limits"), [15.0, 0.0, 20.0, 0.0])


def test_tracking_lin_vel(env):
    assert env.cfg.rewards.tracking_sigma == 0.25
    env.commands[:] = T([[1, 0, 0, 0], [0, 0, 0, 0], [0.3, -0.2, 0, 0], [1, 1, 0, 0]])
    env.base_lin_vel[:] = T([[0.5, 0, 0], [0, 0.5, 7], [0.3, -0.2, -1], [0, 0, 0]])
    close(env.reward_term("tracking_lin_vel"), [math.exp(-1.0), math.exp(-1.0), 1.0, math.exp(-8.0)])


def test_tracking_ang_vel(env):
    env.commands[:] = T([[0, 0, 1, 0], [5, 5, 0, 0], [0, 0, -1, 0], [0, 0, 0.5, 0]])
    env.base_ang_vel[:] = T([[0, 0, 0.5], [3, 3, 0], [0, 0, 0], [0.9, 0.9, 0.5]])
    close(env.reward_term("tracking_ang_vel"), [math.exp(-1.0), 1.0, math.exp(-4.0), 1.0])


def test_feet_air_time(env):
    feet = ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]
    env.commands[:] = T([[1, 0, 0, 0], [0.05, 0.05, 0, 0], [1, 0, 0, 0], [0, -1, 0, 0]])
    env.feet_air_time[:] = T([[0.6, 0.3, 0.0, 0.6], [0.6, 0.3, 0.0, 0.6], [0.6, 0.6, 0.6, 0.6],
                              [0.7, 0.0, 0.0, 0.0]])
    env.last_contacts[:] = torch.tensor([[False] * 4, [False] * 4, [False] * 4, [True, False, False, False]])
    for world in (0, 1):  # three feet touch down, the RH foot stays in the air
        for foot in feet[:3]:
            set_contact(env, world, foot, [0, 0, 50.0])
    # world 2: all feet in the air. world 3: LF lifted this step but was down last step (filtered contact).

    # world 0: LF (0.6 + 0.02 - 0.5) + RF (0.3 + 0.02 - 0.5) = 0.12 - 0.18; LH had no air time.
    # world 1: same contacts, but the command norm 0.0707 is a standing command: nothing.
    # world 3: LF counts as in contact through last_contacts: 0.7 + 0.02 - 0.5.
    close(env.reward_term("feet_air_time"), [-0.06, 0.0, 0.0, 0.22])
    close(env.feet_air_time, [[0, 0, 0, 0.62], [0, 0, 0, 0.62], [0.62] * 4, [0, 0.02, 0.02, 0.02]])
    assert env.last_contacts.tolist() == [[True, True, True, False]] * 2 + [[False] * 4] * 2

    # Next step, same contacts: feet that stay down pay nothing again; airborne feet keep counting.
    close(env.reward_term("feet_air_time"), [0.0, 0.0, 0.0, 0.0])
    close(env.feet_air_time, [[0, 0, 0, 0.64], [0, 0, 0, 0.64], [0.64] * 4, [0.02, 0.04, 0.04, 0.04]])

    # RH touches down in worlds 0 and 1, every foot in world 2: paid once, at first contact.
    for world in (0, 1, 2):
        set_contact(env, world, "RH_FOOT", [0, 0, 50.0])
    for foot in feet[:3]:
        set_contact(env, 2, foot, [0, 0, 50.0])
    close(env.reward_term("feet_air_time"), [0.16, 0.0, 4 * 0.16, 0.0])
    close(env.reward_term("feet_air_time"), [0.0, 0.0, 0.0, 0.0])


def test_feet_air_time_ignores_weak_contact(env):
    env.commands[:] = T([[1, 0, 0, 0]] * 4)
    env.feet_air_time[:] = 0.6
    env.last_contacts[:] = False
    set_contact(env, 0, "LF_FOOT", [0, 0, 1.0])  # not above the 1 N threshold
    set_contact(env, 1, "LF_FOOT", [50.0, 0, 0])  # horizontal only: z decides
    set_contact(env, 2, "LF_FOOT", [0, 0, 1.5])
    close(env.reward_term("feet_air_time"), [0.0, 0.0, 0.12, 0.0])


def test_stumble(env):
    set_contact(env, 0, "LF_FOOT", [6.0, 0, 1.0])  # 6 > 5 x 1
    set_contact(env, 1, "RF_FOOT", [4.0, 3.0, 1.0])  # 5 is not > 5
    set_contact(env, 1, "LH_FOOT", [0, 0, 100.0])
    set_contact(env, 2, "LF_SHANK", [100.0, 0, 0])  # not a foot
    set_contact(env, 3, "RH_FOOT", [0.1, 0, 0])
    set_contact(env, 3, "LF_FOOT", [0.0, 1.0, -0.1])  # |z| is used
    close(env.reward_term("stumble"), [1.0, 0.0, 0.0, 1.0])


def test_stand_still(env):
    offsets = [0.1, -0.2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    env.dof_pos[:] = T(DEFAULT_POSE)
    env.dof_pos[0] += T(offsets)
    env.dof_pos[1] += T(offsets)
    env.dof_pos[2] += T(offsets)
    env.dof_pos[3, 11] = 0.0  # 0.8 away from the default
    env.commands[:] = T([[0, 0, 1, 0], [0.5, 0, 0, 0], [0.05, 0.05, 0, 0], [0, 0, 0, 0]])
    close(env.reward_term("stand_still"), [0.3, 0.0, 0.3, 0.8])


def test_feet_contact_forces(env):
    assert env.cfg.rewards.max_contact_force == 350.0
    set_contact(env, 0, "LF_FOOT", [0, 0, 400.0])
    set_contact(env, 1, "LF_FOOT", [300.0, 0, 400.0])  # norm 500
    set_contact(env, 1, "RF_FOOT", [0, 0, 100.0])
    set_contact(env, 2, "base", [0, 0, 1000.0])  # not a foot
    for foot in ("LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"):
        set_contact(env, 3, foot, [0, 0, 360.0])
    close(env.reward_term("feet_contact_forces"), [50.0, 150.0, 0.0, 40.0], atol=1e-3)


# ------------------------------------------------------------------------------------------------
# compute_reward
def test_reward_scales_are_multiplied_by_dt(env):
    expected = {  # anymal_flat's non-zero scales x 0.02
        "tracking_lin_vel": 0.02, "tracking_ang_vel": 0.01, "lin_vel_z": -0.04, "ang_vel_xy": -0.001,
        "orientation": -0.1, "torques": -5e-7, "dof_acc": -5e-9, "feet_air_time": 0.04,
        "collision": -0.02, "action_rate": -0.0002,
    }
    assert set(env.reward_scales) == set(expected)  # zero scales (termination is -0.0) are dropped
    for name, value in expected.items():
        assert env.reward_scales[name] == pytest.approx(value, rel=1e-9), name
    assert set(env.episode_sums) == set(expected)


def _neutral_state(env):
    """A state where every anymal_flat term is 0 except both tracking terms, which are 1."""
    env.base_lin_vel[:] = T([1, 0, 0])
    env.base_ang_vel[:] = 0.0
    env.projected_gravity[:] = T([0, 0, -1])
    env.commands[:] = T([1, 0, 0, 0])
    env.torques[:] = 0.0
    env.dof_vel[:] = 0.0
    env.last_dof_vel[:] = 0.0
    env.actions[:] = 0.0
    env.last_actions[:] = 0.0
    env.feet_air_time[:] = 0.0
    env.last_contacts[:] = False
    env.sim.cfrc_ext.zero_()
    env.reset_buf[:] = 0
    env.time_out_buf[:] = False


def test_compute_reward_sums_scaled_terms(env):
    _neutral_state(env)
    env.torques[0, 0] = 10.0  # torques 100 x -5e-7 = -5e-5
    env.base_lin_vel[2] = T([0.5, 0, 0])  # tracking_lin_vel exp(-1)
    env.base_lin_vel[3] = T([1, 0, 1])  # lin_vel_z 1 x -0.04: the sum is negative
    env.compute_reward()
    # world 0: 0.02 + 0.01 - 0.00005; world 1: 0.02 + 0.01; world 2: 0.02 exp(-1) + 0.01;
    # world 3: 0.02 + 0.01 - 0.04 = -0.01, clipped to 0 (only_positive_rewards).
    close(env.rew_buf, [0.02995, 0.03, 0.02 * math.exp(-1) + 0.01, 0.0], atol=1e-7)
    close(env.episode_sums["tracking_lin_vel"], [0.02, 0.02, 0.02 * math.exp(-1), 0.02], atol=1e-7)
    close(env.episode_sums["torques"], [-5e-5, 0, 0, 0], atol=1e-9)
    # episode_sums hold the unclipped terms.
    close(env.episode_sums["lin_vel_z"], [0, 0, 0, -0.04], atol=1e-7)
    total3 = sum(float(s[3]) for s in env.episode_sums.values())
    assert total3 == pytest.approx(-0.01, abs=1e-7)

    # A second step accumulates.
    env.compute_reward()
    close(env.episode_sums["tracking_ang_vel"], [0.02] * 4, atol=1e-7)
    close(env.episode_sums["lin_vel_z"], [0, 0, 0, -0.08], atol=1e-7)
    close(env.rew_buf, [0.02995, 0.03, 0.02 * math.exp(-1) + 0.01, 0.0], atol=1e-7)


def test_compute_reward_without_clipping(make_anymal):
    env = clean(make_anymal(4, rewards__only_positive_rewards=False))  # fixed once built: set before
    _neutral_state(env)
    env.base_lin_vel[3] = T([1, 0, 1])
    env.compute_reward()
    close(env.rew_buf, [0.03, 0.03, 0.03, -0.01], atol=1e-7)


def test_termination_is_added_after_clipping(make_anymal):
    # anymal_flat has termination = -0.0 (inactive); give it a scale of -1 (x dt = -0.02).
    env = clean(make_anymal(4, rewards__scales__termination=-1.0))
    termination_sums = env.rewards.episode_matrix[:, -1]  # termination's column
    _neutral_state(env)
    env.base_lin_vel[2:4] = T([1, 0, 1])  # worlds 2 and 3: sum -0.01 before clipping
    env.reset_buf[:] = torch.tensor([0, 1, 1, 1])
    env.time_out_buf[:] = torch.tensor([False, False, False, True])  # world 3 timed out: no penalty
    env.compute_reward()
    # world 1: 0.03 - 0.02; world 2: clip(-0.01) = 0, then - 0.02; world 3: clip(-0.01) = 0.
    close(env.rew_buf, [0.03, 0.01, -0.02, 0.0], atol=1e-7)
    close(termination_sums, [0, -0.02, -0.02, 0], atol=1e-7)
    env.cfg.rewards.scales.termination = -2.0  # live: the next reward reads it
    env.compute_reward()
    close(termination_sums, [0, -0.06, -0.06, 0], atol=1e-7)


def test_reward_values_set_after_the_build_reach_the_next_step(env):
    """A reward parameter and a reward scale set on the built env's config change the next step's reward
    (device values the step reads, captured or not); a value the step reads once is refused in one line."""
    rewards = env.cfg.rewards
    try:
        rewards.tracking_sigma = 0.5  # 0.25 when built
        rewards.scales.tracking_lin_vel = 2.0  # 1.0 when built
        env.step(torch.zeros(4, 12))
        assert not env.reset_buf.any()
        error = torch.sum(torch.square(env.commands[:, :2] - env.base_lin_vel[:, :2]), dim=1)
        assert error.min() > 0.01  # so that sigma 0.25 and 0.5 pay clearly apart
        expected = 2.0 * DT * torch.exp(-error / 0.5)
        torch.testing.assert_close(env.step_rewards["tracking_lin_vel"], expected, rtol=1e-5, atol=1e-7)
    finally:
        rewards.tracking_sigma, rewards.scales.tracking_lin_vel = 0.25, 1.0
    assert env.reward_scales["tracking_lin_vel"] == pytest.approx(DT)
    with pytest.raises(ConfigError) as raised:
        rewards.only_positive_rewards = False
    assert str(raised.value) == ("rewards.only_positive_rewards is fixed when the env is built (the captured env "
                                 "step, sim.capture_env_step, reads it once): set it before building the env")
    assert rewards.only_positive_rewards is True


def test_episode_sums_move_to_last_episode_on_reset(env):
    _neutral_state(env)
    env.compute_reward()
    env.compute_reward()
    env.compute_reward()
    env.reset_idx(torch.tensor([True, False, True, False]))
    close(env.last_episode_sums["tracking_lin_vel"], [0.06, 0, 0.06, 0], atol=1e-7)
    close(env.episode_sums["tracking_lin_vel"], [0, 0.06, 0, 0.06], atol=1e-7)
    # Logged per second of episode: mean over the worlds that reset / 20 s.
    logged = float(env.extras["log"]["Episode_Reward/tracking_lin_vel"])
    assert logged == pytest.approx(0.06 / 20.0, rel=1e-5)


def test_reward_signal_shrinks_as_the_action_noise_grows():
    """benchmarks/reward_signal.py: noisier actions raise the joint-acceleration and action-rate penalties,
    so more of ANYmal's clipped rewards are exactly 0 (the analysis behind docs/results.md's "Seeds")."""
    module = load_benchmark("reward_signal")
    quiet, noisy = (module.reward_signal("anymal_flat", std, steps=50, num_envs=8, overrides=[]) for std in (0.0, 3.0))
    assert noisy["zero_share"] > quiet["zero_share"] + 0.3
    assert noisy["terms"]["dof_acc"] < 10 * quiet["terms"]["dof_acc"] < 0.0
    assert noisy["terms"]["action_rate"] < quiet["terms"]["action_rate"] == 0.0  # zero actions never change
