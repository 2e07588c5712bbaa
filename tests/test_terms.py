"""Terms added from outside the package: an env subclass defined here, with an observation term that declares
its scale and noise, a reward term with a parameter and a per-world buffer, and a legged_gym-style reward
method without a declaration. Built, stepped and trained like a built-in task."""

from __future__ import annotations

import pytest
import torch
from conftest import make_deterministic

from legged_lab.configs.anymal_c import AnymalCFlatCfg, AnymalCFlatCfgPPO
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.runs.runner import make_runner
from legged_lab.terms.declare import Buffer, collect_terms, observation, reward
from legged_lab.utils.config import ConfigError

DT = 0.02


class PatientAnymal(LeggedRobot):
    @observation(scale="base_z", noise="base_z")
    def _obs_base_z(self):
        return self.root_pos[:, 2:3]

    @reward(params=("slow_speed",), buffers={"slow_time": Buffer()})
    def _reward_slow_time(self, slow_speed):
        """Seconds the base has moved slower than slow_speed in xy, without a break."""
        slow = torch.norm(self.base_lin_vel[:, :2], dim=1) < slow_speed
        self.slow_time[:] = torch.where(slow, self.slow_time + self.dt, torch.zeros_like(self.slow_time))
        return self.slow_time

    def _reward_base_above_half_metre(self):  # legged_gym's style: no declaration
        return (self.root_pos[:, 2] > 0.5).float()


class PatientAnymalCfg(AnymalCFlatCfg):
    class observations(AnymalCFlatCfg.observations):
        policy = AnymalCFlatCfg.observations.policy + ["base_z"]
        critic = AnymalCFlatCfg.observations.critic + ["base_z"]

    class normalization(AnymalCFlatCfg.normalization):
        class obs_scales(AnymalCFlatCfg.normalization.obs_scales):
            base_z = 3.0

    class noise(AnymalCFlatCfg.noise):
        class noise_scales(AnymalCFlatCfg.noise.noise_scales):
            base_z = 0.02  # m: 0.06 in observation units

    class rewards(AnymalCFlatCfg.rewards):
        slow_speed = 0.3  # m/s

        class scales(AnymalCFlatCfg.rewards.scales):
            slow_time = 0.5
            base_above_half_metre = 0.25


def patient_cfg() -> PatientAnymalCfg:
    cfg = PatientAnymalCfg()
    cfg.env.num_envs = 4
    make_deterministic(cfg)
    cfg.noise.add_noise = True
    return cfg


@pytest.fixture(scope="module")
def env() -> PatientAnymal:
    torch.manual_seed(0)
    return PatientAnymal(patient_cfg(), device="cpu")


def test_observation_term_is_scaled_and_noised_as_declared(env):
    torch.manual_seed(0)
    env.reset()
    assert env.num_obs == 49 and env.obs_dict["critic"].shape == (4, 49)
    env.root_pos[:, 2] = torch.tensor([0.5, 0.6, 0.0, -1.0])
    env.compute_observations()
    torch.testing.assert_close(env.obs_dict["critic"][:, 48], torch.tensor([1.5, 1.8, 0.0, -3.0]))
    assert float(env.observations.noise_scale_vec[48]) == pytest.approx(0.06)
    base_noise = env.observations.noise_scale_vec[:48]  # the base terms' noise is unchanged
    torch.testing.assert_close(base_noise, torch.tensor(
        [0.2] * 3 + [0.05] * 3 + [0.05] * 3 + [0.0] * 3 + [0.01] * 12 + [0.075] * 12 + [0.0] * 12))
    diffs = []
    for _ in range(200):
        env.compute_observations()
        diffs.append(env.obs_dict["policy"][:, 48] - env.obs_dict["critic"][:, 48])
    peak = torch.cat(diffs).abs().max()
    assert 0.95 * 0.06 < peak <= 0.06 * (1 + 1e-5)  # uniform in +-0.06: 800 draws come near the bound
    try:  # noise on/off and its level are live: the next observations read them
        env.cfg.noise.noise_level = 0.5
        assert float(env.observations.noise_scale_vec[48]) == pytest.approx(0.03)
        env.cfg.noise.add_noise = False
        env.compute_observations()
        torch.testing.assert_close(env.obs_dict["policy"], env.obs_dict["critic"])
    finally:
        env.cfg.noise.add_noise, env.cfg.noise.noise_level = True, 1.0
    assert float(env.observations.noise_scale_vec[48]) == pytest.approx(0.06)


