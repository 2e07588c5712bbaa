"""End-to-end: the scripts as a user runs them (train, play, export, errors, a user's own robot file), and the
CubeBot study of benchmarks/."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
import torch

from legged_lab.algorithms.rsl_rl_compat import RENAMED_TAGS, TAGS

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"
BENCHMARKS = ROOT / "benchmarks"


def run_script(name: str, *args: str, check: bool = True, folder: Path = SCRIPTS) -> subprocess.CompletedProcess:
    result = subprocess.run([sys.executable, str(folder / name), *args], capture_output=True, text=True,
                            cwd=ROOT, timeout=600)
    if check and result.returncode != 0:
        raise AssertionError(f"{name} {' '.join(args)} failed ({result.returncode}):\n{result.stderr[-3000:]}")
    return result


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory) -> Path:
    """A 2-iteration anymal_flat training with 4 envs on the CPU."""
    log_root = tmp_path_factory.mktemp("logs")
    out = run_script("train.py", "--task=anymal_flat", "--num_envs=4", "--max_iterations=2", "--device=cpu",
                     f"--log_root={log_root}", "--headless", "--seed=3")
    assert "training on the CPU" in out.stdout
    runs = list((log_root / "flat_anymal_c").iterdir())
    assert len(runs) == 1
    return runs[0]


def test_training_writes_checkpoints_and_configs(trained_run):
    assert (trained_run / "model_0.pt").is_file() and (trained_run / "model_1.pt").is_file()
    assert (trained_run / "env_cfg.json").is_file() and (trained_run / "train_cfg.json").is_file()
    assert list(trained_run.glob("events.out.tfevents.*"))
    saved = (trained_run / "train_cfg.json").read_text()
    assert '"task": "anymal_flat"' in saved and '"seed": 3' in saved and '"device": "cpu"' in saved


def test_play_on_the_cpu_keeps_at_most_25_video_frames_a_second_and_every_step_on_a_gpu():
    from types import SimpleNamespace

    from scripts.play import CPU_VIDEO_FPS, video_stride

    assert CPU_VIDEO_FPS == 25
    assert video_stride(SimpleNamespace(dt=0.02), "cpu") == 2 and video_stride(SimpleNamespace(dt=0.005), "cpu") == 8
    assert video_stride(SimpleNamespace(dt=0.05), "cpu") == 1 and video_stride(SimpleNamespace(dt=0.02), "cuda") == 1


def test_play_loads_exports_records_and_torchscript_matches_actor(trained_run):
    log_root = trained_run.parents[1]
    out = run_script("play.py", "--task=anymal_flat", f"--log_root={log_root}", "--device=cpu", "--steps=15",
                     "--num_envs=2", "--headless")
    assert "playing 2 worlds and recording: 15/15 steps" in out.stdout
    jit_path = trained_run / "exported" / "policy.pt"
    assert jit_path.is_file()
    assert {p.name for p in (trained_run / "exported").iterdir()} == {"policy.pt", "policy.onnx", "policy.json",
                                                                     "robot.xml"}  # the bundle, no .onnx.data
    assert (trained_run / "plots" / "play_1.png").stat().st_size > 10_000
    video = trained_run / "videos" / "play_1.mp4"
    assert video.stat().st_size > 1_000 and video.read_bytes()[4:8] == b"ftyp"  # an mp4 container
    assert (trained_run / "videos" / "play_1_sheet.png").stat().st_size > 50_000  # the contact sheet of frames

    # The exported TorchScript policy reproduces the actor's deterministic actions.
    from legged_lab.runs.trained import load_trained
    from legged_lab.task_registry import TaskOptions

    trained = load_trained("anymal_flat", TaskOptions(log_root=log_root, device="cpu", num_envs=3, seed=0))
    env = trained.env
    obs = env.get_observations()
    for _ in range(3):
        with torch.inference_mode():
            actions = trained.policy(obs)
        jit = torch.jit.load(str(jit_path))
        torch.testing.assert_close(jit(obs["policy"].clone()), actions, atol=1e-5, rtol=1e-5)
        obs, _, _, _ = env.step(actions)


def _one_error_line(result) -> str:
    assert result.returncode == 2, result.stderr
    lines = [line for line in result.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    return lines[0]


def test_unknown_task_is_one_line_with_the_list(tmp_path):
    line = _one_error_line(run_script("train.py", "--task=anymal_flt", "--device=cpu", f"--log_root={tmp_path}",
                                      check=False))
    assert "unknown task 'anymal_flt'" in line and "anymal_flat" in line and "cubebot" in line
    assert not any(tmp_path.iterdir())  # nothing written


def test_mistyped_config_key_names_the_nearest(tmp_path):
    line = _one_error_line(run_script("train.py", "--task=anymal_flat", "--device=cpu", f"--log_root={tmp_path}",
                                      "--set", "rewards.scales.torqes=-1e-4", check=False))
    assert "rewards.scales.torqes" in line and "rewards.scales.torques" in line
    line = _one_error_line(run_script("train.py", "--task=anymal_flat", "--device=cpu", f"--log_root={tmp_path}",
                                      "--set", "env.num_envs=many", check=False))
    assert "env.num_envs" in line and "int" in line
    assert not any(tmp_path.iterdir())


def test_captured_update_with_rsl_rl_ppo_is_one_line(tmp_path):
    line = _one_error_line(run_script("train.py", "--task=cubebot", "--device=cpu", "--num_envs=4", "--headless",
                                      f"--log_root={tmp_path}", "--set", "algorithm.class_name=PPO",
                                      "--set", "algorithm.capture_update=True", check=False))
    assert "algorithm.capture_update=True needs algorithm.class_name" in line and "SyncFreePPO" in line
    assert "capture_update=False" in line  # the fix
    assert not any(tmp_path.iterdir())


def test_missing_run_and_incompatible_checkpoint(trained_run, tmp_path):
    line = _one_error_line(run_script("play.py", "--task=anymal_flat", "--device=cpu", "--headless",
                                      f"--log_root={tmp_path}", check=False))
    assert "no runs in" in line and "train first" in line
    log_root = trained_run.parents[1]
    before = sorted(p.name for p in trained_run.rglob("*"))
    line = _one_error_line(run_script("play.py", "--task=anymal_flat", "--device=cpu", "--headless",
                                      f"--log_root={log_root}", "--set", "actor.hidden_dims=[64, 64]", "--num_envs=2",
                                      check=False))
    assert "does not fit" in line and "model_1.pt" in line
    line = _one_error_line(run_script("play.py", "--task=cubebot", "--device=cpu", "--headless",
                                      f"--log_root={log_root}", "--experiment_name=flat_anymal_c", check=False))
    assert "trained for task 'anymal_flat'" in line
    assert sorted(p.name for p in trained_run.rglob("*")) == before  # nothing overwritten or added


BUGGY_TERM = """
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.task_registry import register
from legged_lab.configs.anymal_c import AnymalCFlatCfg, AnymalCFlatCfgPPO


