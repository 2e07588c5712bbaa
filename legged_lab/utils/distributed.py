"""Multi-GPU bookkeeping for ``torchrun --nproc_per_node=N scripts/train.py --distributed``.

Each process simulates its own ``num_envs`` worlds on its own GPU (num_envs is per process, so
total worlds = N x num_envs), seeds differently, and only rank 0 writes logs and checkpoints.
rsl-rl's PPO averages the gradients over the processes with NCCL.
"""

from __future__ import annotations

import dataclasses
import os

from legged_lab.task_registry import TaskOptions


@dataclasses.dataclass(frozen=True)
class RankInfo:
    world_size: int = 1
    rank: int = 0
    local_rank: int = 0

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @property
    def device(self) -> str:
        return f"cuda:{self.local_rank}"


def rank_info(environ=None) -> RankInfo:
    """Read torchrun's WORLD_SIZE / RANK / LOCAL_RANK (absent: a single process)."""
    environ = os.environ if environ is None else environ
    return RankInfo(int(environ.get("WORLD_SIZE", 1)), int(environ.get("RANK", 0)), int(environ.get("LOCAL_RANK", 0)))


def configure(options: TaskOptions, train_cfg, info: RankInfo) -> TaskOptions:
    """Give this process its own seed, the run's seed (after --seed and --set) plus its rank; returns the
    options bound to its GPU."""
    train_cfg.seed += info.rank
    return options.replace(device=info.device) if info.world_size > 1 else options
