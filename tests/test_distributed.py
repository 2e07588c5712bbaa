"""Multi-GPU bookkeeping under torchrun, checked without NCCL or GPUs."""

from __future__ import annotations

from legged_lab import task_registry
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskOptions
from legged_lab.utils import distributed


def test_rank_info_reads_torchrun_environment():
    info = distributed.rank_info({"WORLD_SIZE": "4", "RANK": "3", "LOCAL_RANK": "1"})
    assert (info.world_size, info.rank, info.local_rank) == (4, 3, 1)
    assert info.device == "cuda:1" and not info.is_main
    single = distributed.rank_info({})
    assert (single.world_size, single.rank, single.is_main) == (1, 0, True)


def test_each_rank_gets_its_gpu_and_its_own_seed():
    seeds, devices = [], []
    for rank in range(3):
        options = TaskOptions(seed=10)
        _, train_cfg = task_registry.get_cfgs("anymal_flat", options)
        info = distributed.RankInfo(world_size=3, rank=rank, local_rank=rank)
        options = distributed.configure(options, train_cfg, info)
        seeds.append(train_cfg.seed)
        devices.append(options.device)
    assert seeds == [10, 11, 12]
    assert devices == ["cuda:0", "cuda:1", "cuda:2"]
    options = distributed.configure(TaskOptions(), train_cfg, distributed.RankInfo())
    assert options.device is None  # a single process keeps the user's device choice


def test_num_envs_is_per_process_and_only_rank_zero_writes(tmp_path):
    """Each rank simulates num_envs worlds; make_runner(write_logs=False) creates no run folder."""
    options = TaskOptions(num_envs=3, device="cpu", log_root=tmp_path)
    env_cfg, train_cfg = task_registry.get_cfgs("anymal_flat", options)
    assert env_cfg.env.num_envs == 3
    env, _ = task_registry.make_env("anymal_flat", options, env_cfg=env_cfg)
    _, _, log_dir = make_runner(env, "anymal_flat", options, train_cfg=train_cfg, write_logs=False)
    assert log_dir is None and not any(tmp_path.iterdir())
    _, _, log_dir = make_runner(env, "anymal_flat", options, train_cfg=train_cfg, write_logs=True)
    assert log_dir is not None and (log_dir / "env_cfg.json").is_file()
