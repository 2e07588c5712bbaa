"""CUDA graphs (GPU only, skipped without one): every task's env step makes no host sync and its captured step
and reset (sim.capture_env_step) match the eager ones; config values set after the capture reach the replays
(live ones) or are refused (fixed ones); evaluation replays the captured step; the captured PPO update
(algorithm.capture_update) matches the eager one."""

import contextlib
import copy

import pytest
import torch
from conftest import anymal_cfg, make_deterministic

from legged_lab import task_registry
from legged_lab.algorithms.rsl_rl_compat import losses_of
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.runs.runner import make_runner, restore_curriculum
from legged_lab.task_registry import TaskOptions
from legged_lab.terms import rewards
from legged_lab.utils.config import ConfigError

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA graphs need a GPU")

STEPS = 12


@contextlib.contextmanager
def no_host_syncs():
    """Inside, a torch op that makes the host wait for the GPU (.item(), bool(tensor), a copy to the host,
    torch.tensor(list) on the GPU) raises."""
    torch.cuda.set_sync_debug_mode("error")
    try:
        yield
    finally:
        torch.cuda.set_sync_debug_mode("default")


def _task_env(task: str, capture: bool, num_envs: int = 8):
    """The task on the GPU without randomization, pushes or noise, seeded alike for every call."""
    env_cfg, _ = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = num_envs
    make_deterministic(env_cfg)
    env_cfg.sim.capture_env_step = capture
    if env_cfg.terrain.mesh_type == "heightfield":  # a small terrain: quicker to build, the same code
        env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 2
    return task_registry.make_env(task, env_cfg=env_cfg, seed=0)[0]


def _actions(env) -> torch.Tensor:
    n = env.num_envs * env.num_actions
    return 0.3 * torch.sin(torch.arange(n, device=env.device, dtype=torch.float32)).reshape(env.num_envs, -1)


def _rollout(env, steps: int = STEPS) -> list[dict]:
    """env.reset(), then ``steps`` steps with fixed actions, all with host syncs forbidden; what each handed out."""
    actions = _actions(env)
    handed_out = []
    with no_host_syncs():
        obs, _ = env.reset()  # the env's second reset: captured (the first, in __init__, ran eagerly)
        handed_out.append({"policy": obs["policy"]})
        for _ in range(steps):
            obs, rew, done, extras = env.step(actions)
            handed_out.append({"policy": obs["policy"], "critic": obs["critic"], "rew": rew.clone(),
                               "done": done.clone(), "time_outs": extras["time_outs"].clone(), "log": extras["log"]})
    torch.cuda.synchronize()
    return handed_out


@pytest.mark.parametrize("task", task_registry.task_names())
def test_every_task_steps_without_host_syncs_and_its_captured_step_matches_the_eager_one(task):
    eager = _task_env(task, capture=False)
    eager_out = _rollout(eager)
    graph = _task_env(task, capture=True)
    graph_out = _rollout(graph)
    assert eager._step_stage.graph is None and eager._reset_stage.graph is None
    assert graph._step_stage.graph is not None and graph._reset_stage.graph is not None  # replayed, not eager
    # The same states, up to float reordering in the solver (its contact order is not fixed).
    torch.testing.assert_close(graph.sim.qpos, eager.sim.qpos, atol=1e-3, rtol=1e-3)
    torch.testing.assert_close(graph.episode_length_buf, eager.episode_length_buf, atol=0, rtol=0)
    for k, (e, g) in enumerate(zip(eager_out, graph_out, strict=True)):
        torch.testing.assert_close(g["policy"], e["policy"], atol=1e-2, rtol=1e-3, msg=f"step {k}")
        if k:
            torch.testing.assert_close(g["rew"], e["rew"], atol=1e-3, rtol=1e-2, msg=f"step {k}")
            assert torch.equal(g["done"], e["done"]) and torch.equal(g["time_outs"], e["time_outs"]), k
            assert g["log"].keys() == e["log"].keys()
    # Each step hands out its own tensors (rsl-rl stores them across steps), and they differ step to step.
    assert graph_out[-1]["policy"].data_ptr() != graph_out[-2]["policy"].data_ptr()
    assert not torch.equal(graph_out[-1]["policy"], graph_out[-2]["policy"])
    key = next(iter(graph_out[-1]["log"]))
    assert graph_out[-1]["log"][key].data_ptr() != graph_out[-2]["log"][key].data_ptr()


