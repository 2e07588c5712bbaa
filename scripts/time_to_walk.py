"""Time to a walking policy: how long from typing the training command to a policy that does what its task asks.

    python scripts/time_to_walk.py --task=anymal_flat --seeds 1 2 3 4 5
    python scripts/time_to_walk.py --task=cubebot --seeds 1 2 3
    python scripts/time_to_walk.py --task=anymal_flat --seeds 1 --device cpu --max_iterations 5   # a dry run

Each seed runs ``scripts/train.py --task=<task> --headless --seed N`` in a fresh process, as a user would,
timed from just before that process starts. After it ends:
- a velocity-tracking task: the run's tensorboard events give, for every threshold (a fraction of the
  ``tracking_lin_vel`` term's scale; default 0.7 and 0.8), the first iteration whose
  ``Episode_Reward/tracking_lin_vel`` reaches it, its wall time from the start and the env steps until then;
- a task judged in evaluation (the ``evaluation_measure`` of its env class's report; CubeBot: the mean height of
  corner 0 over the second half of an episode, default threshold 0.5 m): train.py saves a checkpoint every
  --save_interval iterations, and each is evaluated in turn over --episodes episodes as scripts/evaluate.py does
  (training aids off); the first checkpoint whose mean reaches a threshold counts from when it was written. The
  evaluations run after the training and are not part of its time.
The set-up time is the one train.py prints (from the start of the env build to the first iteration), after its
imports and start-up (Python, torch, Warp, MuJoCo Warp; train.py prints both), with train.py's breakdowns of
the set-up (robot, simulator, first reset, runner) and, on CUDA, of the first iteration's one-off work (the
first eager runs, which load or compile Warp's kernels, and the CUDA-graph captures). The JSON (--out) holds every
seed's numbers, the card, the commit, the package versions and the commands; a PNG beside it plots every seed's measure
against the seconds since its command, with the thresholds.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

from legged_lab import task_registry
from legged_lab.runs.time_to_walk import evaluated_crossings, first_crossings, plot
from legged_lab.task_registry import TaskOptions, default_device
from legged_lab.utils.cli import ArgumentParser, fail, finite_float, non_negative_int, positive_int, run_or_exit
from legged_lab.utils.config import ConfigError
from legged_lab.utils.hardware import card_name, configure_torch_threads, package_versions, source_commit
from legged_lab.utils.startup import parse_phases
from legged_lab.utils.validation import check_device

TRAIN = Path(__file__).resolve().with_name("train.py")
SETUP_LINE = re.compile(r"logging to (?P<dir>.+?)\s+\(set-up took (?P<s>[0-9.]+) s"
                        r"(; (?P<imports>[0-9.]+) s of imports and start-up before it)?\)")
# train.py's breakdowns (legged_lab.utils.startup): of the set-up, and of the first iteration's one-off work
PHASE_LINES = {"setup_phases": re.compile(r"^set-up: (?P<phases>.*)$"),
               "first_iteration_one_offs": re.compile(r"^first iteration's one-off work: (?P<phases>.*?)( \(.*)?$")}


def task_measure(task: str, overrides: list[str]) -> tuple[str, str, float] | None:
    """Before the first training: the task exists and the overrides apply. None for a velocity-tracking task,
    else the env class's evaluation measure (quantity, unit, default threshold)."""
    env_cfg, _ = task_registry.get_cfgs(task, TaskOptions(overrides=tuple(overrides)))
    if getattr(env_cfg.rewards.scales, "tracking_lin_vel", 0):
        return None
    measure = task_registry.get_task(task).env_class.report_class.evaluation_measure
    if measure is None:
        raise ConfigError(f"task {task} has no tracking_lin_vel reward and its env class's report no "
                          "evaluation_measure: time_to_walk has nothing to judge it by")
    return measure


def run_seed(task: str, seed: int, extra: list[str], log_root: Path, judge) -> dict:
    command = [sys.executable, str(TRAIN), f"--task={task}", "--headless", "--seed", str(seed),
               "--run_name", f"time_to_walk_seed{seed}", "--log_root", str(log_root), *extra]
    start = time.time()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    run_dir, setup_s, imports_s, tail, phases = None, None, None, [], {}
    for line in process.stdout:
        tail = (tail + [line])[-20:]
        for key, pattern in PHASE_LINES.items():
            if (found := pattern.match(line.strip())) and key not in phases:
                phases[key] = parse_phases(found["phases"])
        match = SETUP_LINE.search(line)
        if match:
            run_dir, setup_s = Path(match["dir"]), float(match["s"])
            imports_s = float(match["imports"]) if match["imports"] else None
            print(f"  seed {seed}: set-up {setup_s:.1f} s, {time.time() - start:.1f} s after the start; training",
                  flush=True)
    code = process.wait()
    total = time.time() - start
    if code == 2:  # a mistake train.py named in one line: that line, as this script's own
        errors = [line.strip() for line in tail if line.startswith("error: ")]
        fail(f"seed {seed}: {errors[-1].removeprefix('error: ') if errors else 'train.py exited with 2'}")
    if code != 0 or run_dir is None:
        sys.stdout.write("".join(tail))
        raise SystemExit(f"error: seed {seed}: train.py exited with {code}")
    result = {"seed": seed, "command": " ".join(command), "started_at": start, "imports_s": imports_s,
              "setup_s": setup_s, "total_s": total, "run": str(run_dir), **phases}
    result.update(run_or_exit(lambda: judge(run_dir, start)))
    return result


