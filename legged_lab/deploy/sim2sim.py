"""Sim-to-sim: the same policy over the same scripted commands in MuJoCo Warp (the env, one world) and in plain
MuJoCo (the bundle alone: its ONNX policy through onnxruntime, its MJCF, its contract's control loop), side by
side: command tracking, falls, torques, power, base height and the height of the bodies a task is judged by
(CubeBot's corner), as a table, a JSON record and a plot.

Both start from the env's reset state of world 0 (the default pose at the task's start height, at rest; the
task's own start distribution where it randomizes more, e.g. CubeBot's orientation). The env runs without
noise, pushes or randomization and with the script's command written into every step; a fall (a contact on a
termination body) resets it, and plain MuJoCo, which counts the same falls, restarts from the same start state.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import torch

from legged_lab.deploy.bundle import Bundle
from legged_lab.deploy.mujoco_robot import MujocoRobot, OnnxPolicy, Perturbation
from legged_lab.deploy.state import quat_rotate_inverse
from legged_lab.utils.plots import plot_traces
from legged_lab.utils.progress import Progress

# The scripted commands: a label and, per command (lin_vel_x, lin_vel_y, ang_vel_yaw), a fraction of the range's
# bound on that side (0.5: half the range's maximum; -0.5: half its minimum).
SCRIPT = (
    ("stand", (0.0, 0.0, 0.0)),
    ("forward", (0.5, 0.0, 0.0)),
    ("fast forward", (1.0, 0.0, 0.0)),
    ("backward", (-0.5, 0.0, 0.0)),
    ("sideways", (0.0, 0.5, 0.0)),
    ("turn left", (0.0, 0.0, 0.5)),
    ("forward, turning right", (0.5, 0.0, -0.5)),
    ("stand", (0.0, 0.0, 0.0)),
)
SIMULATORS = ("MuJoCo Warp", "MuJoCo")


@dataclasses.dataclass
class Segment:
    label: str
    command: np.ndarray  # (3,) lin_vel_x, lin_vel_y, ang_vel_yaw
    start: int  # control step
    steps: int


def command_script(contract: dict, segment_s: float, duration_s: float) -> list[Segment]:
    """SCRIPT in the contract's command ranges, ``segment_s`` per command; a task without commands gets one
    segment of ``duration_s``."""
    dt = contract["control"]["dt"]
    names = contract["commands"]["names"]
    steps = max(1, int(round(segment_s / dt)))
    if not names:
        return [Segment("no command", np.zeros(3), 0, max(1, int(round(duration_s / dt))))]
    segments = []
    for i, (label, fractions) in enumerate(SCRIPT):
        command = np.zeros(3)
        for j, name in enumerate(names):
            low, high = contract["commands"]["ranges"][name]
            command[j] = fractions[j] * (high if fractions[j] > 0 else -low)
        segments.append(Segment(label, command, i * steps, steps))
    return segments


def script_duration(env_cfg, segment_s: float) -> float:
    """Seconds the script runs for the task of ``env_cfg``: one segment per SCRIPT command, or (no commands)
    one episode."""
    return len(SCRIPT) * segment_s if env_cfg.commands.num_commands else float(env_cfg.env.episode_length_s)


def prepare_env_cfg(env_cfg, duration_s: float) -> None:
    """The env as sim2sim compares it: one world, no randomization, the start at rest in the default pose, the
    commands left to the script (no resampling, no heading), episodes longer than the script."""
    env_cfg.env.num_envs = 1
    env_cfg.env.episode_length_s = duration_s + 1.0
    env_cfg.domain_rand.randomize_friction = False
    env_cfg.domain_rand.randomize_base_mass = False
    env_cfg.domain_rand.push_robots = False
    env_cfg.noise.add_noise = False
    env_cfg.init_state.joint_pos_scale_range = [1.0, 1.0]
    env_cfg.init_state.base_vel_range = [0.0, 0.0]
    env_cfg.init_state.joint_vel_range = [0.0, 0.0]
    env_cfg.commands.heading_command = False
    env_cfg.commands.resampling_time = duration_s + 1.0


@dataclasses.dataclass
class Trace:
    """Per control step of one simulator (after the step)."""

    command: list = dataclasses.field(default_factory=list)
    lin_vel: list = dataclasses.field(default_factory=list)  # base frame
    yaw_rate: list = dataclasses.field(default_factory=list)
    base_height: list = dataclasses.field(default_factory=list)
    torques: list = dataclasses.field(default_factory=list)
    dof_vel: list = dataclasses.field(default_factory=list)
    fell: list = dataclasses.field(default_factory=list)
    body_heights: list = dataclasses.field(default_factory=list)  # one per judged body

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=np.float64) for k, v in dataclasses.asdict(self).items()}


def commands_per_step(segments: list[Segment]) -> np.ndarray:
    return np.concatenate([np.repeat(s.command[None], s.steps, axis=0) for s in segments])


def body_ids(model: mujoco.MjModel, names: list[str]) -> list[int]:
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in names]
    missing = [name for name, i in zip(names, ids, strict=True) if i < 0]
    if missing:
        raise ValueError(f"no body named {', '.join(missing)} in the model")
    return ids


def run_warp(env, policy, commands: np.ndarray, judged_bodies: list[str],
             on_step: Callable[[], None] = lambda: None) -> Trace:
    """The env (world 0) under ``policy`` (rsl-rl's actor) with ``commands`` (steps, 3) written every step.
    ``judged_bodies``: bodies of the env's model whose heights are recorded; ``on_step`` is called after each."""
    trace = Trace()
    bodies = body_ids(env.mj_model, judged_bodies)
    with torch.inference_mode():
        for command in commands:
            if env.commands.shape[1]:
                env.commands[:, :3] = torch.as_tensor(command, dtype=torch.float32, device=env.device)
                env.compute_observations()
            env.step(policy(env.get_observations()))
            trace.command.append(command)
            trace.lin_vel.append(env.base_lin_vel[0].cpu().numpy().copy())  # (on the CPU, .cpu() is a view)
            trace.yaw_rate.append(float(env.base_ang_vel[0, 2]))
            trace.base_height.append(float(env.root_pos[0, 2]))
            trace.torques.append(env.torques[0].cpu().numpy().copy())
            trace.dof_vel.append(env.dof_vel[0].cpu().numpy().copy())
            trace.fell.append(bool(env.reset_buf[0]) and not bool(env.time_out_buf[0]))
            trace.body_heights.append(env.body_pos[0, bodies, 2].cpu().numpy().copy())
            on_step()
    return trace


def run_mujoco(robot: MujocoRobot, policy: OnnxPolicy, commands: np.ndarray, start: tuple,
               judged_bodies: list[str], on_step: Callable[[], None] = lambda: None) -> Trace:
    """Plain MuJoCo from the state ``start`` (qpos, qvel) with ``commands``; a fall restarts it from there.
    ``judged_bodies``: bodies of the bundle's MJCF whose heights are recorded; ``on_step`` is called after each
    step."""
    trace = Trace()
    bodies = body_ids(robot.model, judged_bodies)
    robot.reset(*start)
    for command in commands:
        robot.step(policy(robot.observation(command)))
        s = robot.state(command)
        trace.command.append(command)
        trace.lin_vel.append(quat_rotate_inverse(s.root_quat, s.lin_vel_w))
        trace.yaw_rate.append(float(s.ang_vel_b[2]))
        trace.base_height.append(float(s.root_pos[2]))
        trace.torques.append(robot.torques.copy())
        trace.dof_vel.append(s.dof_vel)
        trace.body_heights.append(robot.data.xpos[bodies, 2].copy())
        fell = robot.fallen()
        trace.fell.append(fell)
        if fell:
            robot.reset(*start)
        on_step()
    return trace


def summarize(trace: Trace, segments: list[Segment], torque_limit: np.ndarray, commanded: bool,
              judged: list[str]) -> dict:
    """Whole-run metrics and, per segment, the mean measured velocities over its second half. ``judged``: the
    labels of the trace's body heights, each reported as its mean over the run's second half (evaluate.py's
    measure: CubeBot swings its corner up in the first)."""
    a = trace.arrays()
    tau = np.abs(a["torques"])
    out = {}
    if commanded:
        out["lin_vel_error (m/s)"] = float(np.linalg.norm(a["command"][:, :2] - a["lin_vel"][:, :2], axis=1).mean())
        out["yaw_rate_error (rad/s)"] = float(np.abs(a["command"][:, 2] - a["yaw_rate"]).mean())
    out["falls"] = int(a["fell"].sum())
    out["mean |torque| (N m)"] = float(tau.mean())
    out["peak |torque| (N m)"] = float(tau.max())
    limited = np.isfinite(torque_limit)
    out["torque at its limit (%)"] = float(100.0 * (tau[:, limited] >= 0.99 * torque_limit[limited]).mean()) \
        if limited.any() else 0.0
    out["mean power (W)"] = float(np.abs(a["torques"] * a["dof_vel"]).sum(axis=1).mean())
    out["mean base height (m)"] = float(a["base_height"].mean())
    for i, label in enumerate(judged):
        out[f"{label}, 2nd half (m)"] = float(a["body_heights"][len(a["body_heights"]) // 2:, i].mean())
    measured = []
    for s in segments:
        half = slice(s.start + s.steps // 2, s.start + s.steps)
        measured.append([float(a["lin_vel"][half, 0].mean()), float(a["lin_vel"][half, 1].mean()),
                         float(a["yaw_rate"][half].mean()), float(a["base_height"][half].mean())])
    return {"metrics": out, "segments": measured}


def format_report(result: dict) -> str:
    """The comparison as text: a table of metrics and one of the segments' tracking."""
    sims = result["simulators"]
    lines = [f"sim2sim: {result['task']}, {Path(result['checkpoint']).name}, {result['duration_s']:g} s; "
             f"plain MuJoCo perturbed by: {result['perturbation']['description']}"]
    width = 28
    lines.append(f"{'quantity':<{width}}" + "".join(f"{name:>14}" for name in sims))
    for key in result[sims[0]]["metrics"]:
        values = [result[name]["metrics"][key] for name in sims]
        lines.append(f"{key:<{width}}" + "".join(f"{v:>14d}" if isinstance(v, int) else f"{v:>14.3f}" for v in values))
    if not result["commands"]:
        return "\n".join(lines)
    lines.append("")
    lines.append("means over the second half of each command:")
    lines.append(f"{'command':<24}{'vx, vy, yaw':>20}" + "".join(f"{name + ' vx, vy, yaw, z':>32}" for name in sims))
    for i, seg in enumerate(result["segments"]):
        cmd = " ".join(f"{v:+.2f}" for v in seg["command"])
        cells = "".join(f"{' '.join(f'{v:+.2f}' for v in result[name]['segments'][i]):>32}" for name in sims)
        lines.append(f"{seg['label']:<24}{cmd:>20}{cells}")
    return "\n".join(lines)


def plot_comparison(traces: dict[str, Trace], dt: float, path: Path, title: str, commanded: bool,
                    judged: list[str]) -> Path:
    arrays = {name: t.arrays() for name, t in traces.items()}
    first = next(iter(arrays.values()))
    panels: dict[str, dict[str, np.ndarray]] = {}
    if commanded:
        for label, key, column, cmd in (("forward velocity (m/s)", "lin_vel", 0, 0),
                                        ("sideways velocity (m/s)", "lin_vel", 1, 1),
                                        ("yaw rate (rad/s)", "yaw_rate", None, 2)):
            panels[label] = {name: a[key][:, column] if column is not None else a[key] for name, a in arrays.items()}
            panels[label]["cmd"] = first["command"][:, cmd]  # last: the simulators keep their colours in every panel
    panels["base height (m)"] = {name: a["base_height"] for name, a in arrays.items()}
    for i, label in enumerate(judged):
        panels[f"{label} (m)"] = {name: a["body_heights"][:, i] for name, a in arrays.items()}
    panels["mean |joint torque| (N m)"] = {name: np.abs(a["torques"]).mean(axis=1) for name, a in arrays.items()}
    panels["mean |joint speed| (rad/s)"] = {name: np.abs(a["dof_vel"]).mean(axis=1) for name, a in arrays.items()}
    return plot_traces(panels, dt, path, title=title)


def compare(env, policy, bundle: Bundle, task: str, checkpoint: Path, segment_s: float, duration_s: float,
            perturbation: Perturbation | None = None, progress: Callable[[str], None] | None = None
            ) -> tuple[dict, dict[str, Trace]]:
    """Run the script in both simulators; returns the JSON-able result and the traces. ``progress`` (e.g. print)
    gets a line, with the time left, at every tenth of the steps of both."""
    contract = bundle.contract
    perturbation = perturbation or Perturbation()
    segments = command_script(contract, segment_s, duration_s)
    commands = commands_per_step(segments)
    env.reset()
    start = (env.sim.qpos[0].cpu().numpy().astype(np.float64), env.sim.qvel[0].cpu().numpy().astype(np.float64))
    robot = MujocoRobot(bundle, perturbation)
    judged = env.report.judged_bodies()
    names = list(judged.values())
    shown = Progress(2 * len(commands), f"running the script in {' and then '.join(SIMULATORS)}",
                     emit=progress or (lambda line: None))
    traces = {SIMULATORS[0]: run_warp(env, policy, commands, names, shown.advance),
              SIMULATORS[1]: run_mujoco(robot, OnnxPolicy(bundle), commands, start, names, shown.advance)}
    commanded = bool(contract["commands"]["names"])
    result = {"task": task, "checkpoint": str(checkpoint), "bundle": str(bundle.folder),
              "duration_s": len(commands) * contract["control"]["dt"], "commands": contract["commands"]["names"],
              "judged_bodies": judged,
              "perturbation": {**dataclasses.asdict(perturbation), "description": perturbation.describe()},
              "simulators": list(SIMULATORS),
              "segments": [{"label": s.label, "command": s.command.tolist(), "start_step": s.start,
                            "steps": s.steps} for s in segments]}
    for name, trace in traces.items():
        result[name] = summarize(trace, segments, robot.torque_limit, commanded, list(judged))
    return result, traces


def write_report(result: dict, traces: dict[str, Trace], dt: float, stem: Path) -> tuple[Path, Path]:
    """``<stem>.json`` (the result) and ``<stem>.png`` (the plot)."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    json_path = stem.with_suffix(".json")
    json_path.write_text(json.dumps(result, indent=2))
    title = f"{result['task']} {Path(result['checkpoint']).name}: MuJoCo Warp vs MuJoCo " \
            f"(perturbation: {result['perturbation']['description']})"
    png = plot_comparison(traces, dt, stem.with_suffix(".png"), title, bool(result["commands"]),
                          list(result["judged_bodies"]))
    return json_path, png
