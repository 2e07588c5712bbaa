"""Train a policy with rsl-rl's PPO.

    python scripts/train.py --task=anymal_flat --headless
    python scripts/train.py --task=cubebot --num_envs 8192 --max_iterations 610
    torchrun --nproc_per_node=2 scripts/train.py --task=anymal_flat --distributed
"""

from __future__ import annotations

import time

from legged_lab.tasks import registry
from legged_lab.utils import distributed
from legged_lab.utils.cli import build_parser, parse_args, run_or_exit


def train(args) -> None:
    env_cfg, train_cfg = registry.get_cfgs(args.task)
    info = distributed.rank_info() if args.distributed else distributed.RankInfo()
    registry.update_cfgs_from_args(env_cfg, train_cfg, args)  # --seed and --set train.seed=N alike
    distributed.configure(args, train_cfg, info)
    device = args.device or registry.default_device()
    args.device = device
    if device == "cpu":
        print(f"note: training on the CPU with {env_cfg.env.num_envs} envs: correct but slow; "
              "a CUDA GPU runs thousands of envs (--device cuda)")
    print(f"task {registry.resolve_name(args.task)}: {env_cfg.env.num_envs} envs on {device}"
          + (f", rank {info.rank} of {info.world_size}" if info.world_size > 1 else ""))
    start = time.time()
    env, _ = registry.make_env(args.task, args, env_cfg=env_cfg, seed=train_cfg.seed)
    runner, train_cfg, log_dir = registry.make_alg_runner(env, args.task, args, train_cfg=train_cfg,
                                                          write_logs=info.is_main)
    if log_dir is not None:
        print(f"logging to {log_dir}  (set-up took {time.time() - start:.1f} s)")
    runner.learn(train_cfg.runner.max_iterations, init_at_random_ep_len=True)
    if log_dir is not None:
        print(f"done: {log_dir}")


def main(argv=None) -> None:
    parser = build_parser("Train a policy with PPO.")
    parser.add_argument("--distributed", action="store_true", help="multi-GPU training under torchrun")
    args = parse_args(parser, argv)
    run_or_exit(lambda: train(args))


if __name__ == "__main__":
    main()
