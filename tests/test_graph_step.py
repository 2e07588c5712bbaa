"""sim.capture_env_step (CUDA only): the captured env step matches the eager one. Skipped without a GPU."""

import pytest
import torch

from legged_lab.envs.base.legged_robot import LeggedRobot

from conftest import anymal_cfg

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
