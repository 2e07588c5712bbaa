"""Write a task's compiled scene (robot, floor, motors, camera) as MJCF for MuJoCo's own viewer.

    python scripts/export_mjcf.py --task=anymal_flat -o anymal_c.xml
    python -m mujoco.viewer --mjcf=anymal_c.xml
"""

from __future__ import annotations

from legged_lab.robots.description import build_robot, export_mjcf
from legged_lab.tasks import registry
from legged_lab.utils.cli import build_parser, parse_args, run_or_exit


def export(args) -> None:
    env_cfg, train_cfg = registry.get_cfgs(args.task)
    registry.update_cfgs_from_args(env_cfg, train_cfg, args)
    robot = build_robot(env_cfg.asset, env_cfg.sim, env_cfg.terrain, env_cfg.viewer.camera_distance)
    path = export_mjcf(robot, args.output or f"{registry.resolve_name(args.task)}.xml")
    m = robot.model
    print(f"wrote {path}: {m.nbody - 1} bodies, {m.njnt} joints, {m.nu} motors, {m.ngeom} geoms")


def main(argv=None) -> None:
    parser = build_parser("Export a task's scene as MJCF.")
    parser.add_argument("-o", "--output", help="MJCF file to write (default: <task>.xml)")
    args = parse_args(parser, argv)
    run_or_exit(lambda: export(args))


if __name__ == "__main__":
    main()
