"""Task registry: names, aliases, fresh configs, checkpoint lookup, and errors at env construction."""

from __future__ import annotations

from pathlib import Path

import pytest

from legged_lab import task_registry
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.robots.loaders import RobotDescriptionError
from legged_lab.runs.folders import RunError, get_load_path
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskError, TaskOptions
from legged_lab.utils.config import ConfigError


# ------------------------------------------------------------------------------------------------
# names
def test_unknown_task_lists_registered_tasks():
    with pytest.raises(TaskError) as info:
        task_registry.get_task("no_such_robot_task")
    message = str(info.value)
    assert "no_such_robot_task" in message
    assert "anymal_flat" in message
    assert isinstance(info.value, LookupError)


def test_unknown_task_suggests_near_name():
    with pytest.raises(TaskError, match="did you mean 'anymal_flat'"):
        task_registry.resolve_name("anymal_flatt")


def test_alias_resolves():
    assert task_registry.resolve_name("anymal_c_flat") == "anymal_flat"
    assert task_registry.get_task("anymal_c_flat").name == "anymal_flat"
    assert task_registry.get_task("anymal_c_flat") is task_registry.get_task("anymal_flat")
    assert "anymal_flat" in task_registry.task_names()
    assert "anymal_c_flat" not in task_registry.task_names()  # aliases are not tasks


def test_get_cfgs_returns_fresh_copies():
    env1, train1 = task_registry.get_cfgs("anymal_flat")
    env1.rewards.scales.torques = 123.0
    env1.init_state.pos.append(9.0)
    env1.control.stiffness["HAA"] = 1.0
    train1.algorithm.learning_rate = 9.0
    train1.actor.hidden_dims[0] = 1
    env2, train2 = task_registry.get_cfgs("anymal_c_flat")
    assert env2 is not env1 and train2 is not train1
    assert env2.rewards.scales.torques == -0.000025
    assert env2.init_state.pos == [0.0, 0.0, 0.6]
    assert env2.control.stiffness["HAA"] == 80.0
    assert train2.algorithm.learning_rate == 1.0e-3
    assert train2.actor.hidden_dims == [128, 64, 32]
    spec = task_registry.get_task("anymal_flat")
    assert spec.env_cfg.rewards.scales.torques == -0.000025


# ------------------------------------------------------------------------------------------------
# checkpoints
def _run(root: Path, name: str, models=()) -> Path:
    run = root / name
    run.mkdir(parents=True)
    for n in models:
        (run / f"model_{n}.pt").write_bytes(b"")
    return run


def test_load_path_missing_root(tmp_path):
    with pytest.raises(RunError, match="no runs in"):
        get_load_path(tmp_path / "does_not_exist")


def test_load_path_no_checkpoints(tmp_path):
    _run(tmp_path, "2024-01-01_00-00-00")
    (tmp_path / "2024-01-01_00-00-00" / "events.out").write_text("")
    with pytest.raises(RunError, match="no run with a checkpoint"):
        get_load_path(tmp_path)
    # A named run without checkpoints.
    with pytest.raises(RunError, match="no model_"):
        get_load_path(tmp_path, "2024-01-01_00-00-00")


def test_load_path_unknown_run_lists_available(tmp_path):
    _run(tmp_path, "2024-01-01_00-00-00_alpha", [1])
    _run(tmp_path, "2024-02-01_00-00-00_beta", [1])
    with pytest.raises(RunError) as info:
        get_load_path(tmp_path, "gamma")
    message = str(info.value)
    assert "gamma" in message
    assert "2024-01-01_00-00-00_alpha" in message
    assert "2024-02-01_00-00-00_beta" in message


def test_load_path_missing_checkpoint_number(tmp_path):
    _run(tmp_path, "run_a", [50, 100])
    with pytest.raises(RunError) as info:
        get_load_path(tmp_path, "run_a", 75)
    message = str(info.value)
    assert "model_75.pt" in message
    assert "model_50.pt" in message and "model_100.pt" in message


