"""The robot model: a description (legged_lab.robots.loaders) with what the config adds to it.

From the file: links, joints and their limits, inertias, geoms, meshes. From ``asset``: the floating base
(unless ``fix_base_link``), the collision groups (``self_collisions``), collision meshes as boxes
(``collision_meshes``), joint armature, damping and friction, the model's name, and one torque motor per
actuated joint (the env's actuator computes the torques). The scene (legged_lab.scene) places it on the ground.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from legged_lab.robots.loaders import JointLimits, RobotDescriptionError, load_description
from legged_lab.robots.loaders.meshes import COLLISION_MESHES, collision_meshes_to_boxes
from legged_lab.utils.config import choice

ROOT_BODY = 1  # the robot's root link in the compiled model: body 0 is MuJoCo's world, the file's root comes next
# Collision groups (contype / conaffinity bits): robot geoms carry GROUND, which the scene's floor accepts; with
# asset.self_collisions they also carry and accept SELF.
GROUND, SELF = 1, 2
# The limits of a joint MuJoCo makes from a file's joint of another type (URDF: a planar one becomes slides and a
# hinge)
NO_LIMITS = JointLimits(-np.inf, np.inf, np.inf, np.inf)


@dataclasses.dataclass
class JointInfo:
    """Per actuated joint, in model (action) order."""

    names: list[str]
    lower: np.ndarray  # position limits (rad); -inf/inf for continuous joints
    upper: np.ndarray
    velocity: np.ndarray  # velocity limits (rad/s)
    effort: np.ndarray  # torque limits (N m)
    qpos_adr: np.ndarray  # each joint's index in qpos and in qvel (the same in every scene the robot is put in)
    dof_adr: np.ndarray


@dataclasses.dataclass
class RobotModel:
    """A robot ready to be put in a scene: its MjSpec (floating base, joint dynamics, collision groups, one torque
    motor per actuated joint, in ``joints`` order), its actuated joints and its bodies."""

    spec: mujoco.MjSpec
    joints: JointInfo
    body_names: list[str]  # in the compiled model's order; "world" first
    source: str  # the robot file, for messages


def build_robot(asset_cfg) -> RobotModel:
    """The robot of ``asset.file`` with what ``asset`` adds to it (see the module docstring)."""
    collision_meshes = choice("asset.collision_meshes", asset_cfg.collision_meshes, COLLISION_MESHES)
    description = load_description(asset_cfg)
    spec, source = description.spec, description.source
    if collision_meshes == "primitives":
        collision_meshes_to_boxes(spec, source)
    spec.modelname = asset_cfg.name or description.name
    root = spec.worldbody.first_body()
    if root is None:
        raise RobotDescriptionError(f"robot in {source} has no links")
    if not asset_cfg.fix_base_link:
        root.add_freejoint(name="root")
    _configure_collisions(spec, asset_cfg.self_collisions)

    # Compile once to learn the model's joint order (spec.joints need not follow it).
    order = compile_model(spec, source)
    movable = [j for j in range(order.njnt) if order.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
    names = [order.joint(j).name for j in movable]
    limits = [description.joints.get(name, NO_LIMITS) for name in names]
    for name in names:
        _add_motor(spec, name, asset_cfg)
    joints = JointInfo(
        names=names,
        lower=np.array([limit.lower for limit in limits], dtype=np.float64),
        upper=np.array([limit.upper for limit in limits], dtype=np.float64),
        velocity=np.array([limit.velocity for limit in limits], dtype=np.float64),
        effort=np.array([limit.effort for limit in limits], dtype=np.float64),
        qpos_adr=order.jnt_qposadr[movable].copy(),
        dof_adr=order.jnt_dofadr[movable].copy(),
    )
    body_names = [order.body(i).name for i in range(order.nbody)]
    return RobotModel(spec=spec, joints=joints, body_names=body_names, source=source)


def compile_model(spec: mujoco.MjSpec, source: str) -> mujoco.MjModel:
    """``spec.compile()``, its failure a RobotDescriptionError naming the robot file."""
    try:
        return spec.compile()
    except Exception as exc:
        raise RobotDescriptionError(f"MuJoCo cannot compile the model of {source}: {exc}") from exc


def _configure_collisions(spec: mujoco.MjSpec, self_collisions: bool) -> None:
    """Robot collision geoms touch the floor; with self_collisions they also touch each other."""
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            continue  # visual geom
        geom.contype = GROUND | (SELF if self_collisions else 0)
        geom.conaffinity = SELF if self_collisions else 0
        geom.condim = 3


def _add_motor(spec: mujoco.MjSpec, name: str, asset_cfg) -> None:
    """The joint's armature, damping and friction from ``asset``, and a torque motor driving it: the env's
    actuator (legged_lab.actuators) computes and clips the torque, so the motor is an unclipped force source."""
    joint = spec.joint(name)
    joint.armature = asset_cfg.armature
    joint.damping = [asset_cfg.joint_damping, 0.0, 0.0]
    joint.frictionloss = asset_cfg.joint_friction
    joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    motor = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    motor.gear[0] = 1.0
