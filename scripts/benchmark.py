"""Throughput benchmark: physics ceiling, env step, policy rollout, training, memory.

    python scripts/benchmark.py --task anymal_flat cubebot --num_envs 1024 4096 16384
    python scripts/benchmark.py --task all --num_envs 4096          # every registered task

For each task and world count it measures
  1. physics: the env's own physics of one control step (decimation x [actuator + MuJoCo Warp step]) alone,
     graph-captured, timed from 8 states that (2)'s timed steps went through, evenly spread (robots standing,
     walking, falling and reset: every call restores the next one first, and the restores alone are timed and
     subtracted), in physics steps/s,
  2. env step with random actions (env steps/s) and its ratio to (1) / decimation (the physics ceiling),
  3. rollout with the policy in the loop (env steps/s),
  4. full PPO iterations, collection + learning (env steps/s),
  5. GPU memory per world (warp pool + torch allocations held by the env, divided by worlds).
It prints one table and writes JSON (card, versions, date, the command; rewritten after every run, so that a
benchmark cut off keeps the runs that finished) and a PNG of env steps/s against num_envs into --out
(default: logs/benchmarks/ under the working directory).

``--profile`` adds where an env step's time goes (CUDA kernel time of physics vs torch ops, against
the step's wall time: a wall time well above the kernel time means the host's launches are the
bottleneck), and the same split for one PPO update (``upd ms`` wall, ``upd krn ms`` torch kernels),
measured on fresh envs after all timed runs, so that the profiler cannot slow the timings.
``--set`` applies config overrides (e.g. ``sim.iterations=4``) and ``--stages physics``
reports only (1) (the env steps it starts from still run), for quick A/B runs of simulator settings.
"""

from __future__ import annotations

import argparse
import gc
import json
import time
from collections.abc import Callable
from datetime import datetime
from pathlib import Path

import torch
import warp as wp

from legged_lab import task_registry
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import ArgumentParser, positive_int, run_or_exit
from legged_lab.utils.cuda_graph import CapturedStage
from legged_lab.utils.hardware import card_name, configure_torch_threads, package_versions, source_commit
from legged_lab.utils.plots import pyplot
from legged_lab.utils.validation import check_device

DEFAULT_OUT = Path("logs") / "benchmarks"  # under the working directory, beside the training runs
STAGES = ("physics", "env", "rollout", "train")


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _timed(fn, steps: int, device) -> float:
    _sync(device)
    start = time.perf_counter()
    for _ in range(steps):
        fn()
    _sync(device)
    return time.perf_counter() - start


SAMPLED_STATES = 8  # states of the env stage the physics stage starts from, evenly spread over its timed steps
State = dict[str, torch.Tensor]  # a Simulator.state_snapshot()


