"""Drive every joint of a task's robot on its own, in the air, and flag what looks wrong.

    python scripts/dof_test.py --task=cubebot
    python scripts/dof_test.py --task=anymal_flat --device cpu --video --seconds_per_joint 2.0

The first test of a new robot (Isaac Gym's dof_control example, the CubeBot write-up's first step):
the robot hangs on a fixed base, each actuated joint follows a position sweep (P control), a speed
ramp (V) or a torque ramp (T) through the task's own controller while the others hold. Prints a
table per joint (commanded and reached range, max |torque|, tracking error, flags hits_limit /
does_not_move / wrong_direction) and writes dof_test.png, dof_test.json and, with --video,
dof_test.mp4 into --output (default: logs/dof_test/<task>/).
"""

from __future__ import annotations

from legged_lab.utils.render import select_gl_backend

select_gl_backend()  # before mujoco is imported

from pathlib import Path  # noqa: E402

from legged_lab import task_registry  # noqa: E402
from legged_lab.robots.dof_test import format_table, run_dof_test  # noqa: E402
from legged_lab.runs.folders import DEFAULT_LOG_ROOT  # noqa: E402
from legged_lab.task_registry import TaskOptions  # noqa: E402
from legged_lab.utils.cli import TRAINING_FLAGS, build_parser, output_folder, parse_args, positive_float, run_or_exit  # noqa: E402


def dof_test(args) -> dict:
    task = task_registry.resolve_name(args.task)
    options = TaskOptions.from_args(args)
    env_cfg, _ = task_registry.get_cfgs(task, options)  # --set overrides (e.g. a gain) apply
    output = Path(args.output) if args.output else Path(args.log_root or DEFAULT_LOG_ROOT) / "dof_test" / task
    result = run_dof_test(env_cfg, device=options.resolved_device, seconds_per_joint=args.seconds_per_joint,
                          output=output, video=args.video, name=task, progress=lambda line: print(line, flush=True))
    print(format_table(result))
    for note in result["notes"]:
        print(f"note: {note}")
    for kind, path in result["files"].items():
        print(f"{kind}: {path}")
    return result


def main(argv=None) -> None:
    parser = build_parser("Sweep every joint of a task's robot on its own and flag problems.",
                          without=(*TRAINING_FLAGS, "--experiment_name", "--load_run", "--checkpoint",
                                   "--headless"))
    parser.add_argument("--video", action="store_true", help="also write dof_test.mp4")
    parser.add_argument("--output", type=output_folder, help="output folder (default: logs/dof_test/<task>/)")
    parser.add_argument("--seconds_per_joint", type=positive_float, default=2.0,
                        help="length of each joint's sweep (s)")
    args = parse_args(parser, argv)
    run_or_exit(lambda: dof_test(args))


if __name__ == "__main__":
    main()
