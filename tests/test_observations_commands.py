"""Observations, observation noise, velocity commands, unstable worlds and episode logs of anymal_flat.

States are crafted by writing the simulator views (root pose/velocity, joint state) and the env's
buffers, then calling the env's own pieces (``refresh_base_state``, ``compute_observations``,
``velocity_commands.resample``, ``update_commands``, ``check_termination``, ``reset_idx``).
Every expected number below is worked out by hand in the test, not recomputed with the env's formula.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from conftest import DEFAULT_POSE, T, close

from legged_lab.utils.math import quat_rotate_inverse

REWARD_TERMS = ["tracking_lin_vel", "tracking_ang_vel", "lin_vel_z", "ang_vel_xy", "orientation", "torques",
                "dof_acc", "feet_air_time", "collision", "action_rate"]  # the non-zero scales of anymal_flat


def yaw_quat(yaw):
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


@pytest.fixture
def env(clean_anymal):
    return clean_anymal


@pytest.fixture(scope="module")
def noisy_env(make_anymal):
    return make_anymal(4, noise__add_noise=True, noise__noise_level=1.0)


@pytest.fixture(scope="module")
def heading_env(make_anymal):
    return make_anymal(4, commands__heading_command=True)


# ------------------------------------------------------------------------------------------------
# 1. observation layout
def _craft_state(env):
    c45 = math.cos(math.pi / 4)
    env.root_quat[:] = T([
        [c45, 0.0, 0.0, c45],                                  # yaw +90 deg
        [c45, c45, 0.0, 0.0],                                  # roll +90 deg
        [math.cos(0.15), math.sin(0.15), 0.0, 0.0],            # roll +0.3 rad
        [math.cos(math.radians(15)), 0.0, math.sin(math.radians(15)), 0.0],  # pitch +30 deg
    ])
    env.root_lin_vel_w[:] = T([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1.0]])
    env.root_ang_vel_b[:] = T([[4.0, -8.0, 2.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [-2.0, 0.4, 6.0]])
    env.commands[:] = T([[0.5, -0.3, 1.2, 0.7], [-1.0, 1.0, -1.5, 0.0], [0.0, 0.0, 0.0, 0.0],
                         [0.25, 0.75, 0.1, -2.0]])
    env.dof_pos[:] = T([[0.2] * 12, [0.0] * 12, DEFAULT_POSE, DEFAULT_POSE])
    env.dof_vel[:] = T([[float(j - 6) for j in range(12)], [10.0] * 12, [0.0] * 12, [-2.0] * 12])
    env.actions[:] = T([[0.1 * j for j in range(12)], [0.0] * 12, [0.5] * 12, [-1.5] * 12])
    env.refresh_base_state()
    env.compute_observations()


def test_policy_observation_layout(env):
    assert env.observations.add_noise is False
    _craft_state(env)
    obs = env.obs_dict["policy"]
    assert obs.shape == (4, 48) and env.num_obs == 48

    # Base-frame linear velocity (x2). Body axes in world coordinates (columns of R):
    #  yaw +90: bx=(0,1,0), by=(-1,0,0), bz=(0,0,1): v_w=(1,0,0) -> (v.bx, v.by, v.bz) = (0,-1,0)
    #  roll +90: bx=(1,0,0), by=(0,0,1), bz=(0,-1,0): v_w=(0,0,1) -> (0,1,0)
    #  roll 0.3: by=(0,cos.3,sin.3), bz=(0,-sin.3,cos.3): v_w=(.5,1,0) -> (.5, .955336, -.295520)
    #  pitch +30: bx=(cos30,0,-sin30), bz=(sin30,0,cos30): v_w=(0,0,1) -> (-.5, 0, .866025)
    close(obs[:, 0:3], [[0.0, -2.0, 0.0], [0.0, 2.0, 0.0], [1.0, 1.910673, -0.591040], [-1.0, 0.0, 1.732051]])
    # Body-frame angular velocity (x0.25), taken as is from the free joint.
    close(obs[:, 3:6], [[1.0, -2.0, 0.5], [0.0, 0.0, 0.0], [0.25, 0.25, 0.25], [-0.5, 0.1, 1.5]])
    # Gravity (0,0,-1) in body coordinates = (g.bx, g.by, g.bz):
    #  yaw: (0,0,-1); roll +90: (0,-1,0); roll 0.3: (0,-sin.3,-cos.3); pitch +30: (sin30, 0, -cos30)
    close(obs[:, 6:9], [[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [0.0, -0.295520, -0.955336], [0.5, 0.0, -0.866025]])
    # Commands x, y (x2), yaw rate (x0.25); the heading command is not observed.
    close(obs[:, 9:12], [[1.0, -0.6, 0.3], [-2.0, 2.0, -0.375], [0.0, 0.0, 0.0], [0.5, 1.5, 0.025]])
    # Joint positions relative to the default pose (LF, RF: 0, .4, -.8; LH, RH: 0, -.4, .8).
    close(obs[:, 12:24], [[0.2, -0.2, 1.0, 0.2, -0.2, 1.0, 0.2, 0.6, -0.6, 0.2, 0.6, -0.6],
                          [0.0, -0.4, 0.8, 0.0, -0.4, 0.8, 0.0, 0.4, -0.8, 0.0, 0.4, -0.8],
                          [0.0] * 12, [0.0] * 12])
    # Joint velocities (x0.05).
    close(obs[:, 24:36], [[-0.3, -0.25, -0.2, -0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2, 0.25],
                          [0.5] * 12, [0.0] * 12, [-0.1] * 12])
    # Last actions, unscaled.
    close(obs[:, 36:48], [[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1],
                          [0.0] * 12, [0.5] * 12, [-1.5] * 12])
    # Without noise the critic sees exactly the same terms.
    assert torch.equal(env.obs_dict["critic"], obs)


def test_observation_clipping(env):
    assert env.cfg.normalization.clip_observations == 100.0
    env.dof_vel[0, 0] = 1.0e4     # 500 -> 100
    env.dof_vel[0, 1] = -3.0e3    # -150 -> -100
    env.dof_vel[0, 2] = 1999.0    # 99.95, inside the clip
    env.root_lin_vel_w[2] = T([80.0, -0.5, 0.0])  # identity orientation: (160, -1) -> (100, -1)
    env.refresh_base_state()
    env.compute_observations()
    for group in ("policy", "critic"):
        obs = env.obs_dict[group]
        close(obs[0, 24:27], [100.0, -100.0, 99.95], atol=1e-3)
        close(obs[2, 0:2], [100.0, -1.0])
        assert obs.abs().max() <= 100.0


# ------------------------------------------------------------------------------------------------
# 2. observation noise
def test_noise_scale_vector(noisy_env):
    expected = T([0.2] * 3 + [0.05] * 3 + [0.05] * 3 + [0.0] * 3 + [0.01] * 12 + [0.075] * 12 + [0.0] * 12)
    assert noisy_env.observations.add_noise is True
    assert torch.equal(noisy_env.observations.noise_scale_vec, expected), noisy_env.observations.noise_scale_vec


def test_noise_is_uniform_within_bounds(noisy_env):
    env = noisy_env
    bound = T([0.2] * 3 + [0.05] * 6 + [0.0] * 3 + [0.01] * 12 + [0.075] * 12 + [0.0] * 12)
    torch.manual_seed(1)
    diffs, critics = [], []
    for _ in range(250):
        env.compute_observations()
        diffs.append(env.obs_dict["policy"] - env.obs_dict["critic"])
        critics.append(env.obs_dict["critic"].clone())
    diff = torch.cat(diffs)  # (1000, 48)
    assert all(torch.equal(c, critics[0]) for c in critics)  # the critic stays noise free
    noisy = bound > 0
    assert torch.all(diff[:, ~noisy] == 0.0)  # commands and actions carry no noise
    peak = diff.abs().max(dim=0).values
    assert torch.all(peak <= bound * (1 + 1e-5) + 1e-7), peak
    # 1000 uniform draws per column: P(max |u| < 0.95 b) = 0.95^1000 ~ 5e-23.
    assert torch.all(peak[noisy] >= 0.95 * bound[noisy]), peak
    # Uniform on [-b, b]: E|u| = b/2 (a Gaussian of std b would give 0.8 b); mean ~ 0.
    mean_abs = diff.abs().mean(dim=0)[noisy] / bound[noisy]
    assert torch.all((mean_abs > 0.45) & (mean_abs < 0.55)), mean_abs
    assert torch.all(diff.mean(dim=0)[noisy].abs() < 0.1 * bound[noisy])
    # Independent across worlds and calls.
    assert not torch.equal(diffs[0][0], diffs[0][1]) and not torch.equal(diffs[0], diffs[1])


# ------------------------------------------------------------------------------------------------
# 3. commands
def test_resample_only_masked_envs(env):
    env.commands[:] = 9.0
    torch.manual_seed(2)
    env.velocity_commands.resample(T([1, 0, 1, 0]).bool())
    assert torch.all(env.commands[[1, 3]] == 9.0)
    new = env.commands[[0, 2]]
    assert torch.all(new != 9.0)
    assert torch.all(new[:, :2].abs() <= 1.0) and torch.all(new[:, 2].abs() <= 1.5)
    assert torch.all(new[:, 3].abs() <= 3.14159)


def test_resampled_command_distribution(env):
    torch.manual_seed(3)
    everyone = torch.ones(4, dtype=torch.bool)
    samples = []
    for _ in range(2500):
        env.velocity_commands.resample(everyone)
        samples.append(env.commands.clone())
    c = torch.cat(samples)  # (10000, 4)
    x, y, yaw, heading = c.unbind(1)
    assert x.abs().max() <= 1.0 and y.abs().max() <= 1.0
    assert yaw.abs().max() <= 1.5 and heading.abs().max() <= 3.14159
    # The ranges are used in full: anymal_flat's yaw rate goes to +-1.5 (the base config's is +-1).
    assert yaw.min() < -1.45 and yaw.max() > 1.45 and x.min() < -0.98 and x.max() > 0.98
    assert heading.min() < -3.0 and heading.max() > 3.0
    norm = torch.sqrt(x**2 + y**2)
    zero = (x == 0.0) & (y == 0.0)
    assert torch.all(zero | (norm >= 0.2))  # no small non-zero xy command survives
    # P(|(x, y)| < 0.2) for (x, y) uniform on [-1, 1]^2 = pi 0.2^2 / 4 = 0.0314 (std over 1e4 ~ 0.0017).
    assert 0.024 < zero.float().mean() < 0.039, zero.float().mean()
    # The ring 0.2 <= r < 0.3 keeps its share pi (0.09 - 0.04) / 4 = 0.0393 (nothing is pushed there).
    ring = ((norm >= 0.2) & (norm < 0.3)).float().mean()
    assert 0.030 < ring < 0.049, ring
    # Only xy is zeroed: the yaw rate of standing commands is still drawn.
    assert yaw[zero].abs().mean() > 0.5


def test_resampling_interval_in_step(env):
    assert env.velocity_commands.resampling_interval == 200  # 4 s / (4 x 0.005 s)
    sentinel = T([[0.3, -0.4, 0.5, 0.6]] * 4)
    env.commands[:] = sentinel
    env.episode_length_buf[:] = torch.tensor([199, 399, 0, 150])
    env.step(torch.zeros(4, 12))
    assert not env.reset_buf.any()
    assert env.episode_length_buf.tolist() == [200, 400, 1, 151]
    assert torch.equal(env.commands[2:], sentinel[2:])  # 1 and 151 are not multiples of 200
    assert torch.all(env.commands[:2, 2:] != sentinel[:2, 2:])  # 200 and 400 are
    after = env.commands.clone()
    env.step(torch.zeros(4, 12))  # 201, 401, 2, 152: nothing is resampled
    assert torch.equal(env.commands, after)


def test_heading_off_leaves_yaw_command(env):
    assert env.cfg.commands.heading_command is False
    env.commands[:] = T([[0.0, 0.0, 0.7, 2.0]] * 4)
    env.episode_length_buf[:] = 1
    env.update_commands()
    close(env.commands, [[0.0, 0.0, 0.7, 2.0]] * 4)


def test_heading_command(heading_env):
    env = heading_env
    assert env.cfg.commands.heading_command and env.cfg.commands.heading_stiffness == 0.5
    env.root_quat[:] = T([yaw_quat(0.0), yaw_quat(0.0), yaw_quat(-3.0), yaw_quat(1.0)])
    env.commands[:] = T([[0.1, 0.2, 9.0, 0.5], [0.1, 0.2, 9.0, 3.1], [0.1, 0.2, 9.0, 3.0], [0.1, 0.2, 9.0, -0.5]])
    env.episode_length_buf[:] = 1  # not a resampling step
    env.refresh_base_state()
    env.update_commands()
    # 0.5 * (0.5 - 0) = 0.25; 0.5 * 3.1 = 1.55 -> clipped to 1.5;
    # 3.0 - (-3.0) = 6.0 -> wrapped 6.0 - 2 pi = -0.28319 -> -0.14159; 0.5 * (-0.5 - 1.0) = -0.75.
    close(env.commands[:, 2], [0.25, 1.5, -0.141593, -0.75])
    close(env.commands[:, [0, 1, 3]], [[0.1, 0.2, 0.5], [0.1, 0.2, 3.1], [0.1, 0.2, 3.0], [0.1, 0.2, -0.5]])


# ------------------------------------------------------------------------------------------------
# 4. unstable worlds
def test_unstable_world(env):
    env.episode_length_buf[:] = torch.tensor([5, 1000, 5, 1000])  # 1000 = max_episode_length
    env.sim.qvel[1, 0] = float("nan")
    env.refresh_base_state()
    env.check_termination()
    assert env.unstable.tolist() == [False, True, False, False]
    assert env.reset_buf.bool().tolist() == [False, True, False, True]
    assert env.time_out_buf.tolist() == [False, False, False, True]  # an unstable world is no time-out

    assert torch.isnan(env.reward_term("tracking_lin_vel")[1])  # the NaN reaches the reward terms ...
    env.compute_reward()
    assert torch.isfinite(env.rew_buf).all() and env.rew_buf[1] == 0.0  # ... but not the reward
    for name in REWARD_TERMS:
        assert env.step_rewards[name][1] == 0.0
        assert torch.isfinite(env.episode_sums[name]).all()

    keep = [0, 2]
    qpos, qvel = env.sim.qpos[keep].clone(), env.sim.qvel[keep].clone()
    env.reset_idx(env.reset_buf.bool())
    assert torch.equal(env.sim.qpos[keep], qpos) and torch.equal(env.sim.qvel[keep], qvel)
    for w in (1, 3):
        close(env.sim.qpos[w, :7], [0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0])
        close(env.dof_pos[w], DEFAULT_POSE)
        close(env.sim.qvel[w], [0.0] * 18)
    assert env.extras["log"]["Episode/unstable_resets"] == 1
    assert env.extras["log"]["Episode/time_outs"] == 0.25
    assert env.episode_length_buf.tolist() == [5, 0, 5, 0]

    env.step(torch.zeros(4, 12))  # the reset world steps normally again
    assert torch.isfinite(env.sim.qpos).all() and torch.isfinite(env.sim.qvel).all()
    assert not env.unstable.any()


def test_absurd_velocity_or_penetration_counts_as_unstable(env):
    env.sim.qvel[2, 8] = 2.0e3  # finite but beyond sim.unstable_speed (1000)
    env.check_termination()
    assert env.unstable.tolist() == [False, False, True, False]
    env.reset_idx(env.reset_buf.bool())
    for _ in range(60):  # dropped from 0.6 m, then standing: feet a few mm into the floor, far from the bound
        env.step(torch.zeros(4, 12))
    depth = env.sim.deepest_penetration()
    assert ((depth > 1e-4) & (depth < 0.02)).all(), depth
    assert not env.unstable.any()
    env.cfg.sim.unstable_penetration = float(depth[3]) - 1e-6  # world 3's contact is now too deep
    env.check_termination()
    assert env.unstable[3] and env.unstable.sum() >= 1
    env.cfg.sim.unstable_penetration = 0.25


def test_deepest_penetration_is_each_worlds_deepest_contact_in_use(env):
    for _ in range(30):  # dropped from 0.6 m, then standing on four feet
        env.step(torch.zeros(4, 12))
    env.sim.qpos[1, 2] += 1.0  # world 1 a metre up: no contact at all
    env.sim.forward()
    contact = env.sim.d.contact
    n = int(env.sim.num_contacts)
    depth, world = -contact.dist.numpy()[:n], contact.worldid.numpy()[:n]
    expected = [max([0.0, *depth[world == w]]) for w in range(4)]
    assert expected[1] == 0.0 and all(expected[w] > 1e-4 for w in (0, 2, 3))
    np.testing.assert_allclose(env.sim.deepest_penetration().numpy(), expected, rtol=0, atol=0)
    # slots past the contacts in use are stale and all say world 0: they must not count
    assert n < contact.dist.shape[0]
    contact.dist.numpy()[n:] = -1.0  # 1 m deep, unused
    np.testing.assert_allclose(env.sim.deepest_penetration().numpy(), expected, rtol=0, atol=0)


# ------------------------------------------------------------------------------------------------
# 5. episode logs
def test_episode_log(env):
    env.step(torch.zeros(4, 12))
    log = env.extras["log"]
    assert set(log) == {f"Episode_Reward/{k}" for k in REWARD_TERMS} | {"Episode/time_outs", "Episode/unstable_resets"}

    env.episode_sums["tracking_lin_vel"][:] = T([20.0, 10.0, 0.0, 0.0])
    env.reset_idx(torch.ones(4, dtype=torch.bool))
    # mean(20, 10, 0, 0) / 20 s episodes
    assert float(env.extras["log"]["Episode_Reward/tracking_lin_vel"]) == pytest.approx(0.375)
    for name in REWARD_TERMS:
        assert torch.all(env.episode_sums[name] == 0.0), name

    # As in legged_gym, a partial reset logs the mean over the envs that reset (env 1 alone) ...
    env.episode_sums["tracking_lin_vel"][:] = T([4.0, 8.0, 0.0, 0.0])
    env.reset_idx(T([0, 1, 0, 0]).bool())
    assert float(env.extras["log"]["Episode_Reward/tracking_lin_vel"]) == pytest.approx(8 / 20)
    close(env.episode_sums["tracking_lin_vel"], [4.0, 0.0, 0.0, 0.0])
    # ... and a step where no env resets repeats the last logged value.
    env.reset_idx(torch.zeros(4, dtype=torch.bool))
    assert float(env.extras["log"]["Episode_Reward/tracking_lin_vel"]) == pytest.approx(8 / 20)
    close(env.episode_sums["tracking_lin_vel"], [4.0, 0.0, 0.0, 0.0])


def test_non_finite_reward_is_reported_at_the_check_interval(make_anymal):
    env = make_anymal(4, sim__overflow_check_interval=2)
    env.reset()
    env.rewards.functions[0] = lambda: torch.full((4,), float("nan"))
    env.step(torch.zeros(4, 12))  # step 1: recorded on the device, not yet read
    with pytest.raises(ValueError, match="non-finite rewards or observations"):
        env.step(torch.zeros(4, 12))


def test_reset_observes_the_reset_state_not_the_one_before(env):
    """env.reset() hands out the observation of the worlds as they are after the reset: a base velocity from
    before it (here 3 m/s sideways) must not leak into the first observation."""
    env.root_lin_vel_w[:] = T([[0.0, 3.0, 0.0]] * 4)
    env.root_ang_vel_b[:] = T([[0.0, 0.0, 5.0]] * 4)
    env.refresh_base_state()
    obs, _ = env.reset()
    base_lin_vel = quat_rotate_inverse(env.root_quat, env.root_lin_vel_w)
    close(obs["policy"][:, 0:3], (base_lin_vel * env.cfg.normalization.obs_scales.lin_vel).tolist())
    close(obs["policy"][:, 3:6], (env.root_ang_vel_b * env.cfg.normalization.obs_scales.ang_vel).tolist())