def timed_sampling_states(fn, steps: int, device, snapshot: Callable[[], State], samples: int):
    """Time ``steps`` calls of fn in ``samples`` equal runs, taking a ``snapshot()`` after each run (untimed): the
    seconds, and the snapshots (the last one is the state the calls end in)."""
    samples = min(samples, steps)
    seconds, copies = 0.0, []
    for k in range(samples):
        seconds += _timed(fn, (k + 1) * steps // samples - k * steps // samples, device)
        copies.append(snapshot())
    return seconds, copies


def env_physics(env, steps: int, states: list[State]) -> float:
    """Physics steps/s of the env's physics alone (``env.simulate``: decimation x [actuator + MuJoCo Warp step]),
    as a CUDA graph on CUDA, from ``states`` of the simulator (``Simulator.state_snapshot`` copies), taken in turn:
    every call first restores the next one, so that the calls simulate control steps of the worlds as the env
    stage went through them (robots standing, walking, falling and reset; a robot left to itself would collapse,
    and lying bodies cost the solver and the heightfield collision more than walking ones do). The restores alone
    are timed and subtracted. The simulator is left in the last state; an actuator's own state (a network's
    history, a motor model's lag) goes on from the calls, which changes what it computes, not the work."""
    stacked = {name: torch.stack([state[name] for state in states]) for name in states[0]}  # [states, ...]
    turn = torch.zeros(1, dtype=torch.long, device=env.device)  # on the device: a graph replay advances it

    def restore():
        env.sim.restore_state({name: fields.index_select(0, turn)[0] for name, fields in stacked.items()})
        turn.add_(1).remainder_(len(states))

    def control_step():
        restore()
        env.simulate()

    physics = CapturedStage(control_step, "the env's physics", None, env.device, env.sim.wp_device, enabled=True)
    restoring = CapturedStage(restore, "the state restore", None, env.device, env.sim.wp_device, enabled=True)
    seconds = []
    for stage in (physics, restoring):
        stage()  # eager: compiles the kernels
        stage()  # captures, on CUDA
        turn.zero_()
        seconds.append(_timed(stage, steps, env.device))
    turn.fill_(len(states) - 1)
    restore()
    return env.num_envs * env.cfg.control.decimation * steps / max(seconds[0] - seconds[1], 1e-9)


def kernel_time_split(fn, steps: int, prefix: str = "") -> dict:
    """CUDA kernel time per call of fn, split into warp kernels (physics, PD) and torch's, by the profiler,
    and the call's wall time (kernel time well below it: the GPU waits for launches)."""
    from torch.profiler import ProfilerActivity, profile

    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if torch.cuda.is_available() else [])
    fn()
    with profile(activities=activities) as prof:
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        start = time.perf_counter()
        for _ in range(steps):
            fn()
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        wall_s = time.perf_counter() - start
    warp_us = torch_us = 0.0
    launches = 0
    for event in prof.key_averages():
        device_us = getattr(event, "self_device_time_total", 0.0) or 0.0
        if event.device_type != torch.autograd.DeviceType.CUDA or device_us <= 0:
            continue
        # Warp names its kernels after the Python function plus "_cuda_kernel_forward".
        if "_cuda_kernel_" in event.key:
            warp_us += device_us
        else:
            torch_us += device_us
            launches += event.count
    return {f"{prefix}warp_kernel_ms": warp_us / steps / 1e3, f"{prefix}torch_kernel_ms": torch_us / steps / 1e3,
            f"{prefix}torch_kernels": launches / steps, f"{prefix}profiled_wall_ms": wall_s / steps * 1e3}


def _random_step(env, unstable: torch.Tensor):
    actions = torch.empty(env.num_envs, env.num_actions, device=env.device)

    def random_step():
        env.step(actions.uniform_(-1.0, 1.0))
        unstable.add_(env.unstable.sum())
    return random_step


def _release(device: str) -> None:
    """Free a finished run's env now (its closures form cycles): freed later, its memory would read as a
    negative memory per world in the next run."""
    gc.collect()
    if device.startswith("cuda"):
        wp.synchronize_device(device)
        torch.cuda.empty_cache()


def benchmark_one(task: str, num_envs: int, device: str, steps: int, iterations: int,
                  overrides: list[str] = (), stages: tuple[str, ...] = STAGES) -> dict:
    dev = torch.device(device)
    cuda = dev.type == "cuda"
    warp_before = wp.get_mempool_used_mem_current(device) if cuda else 0
    torch_before = torch.cuda.memory_allocated(dev) if cuda else 0
    t0 = time.perf_counter()
    options = TaskOptions(device=device, num_envs=num_envs, overrides=overrides)
    env, _ = task_registry.make_env(task, options)
    setup_s = time.perf_counter() - t0
    _sync(dev)

    decimation = env.cfg.control.decimation
    env.reset()
    unstable = torch.zeros((), device=dev)
    random_step = _random_step(env, unstable)
    random_step()  # eager: compiles every kernel
    random_step()  # captures the step graph (CUDA), outside the timed steps
    _sync(dev)
    # Bytes the env holds: warp's pool (Model, Data) plus torch's allocations (env buffers, the step graph).
    env_bytes = (wp.get_mempool_used_mem_current(device) - warp_before
                 + torch.cuda.memory_allocated(dev) - torch_before) if cuda else 0
    env_step_s, states = timed_sampling_states(random_step, steps, dev, env.sim.state_snapshot, SAMPLED_STATES)
    env_step_s /= steps
    physics = env_physics(env, steps, states)  # from states these steps went through
    result = {
        "task": task, "num_envs": num_envs, "decimation": decimation, "overrides": list(overrides),
        "physics_steps_per_s": physics, "ceiling_env_steps_per_s": physics / decimation,
        "setup_s": setup_s, "nconmax": env.sim.nconmax, "njmax": env.sim.njmax,
    }
    if stages == ("physics",):
        return result
    result.update({
        "env_steps_per_s": env.num_envs / env_step_s,
        "env_to_ceiling": env.num_envs / env_step_s / (physics / decimation),
        "env_step_ms": env_step_s * 1e3, "env_memory_bytes_per_world": env_bytes / num_envs,
    })
    if "rollout" in stages or "train" in stages:
        runner, train_cfg, _ = make_runner(env, task, options, write_logs=False)
        obs = env.get_observations()
        state = {"obs": obs}

        def policy_step():
            with torch.inference_mode():
                state["obs"], _, _, _ = env.step(runner.alg.act(state["obs"]))
            unstable.add_(env.unstable.sum())

        policy_step()
        rollout_step_s = _timed(policy_step, steps, dev) / steps
        result["rollout_steps_per_s"] = env.num_envs / rollout_step_s
    if "train" in stages:
        runner.learn(1)  # warm-up iteration
        _sync(dev)
        start = time.perf_counter()
        runner.learn(iterations)
        _sync(dev)
        iteration_s = (time.perf_counter() - start) / iterations
        collection_s = train_cfg.runner.num_steps_per_env * rollout_step_s
        result.update({
            "train_steps_per_s": train_cfg.runner.num_steps_per_env * env.num_envs / iteration_s,
            "train_iteration_s": iteration_s,
            # The rest of an iteration after collecting its steps: PPO's update (and the storage work).
            "learn_s_estimate": max(iteration_s - collection_s, 0.0),
        })
    result.update({"unstable_world_steps": float(unstable), "overflowed_worlds": int(env.sim.overflowed_worlds())})
    return result


