"""Shared fixtures: deterministic ANYmal environments on the CPU.

Building a LeggedRobot costs a few seconds, so the suite builds as few as possible:
``anymal_env`` is one session-wide 4-world env that the reward and simulator tests share. Tests that
use it start from ``clean_anymal`` (a full reset plus zeroed derived buffers), so the order in which
they run does not matter.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import torch

from legged_lab import task_registry
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.utils.config import set_by_path

# anymal_flat's default joint angles in the compiled joint order (LF, RF, LH, RH x HAA, HFE, KFE).
DEFAULT_POSE = [0.0, 0.4, -0.8, 0.0, 0.4, -0.8, 0.0, -0.4, 0.8, 0.0, -0.4, 0.8]


def T(rows):
    return torch.tensor(rows, dtype=torch.float32)


def close(actual, expected, atol=1e-5):
    torch.testing.assert_close(actual, T(expected), atol=atol, rtol=1e-5)


def load_benchmark(name: str):
    """A script of benchmarks/ (not a package) as a module, to test its functions."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def make_deterministic(env_cfg) -> None:
    """No randomization, pushes or noise; resets to the exact default pose at rest."""
    env_cfg.domain_rand.randomize_friction = False
    env_cfg.domain_rand.randomize_base_mass = False
    env_cfg.domain_rand.push_robots = False
    env_cfg.init_state.joint_pos_scale_range = [1.0, 1.0]
    env_cfg.init_state.base_vel_range = [0.0, 0.0]
    env_cfg.noise.add_noise = False


def anymal_cfg(num_envs: int = 4, **overrides):
    """The anymal_flat env config without randomization or noise.

    ``overrides`` are config paths with ``__`` for ``.``: ``control__decimation=1``.
    """
    env_cfg, _ = task_registry.get_cfgs("anymal_flat")
    env_cfg.env.num_envs = num_envs
    make_deterministic(env_cfg)
    for key, value in overrides.items():
        set_by_path(env_cfg, key.replace("__", "."), value)
    return env_cfg


def _build_anymal(num_envs: int = 4, **overrides) -> LeggedRobot:
    torch.manual_seed(0)
    return LeggedRobot(anymal_cfg(num_envs, **overrides), device="cpu")


@pytest.fixture(scope="session")
def make_anymal_cfg():
    """``make_anymal_cfg(num_envs=4, **overrides)`` -> the deterministic anymal_flat env config."""
    return anymal_cfg


@pytest.fixture(scope="session")
def make_anymal():
    """``make_anymal(num_envs=4, **overrides)`` -> a new deterministic LeggedRobot on the CPU."""
    return _build_anymal


@pytest.fixture(scope="session")
def anymal_env(make_anymal) -> LeggedRobot:
    """One 4-world ANYmal env shared by the whole session. Use ``clean_anymal`` to get it reset."""
    return make_anymal(4)


def clean(env: LeggedRobot) -> LeggedRobot:
    """Reset every world and clear what a reset leaves behind (derived forces, last torques, flags)."""
    torch.manual_seed(0)
    env.reset()
    env.sim.cfrc_ext.zero_()
    env.torques.zero_()
    env.reset_buf.zero_()
    env.time_out_buf.zero_()
    env.rew_buf.zero_()
    env.episode_length_buf.zero_()
    for sums in (env.episode_sums, env.last_episode_sums):
        for total in sums.values():
            total.zero_()
    env.refresh_base_state()
    return env


@pytest.fixture
def clean_anymal(anymal_env) -> LeggedRobot:
    return clean(anymal_env)
