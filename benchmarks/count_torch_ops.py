"""Count the torch operations (and warp kernels) one env.step, and one PPO mini-batch step, issue besides the
physics (CPU, no GPU needed).

    python benchmarks/count_torch_ops.py anymal_flat cubebot

Each top-level aten op is roughly one kernel launch on a GPU; their number bounds how close the env
step can get to the physics ceiling, and how fast an eager (uncaptured) PPO update can be, while they
are launched one by one from Python.
"""

from __future__ import annotations

import collections

import torch
import warp as wp
from torch.profiler import ProfilerActivity, profile, record_function

from legged_lab import task_registry
from legged_lab.runs.runner import make_runner
from legged_lab.utils.cli import ArgumentParser, run_or_exit

# The parts of an env step the ops are attributed to (innermost wins: resets also refresh observations' inputs).
PHASES = ("refresh_base_state", "update_commands", "check_termination", "compute_reward", "reset_idx",
          "compute_observations", "_update_logs")


def count(task: str, steps: int = 10) -> tuple[collections.Counter, collections.Counter, collections.Counter]:
    """Top-level aten ops per env.step (physics left out), as a CUDA step runs them: the masked reset every
    step. Returns (ops by name, ops by phase of the step, warp kernels by name: the env's own and MuJoCo Warp's
    outside its physics step, the actuator's marked as such)."""
    env_cfg, _ = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 64
    env, _ = task_registry.make_env(task, env_cfg=env_cfg)
    env.skip_empty_resets = False  # what a CUDA step does (on the CPU a host check skips empty resets)
    actions = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(3):
        env.step(actions)
    env.sim.step = lambda contact_forces=True: None  # leave the physics out: only the torch work around it
    for phase in PHASES:
        method = getattr(env, phase, None)
        if method is None:  # a phase of another env class
            continue

        def labelled(*args, _method=method, _phase=phase, **kwargs):
            with record_function(f"phase::{_phase}"):
                return _method(*args, **kwargs)
        setattr(env, phase, labelled)
    launches, in_actuator = collections.Counter(), [False]
    launch, apply = wp.launch, env.actuator.apply

    def counted_launch(kernel, *args, **kwargs):
        launches[("actuator: " if in_actuator[0] else "") + getattr(kernel, "key", str(kernel))] += 1
        return launch(kernel, *args, **kwargs)

    def actuator_apply(*args, **kwargs):
        in_actuator[0] = True
        try:
            return apply(*args, **kwargs)
        finally:
            in_actuator[0] = False

    wp.launch, env.actuator.apply = counted_launch, actuator_apply
    try:
        with profile(activities=[ProfilerActivity.CPU]) as prof:
            for _ in range(steps):
                env.step(actions)
    finally:
        wp.launch = launch
        del env.actuator.apply  # the class's method again
    ops, phases = collections.Counter(), collections.Counter()
    for event in prof.events():
        if not event.name.startswith("aten::") or (event.cpu_parent and event.cpu_parent.name.startswith("aten::")):
            continue
        ops[event.name] += 1
        parent = event.cpu_parent
        while parent is not None and not parent.name.startswith("phase::"):
            parent = parent.cpu_parent
        phases[parent.name[len("phase::"):] if parent else "other (actions, targets, checks, outputs)"] += 1
    per_step = lambda counter: collections.Counter({k: v / steps for k, v in counter.items()})  # noqa: E731
    return per_step(ops), per_step(phases), per_step(launches)


def count_update(task: str) -> tuple[collections.Counter, int]:
    """Top-level aten ops of one PPO update (eager), per mini-batch step; and the number of those steps."""
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 64
    train_cfg.algorithm.capture_update = False  # CUDA only; the eager update is what launches one by one
    env, _ = task_registry.make_env(task, env_cfg=env_cfg)
    runner, _, _ = make_runner(env, task, train_cfg=train_cfg, write_logs=False)
    update, profiles = runner.alg.update, []

    def profiled_update(*args, **kwargs):
        with profile(activities=[ProfilerActivity.CPU]) as prof:
            result = update(*args, **kwargs)
        profiles.append(prof)
        return result

    runner.alg.update = profiled_update
    runner.learn(num_learning_iterations=1)
    steps = train_cfg.algorithm.num_learning_epochs * train_cfg.algorithm.num_mini_batches
    # Outermost aten ops, also those under autograd's backward functions and the optimizer's step.
    ops = collections.Counter(event.name for event in profiles[0].events() if event.name.startswith("aten::")
                              and not (event.cpu_parent and event.cpu_parent.name.startswith("aten::")))
    return collections.Counter({k: v / steps for k, v in ops.items()}), steps


def report(task: str) -> None:
    ops, phases, launches = count(task)
    views = sum(v for k, v in ops.items() if k in ("aten::slice", "aten::select", "aten::view", "aten::expand",
                                                      "aten::unsqueeze", "aten::alias", "aten::as_strided"))
    print(f"{task}: {sum(ops.values()):.0f} top-level aten ops per env.step, {views:.0f} of them views")
    for name, n in ops.most_common(10):
        print(f"  {name:32s} {n:.0f}")
    print("  by phase of the step:")
    for name, n in phases.most_common():
        print(f"    {name:42s} {n:.0f}")
    actuator = sum(v for k, v in launches.items() if k.startswith("actuator: "))
    print(f"{task}: {sum(launches.values()):.0f} warp kernels per env.step besides MuJoCo Warp's physics steps, "
          f"{actuator:.0f} of them the actuator's (the physics ceiling includes those)")
    for name, n in launches.most_common():
        print(f"  {name:58s} {n:.0f}")
    ops, steps = count_update(task)
    print(f"{task}: {sum(ops.values()):.0f} top-level aten ops per PPO mini-batch step (eager), "
          f"{steps} such steps per update")
    for name, n in ops.most_common(6):
        print(f"  {name:32s} {n:.0f}")


if __name__ == "__main__":
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", nargs="*", default=["anymal_flat"], help="registered tasks (default: anymal_flat)")
    args = parser.parse_args()
    run_or_exit(lambda: [task_registry.resolve_name(task) for task in args.task])  # every name before the first count
    for task in args.task:
        report(task)
