"""Joint-by-joint test of a robot and its controller (Isaac Gym's dof_control example).

The CubeBot write-up's first test of a new robot: before training anything, drive every actuated
joint on its own through its range and look at what it does. The robot hangs in the air on a fixed
base (``asset.fix_base_link``), lifted ``lift`` metres above the world origin and with floor contact
switched off, so nothing but gravity, its joint limits and the controller act on it. The control is
the task's own: its actuator (``control.actuator``), built from the same joint drive as LeggedRobot's
(control type, per-joint gains matched by name, torque limits from the URDF efforts, ``joint_drive``),
and its decimation, on the task's Simulator.

Worlds run in parallel, one per actuated joint: in world ``j`` joint ``j`` follows the test signal
and every other joint is held at its default angle (P) or at zero speed / torque (V, T). So each
joint is tested alone, as when testing them in turn, in the time of one. One more world holds every
joint: the motion a joint makes there (sagging or swinging under gravity) is not a response to the
command, so the flags judge the motion relative to that held run.

The test signal, over ``seconds_per_joint`` after a short settle at the default pose, is a smooth
ramp-hold profile 0 -> +1 -> hold -> -1 -> hold -> 0, scaled per control type:

- P: target position from the default angle up to the upper end of the range, down to the lower
  end and back (finite URDF limits less a 5 % margin; unlimited joints: default +- 1.5 rad);
- V: target speed 0 -> +max -> -max -> 0, max = action_scale (times clip_actions when below 1);
- T: torque 0 -> +limit -> -limit -> 0 (the URDF effort; action_scale where it has none).

Per joint it flags ``hits_limit`` (reached position within 2 % of a finite range end, or torque at
its limit for more than 20 % of the sweep under P/V), ``does_not_move`` (reached position range (P)
or speed range (V) under 10 % of the commanded range; under T, less than 0.05 rad of motion) and
``wrong_direction`` (a joint that moves, with commanded and reached signal anti-correlated: position
for P, speed for V, acceleration for T). Both judge the response: the reached signal less the held run's.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from legged_lab.actuators import make_actuator
from legged_lab.actuators.control_step import step_control
from legged_lab.robots.model import ROOT_BODY, build_robot
from legged_lab.robots.selection import joint_drive, match_by_name
from legged_lab.scene import build_scene
from legged_lab.sim.simulator import Simulator
from legged_lab.utils.plots import pyplot, save_figure
from legged_lab.utils.progress import Progress

RANGE_MARGIN = 0.05  # P sweeps stop this fraction of the range short of each URDF limit
UNLIMITED_AMPLITUDE = 1.5  # rad either side of the default for joints without finite limits
LIMIT_BAND = 0.02  # reached within this fraction of the range from an end: hits_limit
SATURATION_FRACTION = 0.2  # torque at its limit for more than this fraction of the sweep: hits_limit
SATURATION_LEVEL = 0.99  # |torque| at or above this fraction of the limit counts as saturated
MOVE_FRACTION = 0.1  # reached range below this fraction of the commanded range: does_not_move
T_MIN_MOTION = 0.05  # rad: under torque control, less motion than this is does_not_move
T_LIMIT_BAND = 0.05  # T: steps this close (fraction of the range) to a limit do not count for direction
DEFAULT_LIFT = 1.0  # m above the world origin for the fixed root
DEFAULT_SETTLE_S = 0.25  # s at the default pose before the sweep (not recorded)
VIDEO_MAX_FPS = 30.0  # the video renders every n-th control step to stay at or below this

# (phase, level) knots of the test signal, joined by cosine ease-in/out segments.
PROFILE_KNOTS = ((0.0, 0.0), (0.2, 1.0), (0.35, 1.0), (0.65, -1.0), (0.8, -1.0), (1.0, 0.0))

FLAGS = ("hits_limit", "does_not_move", "wrong_direction")
UNITS = {
    "P": {"command": "rad", "reached": "rad", "reached_signal": "position"},
    "V": {"command": "rad/s", "reached": "rad/s", "reached_signal": "velocity"},
    "T": {"command": "N m", "reached": "rad/s", "reached_signal": "velocity"},
}


def profile(num_steps: int) -> np.ndarray:
    """The unit test signal in [-1, 1], sampled at the end of each of ``num_steps`` control steps."""
    s = (np.arange(num_steps) + 1.0) / num_steps
    out = np.zeros(num_steps)
    for (s0, v0), (s1, v1) in zip(PROFILE_KNOTS[:-1], PROFILE_KNOTS[1:], strict=True):
        inside = (s > s0) & (s <= s1)
        u = (s[inside] - s0) / (s1 - s0)
        out[inside] = v0 + (v1 - v0) * (1.0 - np.cos(np.pi * u)) / 2.0
    return out


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    if len(a) < 2 or np.std(a) < 1e-12 or np.std(b) < 1e-12:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def _finite_or_none(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return _finite_or_none(float(obj))
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def build_test_sim(env_cfg, device: str, num_worlds: int | None = None, lift: float = DEFAULT_LIFT):
    """The task's robot on a fixed base, lifted and without floor contact, with the task's actuator.

    Returns (sim, actuator, robot, default_dof_pos). ``num_worlds`` defaults to one per actuated joint
    plus one.
    """
    cfg = copy.deepcopy(env_cfg)
    cfg.asset.fix_base_link = True
    robot = build_robot(cfg.asset)
    model = build_scene(robot, cfg.sim, cfg.terrain, cfg.viewer).model
    root = ROOT_BODY
    if model.body_jntnum[root] != 0:
        raise RuntimeError(f"root body '{model.body(root).name}' has joints; expected a fixed base")
    model.body_pos[root][2] += lift  # a jointless child of the world: body_pos is its placement
    floor = model.geom_bodyid == 0
    model.geom_contype[floor] = 0
    model.geom_conaffinity[floor] = 0

    num_worlds = num_worlds or len(robot.joints.names) + 1
    sim = Simulator(model, num_worlds, cfg.sim, device)
    actuator = make_actuator(cfg.control.actuator, joint_drive(cfg, robot, sim.device), num_worlds, sim.device,
                             cfg.control)
    default = match_by_name(robot.joints.names, cfg.init_state.default_joint_angles, "angle", False)
    return sim, actuator, robot, default


def _commands(control_type: str, env_cfg, robot, default: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Per-joint test targets, shape (num_steps, num_joints)."""
    joints = robot.joints
    scale = float(env_cfg.control.action_scale) * min(1.0, float(env_cfg.normalization.clip_actions))
    if control_type == "P":
        finite = np.isfinite(joints.lower) & np.isfinite(joints.upper)
        span = np.where(finite, joints.upper - joints.lower, 0.0)
        hi = np.where(finite, joints.upper - RANGE_MARGIN * span, default + UNLIMITED_AMPLITUDE)
        lo = np.where(finite, joints.lower + RANGE_MARGIN * span, default - UNLIMITED_AMPLITUDE)
        up, down = np.clip(shape, 0.0, None)[:, None], np.clip(shape, None, 0.0)[:, None]
        return default[None] + up * (hi - default)[None] + down * (default - lo)[None]
    if control_type == "V":
        amplitude = np.full(len(joints.names), scale)
    else:
        amplitude = np.where(np.isfinite(joints.effort), joints.effort, scale)
    return shape[:, None] * amplitude[None]


