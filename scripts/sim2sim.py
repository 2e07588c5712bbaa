"""Sim-to-sim: a trained policy in plain MuJoCo (from its exported bundle alone) next to MuJoCo Warp.

    python scripts/sim2sim.py --task=anymal_flat                        # newest run, newest checkpoint
    python scripts/sim2sim.py --task=anymal_flat --load_run <run> --friction 0.5 --latency 0.01
    python scripts/sim2sim.py --task=cubebot --load_run <run> --added_mass 0.2

Exports the checkpoint's bundle into the run's exported/ folder (as play.py does), runs the scripted
commands in both simulators and prints the comparison; writes sim2sim/sim2sim_<it>[_<tag>].json and .png
into the run's folder. The perturbations act on plain MuJoCo only: MuJoCo Warp is the nominal reference.
See docs/deploy.md.
"""

from __future__ import annotations

from legged_lab import task_registry
from legged_lab.deploy import sim2sim
from legged_lab.deploy.bundle import export_bundle, load_bundle
from legged_lab.deploy.mujoco_robot import Perturbation, check_added_mass
from legged_lab.robots.model import ROOT_BODY
from legged_lab.runs.folders import checkpoint_iteration
from legged_lab.runs.trained import load_trained
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import (
    TRAINING_FLAGS,
    build_parser,
    finite_float,
    non_negative_float,
    parse_args,
    positive_float,
    run_or_exit,
)


def run(args) -> None:
    duration = {}

    def prepare(env_cfg):
        duration["s"] = sim2sim.script_duration(env_cfg, args.segment_s)
        sim2sim.prepare_env_cfg(env_cfg, duration["s"])

    trained = load_trained(args.task, TaskOptions.from_args(args).replace(num_envs=1), prepare_env_cfg=prepare)
    task = task_registry.resolve_name(args.task)
    check_added_mass(float(trained.env.mj_model.body_mass[ROOT_BODY]), args.added_mass)  # before anything is written
    folder = export_bundle(trained.env, trained.policy, trained.run_dir / "exported", task, trained.checkpoint)
    print(f"exported the bundle to {folder}")
    perturbation = Perturbation(friction=args.friction, added_mass=args.added_mass, latency=args.latency,
                                push_interval=args.push_interval, push_velocity=args.push_velocity,
                                seed=args.seed or 0)
    bundle = load_bundle(folder)
    result, traces = sim2sim.compare(trained.env, trained.policy, bundle, task, trained.checkpoint, args.segment_s,
                                     duration["s"], perturbation, progress=lambda line: print(line, flush=True))
    print(sim2sim.format_report(result))
    it = checkpoint_iteration(trained.checkpoint)
    tag = f"_{args.tag}" if args.tag else ""
    json_path, png = sim2sim.write_report(result, traces, bundle.contract["control"]["dt"],
                                          trained.run_dir / "sim2sim" / f"sim2sim_{it}{tag}")
    print(f"table: {json_path}  plot: {png}")


def main(argv=None) -> None:
    parser = build_parser("Run a trained policy in plain MuJoCo next to MuJoCo Warp.",
                          without=(*TRAINING_FLAGS, "--num_envs", "--headless"))  # one world in each simulator
    parser.add_argument("--segment_s", type=positive_float, default=2.5,
                        help="seconds per scripted command (default 2.5)")
    parser.add_argument("--friction", type=positive_float, default=1.0,
                        help="plain MuJoCo: multiply every friction by this")
    parser.add_argument("--added_mass", type=finite_float, default=0.0, help="plain MuJoCo: kg added to the base")
    parser.add_argument("--latency", type=non_negative_float, default=0.0,
                        help="plain MuJoCo: s from policy output to targets")
    parser.add_argument("--push_interval", type=non_negative_float, default=0.0,
                        help="plain MuJoCo: s between pushes (0: none)")
    parser.add_argument("--push_velocity", type=non_negative_float, default=0.0,
                        help="plain MuJoCo: a push sets the base's x, y velocity to U(-this, this) m/s")
    parser.add_argument("--tag", default="", help="suffix of the output files (e.g. low_friction)")
    args = parse_args(parser, argv)
    run_or_exit(lambda: run(args))


if __name__ == "__main__":
    main()
