"""Run folders and checkpoints at their edges: interrupts, atomic saves, corrupt checkpoints, resume, bad
iteration counts, duplicate task names, the newest run, and a user's task found from its run."""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import torch

from legged_lab import task_registry
from legged_lab.algorithms.rsl_rl_compat import TAGS
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.runs.folders import checkpoint_iteration, checkpoint_name, checkpoints, get_load_path
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskError, TaskOptions
from legged_lab.utils.plots import read_scalars

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"
FAST = ("--device=cpu", "--num_envs=2", "--headless", "--set", "runner.num_steps_per_env=4",
        "--set", "algorithm.num_learning_epochs=1", "--set", "algorithm.num_mini_batches=1")


def script_env() -> dict:
    return {**os.environ, "PYTHONUNBUFFERED": "1",
            "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}


def run_script(name: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPTS / name), *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=600, env=script_env())


def one_error_line(result: subprocess.CompletedProcess) -> str:
    assert result.returncode == 2, result.stderr[-3000:]
    lines = [line for line in result.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr[-3000:]
    return lines[0]


def runs_in(experiment: Path) -> list[Path]:
    return sorted(p for p in experiment.iterdir() if p.is_dir()) if experiment.is_dir() else []


@pytest.fixture(scope="module")
def walk_run(tmp_path_factory) -> Path:
    """A 2-iteration anymal_flat training named 'walk' (checkpoints 0 and 1)."""
    log_root = tmp_path_factory.mktemp("logs")
    result = run_script("train.py", "--task=anymal_flat", *FAST, "--max_iterations=2", "--run_name=walk",
                        "--set", "runner.save_interval=1", f"--log_root={log_root}")
    assert result.returncode == 0, result.stderr[-3000:]
    (run,) = runs_in(log_root / "flat_anymal_c")
    return run


def copy_run(run: Path, log_root: Path) -> Path:
    copied = log_root / run.parent.name / run.name
    shutil.copytree(run, copied)
    return copied


# ------------------------------------------------------------------------------------------------
# interrupts
def _default_stop_signals() -> None:
    # A job started in the background inherits SIGINT ignored, and train.py rightly keeps it so; the
    # trainings here must receive it whoever started the suite.
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_DFL)


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_saves_the_current_iteration_and_exits_without_a_traceback(tmp_path, signum, code):
    process = subprocess.Popen(
        [sys.executable, str(SCRIPTS / "train.py"), "--task=anymal_flat", *FAST, "--max_iterations=1000",
         f"--log_root={tmp_path}"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        env=script_env(), preexec_fn=_default_stop_signals)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stdout], daemon=True).start()
    stdout = []
    try:
        deadline = time.monotonic() + 300
        while not any("Learning iteration 1/" in line for line in stdout):  # iteration 1 has been logged
            assert time.monotonic() < deadline, "".join(stdout)[-3000:]
            try:
                stdout.append(lines.get(timeout=5))
            except queue.Empty:
                assert process.poll() is None, process.stderr.read()[-3000:]
        process.send_signal(signum)
        returncode = process.wait(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=30)
    stderr = process.stderr.read()
    time.sleep(0.5)  # the reader thread drains the pipe
    while not lines.empty():
        stdout.append(lines.get())
    output = "".join(stdout) + stderr
    assert returncode == code, stderr[-3000:]
    assert "Traceback" not in stderr, stderr[-3000:]
    saved = [line for line in output.splitlines() if "model_" in line]
    assert len(saved) == 1, output[-3000:]
    (run,) = runs_in(tmp_path / "flat_anymal_c")
    # model_0.pt (save_interval 50) and the iteration the signal came in
    checkpoint = checkpoints(run)[-1]
    assert str(checkpoint) in saved[0]
    state = torch.load(checkpoint, weights_only=False)
    assert state["iter"] >= 1 and "actor_state_dict" in state and "optimizer_state_dict" in state
    steps, _ = read_scalars(run)[TAGS["learning_rate"]]  # tensorboard was flushed up to that iteration
    assert steps.max() == state["iter"]