class BuggyRobot(LeggedRobot):
    def _reward_tracking_lin_vel(self):
        return {}["no such buffer"]


register("buggy_anymal", BuggyRobot, AnymalCFlatCfg, AnymalCFlatCfgPPO)
"""


def test_a_bug_in_a_term_shows_its_traceback_and_a_bad_set_stays_one_line(tmp_path):
    config_file = tmp_path / "buggy.py"
    config_file.write_text(BUGGY_TERM)
    common = (f"--config_file={config_file}", "--task=buggy_anymal", "--num_envs=2", "--device=cpu",
              "--max_iterations=1", f"--log_root={tmp_path / 'logs'}", "--headless")
    result = run_script("train.py", *common, check=False)
    assert result.returncode == 1, result.stderr
    assert "Traceback" in result.stderr and "_reward_tracking_lin_vel" in result.stderr
    assert "KeyError: 'no such buffer'" in result.stderr
    line = _one_error_line(run_script("train.py", *common, "--set", "rewards.scales.torqes=-1e-4", check=False))
    assert "did you mean rewards.scales.torques" in line


def test_missing_robot_file_is_one_line(tmp_path):
    line = _one_error_line(run_script("train.py", "--task=anymal_flat", "--device=cpu", f"--log_root={tmp_path}",
                                      "--headless", "--set", "asset.file=/nonexistent/robot.urdf", check=False))
    assert "robot file not found" in line and "/nonexistent/robot.urdf" in line


def test_readme_example_registers_and_trains(tmp_path):
    readme = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- example: my_robot.py -->\s*```python\n(.*?)```", readme, re.S)
    assert match, "README lost its my_robot.py example"
    config_file = tmp_path / "my_robot.py"
    config_file.write_text(match.group(1))
    run_script("train.py", f"--config_file={config_file}", "--task=my_robot", "--num_envs=2",
               "--max_iterations=1", "--device=cpu", f"--log_root={tmp_path / 'logs'}", "--headless")
    run = next((tmp_path / "logs" / "my_robot").iterdir())
    assert (run / "model_0.pt").is_file()
    assert '"lin_vel_x": [\n        0.0,\n        1.5\n      ]' in (run / "env_cfg.json").read_text()


def test_readme_python_example_trains_with_its_options(tmp_path):
    readme = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- example: python_api -->\s*```python\n(.*?)```", readme, re.S)
    assert match, "README lost its Python example"
    code = match.group(1) + "print(env_cfg.env.num_envs, env_cfg.rewards.scales.torques, log_dir.resolve())\n"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    num_envs, torques, log_dir = result.stdout.strip().splitlines()[-1].split()
    assert (int(num_envs), float(torques)) == (8, -1e-4)
    assert Path(log_dir).parent == tmp_path / "logs" / "flat_anymal_c"
    assert (Path(log_dir) / "model_1.pt").is_file()  # the second and last iteration


@pytest.mark.parametrize("task", ["anymal_flat", "cubebot"])
def test_exported_mjcf_opens_in_mujoco_with_the_same_model(task, tmp_path):
    import mujoco

    from legged_lab import task_registry
    from legged_lab.robots.model import build_robot
    from legged_lab.scene import build_scene

    path = tmp_path / f"{task}.xml"
    run_script("export_mjcf.py", f"--task={task}", f"--output={path}")
    loaded = mujoco.MjModel.from_xml_path(str(path))
    cfg, _ = task_registry.get_cfgs(task)
    built = build_scene(build_robot(cfg.asset), cfg.sim, cfg.terrain).model
    assert (loaded.nbody, loaded.njnt, loaded.nu, loaded.ngeom) == (built.nbody, built.njnt, built.nu, built.ngeom)
    assert abs(loaded.body_mass.sum() - built.body_mass.sum()) < 1e-4  # MJCF prints 6 significant digits
    assert loaded.opt.timestep == pytest.approx(built.opt.timestep, rel=1e-5)
    assert loaded.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE


def test_resume_continues_from_a_named_checkpoint_into_a_new_run(trained_run):
    log_root = trained_run.parents[1]
    before = sorted(p.name for p in trained_run.iterdir())
    out = run_script("train.py", "--task=anymal_flat", "--num_envs=4", "--max_iterations=1", "--device=cpu",
                     f"--log_root={log_root}", "--headless", "--resume", f"--load_run={trained_run.name}",
                     "--checkpoint=1", "--run_name=resumed")
    assert f"resumed from {trained_run / 'model_1.pt'}: iteration 2 is next" in out.stdout
    resumed = [p for p in (log_root / "flat_anymal_c").iterdir() if p.name.endswith("_resumed")]
    assert len(resumed) == 1
    # The iteration count goes on after the checkpoint's ("iter" 1), not from 0.
    assert sorted(p.name for p in resumed[0].glob("model_*.pt")) == ["model_2.pt"]
    assert torch.load(resumed[0] / "model_2.pt", weights_only=False)["iter"] == 2
    assert sorted(p.name for p in trained_run.iterdir()) == before  # the loaded run is untouched


def test_evaluate_writes_its_table_and_judges_cubebot_without_corner_starts(tmp_path):
    """evaluate.py on a (1-iteration) cubebot run writes CSV and JSON; corner starts, a training aid of the
    task's config, are off in the env it evaluates (and plays) in."""
    import json

    from legged_lab import task_registry
    from legged_lab.runs.trained import load_trained
    from legged_lab.task_registry import TaskOptions
    from legged_lab.utils.math import quat_rotate

    assert task_registry.get_cfgs("cubebot")[0].init_state.corner_start_fraction == 0.25  # what training uses
    run_script("train.py", "--task=cubebot", "--num_envs=8", "--max_iterations=1", "--device=cpu",
               f"--log_root={tmp_path}", "--headless")
    out = run_script("evaluate.py", "--task=cubebot", "--episodes=8", "--num_envs=8", "--device=cpu",
                     f"--log_root={tmp_path}")
    run = next((tmp_path / "cubebot").iterdir())
    saved = json.loads((run / "evaluation_0.json").read_text())
    assert saved["episodes"] == 8 and "corner_height/second_half_mean" in out.stdout
    assert saved["reward_total"] in out.stdout and "reward/total = reward/sum_of_terms" in saved["reward_total"]
    assert "evaluating (1 x 8 episodes): 50/500 steps" in out.stdout  # progress, every tenth of the steps
    assert "evaluating (1 x 8 episodes): 500/500 steps" in out.stdout
    assert {row["quantity"] for row in saved["results"]} >= {"corner_height/second_half_mean", "standing_on_corner"}
    assert (run / "evaluation_0.csv").read_text().startswith("quantity,mean,std,episodes")

    options = TaskOptions(log_root=tmp_path, device="cpu", num_envs=64, seed=0)
    env = load_trained("cubebot", options).env
    assert env.cfg.init_state.corner_start_fraction == 0.0
    up = env.corner_offsets[0] / env.corner_offsets[0].norm()
    # Corner 0 within 0.3 rad of straight up: ~16 of 64 worlds with corner starts (tilt N(0, 0.1) rad), ~1.4
    # with uniformly random orientations (probability 0.022 each).
    near_up = int((quat_rotate(env.root_quat, up.expand(64, 3))[:, 2] > 0.955).sum())
    assert near_up < 6, near_up
    asked = options.replace(overrides=["init_state.corner_start_fraction=1.0"], num_envs=4)  # on the command line
    assert load_trained("cubebot", asked).env.cfg.init_state.corner_start_fraction == 1.0  # kept
    options = options.replace(num_envs=4)  # analyses in the training configuration keep the aids
    assert load_trained("cubebot", options, keep_training_aids=True).env.cfg.init_state.corner_start_fraction == 0.25


