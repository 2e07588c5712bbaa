"""CUDA graphs (GPU only, skipped without one): the captured env step (sim.capture_env_step) and the
captured PPO update (algorithm.capture_update) match their eager versions."""

import copy

import pytest
import torch
from conftest import anymal_cfg

from legged_lab.algorithms.rsl_rl_compat import losses_of
from legged_lab.envs.base.legged_robot import LeggedRobot

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA graphs need a GPU")


def _run(capture: bool, steps: int = 60):
    torch.manual_seed(0)
    env = LeggedRobot(anymal_cfg(16, sim__capture_env_step=capture), device="cuda")
    env.reset()
    actions = 0.3 * torch.sin(torch.arange(16 * 12, device="cuda", dtype=torch.float32).reshape(16, 12))
    observations = []
    for _ in range(steps):
        obs, rew, done, extras = env.step(actions)
        observations.append(obs["policy"])
    return env, observations


def test_captured_step_matches_eager_step():
    eager, eager_obs = _run(False)
    graph, graph_obs = _run(True)
    assert graph._step_graph is not None
    # Deterministic config: the same states, up to float reordering in the solver.
    assert torch.allclose(graph.sim.qpos, eager.sim.qpos, atol=1e-3)
    # Each step hands out its own observation tensor (rsl-rl stores them across steps).
    assert graph_obs[-1].data_ptr() != graph_obs[-2].data_ptr()
    assert not torch.equal(graph_obs[-1], graph_obs[-2])
    assert torch.allclose(graph_obs[-1], eager_obs[-1], atol=1e-2)


def test_rsl_rl_style_episode_length_assignment_reaches_the_graph():
    env, _ = _run(True, steps=3)
    env.episode_length_buf = torch.full_like(env.episode_length_buf, 7)
    env.step(torch.zeros(16, 12, device="cuda"))
    assert torch.all(env.episode_length_buf == 8)


def test_training_with_the_captured_step(tmp_path):
    from legged_lab.tasks import registry

    env_cfg, train_cfg = registry.get_cfgs("anymal_flat")
    env_cfg.env.num_envs = 256
    env_cfg.sim.capture_env_step = True
    train_cfg.runner.num_steps_per_env = 8
    env = LeggedRobot(env_cfg, device="cuda")
    runner, _, log_dir = registry.make_alg_runner(env, "anymal_flat", None, train_cfg=train_cfg, log_root=tmp_path)
    runner.learn(3, init_at_random_ep_len=True)
    assert env._step_graph is not None  # captured, not fallen back to the eager step
    assert (log_dir / "model_2.pt").exists() or any(log_dir.glob("model_*.pt"))
    assert torch.isfinite(env.rew_buf).all()


@pytest.mark.parametrize("obs_normalization", [False, True])
def test_captured_ppo_update_matches_the_eager_one(obs_normalization):
    """algorithm.capture_update: each mini-batch step replayed as a CUDA graph gives the eager update,
    also in the second update, after the normalizer statistics (read by the graph) have changed."""
    from test_ppo import _filled_pair, same_params

    _, eager = _filled_pair(0.01, device="cuda", obs_normalization=obs_normalization)
    _, captured = _filled_pair(0.01, device="cuda", obs_normalization=obs_normalization)
    captured.capture_update = True
    storage = eager.storage
    for round_ in range(2):
        eager.storage, captured.storage = copy.deepcopy(storage), copy.deepcopy(storage)
        torch.manual_seed(round_)
        expected = losses_of(eager.update())
        torch.manual_seed(round_)
        got = losses_of(captured.update())
        assert captured._update_graph is not None
        assert got == pytest.approx(expected, rel=1e-4, abs=1e-6)
        assert captured.learning_rate == pytest.approx(eager.learning_rate, rel=1e-5)
        assert same_params(eager, captured, rtol=1e-4, atol=1e-6)


def test_training_with_the_captured_update(tmp_path):
    from legged_lab.tasks import registry

    env_cfg, train_cfg = registry.get_cfgs("cubebot")
    env_cfg.env.num_envs = 256
    train_cfg.algorithm.capture_update = True
    env = registry.make_env("cubebot", None, env_cfg=env_cfg)[0]
    runner, _, log_dir = registry.make_alg_runner(env, "cubebot", None, train_cfg=train_cfg, log_root=tmp_path)
    runner.learn(3)
    assert runner.alg._update_graph is not None
    assert all(torch.isfinite(p).all() for p in runner.alg.actor.parameters())
    assert any(log_dir.glob("model_*.pt"))


class _HostReadingRobot(LeggedRobot):
    """A reward term that reads the host (a Python if on a tensor): it cannot be captured."""

    def _reward_tracking_lin_vel(self):
        if self.commands[:, 0].abs().max() > 10.0:
            return torch.zeros(self.num_envs, device=self.device)
        return super()._reward_tracking_lin_vel()


def test_a_step_that_cannot_be_captured_is_an_error_naming_the_switch():
    from legged_lab.utils.errors import GraphCaptureError

    env = _HostReadingRobot(anymal_cfg(16, sim__capture_env_step=True), device="cuda")
    actions = torch.zeros(16, 12, device="cuda")
    env.step(actions)  # the first step runs eagerly (it compiles every kernel), the second captures
    with pytest.raises(GraphCaptureError, match="sim.capture_env_step=False"):
        env.step(actions)
    assert env.cfg.sim.capture_env_step  # the config still says what was asked
    eager = _HostReadingRobot(anymal_cfg(16, sim__capture_env_step=False), device="cuda")
    for _ in range(3):
        eager.step(actions)  # asked for eagerly: it runs
    assert eager._step_graph is None
