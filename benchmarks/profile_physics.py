"""Where a physics step's GPU time goes: every kernel of one `sim.step()` on a task's simulator (CUDA only).

    python benchmarks/profile_physics.py --task anymal_flat --num_envs 4096 [--set sim.iterations=4 ...]

Runs --steps physics steps eagerly under torch's profiler (CUPTI sees warp's kernels too) from the
state a short random-action rollout left (standing and falling robots, as in training), and prints the
kernels by GPU time per physics step, the same grouped by MuJoCo Warp stage (source module: collision,
constraint, solver, smooth, ...), and how many Newton iterations the worlds took. Kernel time is GPU
time only; the graph-captured physics' wall time (`scripts/benchmark.py`, stage physics, which adds the actuator's
kernel) is the sum plus the gaps between kernels.
"""

from __future__ import annotations

import collections
import json
import re
import sys
from pathlib import Path

import torch

from legged_lab import task_registry
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import ArgumentParser, fail, positive_int, run_or_exit

# Warp names a kernel's CUDA function "<key>_<hash>_cuda_kernel_forward"; a kernel made by a factory
# function has the key "<factory>__locals__kernel".
_WARP_KERNEL = re.compile(r"^(?P<key>.+?)_[0-9a-f]{7,}_cuda_kernel_(forward|backward)$")


def kernel_stage_map() -> dict[str, str]:
    """Function name -> MuJoCo Warp source module (its stage of the step), from the package's sources."""
    import mujoco_warp

    src = Path(mujoco_warp.__file__).parent / "_src"
    stages = {}
    for path in sorted(src.glob("*.py")):
        if path.stem.endswith("_test"):
            continue
        for name in re.findall(r"^\s*def (\w+)\(", path.read_text(), flags=re.M):
            stages.setdefault(name, path.stem)
    return stages


def kernel_name(cuda_name: str) -> str | None:
    """The warp kernel's Python name (factory name for closures), or None for a non-warp kernel."""
    match = _WARP_KERNEL.match(cuda_name)
    if match is None:
        return None
    return match["key"].split("__locals__")[0]


def profile_physics(task: str, num_envs: int, steps: int, overrides: list[str], warmup_steps: int = 50) -> dict:
    from torch.profiler import ProfilerActivity, profile

    env, _ = task_registry.make_env(task, TaskOptions(device="cuda", seed=1, num_envs=num_envs, overrides=overrides))
    env.reset()
    actions = torch.empty(env.num_envs, env.num_actions, device=env.device)
    for _ in range(warmup_steps):  # a training-like mix of states: some robots standing, some fallen
        env.step(actions.uniform_(-1.0, 1.0))
    sim = env.sim
    sim.step()  # compiled before profiling
    torch.cuda.synchronize()
    with profile(activities=[ProfilerActivity.CUDA]) as prof:
        for _ in range(steps):
            sim.step()
        torch.cuda.synchronize()
    stage_of = kernel_stage_map()
    kernels = collections.defaultdict(lambda: [0, 0.0])  # name -> [launches, device µs]
    for event in prof.key_averages():
        device_us = getattr(event, "self_device_time_total", 0.0) or 0.0
        if event.device_type != torch.autograd.DeviceType.CUDA or device_us <= 0:
            continue
        name = kernel_name(event.key) or event.key
        kernels[name][0] += event.count
        kernels[name][1] += device_us
    rows = sorted(({"kernel": name, "stage": stage_of.get(name, "other"), "launches_per_step": n / steps,
                    "us_per_step": us / steps} for name, (n, us) in kernels.items()),
                  key=lambda r: -r["us_per_step"])
    stages = collections.defaultdict(float)
    for row in rows:
        stages[row["stage"]] += row["us_per_step"]
    niter = sim.solver_iterations.float()
    nefc = sim.constraint_rows.float()
    return {
        "task": task, "num_envs": num_envs, "overrides": list(overrides), "steps": steps,
        "kernel_us_per_step": sum(r["us_per_step"] for r in rows),
        "launches_per_step": sum(r["launches_per_step"] for r in rows),
        "stages_us_per_step": dict(sorted(stages.items(), key=lambda kv: -kv[1])),
        "kernels": rows,
        "solver_iterations": {"mean": float(niter.mean()), "max": float(niter.max()),
                              "share_at_cap": float((niter >= sim.mj_model.opt.iterations).float().mean())},
        "constraint_rows": {"mean": float(nefc.mean()), "max": float(nefc.max()), "njmax": sim.njmax},
    }


def print_profile(result: dict, top: int) -> None:
    total = result["kernel_us_per_step"]
    print(f"{result['task']}, {result['num_envs']} worlds"
          + (f", overrides: {' '.join(result['overrides'])}" if result["overrides"] else "")
          + f": {total:.0f} µs of kernels per physics step, {result['launches_per_step']:.0f} launches")
    it, rows = result["solver_iterations"], result["constraint_rows"]
    print(f"  Newton iterations per world: mean {it['mean']:.1f}, max {it['max']:.0f}, "
          f"{it['share_at_cap']:.1%} at the cap; constraint rows mean {rows['mean']:.1f}, "
          f"max {rows['max']:.0f} of njmax {rows['njmax']}")
    print("  by stage:  " + ", ".join(f"{s} {us:.0f} µs ({us / total:.0%})"
                                     for s, us in result["stages_us_per_step"].items()))
    print(f"  {'kernel':54s}{'stage':>18s}{'launches':>10s}{'µs/step':>10s}{'share':>8s}")
    for row in result["kernels"][:top]:
        print(f"  {row['kernel'][:54]:54s}{row['stage']:>18s}{row['launches_per_step']:>10.1f}"
              f"{row['us_per_step']:>10.1f}{row['us_per_step'] / total:>8.1%}")


def main() -> None:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", nargs="+", default=["anymal_flat"])
    p.add_argument("--num_envs", type=positive_int, default=4096)
    p.add_argument("--steps", type=positive_int, default=40, help="physics steps profiled")
    p.add_argument("--top", type=positive_int, default=25, help="kernels listed")
    p.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help="config overrides")
    p.add_argument("--out", type=Path, default=None, help="also write the results as JSON here")
    args = p.parse_args()
    if not torch.cuda.is_available():
        fail("profile_physics.py needs a CUDA GPU (warp's CPU kernels are invisible to the profiler); "
             "for CPU timings use scripts/benchmark.py --device cpu")
    results = run_or_exit(lambda: [profile_physics(t, args.num_envs, args.steps, args.set) for t in args.task])
    for result in results:
        print_profile(result, args.top)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=1))
        print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