# ------------------------------------------------------------------------------------------------
# checkpoints
def test_checkpoint_names_round_trip_and_other_files_are_not_checkpoints(tmp_path):
    """The one name builder and parser every tool uses: the iteration comes back from the name, a run's
    checkpoints are ordered by it (10 after 9), and files that only look alike are not checkpoints."""
    assert checkpoint_name(250) == "model_250.pt" and checkpoint_iteration(tmp_path / "model_250.pt") == 250
    assert checkpoint_iteration(checkpoint_name(0)) == 0
    for name in ("model_best.pt", "model_12.pt.tmp", "policy.pt", "model_3_old.pt"):
        (tmp_path / name).write_bytes(b"")
        with pytest.raises(ValueError, match="not a checkpoint name"):
            checkpoint_iteration(tmp_path / name)
    for iteration in (10, 9, 100):
        (tmp_path / checkpoint_name(iteration)).write_bytes(b"")
    assert [checkpoint_iteration(p) for p in checkpoints(tmp_path)] == [9, 10, 100]


def cubebot_runner(num_envs: int = 2):
    env_cfg, train_cfg = task_registry.get_cfgs("cubebot")
    env_cfg.env.num_envs = num_envs
    env, _ = task_registry.make_env("cubebot", TaskOptions(device="cpu", seed=1), env_cfg=env_cfg)
    runner, _, _ = make_runner(env, "cubebot", train_cfg=train_cfg, write_logs=False)
    return runner


def test_an_interrupted_checkpoint_write_leaves_the_previous_checkpoint(tmp_path, monkeypatch):
    runner = cubebot_runner()
    path = tmp_path / "model_5.pt"
    runner.current_learning_iteration = 5
    runner.save(str(path))
    before = path.read_bytes()
    real_save = torch.save

    def save_half_then_fail(obj, f, *args, **kwargs):
        real_save(obj, f, *args, **kwargs)
        if hasattr(f, "truncate"):
            f.truncate(100)
        else:
            Path(f).write_bytes(Path(f).read_bytes()[:100])
        raise OSError("no space left on device")

    monkeypatch.setattr(torch, "save", save_half_then_fail)
    runner.current_learning_iteration = 6
    with pytest.raises(OSError, match="no space left"):
        runner.save(str(path))
    assert path.read_bytes() == before
    assert torch.load(path, weights_only=False)["iter"] == 5
    assert [p.name for p in tmp_path.iterdir()] == ["model_5.pt"]  # no partial or temporary file