def _analyze(control_type: str, cmd, pos, vel, tau, held_pos, held_vel, lower, upper, effort, dt) -> dict:
    reached = pos if control_type == "P" else vel
    # The response to the command: reached less what the joint does when held (gravity sag, swing).
    response = (pos - held_pos + held_pos[0]) if control_type == "P" else (vel - held_vel)
    cmd_range = [float(cmd.min()), float(cmd.max())]
    reached_range = [float(reached.min()), float(reached.max())]
    if control_type == "P":
        rms = float(np.sqrt(np.mean((cmd - pos) ** 2)))
    elif control_type == "V":
        rms = float(np.sqrt(np.mean((cmd - vel) ** 2)))
    else:
        rms = float(np.sqrt(np.mean((cmd - tau) ** 2)))

    if control_type == "T":
        # Torque against the acceleration it causes, away from the joint limits (impacts there
        # decelerate the joint whatever the torque).
        accel = np.diff(response) / dt
        free = np.ones(len(accel), dtype=bool)
        if np.isfinite(lower) and np.isfinite(upper):
            band = T_LIMIT_BAND * (upper - lower)
            inside = (pos > lower + band) & (pos < upper - band)
            free = inside[1:] & inside[:-1]
        corr = _correlation(cmd[1:][free], accel[free])
        gain = float("nan")
        moved = pos - held_pos
        does_not_move = float(moved.max() - moved.min()) < T_MIN_MOTION
    else:
        corr = _correlation(cmd, response)
        # Least-squares slope of the response on the command: 1 when it tracks.
        var = float(np.var(cmd))
        gain = float(np.mean((cmd - cmd.mean()) * (response - response.mean())) / var) if var > 1e-12 else float("nan")
        does_not_move = bool(float(response.max() - response.min()) < MOVE_FRACTION * (cmd_range[1] - cmd_range[0]))
    # A joint that does not move has no direction: its correlation is noise.
    wrong_direction = bool(not does_not_move and np.isfinite(corr) and corr < 0.0)

    at_limit = False
    if np.isfinite(lower) and np.isfinite(upper):
        band = LIMIT_BAND * (upper - lower)
        at_limit = bool(pos.max() >= upper - band or pos.min() <= lower + band)
    saturated = float(np.mean(np.abs(tau) >= SATURATION_LEVEL * effort)) if np.isfinite(effort) else 0.0
    torque_saturated = control_type != "T" and saturated > SATURATION_FRACTION
    flags = {"hits_limit": bool(at_limit or torque_saturated), "does_not_move": bool(does_not_move),
             "wrong_direction": wrong_direction}
    return {
        "commanded_range": cmd_range,
        "reached_range": reached_range,
        "position_range": [float(pos.min()), float(pos.max())],
        "velocity_range": [float(vel.min()), float(vel.max())],
        "joint_limits": [float(lower), float(upper)],
        "max_abs_torque": float(np.abs(tau).max()),
        "torque_limit": float(effort),
        "torque_saturated_fraction": saturated,
        "at_position_limit": at_limit,
        "tracking_rms": rms,
        "correlation": corr,
        "response_gain": gain,
        **flags,
        "flags": [f for f in FLAGS if flags[f]],
    }