def test_evaluation_reports_the_clipped_total_and_the_sum_of_terms_and_says_which_is_which():
    """With rewards.only_positive_rewards (anymal's default) reward/total sums each step's reward clipped at zero,
    the reward PPO learned from; reward/sum_of_terms is the sum of the per-term sums. Flailing joints make the
    penalties win, so the two differ; without the clip they are equal. The rule says so in words."""
    from legged_lab import task_registry
    from legged_lab.runs.evaluation import episode_quantities, evaluate_policy, reward_total_rule
    from legged_lab.task_registry import TaskOptions

    results = {}
    for clip in (True, False):
        options = TaskOptions(device="cpu", num_envs=4, seed=1, overrides=(
            "env.episode_length_s=0.3", f"rewards.only_positive_rewards={clip}"))
        env, _ = task_registry.make_env("anymal_flat", options)
        generator = torch.Generator().manual_seed(0)
        per_episode = evaluate_policy(env, lambda obs, g=generator: torch.randn(4, 12, generator=g) * 3.0, 4)
        assert list(per_episode)[:2] == ["reward/total", "reward/sum_of_terms"] == episode_quantities(env)[:2]
        terms = sum(v for k, v in per_episode.items() if k.startswith("reward/") and k not in
                    ("reward/total", "reward/sum_of_terms"))
        torch.testing.assert_close(per_episode["reward/sum_of_terms"], terms)
        results[clip] = (per_episode, reward_total_rule(env))
    clipped, rule = results[True]
    assert (clipped["reward/total"] >= 0).all() and (clipped["reward/sum_of_terms"] < 0).all()
    assert "max(0, the sum of its terms)" in rule and "only_positive_rewards" in rule
    unclipped, rule = results[False]
    torch.testing.assert_close(unclipped["reward/total"], unclipped["reward/sum_of_terms"])
    assert "reward/total = reward/sum_of_terms" in rule


