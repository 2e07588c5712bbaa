"""Stand a task's robot on the floor at its default pose under its configured drive and judge whether it stands.

    python scripts/stand_check.py --task=anymal_flat
    python scripts/stand_check.py --task=a1_flat --seconds 4 --set control.stiffness.joint=40

The second test of a new robot, after dof_test.py: one world on the CPU (--device to change), at rest (no
noise, pushes or randomization), zero actions for --seconds, so that P control holds the default angles.
Prints the weight share on the feet, the non-foot bodies that touch the ground, the base height against the
start height (and rewards.base_height_target where the task sets it), the largest joint drift from the
default angles, whether it fell, the verdict and the likely fix (legged_lab/robots/stand_check.py says how
each is judged). Exit code 0: it stands; 1: it does not stand; 2: a mistake on the command line or in the
config.
"""

from __future__ import annotations

import sys

from legged_lab import task_registry
from legged_lab.robots.stand_check import DEFAULT_SECONDS, at_rest, check_standable, format_report, stand_check
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import LOADING_FLAGS, TRAINING_FLAGS, build_parser, parse_args, positive_float, run_or_exit


def check(args) -> bool:
    """Build the task's env at rest, stand it, print the report; whether every world stands."""
    task = task_registry.resolve_name(args.task)
    options = TaskOptions.from_args(args)
    options = options.replace(device=options.device or "cpu", num_envs=1)
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    at_rest(task_registry.get_task(task).env_class, env_cfg, args.seconds)
    task_registry.apply_options(env_cfg, train_cfg, options)  # --set wins over the check's settings
    check_standable(env_cfg, args.seconds)
    task_registry.check_cfgs(task, env_cfg, train_cfg)
    env, _ = task_registry.make_env(task, options, env_cfg=env_cfg, seed=train_cfg.seed)
    results = stand_check(env, args.seconds, progress=True)
    for w, result in enumerate(results):
        print(format_report(result, task if len(results) == 1 else f"{task}, world {w}"))
    return all(r.stands for r in results)


def main(argv=None) -> None:
    parser = build_parser("Stand a task's robot at its default pose and say whether it stands "
                          "(exit 0: it stands, 1: it does not).",
                          without=(*TRAINING_FLAGS, *LOADING_FLAGS, "--num_envs", "--headless", "--seed", "--device"))
    parser.add_argument("--device", type=str, help="cpu, cuda or cuda:N (default: cpu, where one world runs fastest)")
    parser.add_argument("--seconds", type=positive_float, default=DEFAULT_SECONDS,
                        help=f"simulated time at the default pose (s, default {DEFAULT_SECONDS:g})")
    args = parse_args(parser, argv)
    stands = run_or_exit(lambda: check(args))
    sys.exit(0 if stands else 1)


if __name__ == "__main__":
    main()