def test_load_path_picks_newest(tmp_path):
    _run(tmp_path, "2024-01-01_00-00-00", [500])
    newest = _run(tmp_path, "2024-02-01_00-00-00", [2, 9, 10])
    _run(tmp_path, "2024-03-01_00-00-00")  # newer but without checkpoints: skipped
    # model_10 beats model_9 numerically (a string sort would pick model_9).
    assert get_load_path(tmp_path) == newest / "model_10.pt"
    assert get_load_path(tmp_path, "-1", -1) == newest / "model_10.pt"
    assert get_load_path(tmp_path, -1, 9) == newest / "model_9.pt"
    assert get_load_path(tmp_path, "2024-01-01_00-00-00") == tmp_path / "2024-01-01_00-00-00" / "model_500.pt"
    # A run may also be given as a path.
    assert get_load_path(tmp_path, str(newest), 2) == newest / "model_2.pt"


# ------------------------------------------------------------------------------------------------
# errors at env construction
def test_unknown_reward_term_raises_config_error(make_anymal_cfg):
    cfg = make_anymal_cfg(1)
    cfg.rewards.scales.feet_slipage = -1.0
    with pytest.raises(ConfigError) as info:
        LeggedRobot(cfg, device="cpu")
    message = str(info.value)
    assert "feet_slipage" in message
    assert "feet_air_time" in message  # lists the known terms


def test_missing_robot_file(tmp_path, make_anymal_cfg):
    cfg = make_anymal_cfg(1)
    missing = tmp_path / "nowhere" / "robot.urdf"
    cfg.asset.file = str(missing)
    with pytest.raises(RobotDescriptionError) as info:
        LeggedRobot(cfg, device="cpu")
    assert str(missing) in str(info.value)


@pytest.mark.parametrize("name, text", [
    ("unclosed.urdf", '<robot name="broken"><link name="base">'),
    ("empty.urdf", ""),
    ("dangling_joint.urdf",
     '<robot name="r"><link name="base"/><joint name="j" type="revolute"><parent link="base"/>'
     '<child link="nope"/><axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/>'
     "</joint></robot>"),
    ("bad.urdf.xacro",
     '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="${undefined_prop}"/></robot>'),
])
def test_malformed_robot_file(tmp_path, make_anymal_cfg, name, text):
    path = tmp_path / name
    path.write_text(text)
    cfg = make_anymal_cfg(1)
    cfg.asset.file = str(path)
    with pytest.raises(RobotDescriptionError) as info:
        LeggedRobot(cfg, device="cpu")
    assert str(path) in str(info.value)


def test_joint_limits_are_read_from_the_robots_own_joints():
    """read_joint_info: a <limit>'s attributes in SI units, a missing one (or a velocity or effort of 0)
    unlimited, a continuous joint without a range, fixed joints left out, a limit that is no number refused
    with the joint's name."""
    import numpy as np

    from legged_lab.robots.loaders.urdf import read_joint_info

    links = "".join(f'<link name="{n}"/>' for n in ("base", "a", "b", "c"))
    joints = ('<joint name="hip" type="revolute"><parent link="base"/><child link="a"/>'
              '<limit lower="-0.5" upper="1.25" velocity="7.5" effort="40"/></joint>'
              '<joint name="wheel" type="continuous"><parent link="base"/><child link="b"/>'
              '<limit velocity="0" effort="3"/></joint>'
              '<joint name="mount" type="fixed"><parent link="base"/><child link="c"/></joint>')
    info, name = read_joint_info(f'<robot name="bot">{links}{joints}</robot>')
    assert name == "bot" and list(info) == ["hip", "wheel"]
    hip, wheel = info["hip"], info["wheel"]
    assert (hip.kind, hip.lower, hip.upper, hip.velocity, hip.effort) == ("revolute", -0.5, 1.25, 7.5, 40.0)
    assert wheel.kind == "continuous" and wheel.lower == -np.inf and wheel.upper == np.inf
    assert wheel.velocity == np.inf and wheel.effort == 3.0 and wheel.unlimited() == ["velocity"]
    with pytest.raises(RobotDescriptionError, match="joint 'hip' has a <limit> that is not a number"):
        read_joint_info(f'<robot name="bot">{links}{joints.replace("7.5", "fast")}</robot>')


