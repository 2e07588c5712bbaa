"""Fault injection: a world whose state turns to NaN mid-rollout is reset in the same step and counted,
the other worlds go on as if nothing happened, and no NaN reaches the learner."""

from __future__ import annotations

import torch
from conftest import anymal_cfg

from legged_lab import task_registry
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskOptions

STEPS, FAULT_STEP, BROKEN = 30, 10, 1


def _actions(step: int) -> torch.Tensor:
    return 0.3 * torch.sin(0.2 * step + torch.arange(4 * 12, dtype=torch.float32).reshape(4, 12))


def _rollout(inject: bool):
    torch.manual_seed(0)
    env = LeggedRobot(anymal_cfg(4), device="cpu")
    states, observations = [], []
    for step in range(STEPS):
        if inject and step == FAULT_STEP:
            env.sim.qvel[BROKEN] = float("nan")  # the world's physics produces NaN in this step
        obs, rew, _, _ = env.step(_actions(step))
        states.append(env.sim.qpos.clone())
        observations.append((obs["policy"].clone(), obs["critic"].clone(), rew.clone()))
        if inject and step == FAULT_STEP:
            log = env.extras["log"]
    return env, states, observations, log if inject else None


def test_a_nan_world_is_reset_and_counted_and_the_others_are_untouched():
    _, reference, _, _ = _rollout(inject=False)
    env, faulty, outputs, log = _rollout(inject=True)
    others = [w for w in range(4) if w != BROKEN]
    for step in range(STEPS):
        assert torch.equal(faulty[step][others], reference[step][others]), step
    assert int(env.unstable_resets) == 1 and log["Episode/unstable_resets"] == 1
    assert torch.isfinite(torch.stack(faulty)).all()  # reset in the step it broke: never NaN after a step
    for policy, critic, reward in outputs:
        assert torch.isfinite(policy).all() and torch.isfinite(critic).all() and torch.isfinite(reward).all()
    assert float(outputs[FAULT_STEP][2][BROKEN]) == 0.0  # the broken step earns nothing


class _FaultyRobot(LeggedRobot):
    """Turns one world's velocities to NaN at a few steps of a training."""

    fault_steps = (5, 13, 30)

    def step(self, actions):
        if self.common_step_counter in self.fault_steps:
            self.sim.qvel[BROKEN] = float("nan")
        return super().step(actions)


def test_no_nan_reaches_the_ppo_update(tmp_path):
    env_cfg, train_cfg = task_registry.get_cfgs("anymal_flat")
    env_cfg.env.num_envs = 4
    train_cfg.runner.num_steps_per_env = 12
    torch.manual_seed(0)
    env = _FaultyRobot(env_cfg, device="cpu")
    runner, _, _ = make_runner(env, "anymal_flat", TaskOptions(log_root=tmp_path), train_cfg=train_cfg)
    storage, update, checked = runner.alg.storage, runner.alg.update, []

    def checked_update():
        batch = [storage.rewards, storage.values, storage.returns, storage.advantages, storage.actions,
                 storage.actions_log_prob, *storage.observations.values()]
        checked.append(all(bool(torch.isfinite(t).all()) for t in batch))
        return update()

    runner.alg.update = checked_update
    runner.learn(3)
    assert int(env.unstable_resets) == 3
    assert checked == [True, True, True]
    assert all(torch.isfinite(p).all() for p in runner.alg.actor.parameters())


def test_soak_reports_unstable_resets_and_no_nan_to_the_learner():
    from conftest import load_benchmark

    soak = load_benchmark("soak").soak
    # A speed bound that actions at their limits exceed: many worlds are reset, none reaches the learner broken.
    result = soak("anymal_flat", env_steps=4 * 40, num_envs=4, device="cpu", overrides=["sim.unstable_speed=2.0"],
                  report_every=4 * 20)
    assert result["env_steps"] == 160 and len(result["reports"]) == 2
    assert result["unstable_resets"] > 0 and result["nonfinite_to_learner"] == 0
    assert result["rss_mb"] > 0 and "memory_growth_mb" in result