def profile_one(task: str, num_envs: int, device: str, steps: int, overrides: list[str] = (),
                update: bool = True) -> dict:
    """Kernel-time split of an env step and of one PPO update, on an env of its own. main() runs these
    after every timed run, because timings taken after a profile in the same process read 1-3 % below
    standalone ones."""
    options = TaskOptions(device=device, num_envs=num_envs, overrides=overrides)
    env, _ = task_registry.make_env(task, options)
    env.reset()
    random_step = _random_step(env, torch.zeros((), device=env.device))
    random_step()
    result = {}
    try:
        result.update(kernel_time_split(random_step, min(steps, 50)))
        if update:  # the PPO update alone, on one rollout's data (the policy it changes is discarded)
            runner, _, _ = make_runner(env, task, options, write_logs=False)
            runner.learn(1)
            result.update(kernel_time_split(runner.alg.update, 2, prefix="update_"))
    except RuntimeError as exc:  # e.g. no profiling rights on the GPU (CUPTI)
        print(f"profile skipped: {exc}")
    return result


def plot_results(results: list[dict], path: Path, card: str) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for task in dict.fromkeys(r["task"] for r in results):
        rows = sorted((r for r in results if r["task"] == task), key=lambda r: r["num_envs"])
        n = [r["num_envs"] for r in rows]
        if "env_steps_per_s" in rows[0]:
            ax.plot(n, [r["env_steps_per_s"] for r in rows], "o-", label=f"{task}: env step")
        if "train_steps_per_s" in rows[0]:
            ax.plot(n, [r["train_steps_per_s"] for r in rows], "s--", label=f"{task}: training")
        ax.plot(n, [r["ceiling_env_steps_per_s"] for r in rows], ":", label=f"{task}: physics ceiling")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("num_envs")
    ax.set_ylabel("env steps / s")
    ax.set_title(f"legged_lab throughput on {card}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", nargs="+", default=["anymal_flat"], help="tasks, or all: every registered one")
    p.add_argument("--num_envs", nargs="+", type=positive_int, default=[1024, 4096, 16384])
    p.add_argument("--steps", type=positive_int, default=200, help="timed steps for (1)-(3)")
    p.add_argument("--iterations", type=positive_int, default=5, help="timed PPO iterations for (4)")
    p.add_argument("--device", default=None)
    p.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                   help="config overrides for every run (repeatable, or several after one --set)")
    p.add_argument("--stages", nargs="+", default=list(STAGES), choices=STAGES,
                   help="what to measure; 'physics' alone skips the policy and training (the env steps still run: "
                        "the physics is timed from the state they reach)")
    p.add_argument("--profile", action="store_true", help="also split an env step's kernel time (physics vs torch)")
    p.add_argument("--out", default=str(DEFAULT_OUT), help="folder for the JSON and PNG (default: %(default)s)")
    return p


