"""Write a task's compiled scene (robot, ground, motors, camera, options) as MJCF for plain MuJoCo.

    python scripts/export_mjcf.py --task=anymal_flat -o anymal_c.xml
    python scripts/export_mjcf.py --task=anymal_flat -o anymal_c_pd.xml --position_actuators
    python -m mujoco.viewer --mjcf=anymal_c_pd.xml        # then load the keyframe "home" (Simulation > Key)

The scene has a keyframe "home": the task's default pose resting on the ground. Its joints are driven by
torque motors, which the task's PD law (in legged_lab's simulator, or a controller of your own) feeds; with
--position_actuators they are MuJoCo position actuators with the task's gains (velocity actuators for a
velocity-controlled task), forces clipped to the effort limits, so that the model holds its pose on its own.
"""

from __future__ import annotations

from legged_lab import task_registry
from legged_lab.deploy.scene import KEYFRAME, write_scene
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import LOADING_FLAGS, TRAINING_FLAGS, build_parser, output_file, parse_args, run_or_exit


def export(args) -> None:
    options = TaskOptions.from_args(args)
    options = options.replace(device=options.device or "cpu")
    env_cfg, train_cfg = task_registry.get_cfgs(args.task, options)
    env_cfg.env.num_envs = 1  # the env resolves the joint tables (default angles, gains, limits)
    env, _ = task_registry.make_env(args.task, options, env_cfg=env_cfg, seed=train_cfg.seed)
    path = write_scene(env, args.output or f"{task_registry.resolve_name(args.task)}.xml",
                       "pd" if args.position_actuators else "motor")
    m = env.mj_model
    kind = "PD actuators" if args.position_actuators else "torque motors"
    print(f"wrote {path}: {m.nbody - 1} bodies, {m.njnt} joints, {m.nu} {kind}, {m.ngeom} geoms, "
          f"keyframe '{KEYFRAME}'")


def main(argv=None) -> None:
    parser = build_parser("Export a task's scene as MJCF.",
                          without=(*TRAINING_FLAGS, *LOADING_FLAGS, "--num_envs", "--headless"))
    parser.add_argument("-o", "--output", type=output_file(".xml"), help="MJCF file to write (default: <task>.xml)")
    parser.add_argument("--position_actuators", action="store_true",
                        help="drive the joints with MuJoCo actuators holding the task's gains, not torque motors")
    args = parse_args(parser, argv)
    run_or_exit(lambda: export(args))


if __name__ == "__main__":
    main()
