"""Count the torch operations one env.step issues besides the physics graph (CPU, no GPU needed).

    python benchmarks/count_torch_ops.py anymal_flat cubebot

Each top-level aten op is roughly one kernel launch on a GPU; their number bounds how close the env
step can get to the physics ceiling while they are launched one by one from Python.
"""

from __future__ import annotations

import collections
import sys

import torch
from torch.profiler import ProfilerActivity, profile

from legged_lab.tasks import registry


def count(task: str, steps: int = 10) -> collections.Counter:
    env_cfg, _ = registry.get_cfgs(task)
    env_cfg.env.num_envs = 64
    env, _ = registry.make_env(task, None, env_cfg=env_cfg)
    actions = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(3):
        env.step(actions)
    env.sim.step = lambda: None  # leave the physics out: only the torch work between graph launches
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(steps):
            env.step(actions)
    ops = collections.Counter()
    for event in prof.events():
        if event.name.startswith("aten::") and event.cpu_parent is None:
            ops[event.name] += 1
    return collections.Counter({k: v / steps for k, v in ops.items()})


if __name__ == "__main__":
    for task in sys.argv[1:] or ["anymal_flat"]:
        ops = count(task)
        views = sum(v for k, v in ops.items() if k in ("aten::slice", "aten::select", "aten::view", "aten::expand",
                                                          "aten::unsqueeze", "aten::alias", "aten::as_strided"))
        print(f"{task}: {sum(ops.values()):.0f} top-level aten ops per env.step, {views:.0f} of them views")
        for name, n in ops.most_common(10):
            print(f"  {name:32s} {n:.0f}")