def test_cubebot_study_trains_the_four_presets_and_writes_one_table(tmp_path):
    """The README's study command, shrunk: four 1-iteration trainings side by side, four evaluations, one
    table (multiplier, accumulated penalty, corner height) as Markdown and CSV, progress while training."""
    import csv

    out = run_script("cubebot_study.py", "--parallel", "--max_iterations=1", "--num_envs=4", "--episodes=4",
                     "--device=cpu", f"--log_root={tmp_path / 'logs'}", f"--output={tmp_path / 'study'}",
                     folder=BENCHMARKS)
    assert re.search(r"training: m=0 \S+, m=0.1 \S+, m=0.5 \S+, m=1 0/1", out.stdout), out.stdout
    rows = list(csv.DictReader((tmp_path / "study.csv").open()))
    assert [float(r["multiplier"]) for r in rows] == [0.0, 0.1, 0.5, 1.0]
    for r in rows:  # untrained policies spin their wheels and lie on a face or an edge
        assert float(r["average_accumulated_penalty"]) > 0.0
        assert 0.0 < float(r["corner_height_second_half"]) < 0.6
    table = (tmp_path / "study.md").read_text().splitlines()
    assert table[0].startswith("| penalty multiplier | average accumulated penalty") and len(table) == 6
    assert all((tmp_path / "study_logs" / f"penalty_{m}.log").is_file() for m in ("0", "0.1", "0.5", "1"))
    assert all(len(list((tmp_path / "logs" / f"cubebot_penalty_{m}").iterdir())) == 1 for m in ("0", "0.1", "0.5", "1"))


