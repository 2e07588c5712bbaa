"""URDF (and xacro) robot files: xacro -> URDF text -> meshes resolved -> joint limits read and checked ->
MuJoCo's URDF importer.

URDF holds the links, joints, inertias, limits and collision shapes (primitives, or meshes: meshes.py).
ElementTree reads the limits: a URDF parser with a scene graph would add a second of imports (trimesh, scipy,
networkx) to every start, and MuJoCo's importer checks the rest.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from legged_lab.robots.loaders.description import (
    Description,
    JointLimits,
    RobotDescriptionError,
    UnlimitedJointWarning,
)
from legged_lab.robots.loaders.meshes import resolve_meshes
from legged_lab.robots.loaders.xacro import expand_xacro
from legged_lab.utils.config import choice

# URDF geometry elements MuJoCo's importer builds. <capsule> is not URDF but a common extension (Gazebo's),
# which MuJoCo reads as its own capsule: radius, and length of the cylinder between the two half-spheres.
SHAPES = ("box", "cylinder", "sphere", "capsule", "mesh")
UNLIMITED_JOINTS = ("warn", "error")


@dataclasses.dataclass
class UrdfJoint(JointLimits):
    """A movable joint as the URDF gives it; a limit it does not give is infinite."""

    kind: str = ""  # "revolute", "continuous" or "prismatic"
    has_limit: bool = False  # the joint has a <limit> element

    def unlimited(self) -> list[str]:
        """The limits the URDF leaves out; a continuous joint has no position range by design."""
        missing = [] if self.kind == "continuous" or np.isfinite([self.lower, self.upper]).all() else ["lower/upper"]
        return missing + [name for name in ("effort", "velocity") if not np.isfinite(getattr(self, name))]


def load_urdf(path: Path, asset_cfg) -> Description:
    """The robot of a .urdf or .urdf.xacro file (``asset.xacro_args``, ``asset.package_dirs``,
    ``asset.unlimited_joints`` apply)."""
    policy = choice("asset.unlimited_joints", asset_cfg.unlimited_joints, UNLIMITED_JOINTS)
    if path.suffix == ".xacro":
        text = expand_xacro(path, getattr(asset_cfg, "xacro_args", None))
    else:
        text = path.read_text()
    urdf = resolve_meshes(text, path, asset_cfg)
    source = str(path)
    joints, name = read_joint_info(urdf, source)
    _check_limits(joints, source, policy)
    return Description(spec=_urdf_to_spec(urdf, source), joints=joints, name=name, source=source)


def _check_shapes(root: ET.Element, source: str) -> None:
    """Every <geometry> holds a shape MuJoCo builds."""
    for link in root.iter("link"):
        for geometry in link.iter("geometry"):
            for shape in geometry:
                if shape.tag not in SHAPES:
                    raise RobotDescriptionError(
                        f"link '{link.get('name')}' in {source} has a <{shape.tag}> geometry, which MuJoCo cannot "
                        f"build; use one of {', '.join(SHAPES)}")


def _limit(limit: ET.Element | None, name: str, missing: float) -> float:
    """A <limit> attribute as a number (URDF gives SI units); absent, or a velocity or effort of 0 (which no
    joint has), means ``missing``."""
    value = None if limit is None else limit.get(name)
    if value is None:
        return missing
    number = float(value)
    return missing if number == 0.0 and name in ("velocity", "effort") else number


def read_joint_info(urdf: str, source: str = "<urdf>") -> tuple[dict[str, UrdfJoint], str]:
    """Validate URDF text (its XML and shapes) and read the limits of the movable joints.

    Returns {joint name: UrdfJoint} and the robot name.
    """
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"malformed URDF in {source}: {exc}") from exc
    if root.tag != "robot":
        raise RobotDescriptionError(f"malformed URDF in {source}: the root element is <{root.tag}>, not <robot>")
    _check_shapes(root, source)
    info = {}
    for joint in root.findall("joint"):  # the robot's own joints, not a <transmission>'s references
        name, kind = joint.get("name"), joint.get("type")
        if kind not in ("revolute", "continuous", "prismatic"):
            continue
        limit = joint.find("limit")
        try:
            lower = -np.inf if kind == "continuous" else _limit(limit, "lower", -np.inf)
            upper = np.inf if kind == "continuous" else _limit(limit, "upper", np.inf)
            velocity, effort = _limit(limit, "velocity", np.inf), _limit(limit, "effort", np.inf)
        except ValueError as exc:
            raise RobotDescriptionError(f"malformed URDF in {source}: joint '{name}' has a <limit> that is not a "
                                        f"number: {exc}") from exc
        info[name] = UrdfJoint(lower=lower, upper=upper, velocity=velocity, effort=effort, kind=kind,
                               has_limit=limit is not None)
    return info, root.get("name", "")


def _check_limits(joints: dict[str, UrdfJoint], source: str, policy: str) -> None:
    """Warn about (policy "warn") or refuse ("error") joints without a range, effort or velocity limit: such a
    joint turns any distance, a PD loop drives it with unlimited torque, dof_vel_limits never pays."""
    for name, joint in joints.items():
        missing = joint.unlimited()
        if not missing:
            continue
        what = "no <limit>" if not joint.has_limit else f"a <limit> without {', '.join(missing)}"
        message = (f"joint '{name}' ({joint.kind}) in {source} has {what}: {', '.join(missing)} unlimited; give the "
                   "limits in the URDF (a joint that turns freely is type continuous)")
        if policy == "error":
            raise RobotDescriptionError(f"{message}, or set asset.unlimited_joints=warn to load it anyway")
        # stacklevel 5: the line that called build_robot (-> load_description -> load_urdf -> _check_limits)
        warnings.warn(f"{message}; asset.unlimited_joints=error refuses such a robot", UnlimitedJointWarning,
                      stacklevel=5)


def _urdf_to_spec(urdf: str, source: str) -> mujoco.MjSpec:
    # Keep every link as its own body (feet and bumpers must stay addressable), keep visuals, and keep the absolute
    # mesh paths resolve_meshes wrote as they are (strippath).
    tag = ('<mujoco><compiler fusestatic="false" discardvisual="false" balanceinertia="true" strippath="false"/>'
           '</mujoco>')
    urdf = re.sub(r"(<robot\b[^>]*>)", r"\1" + tag, urdf, count=1)
    try:
        return mujoco.MjSpec.from_string(urdf)
    except Exception as exc:
        raise RobotDescriptionError(f"MuJoCo cannot import the URDF from {source}: {exc}") from exc