def run(args) -> None:
    stages = tuple(s for s in STAGES if s in args.stages)
    device = args.device or task_registry.default_device()
    check_device(device)
    configure_torch_threads(device)
    tasks = task_registry.task_names() if args.task == ["all"] else args.task
    for task in tasks:  # every task and --set key before the first measurement, which can take minutes
        task_registry.check_cfgs(task, *task_registry.get_cfgs(task, TaskOptions(device=device, overrides=args.set)))
    card = card_name(device)
    out = Path(args.out)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    slug = card.replace(" ", "_").replace("/", "_")
    label = "_ab" if args.set or stages != STAGES else ""
    json_path = out / f"{stamp}_{slug}{label}.json"
    commit = source_commit()
    results = []
    payload = {
        "date": stamp, "card": card, "device": device, "commit": commit,
        "versions": package_versions(),
        "command": "python scripts/benchmark.py " + " ".join(
            ["--task", *args.task, "--num_envs", *map(str, args.num_envs), "--steps", str(args.steps),
             "--iterations", str(args.iterations), "--stages", *stages]
            + (["--set", *args.set] if args.set else []) + (["--profile"] if args.profile else [])),
        "results": results,
    }

    def save() -> None:  # after every run: a benchmark cut off later keeps the runs that finished
        out.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(payload, indent=2))

    runs = [(task, n) for task in tasks for n in args.num_envs]
    for task, n in runs:
        print(f"benchmarking {task} with {n} envs on {card} ...", flush=True)
        results.append(benchmark_one(task, n, device, args.steps, args.iterations, args.set, stages))
        print("result " + json.dumps(results[-1]), flush=True)
        save()
        _release(device)
    if args.profile and stages != ("physics",):
        for (task, n), result in zip(runs, results, strict=True):
            print(f"profiling {task} with {n} envs ...", flush=True)
            result.update(profile_one(task, n, device, args.steps, args.set, update="train" in stages))
            print("profile " + json.dumps(result), flush=True)
            save()
            _release(device)
    columns = [  # (heading, key, format); a column shows when its stage ran
        ("physics/s", "physics_steps_per_s", "12.3g"), ("ceiling/s", "ceiling_env_steps_per_s", "12.3g"),
        ("env step/s", "env_steps_per_s", "12.3g"), ("ratio", "env_to_ceiling", "7.2f"),
        ("rollout/s", "rollout_steps_per_s", "12.3g"), ("train/s", "train_steps_per_s", "12.3g"),
        ("learn s", "learn_s_estimate", "9.3f"), ("warp ms", "warp_kernel_ms", "9.2f"),
        ("torch ms", "torch_kernel_ms", "9.2f"), ("step ms", "env_step_ms", "9.2f"),
        ("upd ms", "update_profiled_wall_ms", "9.1f"), ("upd krn ms", "update_torch_kernel_ms", "11.1f"),
        ("MB/world", "env_memory_bytes_per_world", "10.3f"), ("unstable", "unstable_world_steps", "9.0f"),
    ]
    columns = [c for c in columns if c[1] in results[0]]
    width = max(14, *(len(task) + 2 for task in tasks))
    lines = [f"{'task':<{width}}{'envs':>7}" + "".join(f"{h:>{f.split('.')[0]}}" for h, _, f in columns)]
    for r in results:
        cells = [r[k] / 2**20 if k == "env_memory_bytes_per_world" else r[k] for _, k, _ in columns]
        row = "".join(f"{v:{f}}" for v, (_, _, f) in zip(cells, columns, strict=True))
        lines.append(f"{r['task']:<{width}}{r['num_envs']:>7}" + row)
    if args.set:
        lines.append("overrides: " + " ".join(args.set))
    plot_results(results, out / f"{stamp}_{slug}{label}.png", card)
    print("\n".join(lines))
    print(f"wrote {json_path}")


def main(argv=None) -> None:
    args = build_parser().parse_args(argv)
    run_or_exit(lambda: run(args))  # a bad task or --set key: one line, exit 2, nothing written


if __name__ == "__main__":
    main()
