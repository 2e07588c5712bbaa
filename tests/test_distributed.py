"""Multi-GPU bookkeeping under torchrun, checked without NCCL or GPUs."""

from __future__ import annotations

from types import SimpleNamespace

from legged_lab.tasks import registry
from legged_lab.utils import distributed


def _args(**kw):
    base = dict(seed=None, device=None)
    base.update(kw)
    return SimpleNamespace(**base)


def test_rank_info_reads_torchrun_environment():
    info = distributed.rank_info({"WORLD_SIZE": "4", "RANK": "3", "LOCAL_RANK": "1"})
    assert (info.world_size, info.rank, info.local_rank) == (4, 3, 1)
    assert info.device == "cuda:1" and not info.is_main
    single = distributed.rank_info({})
    assert (single.world_size, single.rank, single.is_main) == (1, 0, True)


def test_each_rank_gets_its_gpu_and_its_own_seed():
    seeds, devices = [], []
    for rank in range(3):
        env_cfg, train_cfg = registry.get_cfgs("anymal_flat")
        args = _args(seed=10)
        registry.update_cfgs_from_args(env_cfg, train_cfg, args)
        info = distributed.RankInfo(world_size=3, rank=rank, local_rank=rank)
        distributed.configure(args, train_cfg, info)
        seeds.append(train_cfg.seed)
        devices.append(args.device)
    assert seeds == [10, 11, 12]
    assert devices == ["cuda:0", "cuda:1", "cuda:2"]
    args = _args()
    distributed.configure(args, train_cfg, distributed.RankInfo())
    assert args.device is None  # a single process keeps the user's device choice


def test_num_envs_is_per_process_and_only_rank_zero_writes(tmp_path):
    """Each rank simulates num_envs worlds; make_alg_runner(write_logs=False) creates no run folder."""
    env_cfg, train_cfg = registry.get_cfgs("anymal_flat")
    args = _args(num_envs=3, device="cpu", seed=None, set=[], max_iterations=None, experiment_name=None,
                 run_name=None, checkpoint=None, load_run=None, resume=False)
    registry.update_cfgs_from_args(env_cfg, train_cfg, args)
    assert env_cfg.env.num_envs == 3
    env, _ = registry.make_env("anymal_flat", args, env_cfg=env_cfg)
    _, _, log_dir = registry.make_alg_runner(env, "anymal_flat", args, train_cfg=train_cfg, log_root=tmp_path,
                                             write_logs=False)
    assert log_dir is None and not any(tmp_path.iterdir())
    _, _, log_dir = registry.make_alg_runner(env, "anymal_flat", args, train_cfg=train_cfg, log_root=tmp_path,
                                             write_logs=True)
    assert log_dir is not None and (log_dir / "env_cfg.json").is_file()
