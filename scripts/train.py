"""Train a policy with rsl-rl's PPO.

    python scripts/train.py --task=anymal_flat --headless
    python scripts/train.py --task=cubebot --num_envs 8192 --max_iterations 610    # with the viewer
    python scripts/train.py --task=anymal_flat --resume                    # the newest run goes on
    torchrun --nproc_per_node=2 scripts/train.py --task=anymal_flat --headless --distributed

Ctrl-C (SIGINT) or SIGTERM finishes the iteration in progress, saves it as model_<iteration>.pt, prints
where, and exits with 130 (SIGINT) or 143 (SIGTERM); a second one aborts at once. A checkpoint is
written to a temporary file and then renamed, so a kill at any moment leaves the earlier ones intact.

--resume loads the newest checkpoint of the newest run (or --load_run / --checkpoint) and goes on in a
new run folder that keeps the run's name (unless --run_name gives another) and records the checkpoint
as "resumed_from" in its train_cfg.json; the loaded run is left as it is. What continues: the
networks, the optimizer state (Adam's moments, the adaptive learning rate), the iteration count (the
first new iteration is the checkpoint's plus one; --max_iterations more follow) and the terrain
curriculum (every world's level). What starts afresh: the episodes (every robot is reset) and the
env's step counter (push timing).

Without --headless, MuJoCo's viewer shows the first training worlds while PPO runs: V stops drawing (training
then runs at full speed), Page Down / Up switch the followed robot. Without a display that is an error: pass
--headless.
"""

from __future__ import annotations

import argparse
import sys
import time

import torch

from legged_lab import task_registry
from legged_lab.runs.folders import load_task_file_of_run
from legged_lab.runs.runner import TrainingStopped, make_runner
from legged_lab.task_registry import TaskOptions
from legged_lab.utils import distributed
from legged_lab.utils.cli import build_parser, fail, parse_args, run_or_exit
from legged_lab.utils.progress import seconds_since_process_start
from legged_lab.utils.startup import STARTUP

SETUP_PHASES = ["robot", "simulator", "first reset", "runner"]  # what train.py's set-up line breaks down


def train(task: str, options: TaskOptions, headless: bool = True, multi_gpu: bool = False) -> None:
    if options.resume:  # a task registered by a user's file that the run recorded
        load_task_file_of_run(task, options)
    info = distributed.rank_info() if multi_gpu else distributed.RankInfo()
    env_cfg, train_cfg = task_registry.get_cfgs(task, options)  # --seed and --set train.seed=N alike
    # before anything is built or printed: a bad --max_iterations or --num_envs fails at once
    task_registry.check_cfgs(task, env_cfg, train_cfg)
    options = distributed.configure(options, train_cfg, info)
    watching = not headless and info.is_main
    if watching:  # the viewer's modules load GLFW: imported only when drawn, a quarter second less start-up
        from legged_lab.viewer.training import FIX as VIEWER_FIX
        from legged_lab.viewer.training import watch_training
        from legged_lab.viewer.window import require_display

        require_display(VIEWER_FIX)  # before anything is built
    options = options.replace(device=options.resolved_device)
    if options.device == "cpu":
        print(f"note: training on the CPU with {env_cfg.env.num_envs} envs and {torch.get_num_threads()} torch "
              "thread(s) (OMP_NUM_THREADS sets them): correct but slow; a CUDA GPU runs thousands of envs "
              "(--device cuda)")
    print(f"task {task_registry.resolve_name(task)}: {env_cfg.env.num_envs} envs on {options.device}"
          + (f", rank {info.rank} of {info.world_size}" if info.world_size > 1 else ""))
    imports_s = seconds_since_process_start()  # Python, torch, Warp and MuJoCo Warp loaded, configs resolved
    start = time.time()
    env, _ = task_registry.make_env(task, options, env_cfg=env_cfg, seed=train_cfg.seed)
    with STARTUP.phase("runner"):
        runner, train_cfg, log_dir = make_runner(env, task, options, train_cfg=train_cfg, write_logs=info.is_main)
    if log_dir is not None:
        started = f"; {imports_s:.1f} s of imports and start-up before it" if imports_s is not None else ""
        print(f"logging to {log_dir}  (set-up took {time.time() - start:.1f} s{started})")
        print(f"set-up: {STARTUP.describe(SETUP_PHASES)}")
    if watching:
        runner.env = watch_training(env)  # the runner steps the env through the viewer
    try:
        runner.learn(train_cfg.runner.max_iterations, init_at_random_ep_len=True)
    except TrainingStopped as stopped:
        print(stopped, flush=True)
        sys.exit(stopped.exit_code)
    if log_dir is not None:
        print(f"done: {log_dir}")


def main(argv=None) -> None:
    parser = build_parser("Train a policy with PPO.")
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__.split("\n\n", 2)[2]  # what a signal and --resume do
    parser.add_argument("--distributed", action="store_true", help="multi-GPU training under torchrun")
    args = parse_args(parser, argv)
    if not args.resume and (args.load_run is not None or args.checkpoint is not None):
        fail("--load_run and --checkpoint choose the checkpoint that --resume continues from: add --resume, or "
             "drop them to train from scratch")
    try:
        run_or_exit(lambda: train(args.task, TaskOptions.from_args(args), args.headless, args.distributed))
    except KeyboardInterrupt:  # before training began: nothing to save
        print("interrupted before training began; no checkpoint saved", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
