"""The task's scene as an MJCF that stands in plain MuJoCo: a "home" keyframe at the default pose, resting on the
ground, and on request actuators that hold it with the task's gains.

The env's own model drives every joint with an unclipped torque motor (its PD law runs in the simulator's
kernel), so in MuJoCo's viewer the exported robot would fall limp from qpos0. ``scene_spec`` adds:
- the keyframe ``home``: joints at their default angles, the root at ``init_state.rot`` and at the spawn point
  of world 0, lowered (or raised) until its lowest collision geom touches the ground;
- with ``actuators="pd"``: the task's control law as MuJoCo actuators: position actuators (kp, kv) for "P",
  velocity actuators (kv) for "V", their forces clipped to the joints' effort limits; the keyframe's ctrl holds
  the default pose (P) or zero speed (V).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from legged_lab.deploy.ground import GroundHeight, lowest_point
from legged_lab.utils.errors import UserError

KEYFRAME = "home"
ACTUATOR_KINDS = ("motor", "pd")


class SceneExportError(UserError, ValueError):
    """The scene cannot be exported as asked (e.g. PD actuators for a torque-controlled task)."""


def home_qpos(env) -> np.ndarray:
    """qpos of the default pose resting on the ground at world 0's spawn point (see the module docstring)."""
    model = env.mj_model
    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    default = env.default_dof_pos.detach().cpu().numpy().astype(np.float64)
    joint_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in env.dof_names]
    qpos[model.jnt_qposadr[joint_ids]] = default
    if env.floating_base:
        s = env.cfg.init_state
        xy = np.asarray(s.pos[:2], dtype=np.float64)
        if env.heightfield:
            xy = xy + env.env_origins[0, :2].detach().cpu().numpy()
        rot = np.asarray(s.rot, dtype=np.float64)
        qpos[0:2], qpos[2], qpos[3:7] = xy, float(s.pos[2]), rot / np.linalg.norm(rot)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        qpos[2] += float(GroundHeight(model).heights(xy)) - lowest_point(model, data)
    return qpos


def scene_spec(env, actuators: str = "motor") -> mujoco.MjSpec:
    """A copy of the env's scene (robot, ground, motors, camera, options) with the ``home`` keyframe, and with
    ``actuators="pd"`` the task's gains as MuJoCo actuators instead of torque motors."""
    if actuators not in ACTUATOR_KINDS:
        raise SceneExportError(f"unknown actuators {actuators!r}: use one of {', '.join(ACTUATOR_KINDS)}")
    spec = env.scene.spec.copy()
    qpos = home_qpos(env)
    ctrl = np.zeros(env.mj_model.nu)
    if actuators == "pd":
        ctrl = _pd_actuators(spec, env)
    spec.add_key(name=KEYFRAME, qpos=qpos.tolist(), ctrl=ctrl.tolist())
    return spec


def _pd_actuators(spec: mujoco.MjSpec, env) -> np.ndarray:
    """Turn each joint's motor into the task's PD law; returns the keyframe's ctrl."""
    control_type = env.cfg.control.control_type
    kp, kd = (g.detach().cpu().numpy().astype(np.float64) for g in (env.p_gains, env.d_gains))
    limits = env.torque_limits.detach().cpu().numpy().astype(np.float64)
    if control_type == "T":
        raise SceneExportError("the task drives joint torques (control.control_type=T): it has no gains for "
                               "PD actuators; export without --position_actuators")
    if control_type == "V" and (kd != 0).any():
        raise SceneExportError("control.control_type=V with damping on the velocity change has no MuJoCo "
                               "actuator; export without --position_actuators")
    for j, name in enumerate(env.dof_names):
        act = spec.actuator(name)
        if control_type == "P":
            act.set_to_position(kp=float(kp[j]), kv=float(kd[j]))
        else:
            act.set_to_velocity(kv=float(kp[j]))
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        if np.isfinite(limits[j]):
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-float(limits[j]), float(limits[j])]
    if control_type == "P":
        return env.default_dof_pos.detach().cpu().numpy().astype(np.float64)
    return np.zeros(len(env.dof_names))


def write_scene(env, path: str | Path, actuators: str = "motor") -> Path:
    """Write ``scene_spec(env, actuators)`` as an MJCF file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(scene_spec(env, actuators).to_xml())
    return path
