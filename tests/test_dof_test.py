"""dof_test: every joint swept on its own in the air (CPU, short sweeps), and a broken gain caught."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from legged_lab import task_registry
from legged_lab.robots.dof_test import profile, run_dof_test

ROOT = Path(__file__).resolve().parents[1]
SECONDS = 0.5  # per joint: short, but long enough for every joint to follow its sweep


@pytest.fixture(scope="module")
def cubebot_result(tmp_path_factory):
    env_cfg, _ = task_registry.get_cfgs("cubebot")
    out = tmp_path_factory.mktemp("dof_cubebot")
    lines = []
    result = run_dof_test(env_cfg, device="cpu", seconds_per_joint=SECONDS, output=out, name="cubebot",
                          progress=lines.append)
    result["progress"] = lines
    return result, out


@pytest.fixture(scope="module")
def anymal_result():
    env_cfg, _ = task_registry.get_cfgs("anymal_flat")
    return run_dof_test(env_cfg, device="cpu", seconds_per_joint=SECONDS, name="anymal_flat")


def test_profile_is_a_smooth_up_down_sweep():
    shape = profile(200)
    assert shape.max() == pytest.approx(1.0) and shape.min() == pytest.approx(-1.0)
    assert abs(shape[0]) < 0.01 and shape[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(np.diff(shape)).max() < 0.06  # no jumps: at most pi/2 x the mean slope
    assert np.argmax(shape) < np.argmin(shape)  # up first, then down


def test_cubebot_wheels_follow_the_speed_ramp(cubebot_result):
    result, out = cubebot_result
    assert result["control_type"] == "V"
    joints = result["joints"]
    assert len(joints) == 6 and all(name.startswith("wheel_") for name in joints)
    for name, r in joints.items():
        assert r["commanded_range"] == pytest.approx([-200.0, 200.0], abs=1e-3), name
        assert not r["does_not_move"] and not r["wrong_direction"], (name, r["flags"])
        assert r["reached_range"][1] >= 100.0, name  # at least half of the 200 rad/s command
        assert r["reached_range"][0] < -10.0, name  # and turned round
        assert r["correlation"] > 0.5, name
        assert r["max_abs_torque"] == pytest.approx(2.0, abs=1e-4)  # the URDF's 2 N m, never more
        trace = result["traces"][name]
        assert np.abs(trace["torque"]).max() <= 2.0 + 1e-5
        assert np.abs(trace["held_velocity"]).max() < 1e-3  # the held world stays still

    # Output files: the plot, and JSON with the same numbers (no inf/nan: wheels have no limits).
    assert (out / "dof_test.png").stat().st_size > 10_000
    saved = json.loads((out / "dof_test.json").read_text())
    assert saved["joints"].keys() == joints.keys()
    assert saved["joints"]["wheel_px_joint"]["joint_limits"] == [None, None]
    assert saved["joints"]["wheel_px_joint"]["reached_range"] == pytest.approx(
        joints["wheel_px_joint"]["reached_range"])
    assert not (out / "dof_test.mp4").exists()  # no video unless asked


def test_the_sweep_reports_progress_with_the_time_left(cubebot_result):
    result, _ = cubebot_result
    steps, lines = result["steps_per_joint"], result["progress"]
    assert len(lines) == 10 and lines[0].startswith(f"sweeping 6 joints: {steps // 10}/{steps} steps, ")
    assert all("s left" in line for line in lines[:-1]) and lines[-1].endswith(f"{steps}/{steps} steps, "
                                                                              f"{lines[-1].split(', ')[1]}, done")


def test_anymal_joints_move_the_right_way(anymal_result):
    result = anymal_result
    assert result["control_type"] == "P"
    joints = result["joints"]
    assert len(joints) == 12
    for name, r in joints.items():
        assert not r["does_not_move"] and not r["wrong_direction"], (name, r["flags"])
        assert r["correlation"] > 0.5, name
        assert r["response_gain"] > 0.5, name
        lo, hi = r["joint_limits"]  # commanded within the URDF range, 5 % short of each end
        c = r["commanded_range"]
        assert c[0] == pytest.approx(lo + 0.05 * (hi - lo), abs=1e-5)
        assert c[1] == pytest.approx(hi - 0.05 * (hi - lo), abs=1e-5)
        q = r["reached_range"]
        assert q[1] - q[0] > 0.8 * (c[1] - c[0]), name
        assert r["max_abs_torque"] <= 80.0 + 1e-4


def test_zero_stiffness_joint_is_flagged(anymal_result):
    env_cfg, _ = task_registry.get_cfgs("anymal_flat")
    # The first matching key wins: this one overrides "KFE" for LF_KFE only.
    env_cfg.control.stiffness = {"LF_KFE": 0.0, **env_cfg.control.stiffness}
    result = run_dof_test(env_cfg, device="cpu", seconds_per_joint=SECONDS)
    broken = result["joints"]["LF_KFE"]
    assert broken["kp"] == 0.0
    assert broken["does_not_move"]
    assert "does_not_move" in result["flagged"]["LF_KFE"]
    for name, r in result["joints"].items():
        if name != "LF_KFE":
            assert not r["does_not_move"], name
        if not name.startswith("LF_"):
            # The other legs do not feel the floppy knee (it also hangs loose, held, in their worlds).
            assert r["reached_range"] == pytest.approx(anymal_result["joints"][name]["reached_range"], abs=1e-4)


def test_script_unknown_task_is_one_line_and_exit_2(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "dof_test.py"), "--task=no_such_task",
                             f"--output={tmp_path}"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: unknown task 'no_such_task'")