def test_reward_term_keeps_its_buffer_and_reads_its_parameter(env):
    torch.manual_seed(0)
    env.reset()
    assert env.slow_time.shape == (4,) and torch.all(env.slow_time == 0)
    assert env.reward_scales["slow_time"] == pytest.approx(0.5 * DT)
    assert env.reward_scales["base_above_half_metre"] == pytest.approx(0.25 * DT)
    env.root_lin_vel_w[:] = torch.tensor([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    env.refresh_base_state()
    env.compute_reward()
    env.compute_reward()
    torch.testing.assert_close(env.slow_time, torch.tensor([2 * DT, 2 * DT, 0.0, 2 * DT]))
    torch.testing.assert_close(env.step_rewards["slow_time"], torch.tensor([2 * DT, 2 * DT, 0.0, 2 * DT]) * 0.5 * DT)
    env.cfg.rewards.slow_speed = 0.15  # live: world 1 (0.2 m/s) is no longer slow
    env.compute_reward()
    torch.testing.assert_close(env.slow_time, torch.tensor([3 * DT, 0.0, 0.0, 3 * DT]))
    env.cfg.rewards.slow_speed = 0.3

    env.feet_air_time[:] = 0.4  # the base's stateful term: its buffers reset alike
    env.reset_idx(torch.tensor([True, False, False, True]))
    torch.testing.assert_close(env.slow_time, torch.tensor([0.0, 0.0, 0.0, 0.0]))
    torch.testing.assert_close(env.feet_air_time, torch.tensor([[0.0] * 4, [0.4] * 4, [0.4] * 4, [0.0] * 4]))
    env.slow_time[:] = torch.tensor([1.0, 2.0, 3.0, 4.0])
    env.reset_idx(torch.tensor([False, True, False, True]))
    torch.testing.assert_close(env.slow_time, torch.tensor([1.0, 0.0, 3.0, 0.0]))


def test_custom_terms_step_and_train(env):
    torch.manual_seed(0)
    env.reset()
    steps_above = torch.zeros(4)
    for steps in range(1, 11):  # dropped from 0.6 m onto its feet: the base barely moves sideways
        env.step(torch.zeros(4, 12))
        assert torch.all(torch.norm(env.base_lin_vel[:, :2], dim=1) < 0.3)
        torch.testing.assert_close(env.slow_time, torch.full((4,), steps * DT))
        steps_above += env.root_pos[:, 2] > 0.5
    # the undecorated term paid 1 per step with the base above 0.5 m (falling from 0.6 m, it stands at 0.47 m)
    assert torch.all((steps_above > 0) & (steps_above < 10))
    torch.testing.assert_close(env.episode_sums["base_above_half_metre"], steps_above * 0.25 * DT)
    train_cfg = AnymalCFlatCfgPPO()
    train_cfg.runner.num_steps_per_env = 8
    runner, _, _ = make_runner(env, "anymal_flat", train_cfg=train_cfg, write_logs=False)
    runner.learn(1)
    assert all(torch.isfinite(p).all() for p in runner.alg.actor.parameters())
    assert runner.alg.actor.mlp[0].in_features == 49  # the actor sees the added term


def test_a_declared_entry_missing_from_the_config_is_one_config_error():
    cfg = patient_cfg()
    cfg.rewards = AnymalCFlatCfg().rewards  # without slow_speed
    cfg.rewards.scales.slow_time = 0.5
    with pytest.raises(ConfigError, match=r"reward term 'slow_time' reads rewards\.slow_speed.*add slow_speed"):
        PatientAnymal(cfg, device="cpu")
    cfg = patient_cfg()
    cfg.normalization.obs_scales = AnymalCFlatCfg().normalization.obs_scales  # without base_z
    with pytest.raises(ConfigError, match=r"observation term 'base_z' reads normalization\.obs_scales\.base_z"):
        PatientAnymal(cfg, device="cpu")


def test_a_buffer_may_not_replace_an_env_attribute():
    class Clobbering(LeggedRobot):
        @reward(buffers={"actions": Buffer("num_dof")})
        def _reward_action_memory(self):
            return self.actions.sum(dim=1)

    cfg = AnymalCFlatCfg()
    cfg.env.num_envs = 2
    with pytest.raises(TypeError, match="_reward_action_memory declares the buffer 'actions'"):
        Clobbering(cfg, device="cpu")


def test_an_env_class_names_its_terms_and_methods_replace_them_keeping_their_declarations():
    """``terms`` lists term modules and functions; an ``_obs_``/``_reward_`` method is a term, and one without a
    decorator that replaces a declared term keeps its scale, noise, buffers and use of the feet."""

    @observation(scale="base_z", noise="base_z")
    def base_z(env):
        return env.root_pos[:, 2:3]

    class Named(LeggedRobot):
        terms = LeggedRobot.terms + (base_z,)

    class Overriding(PatientAnymal):
        def _obs_base_z(self):
            return self.root_pos[:, 2:3] * 0

        def _reward_feet_air_time(self):
            return self.feet_air_time.sum(dim=1)

    named = collect_terms(Named)
    assert named.observations["base_z"] is base_z and named.rewards["tracking_lin_vel"].params == ("tracking_sigma",)
    assert "base_z" not in collect_terms(LeggedRobot).observations
    terms = collect_terms(Overriding)
    z, air = terms.observations["base_z"], terms.rewards["feet_air_time"]
    assert (z.scale, z.noise, z.fn) == ("base_z", "base_z", Overriding._obs_base_z)
    assert set(air.buffers) == {"feet_air_time", "last_contacts"} and air.feet
    assert air.fn is Overriding._reward_feet_air_time
    assert terms.rewards["slow_time"].params == ("slow_speed",)
    with pytest.raises(TypeError, match="Broken.terms holds 3"):
        class Broken(LeggedRobot):
            terms = (3,)

        collect_terms(Broken)