def test_benchmark_prints_one_table_and_writes_json_and_plot(tmp_path):
    """scripts/benchmark.py on the CPU, tiny: every stage for two world counts, one table, a JSON record
    (card, versions, date, command) and the steps/s-vs-worlds plot; --set is recorded with the results."""
    import json

    out = run_script("benchmark.py", "--task", "cubebot", "--num_envs", "4", "8", "--steps", "5", "--iterations",
                     "1", "--device", "cpu", "--set", "sim.iterations=4", "--set", "sim.ls_iterations=8", "--profile",
                     "--out", str(tmp_path))
    table = [line for line in out.stdout.splitlines() if line.startswith(("task ", "cubebot "))]
    assert len(table) == 3 and table[0].split()[:4] == ["task", "envs", "physics/s", "ceiling/s"], out.stdout
    (record,) = tmp_path.glob("*.json")
    assert list(tmp_path.glob("*.png"))
    saved = json.loads(record.read_text())
    assert saved["card"] == "cpu" and saved["versions"]["mujoco-warp"] == metadata.version("mujoco-warp")
    assert saved["date"] and "benchmark.py" in saved["command"]
    assert [r["num_envs"] for r in saved["results"]] == [4, 8]
    for r in saved["results"]:
        assert r["overrides"] == ["sim.iterations=4", "sim.ls_iterations=8"]  # --set repeats as everywhere
        for key in ("physics_steps_per_s", "env_steps_per_s", "rollout_steps_per_s", "train_steps_per_s"):
            assert r[key] > 0.0, key
        assert r["ceiling_env_steps_per_s"] == pytest.approx(r["physics_steps_per_s"] / r["decimation"])
        assert r["env_to_ceiling"] == pytest.approx(r["env_steps_per_s"] / r["ceiling_env_steps_per_s"])
        assert r["unstable_world_steps"] == 0 and r["overflowed_worlds"] == 0
        assert r["update_profiled_wall_ms"] > 0.0  # --profile timed one PPO update on its own
        assert r["profiled_wall_ms"] > 0.0 and r["torch_kernels"] >= 0
    # The profiles run after every timed run, so the profiler cannot slow a timing.
    lines = out.stdout.splitlines()
    timed = [i for i, line in enumerate(lines) if line.startswith("result ")]
    profiled = [i for i, line in enumerate(lines) if line.startswith("profiling ")]
    assert len(timed) == len(profiled) == 2 and max(timed) < min(profiled), out.stdout