def test_a_cpu_training_repeats_exactly_for_its_seed():
    """The seed given to make_env decides a CPU training bit for bit (physics, resets, sampling, update);
    another seed gives another policy. (GPU trainings are not bit-reproducible: README, honest notes.)"""
    import torch

    def trained_actor(seed: int) -> dict:
        env_cfg, train_cfg = task_registry.get_cfgs("cubebot")
        env_cfg.env.num_envs = 8
        train_cfg.runner.num_steps_per_env = 8
        env, _ = task_registry.make_env("cubebot", TaskOptions(device="cpu", seed=seed), env_cfg=env_cfg)
        runner, _, _ = make_runner(env, "cubebot", train_cfg=train_cfg, write_logs=False)
        runner.learn(2)
        return {k: v.clone() for k, v in runner.alg.actor.state_dict().items()}

    first, again, other = trained_actor(5), trained_actor(5), trained_actor(6)
    assert all(torch.equal(first[k], again[k]) for k in first)
    assert any(not torch.equal(first[k], other[k]) for k in first)


def test_the_run_seed_comes_from_seed_or_set_alike(monkeypatch):
    """make_env seeds with the run's seed: --seed and --set train.seed=N are the same override."""
    seeded = []

    class Seeded(Exception):
        pass

    def record(seed):
        seeded.append(seed)
        raise Seeded  # stop before building the env

    monkeypatch.setattr(task_registry, "set_seed", record)
    for options in (TaskOptions(device="cpu", overrides=["train.seed=5"]), TaskOptions(device="cpu", seed=5),
                    TaskOptions(device="cpu")):
        with pytest.raises(Seeded):
            task_registry.make_env("anymal_flat", options)
    assert seeded == [5, 5, task_registry.get_cfgs("anymal_flat")[1].seed]


def test_the_command_line_becomes_task_options_that_set_both_configs():
    from legged_lab.utils.cli import build_parser

    args = build_parser("test").parse_args([
        "--task=cubebot", "--num_envs=7", "--seed=3", "--max_iterations=9", "--run_name=walk", "--load_run=old",
        "--checkpoint=4", "--resume", "--device=cpu", "--log_root=/tmp/runs",
        "--set", "rewards.scales.wheel_speed=-1", "--set", "train.runner.save_interval=2"])
    options = TaskOptions.from_args(args)
    assert options == TaskOptions(device="cpu", num_envs=7, seed=3, max_iterations=9, run_name="walk",
                                  load_run="old", checkpoint=4, resume=True, log_root="/tmp/runs",
                                  overrides=("rewards.scales.wheel_speed=-1", "train.runner.save_interval=2"))
    env_cfg, train_cfg = task_registry.get_cfgs("cubebot", options)
    runner = train_cfg.runner
    assert (env_cfg.env.num_envs, train_cfg.seed, env_cfg.rewards.scales.wheel_speed) == (7, 3, -1)
    assert (runner.max_iterations, runner.run_name, runner.load_run, runner.checkpoint, runner.resume,
            runner.save_interval) == (9, "walk", "old", 4, True, 2)
    assert task_registry.get_cfgs("cubebot", TaskOptions(device="cpu"))[0].env.num_envs == env_cfg.env.num_envs_cpu
    untouched = task_registry.get_cfgs("cubebot")  # no options: the registered configs
    assert untouched[0].env.num_envs == task_registry.get_task("cubebot").env_cfg.env.num_envs
    assert untouched[1].runner.run_name == task_registry.get_task("cubebot").train_cfg.runner.run_name