def test_eager_tensors_made_after_the_capture_survive_its_replays():
    """Every allocation of the captured step stays in the graph's private pool. Torch routes a capture's
    allocations to that pool by the stream's capture id, which changes where warp pauses and resumes the capture
    (MuJoCo Warp's solver loop, a conditional node); a temporary that escaped to the ordinary pool would be handed
    to eager code after the capture (the policy's actions, rsl-rl's copies) and overwritten by every replay."""
    env = LeggedRobot(anymal_cfg(64, sim__capture_env_step=True), device="cuda")
    actions = _actions(env)
    env.step(actions)  # eager warm-up
    env.step(actions)  # capture and first replay
    torch.cuda.synchronize()
    sentinels = [torch.full((64, n), 7.0, device="cuda") for n in (1, 3, 4, 12, 16, 48, 187) for _ in range(300)]
    for _ in range(5):
        env.step(actions)
    torch.cuda.synchronize()
    overwritten = sum(int((s != 7.0).any()) for s in sentinels)
    assert overwritten == 0, f"{overwritten} of {len(sentinels)} eager tensors were overwritten by the step's replays"


def test_the_sync_check_catches_a_host_read():
    """The check the test above relies on: a term with a host read fails the eager step under no_host_syncs."""
    env = _HostReadingRobot(anymal_cfg(8, sim__capture_env_step=False), device="cuda")
    actions = torch.zeros(8, 12, device="cuda")
    env.step(actions)
    with pytest.raises(RuntimeError, match="synchroniz"), no_host_syncs():
        env.step(actions)


def test_rsl_rl_style_episode_length_assignment_reaches_the_graph():
    env = _task_env("anymal_flat", capture=True)
    _rollout(env, steps=3)
    captured = env.episode_length_buf
    env.episode_length_buf = torch.full_like(env.episode_length_buf, 7)  # what rsl-rl's learn() does
    env.step(_actions(env))
    assert env.episode_length_buf is captured
    assert torch.all(env.episode_length_buf == 8)


def test_config_values_set_after_the_capture_reach_the_replayed_step():
    """A reward parameter and a reward scale set after the step was captured change the replayed step's reward
    to the value computed by hand from its state; command ranges set after the reset was captured reach the
    replayed reset; a value the graph reads once is refused in one line."""
    env = _task_env("anymal_flat", capture=True)
    _rollout(env, steps=3)  # the step: eager, captured, replayed; the reset: captured
    assert env._step_stage.graph is not None and env._reset_stage.graph is not None
    rewards = env.cfg.rewards
    assert rewards.tracking_sigma == 0.25 and rewards.scales.tracking_lin_vel == 1.0
    rewards.tracking_sigma = 0.5
    rewards.scales.tracking_lin_vel = 2.0
    with no_host_syncs():
        env.step(_actions(env))
    torch.cuda.synchronize()
    kept = ~env.reset_buf.bool()  # a world that reset drew new commands after its reward
    assert int(kept.sum()) >= 4
    error = torch.sum(torch.square(env.commands[:, :2] - env.base_lin_vel[:, :2]), dim=1)
    paid = env.step_rewards["tracking_lin_vel"][kept]
    torch.testing.assert_close(paid, (2.0 * env.dt * torch.exp(-error / 0.5))[kept], rtol=1e-5, atol=1e-7)
    assert not torch.allclose(paid, (env.dt * torch.exp(-error / 0.25))[kept])  # what the capture read

    env.cfg.commands.ranges.lin_vel_x = [1.5, 1.5]
    env.cfg.commands.ranges.lin_vel_y = [-0.5, -0.5]
    with no_host_syncs():
        env.reset()
    torch.cuda.synchronize()
    torch.testing.assert_close(env.commands[:, :2], torch.tensor([[1.5, -0.5]], device="cuda").expand(8, 2))

    with pytest.raises(ConfigError, match=r"^rewards.only_positive_rewards is fixed when the env is built \(the "
                                          r"captured env step, sim.capture_env_step, reads it once\): set it before"):
        rewards.only_positive_rewards = False