def run_dof_test(env_cfg, device: str = "cpu", seconds_per_joint: float = 2.0, output: str | Path | None = None,
                 video: bool = False, name: str | None = None, lift: float = DEFAULT_LIFT,
                 settle_s: float = DEFAULT_SETTLE_S, verbose: bool = False,
                 progress: Callable[[str], None] | None = None) -> dict:
    """Sweep every actuated joint of ``env_cfg``'s robot on its own and flag what looks wrong.

    ``env_cfg`` is not modified. With ``output`` a folder, writes dof_test.png, dof_test.json and
    (with ``video``) dof_test.mp4 there. Returns the results: per joint (in model order) the ranges,
    torque, tracking error and flags, the recorded traces, and the paths written. ``progress`` (e.g. print) gets
    a line, with the time left, at every tenth of the sweep (minutes on a CPU with a video).
    """
    name = name or env_cfg.asset.name or "robot"
    control_type = env_cfg.control.control_type
    sim, actuator, robot, default = build_test_sim(env_cfg, device, lift=lift)
    names, nu = robot.joints.names, sim.nu
    decimation = env_cfg.control.decimation
    dt = decimation * env_cfg.sim.dt
    steps = max(2, int(round(seconds_per_joint / dt)))
    settle = max(0, int(round(settle_s / dt)))

    dev = sim.device
    qadr, dadr = actuator.drive.qpos_adr, actuator.drive.dof_adr
    f32 = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32, device=dev)  # noqa: E731

    commands = _commands(control_type, env_cfg, robot, default, profile(steps))  # (steps, nu)
    hold = default if control_type == "P" else np.zeros(nu)
    nw = sim.num_worlds  # world j < nu drives joint j; the last world holds every joint
    eye = torch.eye(nw, nu, dtype=torch.bool, device=dev)
    hold_t = f32(hold).expand(nw, nu)

    everything = torch.ones(sim.num_worlds, dtype=torch.bool, device=dev)
    sim.reset(everything)
    actuator.reset(everything)
    sim.qpos[:, qadr] = f32(default).expand(nw, nu)
    sim.qvel[:, dadr] = 0.0
    actuator.target.copy_(hold_t)
    for _ in range(settle):
        step_control(actuator, sim, decimation, contact_forces=False)  # hanging, it touches nothing

    recorder = None
    notes = []
    stride = max(1, int(round(1.0 / (dt * VIDEO_MAX_FPS))))
    if video:
        try:
            from legged_lab.utils.render import VideoRecorder

            v = env_cfg.viewer
            recorder = VideoRecorder(sim, v.width, v.height)
        except Exception as exc:  # no GL here: the numbers and the plot still come
            notes.append(f"no video ({type(exc).__name__}: {exc}); set MUJOCO_GL=egl or osmesa")

    keys = ("target", "position", "velocity", "torque", "held_position", "held_velocity")
    record = {k: torch.zeros(steps, nu, device=dev) for k in keys}
    shown = Progress(steps, f"sweeping {nu} joints" + (" and recording" if recorder is not None else ""),
                     emit=progress or (lambda line: None))
    for k in range(steps):
        # World j drives joint j; the others hold.
        actuator.target.copy_(torch.where(eye, f32(commands[k]).expand(nw, nu), hold_t))
        step_control(actuator, sim, decimation, contact_forces=False)
        record["target"][k] = torch.diagonal(actuator.target)
        record["position"][k] = torch.diagonal(sim.qpos[:, qadr])
        record["velocity"][k] = torch.diagonal(sim.qvel[:, dadr])
        record["torque"][k] = torch.diagonal(actuator.torques)
        record["held_position"][k] = sim.qpos[nu, qadr]
        record["held_velocity"][k] = sim.qvel[nu, dadr]
        if recorder is not None and k % stride == 0:
            for j in range(nu):
                recorder.world = j
                recorder.capture()
        shown.advance()
    sim.check_overflow()
    traces = {key: value.cpu().double().numpy() for key, value in record.items()}

    joints = {}
    for j, joint in enumerate(names):
        joints[joint] = {
            "kp": float(actuator.drive.kp[j]), "kd": float(actuator.drive.kd[j]), "default": float(default[j]),
            **_analyze(control_type, traces["target"][:, j], traces["position"][:, j], traces["velocity"][:, j],
                       traces["torque"][:, j], traces["held_position"][:, j], traces["held_velocity"][:, j],
                       robot.joints.lower[j], robot.joints.upper[j], robot.joints.effort[j], dt),
        }
    result = {
        "task": name,
        "control_type": control_type,
        "units": UNITS[control_type],
        "dt": dt,
        "seconds_per_joint": steps * dt,
        "settle_s": settle * dt,
        "steps_per_joint": steps,
        "lift_m": lift,
        "joints": joints,
        "flagged": {j: r["flags"] for j, r in joints.items() if r["flags"]},
        "traces": {joint: {key: traces[key][:, j] for key in traces} for j, joint in enumerate(names)},
        "notes": notes,
        "files": {},
    }

    if output is not None:
        out = Path(output)
        out.mkdir(parents=True, exist_ok=True)
        result["files"]["plot"] = str(plot_dof_test(result, out / "dof_test.png"))
        if recorder is not None:
            # Frames were captured world by world within each step: order them joint by joint.
            frames, per_joint = recorder.frames, len(recorder.frames) // nu
            recorder.frames = [frames[k * nu + j] for j in range(nu) for k in range(per_joint)]
            result["files"]["video"] = str(recorder.save(out / "dof_test.mp4", fps=1.0 / (dt * stride)))
        result["files"]["json"] = str(out / "dof_test.json")
        Path(result["files"]["json"]).write_text(json.dumps(_jsonable(result), indent=1))
    if recorder is not None:
        recorder.close()
    if verbose:
        print(format_table(result))
    return result


