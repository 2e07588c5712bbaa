"""Record an actuator log: run a task with a simulated drive ("motor_model") and keep every physics substep's
target, joint position, joint velocity and torque (the format of docs/actuator_networks.md).

    python scripts/record_actuator_log.py --task=anymal_flat --out logs/actuator_logs/anymal_c.npz
    python scripts/record_actuator_log.py --task=anymal_flat --load_run <run> --out walk.npz    # a policy acts
    python scripts/record_actuator_log.py --task=anymal_flat --actuator mlp \\
        --set control.actuator_network=anymal_c_mlp.pt --out mlp.npz --compare logs/actuator_logs/anymal_c.npz

Without --load_run the actions are excitation signals around the default pose (legged_lab.actuators.excitation:
random steps in half the worlds, a chirp in the other half, --amplitude in action units). The robots stand on the
ground as the task has them (falls reset them, which the log marks as series starts); domain randomization and
pushes are off, so that two recordings with the same --seed differ only in their actuator. --compare prints how
far this recording's joint positions are from another log's of the same length (the closed-loop check of a
fitted network against the drive it imitates).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from legged_lab import task_registry
from legged_lab.actuators import ACTUATORS
from legged_lab.actuators.excitation import excitation
from legged_lab.actuators.figures import plot_joint_positions
from legged_lab.actuators.fitting import rms
from legged_lab.actuators.log import ActuatorLog
from legged_lab.actuators.recording import ActuatorRecorder
from legged_lab.runs.trained import load_trained
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import (
    TRAINING_FLAGS,
    build_parser,
    fail,
    non_negative_float,
    parse_args,
    positive_float,
    run_or_exit,
)
from legged_lab.utils.progress import Progress


def prepare(env_cfg, args) -> None:
    """The recording's settings: the chosen actuator, no randomization, pushes or observation noise."""
    env_cfg.control.actuator = args.actuator
    env_cfg.domain_rand.randomize_friction = False
    env_cfg.domain_rand.randomize_base_mass = False
    env_cfg.domain_rand.push_robots = False
    env_cfg.noise.add_noise = False


def build_env(args):
    """(env, policy or None): the task's env with the recording's settings, and the run's policy if asked."""
    options = TaskOptions.from_args(args)
    if args.load_run is not None:
        trained = load_trained(args.task, options, prepare_env_cfg=lambda cfg: prepare(cfg, args))
        return trained.env, trained.policy
    env_cfg, train_cfg = task_registry.get_cfgs(args.task, options)
    prepare(env_cfg, args)
    env, _ = task_registry.make_env(args.task, options, env_cfg=env_cfg, seed=train_cfg.seed)
    return env, None


def compare(log: ActuatorLog, out: Path, path: str, label: str) -> None:
    """Print the RMS difference of joint positions and torques between ``log`` and the log at ``path``, and plot
    the first world's first joints of both (``out`` with _compare.png)."""
    other = ActuatorLog.load(path)
    if other.q.shape != log.q.shape:
        fail(f"--compare {path}: {other.q.shape[0]} rows x {other.q.shape[1]} columns, this recording "
             f"{log.q.shape[0]} x {log.q.shape[1]}: record both with the same --task, --num_envs and --seconds")
    second = min(log.num_steps, int(round(1.0 / log.dt)))
    print(f"compared with {path}: joint positions differ by {rms(log.q[:second] - other.q[:second]):.4f} rad RMS in "
          f"the first second, {rms(log.q - other.q):.4f} rad over the whole recording (its joints' RMS excursion "
          f"about their mean: {rms(other.q - other.q.mean(axis=0)):.4f} rad); torques by "
          f"{rms(log.tau[:second] - other.tau[:second]):.3f} and {rms(log.tau - other.tau):.3f} N m RMS")
    figure = plot_joint_positions({Path(path).stem: other, label: log}, out.with_name(f"{out.stem}_compare.png"))
    print(f"plot: {figure}")


def record(args) -> None:
    env, policy = build_env(args)
    steps = max(1, int(round(args.seconds / env.dt)))
    rows = steps * env.cfg.control.decimation
    recorder = env.actuator = ActuatorRecorder(env.actuator, rows)
    actions = None
    if policy is None:
        actions = torch.from_numpy(excitation(steps, env.num_envs, env.num_actions, env.dt, args.amplitude,
                                              seed=args.seed if args.seed is not None else 0)).to(env.device)
    what = "the policy" if policy is not None else f"excitation of amplitude {args.amplitude}"
    print(f"recording {env.num_envs} worlds x {len(recorder.drive.names)} joints with the {args.actuator!r} "
          f"actuator, {args.seconds:g} s ({rows} physics steps of {env.cfg.sim.dt * 1e3:g} ms), {what}")
    obs = env.get_observations()
    shown = Progress(steps, "recording")
    with torch.inference_mode():
        for t in range(steps):
            obs, _, _, _ = env.step(policy(obs) if policy is not None else actions[t])
            shown.advance()
    log = recorder.log()
    out = log.save(args.out)
    restarts = int(log.episode_start[1:].any(axis=1).sum())
    print(f"wrote {out}: {log.num_steps} rows x {len(log.joint_names)} columns, torque RMS "
          f"{np.sqrt(np.mean(log.tau ** 2)):.2f} N m, {restarts} rows where a world restarted")
    if args.compare:
        compare(log, out, args.compare, f"{out.stem} ({args.actuator})")


def main(argv=None) -> None:
    p = build_parser(__doc__.splitlines()[0], without=(*TRAINING_FLAGS, "--headless"))
    p.add_argument("--out", required=True, help="log file to write: .npz or .csv")
    p.add_argument("--seconds", type=positive_float, default=20.0, help="simulated seconds to record")
    p.add_argument("--amplitude", type=non_negative_float, default=1.0,
                   help="excitation amplitude, action units (x action_scale)")
    p.add_argument("--actuator", default="motor_model", help="the actuator to record (default: the motor model)")
    p.add_argument("--compare", help="a log to compare this recording's joint positions and torques with")
    p.set_defaults(num_envs=32)
    args = parse_args(p, argv)
    if args.actuator not in ACTUATORS:
        fail(f"--actuator {args.actuator!r} is not an actuator; known: {', '.join(sorted(ACTUATORS))}")
    if Path(args.out).suffix not in (".npz", ".csv"):
        fail(f"--out {args.out}: write a .npz or .csv file")
    if args.compare and not Path(args.compare).is_file():  # before the recording, not after it
        fail(f"--compare {args.compare} not found: pass a log that scripts/record_actuator_log.py wrote")
    run_or_exit(lambda: record(args))


if __name__ == "__main__":
    main()