def test_a_truncated_checkpoint_is_corrupt_for_play_and_resume(walk_run, tmp_path):
    run = copy_run(walk_run, tmp_path)
    checkpoint = run / "model_1.pt"
    data = checkpoint.read_bytes()
    checkpoint.write_bytes(data[: len(data) // 2])
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    line = one_error_line(run_script("play.py", "--task=anymal_flat", "--device=cpu", "--num_envs=2", "--steps=2",
                                     "--headless", "--no_video", f"--log_root={tmp_path}"))
    assert f"checkpoint {checkpoint} is corrupt or truncated" in line and "--checkpoint N" in line, line
    assert "does not fit" not in line
    line = one_error_line(run_script("train.py", "--task=anymal_flat", *FAST, "--max_iterations=1", "--resume",
                                     f"--log_root={tmp_path}"))
    assert f"checkpoint {checkpoint} is corrupt or truncated" in line, line
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # no new run folder


def test_a_broken_run_config_is_one_line_for_evaluation(walk_run, tmp_path):
    run = copy_run(walk_run, tmp_path)
    (run / "train_cfg.json").write_text('{"task": "anymal_flat",')  # cut off mid-write
    line = one_error_line(run_script("evaluate.py", "--task=anymal_flat", "--device=cpu", "--num_envs=2",
                                     "--episodes=2", f"--log_root={tmp_path}"))
    assert f"{run / 'train_cfg.json'} is not the config a run writes (JSONDecodeError" in line, line
    assert not list(run.glob("evaluation_*"))


def test_resume_keeps_the_run_name_records_the_parent_and_continues_counting(walk_run, tmp_path):
    run = copy_run(walk_run, tmp_path)
    result = run_script("train.py", "--task=anymal_flat", *FAST, "--max_iterations=2", "--resume",
                        "--set", "runner.save_interval=1", f"--log_root={tmp_path}")
    assert result.returncode == 0, result.stderr[-3000:]
    resumed = [p for p in runs_in(tmp_path / "flat_anymal_c") if p != run]
    assert len(resumed) == 1 and resumed[0].name.endswith("_walk"), resumed
    saved = json.loads((resumed[0] / "train_cfg.json").read_text())
    assert saved["resumed_from"] == str(run / "model_1.pt") and saved["runner"]["run_name"] == "walk"
    # iterations 2 and 3 follow the parent's 0 and 1
    assert sorted(p.name for p in resumed[0].glob("model_*.pt")) == ["model_2.pt", "model_3.pt"]
    parent = torch.load(run / "model_1.pt", weights_only=False)
    child = torch.load(resumed[0] / "model_2.pt", weights_only=False)
    assert child["iter"] == 2
    # the optimizer went on from the parent's state (Adam's step count keeps growing)
    steps = lambda state: max(float(s["step"]) for s in state["optimizer_state_dict"]["state"].values())  # noqa: E731
    assert steps(child) > steps(parent)


def test_the_terrain_curriculum_continues_on_resume(tmp_path):
    def rough_runner():
        env_cfg, train_cfg = task_registry.get_cfgs("anymal_rough")
        env_cfg.env.num_envs = 4
        env, _ = task_registry.make_env("anymal_rough", TaskOptions(device="cpu", seed=1),
                                   env_cfg=env_cfg)
        return make_runner(env, "anymal_rough", train_cfg=train_cfg, write_logs=False)[0]

    trained = rough_runner()
    trained.env.terrain_levels[:] = torch.tensor([9, 0, 7, 3])
    trained.env.env_origins[:] = trained.env.terrain_origins[trained.env.terrain_levels, trained.env.terrain_types]
    trained.save(str(tmp_path / "model_0.pt"))
    resumed = rough_runner()
    assert resumed.env.terrain_levels.tolist() != [9, 0, 7, 3]
    resumed.resume_from(tmp_path / "model_0.pt")
    assert resumed.env.terrain_levels.tolist() == [9, 0, 7, 3]
    origins = resumed.env.terrain_origins[resumed.env.terrain_levels, resumed.env.terrain_types]
    assert torch.equal(resumed.env.env_origins, origins)
    # the robots stand on their restored tiles
    assert torch.all((resumed.env.root_pos[:, :2] - origins[:, :2]).norm(dim=1) < 2.0)


@pytest.mark.parametrize("flag", ["--max_iterations=0", "--max_iterations=-1", "runner.max_iterations=0"])
def test_no_iterations_is_one_line_and_writes_nothing(tmp_path, flag):
    args = ("--set", flag) if flag.startswith("runner.") else (flag,)
    line = one_error_line(run_script("train.py", "--task=anymal_flat", "--device=cpu", "--num_envs=2", *args,
                                     f"--log_root={tmp_path}"))
    assert "max_iterations" in line and "integer >= 1" in line, line
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("args, message", [
    (("--run_name=../../victim",), "runner.run_name='../../victim' is not a folder name"),
    (("--experiment_name=../victim",), "runner.experiment_name='../victim' is not a folder name"),
    (("--experiment_name=",), "runner.experiment_name='' is not a folder name"),
    (("--seed=-1",), "seed=-1 is not allowed: it must be an integer in [0, 2**32 - 1]"),
])
def test_a_run_cannot_be_written_outside_its_own_new_folder(tmp_path, args, message):
    """A run name or experiment with a path in it reached an existing run and overwrote its checkpoint."""
    victim = tmp_path / "logs" / "victim"
    victim.mkdir(parents=True)
    (victim / "model_0.pt").write_bytes(b"the victim's checkpoint")
    line = one_error_line(run_script("train.py", "--task=cubebot", "--headless", "--device=cpu", "--num_envs=2",
                                     "--max_iterations=1", f"--log_root={tmp_path / 'logs'}", *args))
    assert message in line, line
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == [
        "logs", "logs/victim", "logs/victim/model_0.pt"]
    assert (victim / "model_0.pt").read_bytes() == b"the victim's checkpoint"


def test_a_log_root_that_is_a_file_is_one_line(tmp_path):
    (tmp_path / "logs").write_text("not a folder")
    line = one_error_line(run_script("train.py", "--task=cubebot", "--headless", "--device=cpu", "--num_envs=2",
                                     "--max_iterations=1", f"--log_root={tmp_path / 'logs'}"))
    assert "is a file, not a folder: pass --log_root a folder" in line, line


# ------------------------------------------------------------------------------------------------
# registry
@pytest.fixture
def restore_registry():
    tasks, aliases = dict(task_registry._TASKS), dict(task_registry._ALIASES)
    yield
    task_registry._TASKS.clear()
    task_registry._TASKS.update(tasks)
    task_registry._ALIASES.clear()
    task_registry._ALIASES.update(aliases)


@pytest.mark.parametrize("source, where", [
    ("import math\n\nSTIFFNESS = math.pi * undefined_gain\n", "line 3: NameError: name 'undefined_gain'"),
    ("def gains():\n    return 1 / 0\n\n\nKP = gains()\n", "line 2: ZeroDivisionError"),
    ("class Cfg:\n    kp = (1, 2\n", "line 2: SyntaxError"),
])
def test_a_config_file_that_fails_names_its_line(restore_registry, tmp_path, source, where):
    path = tmp_path / "my_robot.py"
    path.write_text(source)
    with pytest.raises(TaskError) as info:
        task_registry.load_config_file(path)
    assert f"config file {path} failed to import, {where}" in str(info.value)


def test_registering_a_name_twice_needs_override(restore_registry):
    spec = task_registry.get_task("anymal_flat")
    with pytest.raises(TaskError, match=r"'anymal_flat' is already registered.*override=True"):
        task_registry.register("anymal_flat", LeggedRobot, spec.env_cfg, spec.train_cfg)
    assert task_registry.get_task("anymal_flat") is spec
    with pytest.raises(TaskError, match=r"'anymal_c_flat' is already registered.*override=True"):
        task_registry.register("my_flat", LeggedRobot, spec.env_cfg, spec.train_cfg, aliases=("anymal_c_flat",))
    env_cfg, train_cfg = task_registry.get_cfgs("anymal_flat")
    env_cfg.rewards.scales.torques = -1.0
    task_registry.register("anymal_flat", LeggedRobot, env_cfg, train_cfg, override=True)
    assert task_registry.get_cfgs("anymal_flat")[0].rewards.scales.torques == -1.0


CLASHING_FILE = """
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.task_registry import register

register("anymal_flat", LeggedRobot, LeggedRobotCfg, LeggedRobotCfgPPO)
"""


def test_a_user_file_registering_a_built_in_name_is_one_line(tmp_path):
    config_file = tmp_path / "mine.py"
    config_file.write_text(CLASHING_FILE)
    line = one_error_line(run_script("train.py", f"--config_file={config_file}", "--task=anymal_flat",
                                     "--device=cpu", "--max_iterations=1", f"--log_root={tmp_path / 'logs'}"))
    assert "'anymal_flat' is already registered" in line and "override=True" in line and str(config_file) in line
    assert not (tmp_path / "logs").exists()


# ------------------------------------------------------------------------------------------------
# finding runs
def test_the_newest_run_is_the_one_with_the_newest_checkpoint(tmp_path):
    older, newer = tmp_path / "b_older", tmp_path / "a_newer"  # their names sort the other way round
    for run, stamp in ((older, 1_000_000), (newer, 2_000_000)):
        run.mkdir()
        (run / "model_3.pt").write_bytes(b"")
        os.utime(run / "model_3.pt", (stamp, stamp))
    assert get_load_path(tmp_path) == newer / "model_3.pt"
    os.utime(older / "model_3.pt", (3_000_000, 3_000_000))
    assert get_load_path(tmp_path) == older / "model_3.pt"
    # A run named by its path is that run, even where the task's experiment folder does not exist.
    assert get_load_path(tmp_path / "no_experiment", str(newer)) == newer / "model_3.pt"


MY_ROBOT = """
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.task_registry import register
from legged_lab.configs.anymal_c import AnymalCFlatCfg, AnymalCFlatCfgPPO


class MyRobotCfgPPO(AnymalCFlatCfgPPO):
    class runner(AnymalCFlatCfgPPO.runner):
        experiment_name = "my_robot"


register("my_robot", LeggedRobot, AnymalCFlatCfg, MyRobotCfgPPO)
"""


def test_play_finds_the_config_file_a_run_was_trained_with(tmp_path):
    config_file = tmp_path / "my_robot.py"
    config_file.write_text(MY_ROBOT)
    log_root = tmp_path / "logs"
    result = run_script("train.py", f"--config_file={config_file}", "--task=my_robot", *FAST, "--max_iterations=1",
                        f"--log_root={log_root}")
    assert result.returncode == 0, result.stderr[-3000:]
    (run,) = runs_in(log_root / "my_robot")
    assert json.loads((run / "train_cfg.json").read_text())["config_file"] == str(config_file.resolve())
    play = ("play.py", "--task=my_robot", "--device=cpu", "--num_envs=2", "--steps=2", "--headless", "--no_video",
            f"--log_root={log_root}")
    result = run_script(*play)
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"loaded {run / 'model_0.pt'}" in result.stdout
    config_file.rename(tmp_path / "moved.py")
    line = one_error_line(run_script(*play))
    assert "unknown task 'my_robot'" in line and str(config_file) in line and "--config_file" in line, line


# ------------------------------------------------------------------------------------------------
# replaying a run whose training config differs
def test_a_replay_names_the_env_config_values_its_run_was_trained_with_and_does_not_have(walk_run, tmp_path,
                                                                                          capsys):
    """A run trained with --set sim.dt=0.01 (or with a config edited since) and replayed without it: one note
    names the value and the --set that replays it as trained. The world count, the replay's own --set, and a
    run replayed as trained give none."""
    from legged_lab.runs.trained import config_differences, note_config_differences

    cpu = TaskOptions(device="cpu")
    assert config_differences(walk_run, "anymal_flat", cpu) == {}  # replayed as trained (2 worlds against 64)
    run = copy_run(walk_run, tmp_path)
    saved = json.loads((run / "env_cfg.json").read_text())
    saved["sim"]["dt"], saved["control"]["decimation"] = 0.01, 2
    (run / "env_cfg.json").write_text(json.dumps(saved))
    assert config_differences(run, "anymal_flat", cpu) == {"control.decimation": (2, 4), "sim.dt": (0.01, 0.005)}
    assert config_differences(run, "anymal_flat", TaskOptions(device="cpu", overrides=("sim.dt=0.02",))) == {
        "control.decimation": (2, 4)}
    note_config_differences(run, "anymal_flat", cpu)
    (line,) = capsys.readouterr().out.splitlines()
    assert "was trained with control.decimation=2 (now 4), sim.dt=0.01 (now 0.005)" in line, line
    assert line.endswith("(add --set control.decimation=2 --set sim.dt=0.01 to replay it as trained)"), line
    options = TaskOptions(device="cpu", overrides=("control.decimation=2", "sim.dt=0.01"))
    assert config_differences(run, "anymal_flat", options) == {}  # the flags it suggests replay it as trained
    (run / "env_cfg.json").unlink()
    assert config_differences(run, "anymal_flat", cpu) == {}