def format_table(result: dict) -> str:
    """One line per joint: commanded and reached range, max |torque|, tracking RMS error, flags."""
    u = result["units"]
    header = (f"{'joint':<22} {'commanded (' + u['command'] + ')':>20} "
              f"{'reached ' + u['reached_signal'][:3] + ' (' + u['reached'] + ')':>22} "
              f"{'max|tau| (N m)':>15} {'rms err':>9}  flags")
    lines = [f"dof test: {result['task']}, control {result['control_type']}, "
             f"{result['seconds_per_joint']:.2f} s per joint", header, "-" * len(header)]
    for joint, r in result["joints"].items():
        c, q = r["commanded_range"], r["reached_range"]
        lines.append(f"{joint:<22} {f'[{c[0]:+.2f}, {c[1]:+.2f}]':>20} {f'[{q[0]:+.2f}, {q[1]:+.2f}]':>22} "
                     f"{r['max_abs_torque']:>15.3g} {r['tracking_rms']:>9.3g}  {', '.join(r['flags']) or 'ok'}")
    return "\n".join(lines)


def plot_dof_test(result: dict, path: str | Path) -> Path:
    """One subplot per joint: target and reached signal, and the applied torque on a twin axis."""
    plt = pyplot()

    joints = result["joints"]
    n = len(joints)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 2.7 * rows), squeeze=False)
    ctype, u, dt = result["control_type"], result["units"], result["dt"]
    for ax, (joint, r) in zip(axes.flat, joints.items(), strict=False):
        tr = result["traces"][joint]
        t = (np.arange(len(tr["target"])) + 1) * dt
        reached = tr["position"] if ctype == "P" else tr["velocity"]
        held = tr["held_position"] if ctype == "P" else tr["held_velocity"]
        if ctype == "T":
            ax.plot(t, reached, "-", color="tab:blue", label=f"velocity ({u['reached']})", linewidth=1.3)
        else:
            ax.plot(t, tr["target"], "--", color="tab:gray", label="target", linewidth=1.2)
            ax.plot(t, reached, "-", color="tab:blue", label=f"reached {u['reached_signal']}", linewidth=1.3)
        ax.plot(t, held, ":", color="tab:green", label="held, no command", linewidth=1.0)
        lo, hi = r["joint_limits"]
        if ctype == "P" and np.isfinite(lo) and np.isfinite(hi):
            for limit in (lo, hi):
                ax.axhline(limit, color="k", linewidth=0.6, linestyle=":")
        ax.set_ylabel(u["reached"], color="tab:blue")
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        twin = ax.twinx()
        twin.plot(t, tr["torque"], "-", color="tab:red", alpha=0.6, linewidth=0.9, label="torque")
        if ctype == "T":
            twin.plot(t, tr["target"], "--", color="tab:gray", linewidth=1.0, label="commanded torque")
        if np.isfinite(r["torque_limit"]):
            twin.set_ylim(-1.1 * r["torque_limit"], 1.1 * r["torque_limit"])
        twin.set_ylabel("torque (N m)", color="tab:red")
        flags = ", ".join(r["flags"]) or "ok"
        ax.set_title(f"{joint}: {flags}", fontsize=9, color="tab:red" if r["flags"] else "black")
        lines = ax.get_lines()[:3] + twin.get_lines()[:2]
        ax.legend(lines, [line.get_label() for line in lines], fontsize=6, loc="best")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"dof test: {result['task']} (control {ctype}, {result['seconds_per_joint']:.2f} s per joint)")
    return save_figure(fig, path, dpi=100)