def test_evaluation_replays_the_captured_step_and_gets_the_eager_results():
    from legged_lab.runs.evaluation import evaluate_policy

    results = []
    for capture in (False, True):
        env = _task_env("anymal_flat", capture=capture)
        env.max_episode_length = 20  # short episodes: a time-out for every world inside the test
        actions = _actions(env)
        results.append(evaluate_policy(env, lambda obs, a=actions: a, episodes=2 * env.num_envs))
        assert (env._step_stage.graph is not None) == capture
    eager, graph = results
    assert eager.keys() == graph.keys() and "lin_vel_error/sum" in graph
    for key in eager:
        torch.testing.assert_close(graph[key], eager[key], atol=1e-3, rtol=1e-2, msg=key)


def test_training_with_the_captured_step(tmp_path):
    env_cfg, train_cfg = task_registry.get_cfgs("anymal_flat")
    env_cfg.env.num_envs = 256
    env_cfg.sim.capture_env_step = True
    train_cfg.runner.num_steps_per_env = 8
    env = LeggedRobot(env_cfg, device="cuda")
    runner, _, log_dir = make_runner(env, "anymal_flat", TaskOptions(log_root=tmp_path), train_cfg=train_cfg)
    runner.learn(3, init_at_random_ep_len=True)
    assert env._step_stage.graph is not None  # captured, not run eagerly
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
    env_cfg, train_cfg = task_registry.get_cfgs("cubebot")
    env_cfg.env.num_envs = 256
    train_cfg.algorithm.capture_update = True
    env = task_registry.make_env("cubebot", env_cfg=env_cfg)[0]
    runner, _, log_dir = make_runner(env, "cubebot", TaskOptions(log_root=tmp_path), train_cfg=train_cfg)
    runner.learn(3)
    assert runner.alg._update_graph is not None
    assert all(torch.isfinite(p).all() for p in runner.alg.actor.parameters())
    assert any(log_dir.glob("model_*.pt"))


class _HostReadingRobot(LeggedRobot):
    """A reward term that reads the host (a Python if on a tensor): it cannot be captured."""

    def _reward_tracking_lin_vel(self):
        if self.commands[:, 0].abs().max() > 10.0:
            return torch.zeros(self.num_envs, device=self.device)
        return rewards.tracking_lin_vel(self, self.cfg.rewards.tracking_sigma)


def test_a_step_that_cannot_be_captured_is_an_error_naming_the_stage_and_the_switch():
    from legged_lab.utils.errors import GraphCaptureError

    env = _HostReadingRobot(anymal_cfg(16, sim__capture_env_step=True), device="cuda")
    actions = torch.zeros(16, 12, device="cuda")
    env.step(actions)  # the first step runs eagerly (it compiles every kernel), the second captures
    with pytest.raises(GraphCaptureError, match=r"capturing the env step .*--set sim.capture_env_step=False"):
        env.step(actions)
    assert env.cfg.sim.capture_env_step  # the config still says what was asked
    # The failed capture leaves the process usable: the eager env asked for next draws random numbers and runs.
    eager = _HostReadingRobot(anymal_cfg(16, sim__capture_env_step=False), device="cuda")
    for _ in range(3):
        eager.step(actions)
    assert eager._step_stage.graph is None


def test_a_reset_replayed_after_a_checkpoints_restore_judges_the_curriculum_as_an_eager_reset_does():
    """restore_curriculum's reset (the reset stage's capture) runs with the curriculum off; a later replayed reset
    judges the curriculum again, as the eager env does: robots standing at their origins with a command to walk
    move down a level."""
    levels = []
    for capture in (False, True):
        env = _task_env("anymal_rough", capture)
        restore_curriculum(env, {"terrain_levels": torch.ones(env.num_envs, dtype=torch.long, device="cuda")})
        assert env.terrain_levels.tolist() == [1] * env.num_envs
        env.reset()
        levels.append(env.terrain_levels.clone())
    assert torch.equal(levels[0], levels[1]) and (levels[0] == 0).any(), levels
