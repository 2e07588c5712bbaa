"""What a user gives is checked where it comes in: config values when an env (or a training) is set up,
name patterns and joint limits when the robot is loaded, URDF shapes, the asset path and the device.
Every mistake is one UserError naming the field and the fix; a script prints it as one line and exits 2."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import pytest
import torch

from legged_lab import task_registry
from legged_lab.algorithms.train_keys import move_legged_gym_keys
from legged_lab.envs.base import legged_robot
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import TRAIN_RULES, LeggedRobotCfg, LeggedRobotCfgPPO, train_cfg_to_rsl_rl
from legged_lab.envs.cubebot.cubebot import CubeBot
from legged_lab.robots.loaders import RobotDescriptionError, UnlimitedJointWarning
from legged_lab.robots.model import build_robot
from legged_lab.scene import build_scene
from legged_lab.utils import cli
from legged_lab.utils.config import ConfigError, set_by_path
from legged_lab.utils.validation import get_by_path

ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------------------------
# config values, checked before the robot is built
@pytest.fixture
def no_robot(monkeypatch):
    """Building the robot fails the test: a value check must come first."""
    def refuse(*args, **kwargs):
        raise AssertionError("the robot was built before the config values were checked")
    monkeypatch.setattr(legged_robot, "build_robot", refuse)


BAD_ENV_VALUES = [
    ("env.num_envs", 0, "integer >= 1"),
    ("env.num_envs", -5, "integer >= 1"),
    ("env.num_envs_cpu", 0, "integer >= 1"),
    ("env.episode_length_s", 0.0, "number > 0"),
    ("control.decimation", 0, "integer >= 1"),
    ("sim.dt", -0.005, "number > 0"),
    ("sim.iterations", 0, "integer >= 1"),
    ("sim.ls_iterations", 0, "integer >= 1"),
    ("commands.resampling_time", 0.0, "number > 0"),
    ("commands.num_commands", 2, "one of"),
    ("commands.num_commands", 0, "one of 3, 4"),  # tracking rewards, observation and metrics read 3 columns
    ("init_state.pos", [0.0, 0.0], "3 numbers"),
    ("init_state.lin_vel", [0.0], "3 numbers"),
    ("init_state.ang_vel", [0.0, 0.0, 0.0, 0.0], "3 numbers"),
    ("sim.gravity", [0.0, -9.81], "3 numbers"),
    ("init_state.rot", [1.0, 0.0, 0.0], "4 numbers"),
    ("init_state.rot", [0.0, 0.0, 0.0, 0.0], "not all 0"),
    ("commands.ranges.lin_vel_x", [1.0, -1.0], "low <= high"),
    ("commands.ranges.heading", [0.0], "low <= high"),
    ("domain_rand.friction_range", [1.25, 0.5], "low <= high"),
    ("domain_rand.friction_range", [-0.5, 0.5], "0 <= low"),
    ("domain_rand.added_mass_range", [1.0, -1.0], "low <= high"),
    ("init_state.joint_pos_scale_range", [1.5, 0.5], "low <= high"),
    ("init_state.joint_vel_range", [1.0], "low <= high"),
    ("init_state.base_vel_range", [0.5, -0.5], "low <= high"),
    ("rewards.soft_dof_pos_limit", 0.0, "(0, 1]"),
    ("rewards.soft_dof_vel_limit", 1.5, "(0, 1]"),
    ("rewards.soft_torque_limit", -1.0, "(0, 1]"),
    ("rewards.tracking_sigma", 0.0, "number > 0"),
    ("domain_rand.push_interval_s", 0.0, "number > 0"),
    ("normalization.clip_actions", 0.0, "number > 0"),
    ("sim.overflow_check_interval", 0, "integer >= 1"),
    ("terrain.num_rows", 0, "integer >= 1"),
    ("terrain.terrain_proportions", {"stairs_up": -0.5, "pits": 1.0}, "share >= 0"),
    ("terrain.terrain_proportions", [0.1] * 9, "at most 8 shares"),
    ("terrain.terrain_proportions", [0.0, 0.0], "a share > 0"),
]


@pytest.mark.parametrize("path, value, allowed", BAD_ENV_VALUES, ids=[f"{p}={v}" for p, v, _ in BAD_ENV_VALUES])
def test_a_bad_env_value_is_one_config_error_naming_field_value_and_range(no_robot, path, value, allowed):
    cfg, _ = task_registry.get_cfgs("anymal_flat")
    cfg.env.num_envs = 1
    section, name = get_by_path(cfg, path.rsplit(".", 1)[0]), path.rsplit(".", 1)[1]
    setattr(section, name, value)  # as a config class could (--set would type-check some of these first)
    with pytest.raises(ConfigError) as info:
        LeggedRobot(cfg, device="cpu")
    message = str(info.value)
    assert f"{path}={value!r}" in message and allowed in message and "\n" not in message


@pytest.mark.parametrize("value", [-0.1, 1.5])
def test_cubebot_corner_start_fraction_is_a_share(no_robot, value):
    cfg, _ = task_registry.get_cfgs("cubebot")
    cfg.env.num_envs = 1
    cfg.init_state.corner_start_fraction = value
    with pytest.raises(ConfigError, match=r"init_state\.corner_start_fraction=.*\[0, 1\]"):
        CubeBot(cfg, device="cpu")


def test_a_heading_command_needs_the_heading_column(no_robot):
    cfg, _ = task_registry.get_cfgs("anymal_rough")  # heading_command=True
    cfg.env.num_envs = 1
    cfg.commands.num_commands = 3
    with pytest.raises(ConfigError, match=r"heading_command=True needs commands\.num_commands=4"):
        LeggedRobot(cfg, device="cpu")


def test_three_command_columns_without_a_heading_step():
    cfg, _ = task_registry.get_cfgs("anymal_flat")  # heading_command=False
    cfg.env.num_envs = 2
    cfg.commands.num_commands = 3
    env = LeggedRobot(cfg, device="cpu")
    env.step(torch.zeros(2, env.num_actions))
    assert env.commands.shape == (2, 3) and set(env.report.task_metrics()) == {"lin_vel_error", "yaw_rate_error"}


def test_cubebot_takes_no_commands(no_robot):
    cfg, _ = task_registry.get_cfgs("cubebot")
    cfg.env.num_envs = 1
    cfg.commands.num_commands = 4
    with pytest.raises(ConfigError, match=r"commands\.num_commands=4 is not allowed: it must be one of 0"):
        CubeBot(cfg, device="cpu")


BAD_TRAIN_VALUES = [
    ("runner.num_steps_per_env", 0, "integer >= 1"),
    ("runner.max_iterations", 0, "integer >= 1"),
    ("runner.save_interval", 0, "integer >= 1"),
    ("algorithm.num_learning_epochs", 0, "integer >= 1"),
    ("algorithm.num_mini_batches", -1, "integer >= 1"),
    ("algorithm.learning_rate", 0.0, "number > 0"),
    ("algorithm.gamma", 0.0, "(0, 1]"),
    ("algorithm.gamma", 1.01, "(0, 1]"),
    ("algorithm.lam", 1.5, "(0, 1]"),
    ("algorithm.clip_param", -0.2, "number > 0"),
]


@pytest.mark.parametrize("path, value, allowed", BAD_TRAIN_VALUES, ids=[f"{p}={v}" for p, v, _ in BAD_TRAIN_VALUES])
def test_a_bad_train_value_is_one_config_error_before_rsl_rl_sees_it(path, value, allowed):
    _, train_cfg = task_registry.get_cfgs("anymal_flat")
    set_by_path(train_cfg, path, value)
    with pytest.raises(ConfigError) as info:
        train_cfg_to_rsl_rl(train_cfg)
    message = str(info.value)
    assert f"{path}={value!r}" in message and allowed in message


def test_every_rule_names_a_field_of_its_config():
    recurrent = LeggedRobotCfgPPO()  # the rnn_* rules are for the fields a recurrent actor and critic have
    recurrent.runner.policy_class_name = "ActorCriticRecurrent"
    recurrent.policy.rnn_type, recurrent.policy.rnn_hidden_size, recurrent.policy.rnn_num_layers = "lstm", 64, 1
    move_legged_gym_keys(recurrent, LeggedRobotCfgPPO())
    for rules, cfg in ((LeggedRobot.config_rules, LeggedRobotCfg()), (CubeBot.config_rules, task_registry.get_cfgs(
            "cubebot")[0]), (TRAIN_RULES, recurrent)):
        for path, _allowed in rules:
            get_by_path(cfg, path)  # raises for a path that is not there


@pytest.mark.parametrize("task", task_registry.task_names())
def test_every_built_in_task_passes_every_check_and_builds(task):
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # their robots have every limit: no warning either
        env = task_registry.get_task(task).env_class(env_cfg, device="cpu")
    train_cfg_to_rsl_rl(train_cfg)
    assert env.num_envs == 1


# ------------------------------------------------------------------------------------------------
# the robot: name patterns, joint limits, shapes, the path of its file
INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
BOX = '<box size="0.2 0.2 0.1"/>'
LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="10"/>'


def tiny_urdf(knee_type: str = "revolute", knee_limit: str = LIMIT, foot_shape: str = '<sphere radius="0.03"/>',
              foot_visual: bool = False) -> str:
    """base -hip-> thigh -knee-> foot; bodies world, base, thigh, foot (with a visual of its shape too)."""
    def link(name, shape):
        visual = f"<visual><geometry>{shape}</geometry></visual>" if name == "foot" and foot_visual else ""
        return f'<link name="{name}">{INERTIAL}<collision><geometry>{shape}</geometry></collision>{visual}</link>'

    def joint(name, kind, parent, child, limit):
        return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="0 0 -0.1"/><axis xyz="0 1 0"/>{limit}</joint>')

    links = link("base", BOX) + link("thigh", BOX) + link("foot", foot_shape)
    hip = joint("hip_joint", "revolute", "base", "thigh", LIMIT)
    knee = joint("knee_joint", knee_type, "thigh", "foot", knee_limit)
    return f'<robot name="tiny">{links}{hip}{knee}</robot>'


class TinyCfg(LeggedRobotCfg):
    class env(LeggedRobotCfg.env):
        num_envs = 1

    class init_state(LeggedRobotCfg.init_state):
        pos = [0.0, 0.0, 0.5]
        default_joint_angles = {"hip": 0.1, "knee": -0.2}

    class control(LeggedRobotCfg.control):
        stiffness = {"hip": 10.0, "knee": 10.0}
        damping = {"hip": 0.5, "knee": 0.5}

    class asset(LeggedRobotCfg.asset):
        foot_name = "foot"
        penalize_contacts_on = ["thigh"]
        terminate_after_contacts_on = ["base"]


@pytest.fixture
def tiny_cfg(tmp_path):
    path = tmp_path / "tiny.urdf"
    path.write_text(tiny_urdf())
    cfg = TinyCfg()
    cfg.asset.file = str(path)
    return cfg


def test_the_tiny_robot_builds(tiny_cfg):
    env = LeggedRobot(tiny_cfg, device="cpu")
    assert env.dof_names == ["hip_joint", "knee_joint"]
    assert env.robot.body_names[env.feet_indices.tolist()[0]] == "foot"
    torch.testing.assert_close(env.default_dof_pos, torch.tensor([0.1, -0.2]))


BAD_PATTERNS = [
    ("asset.foot_name", "toe", "body"),
    ("asset.penalize_contacts_on", ["thigh", "shin"], "body"),
    ("asset.terminate_after_contacts_on", ["torso"], "body"),
    ("control.stiffness", {"hip": 10.0, "knee": 10.0, "ankle": 5.0}, "joint"),
    ("control.damping", {"hip": 0.5, "knee": 0.5, "ankle": 0.1}, "joint"),
    ("init_state.default_joint_angles", {"hip": 0.1, "kneee": -0.2}, "joint"),
]


@pytest.mark.parametrize("path, value, kind", BAD_PATTERNS, ids=[p for p, _, _ in BAD_PATTERNS])
def test_a_name_pattern_that_matches_nothing_is_one_config_error(tiny_cfg, path, value, kind):
    set_by_path(tiny_cfg, path, value)
    with pytest.raises(ConfigError) as info:
        LeggedRobot(tiny_cfg, device="cpu")
    message = str(info.value)
    bad = {"asset.foot_name": "toe", "asset.penalize_contacts_on": "shin", "asset.terminate_after_contacts_on": "torso",
           "init_state.default_joint_angles": "kneee"}.get(path, "ankle")
    assert path in message and repr(bad) in message and "\n" not in message
    available = ("world", "base", "thigh", "foot") if kind == "body" else ("hip_joint", "knee_joint")
    assert all(name in message for name in available)


@pytest.mark.parametrize("no_feet", ["", None])
def test_no_feet_is_an_explicit_value_and_needs_the_feet_terms_off(tiny_cfg, no_feet):
    tiny_cfg.asset.foot_name = no_feet
    with pytest.raises(ConfigError, match=r"rewards\.scales\.feet_air_time.*asset\.foot_name"):
        LeggedRobot(tiny_cfg, device="cpu")
    tiny_cfg.rewards.scales.feet_air_time = 0.0
    env = LeggedRobot(tiny_cfg, device="cpu")
    assert env.feet_indices.numel() == 0


def test_empty_contact_lists_are_allowed(tiny_cfg):
    tiny_cfg.asset.penalize_contacts_on = []
    tiny_cfg.asset.terminate_after_contacts_on = []
    env = LeggedRobot(tiny_cfg, device="cpu")
    assert env.penalised_contact_indices.numel() == 0 and env.termination_contact_indices.numel() == 0


def test_cubebot_reward_corner_must_be_a_body():
    cfg, _ = task_registry.get_cfgs("cubebot")
    cfg.env.num_envs = 1
    cfg.asset.reward_corner = "corner_8"
    with pytest.raises(ConfigError) as info:
        CubeBot(cfg, device="cpu")
    assert "asset.reward_corner" in str(info.value) and "'corner_8'" in str(info.value)
    assert "corner_0" in str(info.value)


def _build(cfg, text: str, tmp_path):
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    cfg.asset.file = str(path)
    return build_robot(cfg.asset)


@pytest.mark.parametrize("knee_type, knee_limit, missing", [
    ("revolute", "", "no <limit>"),
    ("revolute", '<limit effort="10" velocity="10"/>', "lower/upper"),
    ("prismatic", '<limit lower="-0.1" upper="0.1" velocity="1"/>', "effort"),
    ("revolute", '<limit lower="-1" upper="1" effort="10"/>', "velocity"),
    ("continuous", "", "effort"),
])
def test_a_joint_without_limits_warns_by_default_and_can_be_refused(tmp_path, knee_type, knee_limit, missing):
    cfg = TinyCfg()
    text = tiny_urdf(knee_type, knee_limit)
    with pytest.warns(UnlimitedJointWarning) as record:
        _build(cfg, text, tmp_path)
    message = str(record[0].message)
    assert "'knee_joint'" in message and missing in message and "asset.unlimited_joints" in message
    assert len(record) == 1  # the hip has its limits
    cfg.asset.unlimited_joints = "error"
    with pytest.raises(RobotDescriptionError, match=rf"'knee_joint'.*{missing}"):
        _build(cfg, text, tmp_path)


def test_a_continuous_joint_with_effort_and_velocity_is_unlimited_by_design(tmp_path):
    cfg = TinyCfg()
    cfg.asset.unlimited_joints = "error"
    robot = _build(cfg, tiny_urdf("continuous", '<limit effort="10" velocity="10"/>'), tmp_path)
    assert robot.joints.upper[1] == float("inf") and robot.joints.effort[1] == 10.0


def test_unlimited_joints_takes_warn_or_error(tmp_path):
    cfg = TinyCfg()
    cfg.asset.unlimited_joints = "ignore"
    with pytest.raises(ConfigError, match=r"asset\.unlimited_joints 'ignore'.*'warn', 'error'"):
        _build(cfg, tiny_urdf(), tmp_path)


def test_a_capsule_becomes_a_mujoco_capsule(tmp_path):
    text = tiny_urdf(foot_shape='<capsule radius="0.03" length="0.2"/>', foot_visual=True)
    cfg = TinyCfg()
    model = build_scene(_build(cfg, text, tmp_path), cfg.sim, cfg.terrain).model
    foot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "foot")
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == foot]
    assert len(geoms) == 2  # collision and visual
    for g in geoms:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert model.geom_size[g][:2].tolist() == pytest.approx([0.03, 0.1])  # radius, half the cylinder length


def test_an_unknown_shape_is_refused_with_the_supported_ones(tmp_path):
    with pytest.raises(RobotDescriptionError) as info:
        _build(TinyCfg(), tiny_urdf(foot_shape='<cone radius="0.03" length="0.2"/>'), tmp_path)
    message = str(info.value)
    assert "<cone>" in message and "'foot'" in message and "robot.urdf" in message
    assert all(shape in message for shape in ("box", "cylinder", "sphere", "capsule", "mesh"))


def test_a_robot_file_is_read_by_its_format_and_one_of_no_known_format_names_those_accepted(tmp_path):
    """The loader is picked by the file's suffix, else by its XML root element: URDF in a .xml file loads, an
    MJCF file (<mujoco>) and a file that is no XML stop with one line naming the formats accepted."""
    cfg = TinyCfg()
    cfg.asset.file = str(tmp_path / "robot.xml")
    (tmp_path / "robot.xml").write_text(tiny_urdf())
    assert build_robot(cfg.asset).joints.names == ["hip_joint", "knee_joint"]
    for name, text, found in [("scene.xml", '<mujoco model="tiny"><worldbody/></mujoco>', "<mujoco>"),
                              ("robot.txt", "base 1.0 kg", ".txt")]:
        (tmp_path / name).write_text(text)
        cfg.asset.file = str(tmp_path / name)
        with pytest.raises(RobotDescriptionError) as info:
            build_robot(cfg.asset)
        message = str(info.value)
        assert "\n" not in message and str(tmp_path / name) in message and found in message
        assert "asset.file takes URDF (.urdf, .xacro, or XML whose root is <robot>)" in message


def _import_file(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_a_relative_asset_file_is_relative_to_the_config_that_set_it(tmp_path, monkeypatch):
    robots, tasks, elsewhere = tmp_path / "robots", tmp_path / "tasks", tmp_path / "elsewhere"
    for folder in (robots, tasks, elsewhere):
        folder.mkdir()
    (robots / "tiny.urdf").write_text(tiny_urdf())
    (robots / "tiny_cfg.py").write_text(
        "from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg\n\n\n"
        "class TinyFileCfg(LeggedRobotCfg):\n"
        "    class asset(LeggedRobotCfg.asset):\n"
        "        file = 'tiny.urdf'\n")
    base = _import_file(robots / "tiny_cfg.py", "legged_lab_test_tiny_cfg")
    (tasks / "derived_cfg.py").write_text(
        "from legged_lab_test_tiny_cfg import TinyFileCfg\n\n\n"
        "class DerivedCfg(TinyFileCfg):\n"
        "    class asset(TinyFileCfg.asset):\n"
        "        foot_name = 'foot'\n")
    derived = _import_file(tasks / "derived_cfg.py", "legged_lab_test_derived_cfg")
    monkeypatch.chdir(elsewhere)
    try:
        for cfg in (base.TinyFileCfg(), derived.DerivedCfg()):  # the class that sets file is in robots/
            assert build_robot(cfg.asset).joints.names == ["hip_joint", "knee_joint"]
        cfg = derived.DerivedCfg()
        cfg.asset.file = "tiny.urdf"  # set on the config itself (as --set does): relative to the working directory
        with pytest.raises(RobotDescriptionError, match=str(elsewhere / "tiny.urdf")):
            build_robot(cfg.asset)
        cfg.asset.file = str(robots / "tiny.urdf")  # absolute: as it is
        assert build_scene(build_robot(cfg.asset), cfg.sim, cfg.terrain).model.njnt == 3
    finally:
        for name in ("legged_lab_test_tiny_cfg", "legged_lab_test_derived_cfg"):
            sys.modules.pop(name, None)


# ------------------------------------------------------------------------------------------------
# the device
def _parse(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.parse_args(cli.build_parser("test"), argv)
    return exc.value.code, capsys.readouterr().err


def test_cuda_without_cuda_is_one_line_naming_the_cpu(monkeypatch, capsys):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 0)
    for device in ("cuda", "cuda:0"):
        code, err = _parse(["--device", device], capsys)
        assert code == 2 and err.count("\n") == 1 and "--device cpu" in err and device in err


def test_a_cuda_index_out_of_range_names_the_cards_there_are(monkeypatch, capsys):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 2)
    code, err = _parse(["--device", "cuda:2"], capsys)
    assert code == 2 and err.count("\n") == 1 and "cuda:0" in err and "cuda:1" in err and "--device cpu" in err
    assert cli.parse_args(cli.build_parser("test"), ["--device", "cuda:1"]).device == "cuda:1"
    code, err = _parse(["--device", "gpu"], capsys)
    assert code == 2 and "unknown device 'gpu'" in err


def test_the_env_refuses_a_missing_cuda_device_too(monkeypatch, no_robot):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    cfg, _ = task_registry.get_cfgs("cubebot")
    with pytest.raises(ConfigError, match="--device cpu"):
        CubeBot(cfg, device="cuda")


# ------------------------------------------------------------------------------------------------
# the scripts: one line, exit 2, nothing written
ENV_FLAGS = ("--task=anymal_flat", "--log_root={log_root}")
TRAIN_FLAGS = (*ENV_FLAGS, "--headless")  # (without it a machine with no display stops first)
SCRIPT_MISTAKES = {  # mistake: (script, its flags ({log_root} must stay empty), what the line says)
    "device cuda": ("train.py", [*TRAIN_FLAGS, "--device", "cuda"], "not available"),
    "num_envs 0": ("train.py", [*TRAIN_FLAGS, "--device", "cpu", "--num_envs", "0"], "env.num_envs=0"),
    "num_envs -5": ("train.py", [*TRAIN_FLAGS, "--device", "cpu", "--num_envs", "-5"], "env.num_envs=-5"),
    "init_state.pos of 2": ("train.py", [*TRAIN_FLAGS, "--device", "cpu", "--set", "init_state.pos=[0,0]"],
                            "init_state.pos=[0, 0]"),
    "load_run without resume": ("train.py", [*TRAIN_FLAGS, "--device", "cpu", "--load_run", "-1", "--checkpoint", "5"],
                                "add --resume"),
    "unknown flag": ("train.py", [*TRAIN_FLAGS, "--device", "cpu", "--num_env", "2"],
                     "unrecognized arguments: --num_env 2"),
    "a flag the script does not use": ("export_mjcf.py", ["--task=cubebot", "--load_run", "x"],
                                       "unrecognized arguments: --load_run x"),
    "play --steps -3": ("play.py", [*TRAIN_FLAGS, "--device", "cpu", "--steps", "-3"],
                        "argument --steps: '-3' is not an integer >= 1"),
    "sim2sim --segment_s nan": ("sim2sim.py", [*ENV_FLAGS, "--device", "cpu", "--segment_s", "nan"],
                                "argument --segment_s: 'nan' is not a number > 0"),
    "actuator net --learning_rate -1": ("train_actuator_net.py", ["--log", "{log_root}/log.npz", "--out",
                                                                  "{log_root}/net.pt", "--learning_rate", "-1"],
                                        "argument --learning_rate: '-1' is not a number > 0"),
    "time_to_walk --thresholds inf": ("time_to_walk.py", ["--log_root", "{log_root}", "--thresholds", "inf"],
                                      "argument --thresholds: 'inf' is not a finite number"),
    "time_to_walk --thresholds 1.5 of a tracking task": (
        "time_to_walk.py", ["--log_root", "{log_root}", "--thresholds", "0.7", "1.5"], "fractions of the term's scale"),
    "time_to_walk --episodes of a tracking task": (
        "time_to_walk.py", ["--log_root", "{log_root}", "--episodes", "10"], "--episodes: anymal_flat is judged by"),
    "record_actuator_log --compare missing": ("record_actuator_log.py", [
        "--task=anymal_flat", "--device=cpu", "--out", "{log_root}/a.npz", "--compare", "{log_root}/missing.npz"],
        "missing.npz not found"),
    "plot_training of a folder without runs": ("plot_training.py", ["{log_root}"], "holds no training curves"),
    "export_mjcf -o a folder": ("export_mjcf.py", ["--task=cubebot", "-o", "{log_root}"], "is a folder: name a .xml"),
    "terrain_image -o .jpgg": ("terrain_image.py", ["--task=anymal_rough", "-o", "{log_root}/terrain.jpgg"],
                               "terrain.jpgg: name a .png"),
}


@pytest.fixture(scope="module")
def script_mistakes(tmp_path_factory):
    """Each script run with its mistake, side by side: {mistake: (completed process, log root)}."""
    runs = {}
    for mistake, (script, argv, _says) in SCRIPT_MISTAKES.items():
        log_root = tmp_path_factory.mktemp("logs")
        cmd = [sys.executable, str(ROOT / "scripts" / script), *(a.format(log_root=log_root) for a in argv)]
        runs[mistake] = (subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True),
                         log_root)
    return {k: (p, *p.communicate(timeout=300), root) for k, (p, root) in runs.items()}


@pytest.mark.parametrize("mistake", list(SCRIPT_MISTAKES))
def test_a_script_mistake_is_one_line_exit_2_and_nothing_written(script_mistakes, mistake):
    if mistake == "device cuda" and torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    process, _out, err, log_root = script_mistakes[mistake]
    lines = err.strip().splitlines()
    assert process.returncode == 2, err[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err
    assert SCRIPT_MISTAKES[mistake][2] in lines[0], lines[0]
    assert not any(log_root.iterdir())
