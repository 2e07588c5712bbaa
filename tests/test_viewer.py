"""The viewer: its keys as state, the one-line error without a display, and (where Xvfb and xdotool are
installed) play.py in a real window: a key press changes the logged command and a screenshot shows the robot."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from legged_lab.viewer.controls import (
    KEY_COMMA,
    KEY_DOWN,
    KEY_HOME,
    KEY_LEFT,
    KEY_PAGE_DOWN,
    KEY_PAGE_UP,
    KEY_SPACE,
    KEY_UP,
    KEY_V,
    PlayControls,
)

ROOT = Path(__file__).resolve().parents[1]
ANYMAL_RANGES = np.array([[-1.0, 1.0], [-1.0, 1.0], [-1.5, 1.5]])  # configs/anymal_c.py


def test_keys_step_the_command_within_the_ranges():
    c = PlayControls(num_robots=3, ranges=ANYMAL_RANGES.copy())
    assert c.handle(KEY_UP) == "command: vx=+0.25 m/s vy=+0.00 m/s yaw=+0.00 rad/s"
    for _ in range(6):
        c.handle(KEY_UP)
    assert c.command[0] == 1.0  # clipped to lin_vel_x's maximum
    c.handle(KEY_DOWN)
    c.handle(KEY_LEFT)
    c.handle(KEY_COMMA)
    assert c.command == pytest.approx([0.75, 0.25, 0.375])  # a quarter of each range's bound per press
    c.handle(KEY_HOME)
    assert not c.command.any()
    assert c.handle(KEY_SPACE) == "paused" and c.paused and c.handle(KEY_SPACE) == "resumed"
    assert c.handle(KEY_PAGE_UP) == "following robot 2" and c.handle(KEY_PAGE_DOWN) == "following robot 0"
    assert c.handle(KEY_V).startswith("drawing off") and not c.drawing
    assert c.handle(ord("Q")) is None  # MuJoCo's own keys are left to it


def test_a_task_without_commands_ignores_the_command_keys():
    c = PlayControls(num_robots=1)  # cubebot: no command ranges
    assert c.handle(KEY_UP) is None and not c.command.any()


def _without_display() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT)
    return env


@pytest.mark.parametrize("script", ["play.py", "train.py"])
def test_no_display_is_one_line_naming_headless(script, tmp_path):
    command = [sys.executable, str(ROOT / "scripts" / script), "--task=anymal_flat", "--device=cpu",
               f"--log_root={tmp_path}"]
    result = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, env=_without_display(), timeout=300)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display for the viewer" in lines[0] and "pass --headless" in lines[0], lines
    assert not any(tmp_path.iterdir())  # nothing built or written


def _free_display() -> int:
    for number in range(90, 100):
        if not Path(f"/tmp/.X11-unix/X{number}").exists() and not Path(f"/tmp/.X{number}-lock").exists():
            return number
    pytest.skip("no free X display number")


def _wait_for(path: Path, text: str, process: subprocess.Popen, timeout: float) -> str:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        out = path.read_text()
        if text in out:
            return out
        if process.poll() is not None:
            break
        time.sleep(0.5)
    raise AssertionError(f"{text!r} not in the output:\n{path.read_text()[-3000:]}")


@pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("xdotool") and shutil.which("import")),
                    reason="needs Xvfb, xdotool and ImageMagick's import (apt-get install xvfb xdotool imagemagick)")
def test_play_opens_a_window_that_a_key_steers(tmp_path):
    """As a person would: under Xvfb play.py opens MuJoCo's viewer, Up raises the logged command, a screenshot
    shows the (red) robot, and when --steps are done the window closes and the plot is written."""
    logs = tmp_path / "logs"
    env = _without_display()
    subprocess.run([sys.executable, str(ROOT / "scripts" / "train.py"), "--task=anymal_flat", "--device=cpu",
                    "--num_envs=2", "--max_iterations=1", "--headless", f"--log_root={logs}", "--set",
                    "runner.num_steps_per_env=4"], check=True, capture_output=True, cwd=ROOT, env=env, timeout=600)
    number = _free_display()
    xvfb = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "1280x720x24"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    env["DISPLAY"] = f":{number}"
    log = tmp_path / "play.log"
    try:
        with log.open("w") as out:
            play = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "play.py"), "--task=anymal_flat",
                                     "--device=cpu", "--num_envs=2", "--steps=120", f"--log_root={logs}"],
                                    stdout=out, stderr=subprocess.STDOUT, cwd=ROOT, env=env)
        try:
            _wait_for(log, "viewer open", play, timeout=300)
            time.sleep(2.0)
            subprocess.run(["xdotool", "key", "Up"], env=env, check=True)
            _wait_for(log, "command: vx=+0.25 m/s vy=+0.00 m/s yaw=+0.00 rad/s", play, timeout=120)
            time.sleep(1.0)
            shot = tmp_path / "screen.png"
            subprocess.run(["import", "-window", "root", str(shot)], env=env, check=True)
            out = _wait_for(log, "viewer closed after 120 steps", play, timeout=600)
            assert play.wait(timeout=60) == 0, out
        finally:
            if play.poll() is None:
                play.kill()
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=30)
    import imageio.v2 as imageio

    image = imageio.imread(shot)[..., :3].astype(int)
    red = (image[..., 0] > 150) & (image[..., 1] < 90) & (image[..., 2] < 90)  # ANYmal's red shells
    assert red.sum() > 200, red.sum()
    run = next((logs / "flat_anymal_c").iterdir())
    assert (run / "plots" / "play_0.png").stat().st_size > 10_000