def test_cubebot_study_mistyped_key_is_one_line_before_any_training(tmp_path):
    result = run_script("cubebot_study.py", "--set", "rewards.scales.corner_heigt=1", "--device", "cpu",
                        "--log_root", str(tmp_path / "logs"), "--output", str(tmp_path / "study"), check=False,
                        folder=BENCHMARKS)
    assert result.returncode == 2 and "did you mean rewards.scales.corner_height" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not list(tmp_path.iterdir())


def test_benchmark_times_the_physics_from_states_the_env_steps_went_through_and_leaves_the_last():
    """The ceiling's physics runs from states the timed env steps went through (standing, walking and falling
    robots), sampled evenly over them: the calls start from those states in turn, each simulates the same
    control step from the same state, and the env is left in the last state the env steps reached."""
    from legged_lab import task_registry
    from legged_lab.task_registry import TaskOptions
    from scripts.benchmark import env_physics, timed_sampling_states

    env, _ = task_registry.make_env("anymal_flat", TaskOptions(device="cpu", num_envs=4, seed=1))
    env.reset()
    stepped = []

    def env_step():
        env.step(torch.rand(env.num_envs, env.num_actions) * 2 - 1)
        stepped.append(env.sim.state_snapshot())

    seconds, states = timed_sampling_states(env_step, 6, env.device, env.sim.state_snapshot, 3)
    assert seconds > 0.0 and len(stepped) == 6 and len(states) == 3
    sampled = [stepped[1], stepped[3], stepped[5]]  # after every second step
    starts, ends, simulate = [], [], env.simulate

    def recorded_simulate():
        starts.append(env.sim.state_snapshot())
        simulate()
        ends.append(env.sim.state_snapshot())

    env.simulate = recorded_simulate
    assert env_physics(env, 3, states) > 0.0
    assert len(starts) == 2 + 3  # warm-up, capture (eager on the CPU), then the timed calls
    order = [0, 1, 0, 1, 2]  # the timed calls start from the first state again
    assert not torch.equal(sampled[0]["qpos"], sampled[2]["qpos"])  # states the test can tell apart
    left = env.sim.state_snapshot()
    assert {"qpos", "qvel", "qacc_warmstart", "time"} <= left.keys()
    for name in left:
        assert all(torch.equal(start[name], sampled[k][name]) for start, k in zip(starts, order, strict=True)), name
        assert torch.equal(ends[0][name], ends[2][name]) and torch.equal(ends[1][name], ends[3][name]), name
        assert torch.equal(left[name], sampled[2][name]), name  # left where the env steps ended
    assert torch.allclose(ends[4]["time"], sampled[2]["time"] + env.dt)  # one control step: decimation physics steps


