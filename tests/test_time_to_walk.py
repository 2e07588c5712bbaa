"""legged_lab.runs.time_to_walk reads the first iteration at each threshold, its wall time and env steps from a run;
scripts/time_to_walk.py records train.py's set-up and its phases."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from torch.utils.tensorboard import SummaryWriter

from legged_lab.runs.time_to_walk import first_crossings, first_reaching, plot, tracking_curve
from legged_lab.utils.startup import StartupTimes, parse_phases

ROOT = Path(__file__).resolve().parents[1]


def _logged_run(tmp_path, start):
    # A run of 8 envs x 24 steps per iteration whose tracking term (scale 1.5) climbs 0.15 per iteration.
    (tmp_path / "env_cfg.json").write_text(json.dumps({"env": {"num_envs": 8},
                                                       "rewards": {"scales": {"tracking_lin_vel": 1.5}}}))
    (tmp_path / "train_cfg.json").write_text(json.dumps({"runner": {"num_steps_per_env": 24}}))
    writer = SummaryWriter(tmp_path)
    for it in range(10):
        writer.add_scalar("Episode_Reward/tracking_lin_vel", 0.15 * it, it, walltime=start + 10.0 + 2.0 * it)
    writer.close()


def test_first_crossings_of_a_logged_run(tmp_path):
    start = 1000.0
    _logged_run(tmp_path, start)
    out = first_crossings(tmp_path, start, [0.65, 0.75, 0.95])
    # fraction 0.1 per iteration: 0.65 -> iteration 7, 0.75 -> iteration 8, 0.95 never.
    assert out["0.65"] == {"iteration": 7, "wall_s": 24.0, "env_steps": 8 * 8 * 24}
    assert out["0.75"]["iteration"] == 8 and out["0.75"]["wall_s"] == 26.0
    assert out["0.95"] is None
    assert out["iterations"] == 10 and abs(out["final_fraction"] - 0.9) < 1e-6


def test_the_plot_draws_tracking_against_the_seconds_since_the_command(tmp_path):
    _logged_run(tmp_path, 1000.0)
    result = {"seed": 1, "run": str(tmp_path), "started_at": 1000.0}
    seconds, fraction = tracking_curve(result)
    np.testing.assert_allclose(seconds, 10.0 + 2.0 * np.arange(10))
    np.testing.assert_allclose(fraction, 0.1 * np.arange(10), atol=1e-6)
    plot([result], [0.7], "test", tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_the_process_age_counts_from_the_process_start():
    # A child that sleeps 1 s before asking: its age covers the sleep and its own imports, no more.
    code = ("import time; time.sleep(1.0); from legged_lab.utils.progress import seconds_since_process_start; "
            "print(seconds_since_process_start())")
    age = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    assert 1.0 <= age < 10.0


def test_phases_read_back_as_described():
    times = StartupTimes()
    times.seconds.update({"robot": 0.314, "first reset": 1.5, "CUDA-graph captures": 0.25})
    assert parse_phases(times.describe()) == {"robot": 0.31, "first reset": 1.5, "CUDA-graph captures": 0.25}
    assert times.describe(["first reset", "runner"]) == "first reset 1.50 s"  # untimed phases are left out


def test_time_to_walk_runs_train_py_and_records_its_set_up_phases(tmp_path):
    """A CPU dry run as the docstring gives it: one seed, two iterations; the JSON holds the set-up that
    train.py printed, broken down into its phases (they add up to at most the whole)."""
    out = tmp_path / "ttw.json"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "time_to_walk.py"), "--task=anymal_flat", "--seeds", "3",
                    "--device", "cpu", "--max_iterations", "2", "--set", "env.num_envs=8", "--set",
                    "runner.num_steps_per_env=4", "--log_root", str(tmp_path / "logs"), "--out", str(out)],
                   check=True, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    seed = json.loads(out.read_text())["seeds"][0]
    assert seed["seed"] == 3 and seed["iterations"] == 2 and seed["setup_s"] > 0
    phases = seed["setup_phases"]
    assert list(phases) == ["robot", "simulator", "first reset", "runner"]
    assert 0 < sum(phases.values()) <= seed["setup_s"] + 0.1
    assert "first_iteration_one_offs" not in seed  # the CPU captures nothing
    assert out.with_suffix(".png").stat().st_size > 1000


SMALL = ("--set", "env.num_envs=8", "--set", "runner.num_steps_per_env=4", "--set", "env.episode_length_s=1.0")


def test_a_task_judged_in_evaluation_is_timed_by_its_evaluated_checkpoints(tmp_path):
    """CubeBot has no tracking term: every checkpoint (saved every --save_interval iterations) is evaluated, and
    a threshold's time is when the first checkpoint whose mean corner height reaches it was written. Each
    checkpoint's value is what evaluate.py gives for it (the last one is checked)."""
    out, logs = tmp_path / "ttw.json", tmp_path / "logs"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "time_to_walk.py"), "--task=cubebot", "--seeds", "2",
                    "--device", "cpu", "--max_iterations", "3", *SMALL, "--save_interval", "2", "--episodes", "8",
                    "--thresholds", "0", "10", "--log_root", str(logs), "--out", str(out)],
                   check=True, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    report = json.loads(out.read_text())
    assert report["measure"] == "corner_height/second_half_mean" and report["thresholds"] == [0.0, 10.0]
    seed = report["seeds"][0]
    iterations, seconds, heights = zip(*seed["curve"], strict=True)
    assert iterations == (0, 2)  # model_0 and the last one, model_2
    assert 0 < seconds[0] <= seconds[1] <= seed["total_s"]
    assert all(0.05 < h < 0.6 for h in heights)  # a cube's corner: between lying on a face and standing on it
    assert seed["0"] == {"iteration": 0, "wall_s": seconds[0], "env_steps": 8 * 4}
    assert seed["10"] is None and seed["final"] == heights[-1]
    assert out.with_suffix(".png").stat().st_size > 1000
    evaluated = subprocess.run([sys.executable, str(ROOT / "scripts" / "evaluate.py"), "--task=cubebot", "--device",
                                "cpu", "--log_root", str(logs), "--load_run", seed["run"], "--checkpoint", "2",
                                "--episodes", "8", *SMALL],
                               check=True, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    row = next(line for line in evaluated.stdout.splitlines() if line.startswith("corner_height/second_half_mean"))
    assert abs(float(row.split()[1]) - heights[-1]) < 1e-4


def test_the_first_point_reaching_a_threshold_counts_not_a_later_one():
    points = [(0, 5.0, 0.10), (25, 9.0, 0.52), (50, 13.0, 0.47), (75, 17.0, 0.55)]  # (iteration, s, value)
    out = first_reaching(points, [0.5, 0.54, 0.6], iteration_steps=100)
    assert out["0.5"] == {"iteration": 25, "wall_s": 9.0, "env_steps": 26 * 100}  # not the dip's neighbour
    assert out["0.54"]["iteration"] == 75 and out["0.6"] is None