def main(argv=None) -> None:
    p = ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("--task", default="anymal_flat")
    p.add_argument("--seeds", nargs="+", type=non_negative_int, default=[1, 2, 3, 4, 5])
    p.add_argument("--thresholds", nargs="+", type=finite_float, default=None,
                   help="fractions of the tracking term's scale (default 0.7 0.8), or values of the evaluation "
                        "measure (default: the task's, CubeBot 0.5 m)")
    p.add_argument("--device", default=None, help="passed to train.py")
    p.add_argument("--max_iterations", type=positive_int, default=None, help="passed to train.py (default: the task's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="passed to train.py")
    p.add_argument("--save_interval", type=positive_int, default=None,
                   help="task judged in evaluation: iterations between the checkpoints that are evaluated (25)")
    p.add_argument("--episodes", type=positive_int, default=None,
                   help="task judged in evaluation: episodes per evaluated checkpoint (1000)")
    p.add_argument("--log_root", type=Path, default=Path("logs"), help="where the runs go")
    p.add_argument("--out", type=Path, default=None,
                   help="JSON of the results (default: logs/benchmarks/time_to_walk_<task>.json)")
    args = p.parse_args(argv)
    measure = run_or_exit(lambda: task_measure(args.task, args.set))
    if args.device is not None:
        run_or_exit(lambda: check_device(args.device))
    configure_torch_threads(args.device or default_device())  # its evaluations; train.py sets its own
    extra = (["--device", args.device] if args.device else []) + (
        ["--max_iterations", str(args.max_iterations)] if args.max_iterations is not None else [])
    if measure is None:
        given = [flag for flag, value in (("--save_interval", args.save_interval), ("--episodes", args.episodes))
                 if value is not None]
        if given:
            fail(f"{' and '.join(given)}: {args.task} is judged by its tracking_lin_vel curve, not by evaluated "
                 "checkpoints; drop them")
        thresholds = args.thresholds or [0.7, 0.8]
        if not all(0 < t <= 1 for t in thresholds):
            fail(f"--thresholds {' '.join(format(t, 'g') for t in thresholds)}: a velocity-tracking task's thresholds "
                 "are fractions of the term's scale, in (0, 1]")
        ylabel = None

        def judge(run_dir, start):
            return first_crossings(run_dir, start, thresholds)
    else:
        quantity, unit, default = measure
        thresholds = args.thresholds or [default]
        ylabel = f"{quantity} ({unit}), evaluated"
        save_interval, episodes = args.save_interval or 25, args.episodes or 1000
        device = args.device or default_device()
        extra += ["--set", f"runner.save_interval={save_interval}"]  # before the user's --set, which wins

        def judge(run_dir, start):
            print(f"  evaluating the checkpoints over {episodes} episodes each", flush=True)
            return evaluated_crossings(args.task, run_dir, start, thresholds, quantity, episodes, device,
                                       tuple(args.set))
    for item in args.set:
        extra += ["--set", item]

    out = args.out or args.log_root / "benchmarks" / f"time_to_walk_{args.task}.json"
    device_name, commit = card_name(args.device or default_device()), source_commit()
    results = []
    for seed in args.seeds:
        print(f"seed {seed}: python scripts/train.py --task={args.task} --headless --seed {seed}", flush=True)
        results.append(run_seed(args.task, seed, extra, args.log_root, judge))
        out.parent.mkdir(parents=True, exist_ok=True)  # after each seed: a later seed's failure keeps them
        out.write_text(json.dumps({"task": args.task, "card": device_name, "commit": commit,
                                   "versions": package_versions(),
                                   "measure": "tracking_lin_vel" if measure is None else measure[0],
                                   "thresholds": thresholds, "seeds": results}, indent=2))

    header = f"{'seed':>4} {'imports s':>9} {'set-up s':>9} {'total s':>8} {'final':>6}" + "".join(
        f" {'to ' + format(t, 'g') + ' s':>9} {'steps':>11}" for t in thresholds)
    print(header)
    for r in results:
        imports = f"{r['imports_s']:>9.1f}" if r["imports_s"] is not None else f"{'-':>9}"
        final = r["final_fraction"] if measure is None else r["final"]
        row = f"{r['seed']:>4} {imports} {r['setup_s']:>9.1f} {r['total_s']:>8.1f} {final:>6.3f}"
        for t in thresholds:
            hit = r[f"{t:g}"]
            row += f" {hit['wall_s']:>9.1f} {hit['env_steps']:>11,}" if hit else f" {'never':>9} {'':>11}"
        print(row)
    plot(results, thresholds, f"{args.task} with its defaults, {device_name}", out.with_suffix(".png"), ylabel)
    print(f"wrote {out} and {out.with_suffix('.png')}")


if __name__ == "__main__":
    main()