def test_benchmark_all_runs_every_registered_task_and_keeps_the_runs_done_when_cut_off(tmp_path, monkeypatch):
    """--task all benchmarks every registered task; the JSON is rewritten after every run, so a benchmark
    that fails (or is killed) on a later task keeps the earlier ones."""
    import json

    import scripts.benchmark as benchmark
    from legged_lab import task_registry

    done, cut_after = [], [2]

    def fake_run(task, num_envs, *args, **kwargs):
        if len(done) in cut_after:
            raise RuntimeError("cut off")
        done.append(task)
        return {"task": task, "num_envs": num_envs, "physics_steps_per_s": 4.0, "ceiling_env_steps_per_s": 1.0}

    monkeypatch.setattr(benchmark, "benchmark_one", fake_run)
    args = benchmark.build_parser().parse_args(["--task", "all", "--num_envs", "4", "--device", "cpu",
                                                "--out", str(tmp_path)])
    with pytest.raises(RuntimeError, match="cut off"):
        benchmark.run(args)
    (record,) = tmp_path.glob("*.json")
    saved = json.loads(record.read_text())
    assert done == task_registry.task_names()[:2]
    assert [r["task"] for r in saved["results"]] == done and "--task all" in saved["command"]

    done.clear()
    cut_after.clear()
    benchmark.run(args)
    assert done == task_registry.task_names() and len(done) >= 11


def test_benchmark_bad_input_is_one_line_and_writes_nothing(tmp_path):
    for args, message in ((["--task", "cubebot", "--set", "sim.integrator=rk4"], "unknown sim.integrator 'rk4'"),
                          (["--task", "cubebot", "--set", "rewards.scales.corner_heigt=1"], "did you mean"),
                          (["--task", "cubebot", "cubbot"], "unknown task 'cubbot'")):  # before cubebot's run
        result = run_script("benchmark.py", *args, "--num_envs", "4", "--steps", "2", "--device", "cpu",
                            "--out", str(tmp_path), check=False)
        assert result.returncode == 2 and message in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert not list(tmp_path.iterdir())


def test_plot_training_plots_and_summarizes_a_run_and_names_a_mistyped_tag(trained_run, tmp_path):
    png = tmp_path / "curves.png"
    out = run_script("plot_training.py", f"run={trained_run}", "-o", str(png), "--tags", TAGS["mean_reward"],
                     "Episode_Reward/tracking_lin_vel")
    assert png.stat().st_size > 10_000 and "[run]" in out.stdout and "iterations: 2" in out.stdout
    assert f"note: no run logs '{TAGS['mean_reward']}' (yet)" in out.stdout  # no episode has ended in 2 iterations
    assert "Episode_Reward/tracking_lin_vel (last)" in out.stdout
    result = run_script("plot_training.py", str(trained_run), "-o", str(tmp_path / "x.png"), "--tags",
                        "Episode_Reward/tracking_lin_vell", check=False)
    assert result.returncode == 2 and not (tmp_path / "x.png").exists()
    assert result.stderr.strip() == ("error: no run logs the tag 'Episode_Reward/tracking_lin_vell'; "
                                     "did you mean Episode_Reward/tracking_lin_vel?")
    # The other rsl-rl version's name of a series (docs/ quote 5.5's) plots this version's run.
    other_fps = next(pair for pair in RENAMED_TAGS if TAGS["fps"] in pair)
    other_fps = other_fps[other_fps[0] == TAGS["fps"]]
    out = run_script("plot_training.py", str(trained_run), "-o", str(tmp_path / "y.png"), "--tags", other_fps)
    assert f"{other_fps} (last)" in out.stdout and "note:" not in out.stdout


def test_results_record_the_commit_and_whether_tracked_files_differ_from_it(tmp_path):
    """Result files name the commit they were measured at, marked -dirty when a tracked file was changed, and
    "unknown" outside a git checkout (an installed wheel)."""
    import subprocess

    from legged_lab.utils.hardware import source_commit

    repo = tmp_path / "repo"
    (repo / "pkg").mkdir(parents=True)
    (repo / "pkg" / "code.py").write_text("x = 1\n")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(repo)]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "c"], check=True)
    head = subprocess.run([*git, "rev-parse", "--short=7", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()
    assert source_commit(repo / "pkg") == head
    (repo / "untracked.txt").write_text("results\n")  # results written beside the code change nothing
    assert source_commit(repo / "pkg") == head
    (repo / "pkg" / "code.py").write_text("x = 2\n")
    assert source_commit(repo / "pkg") == f"{head}-dirty"
    outside = tmp_path / "outside"
    outside.mkdir()
    assert source_commit(outside) == "unknown"
