"""Throughput benchmark: physics ceiling, env step, policy rollout, training, memory.

    python scripts/benchmark.py --task anymal_flat cubebot --num_envs 1024 4096 16384

For each task and world count it measures
  1. raw physics: graph-captured ``mjw.step`` on the task's compiled model (physics steps/s),
  2. env step with random actions (env steps/s) and its ratio to (1) / decimation,
  3. rollout with the policy in the loop (env steps/s),
  4. full PPO iterations, collection + learning (env steps/s),
  5. GPU memory per world (warp pool + torch allocations held by the env, divided by worlds).
It prints one table, writes JSON (card, versions, date) to benchmarks/results/ and a PNG of env
steps/s against num_envs.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from datetime import datetime
from pathlib import Path
from types import SimpleNamespace

import mujoco
import mujoco_warp as mjw
import torch
import warp as wp

from legged_lab.tasks import registry
from legged_lab.utils.plots import pyplot

RESULTS_DIR = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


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


def raw_physics(env, steps: int) -> float:
    """Physics steps/s of bare mjw.step on the env's model and data (graph-captured on CUDA)."""
    sim = env.sim
    device = env.device
    with wp.ScopedDevice(sim.wp_device):
        mjw.step(sim.m, sim.d)
        if sim.wp_device.is_cuda:
            with wp.ScopedCapture() as capture:
                mjw.step(sim.m, sim.d)
            graph = capture.graph
            fn = lambda: wp.capture_launch(graph)  # noqa: E731
        else:
            fn = lambda: mjw.step(sim.m, sim.d)  # noqa: E731
        fn()
        elapsed = _timed(fn, steps, device)
    return env.num_envs * steps / elapsed


def benchmark_one(task: str, num_envs: int, device: str, steps: int, iterations: int) -> dict:
    env_cfg, train_cfg = registry.get_cfgs(task)
    env_cfg.env.num_envs = num_envs
    dev = torch.device(device)
    cuda = dev.type == "cuda"
    warp_before = wp.get_mempool_used_mem_current(device) if cuda else 0
    torch_before = torch.cuda.memory_allocated(dev) if cuda else 0
    t0 = time.perf_counter()
    env, _ = registry.make_env(task, SimpleNamespace(device=device, seed=None, headless=True), env_cfg=env_cfg)
    setup_s = time.perf_counter() - t0
    _sync(dev)

    physics = raw_physics(env, steps * env.cfg.control.decimation)
    env.reset()
    actions = torch.empty(env.num_envs, env.num_actions, device=dev)

    diverged = torch.zeros((), device=dev)

    def random_step():
        env.step(actions.uniform_(-1.0, 1.0))
        diverged.add_(env.diverged.sum())

    random_step()  # also captures the step graph
    _sync(dev)
    # Bytes the env holds: warp's pool (Model, Data, graphs) plus torch's allocations (env buffers).
    env_bytes = (wp.get_mempool_used_mem_current(device) - warp_before
                 + torch.cuda.memory_allocated(dev) - torch_before) if cuda else 0
    env_sps = env.num_envs * steps / _timed(random_step, steps, dev)

    runner, _, _ = registry.make_alg_runner(env, task, None, train_cfg=train_cfg, write_logs=False)
    obs = env.get_observations()
    state = {"obs": obs}

    def policy_step():
        with torch.inference_mode():
            state["obs"], _, _, _ = env.step(runner.alg.act(state["obs"]))
        diverged.add_(env.diverged.sum())

    policy_step()
    rollout_sps = env.num_envs * steps / _timed(policy_step, steps, dev)

    runner.learn(1)  # warm-up iteration
    _sync(dev)
    start = time.perf_counter()
    runner.learn(iterations)
    _sync(dev)
    train_time = time.perf_counter() - start
    train_sps = iterations * train_cfg.runner.num_steps_per_env * env.num_envs / train_time
    result = {
        "task": task, "num_envs": num_envs, "decimation": env.cfg.control.decimation,
        "physics_steps_per_s": physics, "ceiling_env_steps_per_s": physics / env.cfg.control.decimation,
        "env_steps_per_s": env_sps, "env_to_ceiling": env_sps / (physics / env.cfg.control.decimation),
        "rollout_steps_per_s": rollout_sps, "train_steps_per_s": train_sps,
        "train_iteration_s": train_time / iterations, "env_memory_bytes_per_world": env_bytes / num_envs,
        "setup_s": setup_s, "nconmax": env.sim.nconmax, "njmax": env.sim.njmax,
        "diverged_world_steps": float(diverged), "overflowed_worlds": int(env.sim.overflowed_worlds()),
    }
    return result


def plot_results(results: list[dict], path: Path, card: str) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for task in dict.fromkeys(r["task"] for r in results):
        rows = sorted((r for r in results if r["task"] == task), key=lambda r: r["num_envs"])
        n = [r["num_envs"] for r in rows]
        ax.plot(n, [r["env_steps_per_s"] for r in rows], "o-", label=f"{task}: env step")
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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", nargs="+", default=["anymal_flat"])
    p.add_argument("--num_envs", nargs="+", type=int, default=[1024, 4096, 16384])
    p.add_argument("--steps", type=int, default=200, help="timed steps for (1)-(3)")
    p.add_argument("--iterations", type=int, default=5, help="timed PPO iterations for (4)")
    p.add_argument("--device", default=None)
    p.add_argument("--out", default=str(RESULTS_DIR))
    args = p.parse_args()
    device = args.device or registry.default_device()
    card = torch.cuda.get_device_name(torch.device(device)) if device.startswith("cuda") else platform.processor() or "cpu"
    results = []
    for task in args.task:
        for n in args.num_envs:
            print(f"benchmarking {task} with {n} envs on {card} ...", flush=True)
            results.append(benchmark_one(task, n, device, args.steps, args.iterations))
            if device.startswith("cuda"):
                torch.cuda.empty_cache()  # the last env is gone with benchmark_one's frame
    header = (f"{'task':<14}{'envs':>7}{'physics/s':>12}{'ceiling/s':>12}{'env step/s':>12}{'ratio':>7}"
              f"{'rollout/s':>12}{'train/s':>12}{'MB/world':>10}{'diverged':>9}")
    lines = [header]
    for r in results:
        lines.append(f"{r['task']:<14}{r['num_envs']:>7}{r['physics_steps_per_s']:>12.3g}"
                     f"{r['ceiling_env_steps_per_s']:>12.3g}{r['env_steps_per_s']:>12.3g}{r['env_to_ceiling']:>7.2f}"
                     f"{r['rollout_steps_per_s']:>12.3g}{r['train_steps_per_s']:>12.3g}"
                     f"{r['env_memory_bytes_per_world'] / 2**20:>10.3f}{r['diverged_world_steps']:>9.0f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    slug = card.replace(" ", "_").replace("/", "_")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).resolve().parent).stdout.strip() or "unknown"
    payload = {
        "date": stamp, "card": card, "device": device, "commit": commit,
        "versions": {"mujoco": mujoco.__version__, "mujoco_warp": mjw.__version__, "warp": wp.__version__,
                     "torch": torch.__version__},
        "command": "python scripts/benchmark.py " + " ".join(
            ["--task", *args.task, "--num_envs", *map(str, args.num_envs), "--steps", str(args.steps),
             "--iterations", str(args.iterations)]),
        "results": results,
    }
    json_path = out / f"{stamp}_{slug}.json"
    json_path.write_text(json.dumps(payload, indent=2))
    plot_results(results, out / f"{stamp}_{slug}.png", card)
    print("\n".join(lines))
    print(f"wrote {json_path}")


if __name__ == "__main__":
    main()
