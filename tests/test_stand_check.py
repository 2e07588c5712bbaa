"""The stand check (legged_lab/robots/stand_check.py, scripts/stand_check.py): ANYmal C stands at its default
pose under its gains, and with every gain divided by 20 it does not, with a verdict that names the gains.
tests/test_robots.py judges the other robots' stands with the same criteria."""

from __future__ import annotations

import math

import pytest
import torch

from legged_lab import task_registry
from legged_lab.robots.stand_check import WEIGHT_TOLERANCE, at_rest, stand_check, tilt_deg
from scripts import stand_check as script

WEAK = [f"--set=control.{gain}.{joint}={value / 20}" for gain, value in (("stiffness", 80.0), ("damping", 2.0))
        for joint in ("HAA", "HFE", "KFE")]  # anymal_flat's gains divided by 20


def test_anymal_flat_stands_on_its_feet_at_the_default_pose():
    env_cfg, _ = task_registry.get_cfgs("anymal_flat")
    env_cfg.env.num_envs = 1
    at_rest(task_registry.get_task("anymal_flat").env_class, env_cfg, 1.5)
    torch.manual_seed(0)
    env = task_registry.get_task("anymal_flat").env_class(cfg=env_cfg, device="cpu")
    (result,) = stand_check(env, 1.5)
    assert result.weight_share == pytest.approx(1.0, abs=WEIGHT_TOLERANCE)
    assert result.touching == {} and result.fell is None
    assert 0.45 < result.base_height < 0.55  # down from its 0.6 m start onto its legs
    assert result.maxtilt_deg < 5.0
    assert result.verdict == "stands" and result.problems == [] and result.fixes == []


def test_gains_divided_by_20_do_not_stand_and_the_verdict_names_the_gains(capsys):
    with pytest.raises(SystemExit) as exit_:
        script.main(["--task=anymal_flat", "--seconds=1", *WEAK])
    out = capsys.readouterr().out
    assert exit_.value.code == 1
    assert "verdict: does not stand" in out
    fixes = [line for line in out.splitlines() if line.startswith("likely fix:")]
    assert any("raise control.stiffness for" in line and "KFE" in line and "now 4 N m/rad" in line
               for line in fixes), fixes
    assert "THIGH" in out  # the legs fold until the thighs touch the ground


def test_a1_at_a_twentieth_of_its_gains_folds_onto_its_base_and_the_fix_names_its_knees():
    env_cfg, _ = task_registry.get_cfgs("a1_flat")
    env_cfg.env.num_envs = 1
    at_rest(task_registry.get_task("a1_flat").env_class, env_cfg, 1.0)
    env_cfg.control.stiffness, env_cfg.control.damping = {"joint": 1.0}, {"joint": 0.025}
    torch.manual_seed(0)
    env = task_registry.get_task("a1_flat").env_class(cfg=env_cfg, device="cpu")
    (result,) = stand_check(env, 1.0)
    assert result.fell == "terminated" and result.seconds == pytest.approx(result.fell_at)  # the base touched
    assert result.base_height < 0.6 * 0.42 and result.verdict == "does not stand"
    assert set(result.fixes[-1].split(" (now")[0].split("for ")[1].split(", ")) == {
        "FL_calf_joint", "FR_calf_joint", "RL_calf_joint", "RR_calf_joint"}
    assert "(now 1 N m/rad)" in result.fixes[-1] and "termination contact (base)" in result.fixes[0]


def test_the_script_exits_0_when_the_robot_stands(capsys):
    with pytest.raises(SystemExit) as exit_:
        script.main(["--task=anymal_flat", "--seconds=1"])
    out = capsys.readouterr().out
    assert exit_.value.code == 0, out
    assert "verdict: stands" in out and "non-foot contacts         none" in out


@pytest.mark.parametrize("argv, message", [
    (["--task=cubebot"], "asset.foot_name is empty"),
    (["--task=anymal_flat", "--set=asset.fix_base_link=True"], "asset.fix_base_link is True"),
    (["--task=anymal_flat", "--seconds=3", "--set=env.episode_length_s=2"], "env.episode_length_s = 2"),
    (["--task=anymal_flat", "--seconds=0"], "--seconds: '0' is not a number > 0"),
])
def test_a_check_that_means_nothing_is_one_line_and_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        script.main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_tilt_is_the_angle_of_the_base_z_axis_from_the_vertical():
    angles = [0.0, 40.0, 90.0, 180.0]
    quats = [[math.cos(math.radians(a) / 2), 0.0, math.sin(math.radians(a) / 2), 0.0] for a in angles]
    torch.testing.assert_close(tilt_deg(torch.tensor(quats)), torch.tensor(angles), atol=1e-3, rtol=0)
    torch.testing.assert_close(tilt_deg(3.0 * torch.tensor(quats)), torch.tensor(angles), atol=1e-3, rtol=0)
    yaw = [math.cos(0.6), 0.0, 0.0, math.sin(0.6)]  # turning about the vertical is no tilt
    assert float(tilt_deg(torch.tensor([yaw]))[0]) == pytest.approx(0.0, abs=1e-3)
