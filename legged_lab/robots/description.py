"""Robot descriptions: xacro -> URDF -> mujoco.MjSpec, plus what URDF cannot say.

URDF holds the links, joints, inertias, limits and collision shapes (primitives, or meshes, which collide as
their convex hulls or are replaced by boxes: ``asset.collision_meshes``). Mesh files are found through
``package://`` (``asset.package_dirs``, then ROS-style the folders above the robot file) or relative paths; COLLADA
(.dae) meshes are converted to STL with trimesh. In code we add the floating base, the floor, one torque motor
per actuated joint (the env's actuator computes the torques), lights and a tracking camera;
``legged_lab.sim.options`` sets the solver options. ``legged_lab.deploy.scene`` writes the result as MJCF
(with a keyframe at the task's default pose) for plain MuJoCo and its viewer.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import re
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from legged_lab.sim.options import apply_options
from legged_lab.utils.config import choice
from legged_lab.utils.errors import UserError

_PACKAGE_DIR = Path(__file__).resolve().parents[1]
# The folder that holds resources/robots/: the installed package (pyproject.toml ships the top-level resources/
# folder as package data, legged_lab/resources), or the source checkout (an editable install, or the checkout on
# sys.path). {LEGGED_LAB_ROOT} expands to it, {LEGGED_LAB_ROBOTS} to its resources/robots.
ROOT_DIR = _PACKAGE_DIR if (_PACKAGE_DIR / "resources" / "robots").is_dir() else _PACKAGE_DIR.parent
RESOURCES_DIR = ROOT_DIR / "resources" / "robots"


class RobotDescriptionError(UserError, RuntimeError):
    """A robot file is missing or cannot be read. The message names the file and the fix."""


class UnlimitedJointWarning(UserWarning):
    """A joint the URDF gives no position range, effort or velocity limit (asset.unlimited_joints="warn")."""


# URDF geometry elements MuJoCo's importer builds. <capsule> is not URDF but a common extension (Gazebo's),
# which MuJoCo reads as its own capsule: radius, and length of the cylinder between the two half-spheres.
SHAPES = ("box", "cylinder", "sphere", "capsule", "mesh")
UNLIMITED_JOINTS = ("warn", "error")
# "convex_hull": a collision mesh collides as its convex hull (MuJoCo's mesh collision); "primitives": it is
# replaced by the box of its bounds (in the mesh's own frame, after the URDF scale), which collides fastest.
COLLISION_MESHES = ("convex_hull", "primitives")
MESH_FILES = (".stl", ".obj")  # mesh files MuJoCo reads; .dae is converted (trimesh with pycollada)
# Where converted .dae meshes are kept, one STL per source file and modification time.
MESH_CACHE = Path(tempfile.gettempdir()) / "legged_lab_meshes"


ROOT_BODY = 1  # the robot's root link in the compiled model: body 0 is MuJoCo's world, the URDF's root comes next


@dataclasses.dataclass
class JointInfo:
    """Per actuated joint, in model order."""

    names: list[str]
    lower: np.ndarray  # position limits (rad); -inf/inf for continuous joints
    upper: np.ndarray
    velocity: np.ndarray  # velocity limits (rad/s)
    effort: np.ndarray  # torque limits (N m)


@dataclasses.dataclass
class RobotModel:
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    joints: JointInfo
    body_names: list[str]
    terrain: object = None  # legged_lab.terrains.Terrain when terrain.mesh_type == "heightfield"


def resolve_path(path: str) -> Path:
    """Expand ``{LEGGED_LAB_ROOT}`` and ``{LEGGED_LAB_ROBOTS}`` placeholders and ``~``."""
    text = str(path).replace("{LEGGED_LAB_ROOT}", str(ROOT_DIR)).replace("{LEGGED_LAB_ROBOTS}", str(RESOURCES_DIR))
    return Path(os.path.expanduser(text))


def config_file_path(section, field: str, value: str | None = None) -> Path:
    """The file a path-valued config field names (``value`` when the field holds several, e.g. a dict of
    folders), expanded (resolve_path). A relative path is relative to the Python file that defines the config
    class setting the field, so that a file next to its config module is found from any working directory; a
    value set on the config itself (--set) is relative to the working directory, as a path on the command
    line is."""
    path = resolve_path(getattr(section, field) if value is None else value)
    if path.is_absolute():
        return path
    if field not in vars(section):
        setter = next((cls for cls in type(section).__mro__ if field in vars(cls)), None)
        module_file = getattr(sys.modules.get(getattr(setter, "__module__", "")), "__file__", None)
        if module_file:  # (a class typed into an interactive session has none)
            return Path(module_file).resolve().parent / path
    return Path.cwd() / path


def asset_path(asset_cfg) -> Path:
    """The robot file of an asset config: ``asset.file`` (config_file_path)."""
    if not asset_cfg.file:
        raise RobotDescriptionError("asset.file is not set: give the robot's .urdf or .urdf.xacro file")
    return config_file_path(asset_cfg, "file")


def expand_to_urdf(path: Path, xacro_args: dict | None = None) -> str:
    """Return URDF text: xacro files are expanded with the ``xacro`` package, URDF files are read."""
    if not path.is_file():
        raise RobotDescriptionError(
            f"robot file not found: {path} (set asset.file to an existing .urdf or .urdf.xacro file)"
        )
    if path.suffix == ".xacro":
        import xacro

        try:
            doc = xacro.process_file(str(path), mappings={k: str(v) for k, v in (xacro_args or {}).items()})
        except Exception as exc:  # xacro raises many types; all mean the same to a user
            raise RobotDescriptionError(f"cannot expand xacro file {path}: {exc}") from exc
        return doc.toprettyxml(indent="  ")
    return path.read_text()


def resolve_meshes(urdf: str, robot_file: Path, asset_cfg) -> str:
    """URDF text with every ``<mesh filename>`` replaced by the absolute path of a file MuJoCo reads.

    ``package://name/path`` resolves through ``asset.package_dirs[name]``, else, as ROS finds a package, through
    the first folder named ``name`` at or above the robot file's folder (or beside one of those); ``file://`` and
    absolute paths are taken as they are, other paths are relative to the robot file's folder. A missing file or
    package is a RobotDescriptionError naming it and the fix.
    """
    if "<mesh" not in urdf:
        return urdf
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"malformed URDF in {robot_file}: {exc}") from exc
    packages = {name: config_file_path(asset_cfg, "package_dirs", folder)
                for name, folder in (getattr(asset_cfg, "package_dirs", None) or {}).items()}
    for link in root.iter("link"):
        for mesh in link.iter("mesh"):
            where = f"link '{link.get('name')}' in {robot_file}"
            path = _mesh_path(mesh.get("filename") or "", robot_file.parent, packages, where)
            mesh.set("filename", str(_readable_mesh(path, where)))
    return ET.tostring(root, encoding="unicode")


def _mesh_path(filename: str, folder: Path, packages: dict[str, Path], where: str) -> Path:
    fix = "put the file there or fix the path (relative paths start at the robot file's folder)"
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://"):].partition("/")
        fix = f"put the file there or set asset.package_dirs['{name}'] to the package's folder"
        base = packages.get(name)
        if base is None:
            base = next((d if d.name == name else d / name for d in (folder, *folder.parents)
                         if d.name == name or (d / name).is_dir()), None)
        if base is None:
            raise RobotDescriptionError(
                f"mesh {filename} ({where}): package '{name}' is not in asset.package_dirs and no folder '{name}' "
                f"is at or above {folder}; set asset.package_dirs = {{'{name}': '/path/to/{name}'}}")
        path = base / rest
    elif filename.startswith("file://"):
        path = Path(filename[len("file://"):])
    else:
        path = folder / os.path.expanduser(filename)  # an absolute filename stays as it is
    if not path.is_file():
        raise RobotDescriptionError(f"mesh file not found: {path} ({where}: {filename}); {fix}")
    return path


def _readable_mesh(path: Path, where: str) -> Path:
    """``path`` if MuJoCo reads it, else (COLLADA) an STL conversion of it in MESH_CACHE."""
    suffix = path.suffix.lower()
    if suffix in MESH_FILES:
        return path
    if suffix != ".dae":
        raise RobotDescriptionError(f"mesh {path} ({where}) is a {suffix or 'suffix-less'} file; use "
                                    f"{', '.join(MESH_FILES)} or .dae")
    stat = path.stat()
    key = hashlib.sha1(f"{path.resolve()}:{stat.st_mtime_ns}:{stat.st_size}".encode()).hexdigest()[:16]
    out = MESH_CACHE / f"{path.stem}-{key}.stl"
    if out.is_file():
        return out
    try:
        import collada  # noqa: F401  (trimesh's COLLADA reader)
        import trimesh
    except ImportError:
        raise RobotDescriptionError(f"mesh {path} ({where}) is COLLADA (.dae), which needs trimesh and pycollada: "
                                    "pip install trimesh pycollada, or convert it to STL or OBJ") from None
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh and pycollada raise many types; all mean an unreadable file
        raise RobotDescriptionError(f"cannot read the COLLADA mesh {path} ({where}): {exc}") from exc
    if len(getattr(mesh, "faces", ())) == 0:
        raise RobotDescriptionError(f"the COLLADA mesh {path} ({where}) has no triangles")
    MESH_CACHE.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f"{out.stem}.{os.getpid()}.partial")
    mesh.export(str(partial), file_type="stl")
    os.replace(partial, out)  # whole or not at all, also with several processes converting at once
    return out


def _collision_meshes_to_boxes(spec: mujoco.MjSpec, source: str) -> None:
    """asset.collision_meshes = "primitives": every colliding mesh geom becomes the box of the mesh's bounds in its
    own frame (after the URDF scale); meshes no geom uses any more are dropped."""
    import trimesh

    for geom in spec.geoms:
        if geom.type != mujoco.mjtGeom.mjGEOM_MESH or (geom.contype == 0 and geom.conaffinity == 0):
            continue
        mesh = spec.mesh(geom.meshname)
        try:
            vertices = np.asarray(trimesh.load(mesh.file, force="mesh").vertices) * np.asarray(mesh.scale)
        except Exception as exc:
            raise RobotDescriptionError(f"cannot read the collision mesh {mesh.file} of {source}: {exc}") from exc
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, np.asarray(geom.quat, dtype=np.float64))
        geom.pos = np.asarray(geom.pos) + rotation.reshape(3, 3) @ ((lo + hi) / 2)
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = np.maximum((hi - lo) / 2, 1e-6)  # a flat mesh makes a thin box, not a degenerate one
        geom.meshname = ""
    used = {geom.meshname for geom in spec.geoms if geom.type == mujoco.mjtGeom.mjGEOM_MESH}
    for mesh in [m for m in spec.meshes if m.name not in used]:
        spec.delete(mesh)


@dataclasses.dataclass
class UrdfJoint:
    """A movable joint as the URDF gives it; a limit it does not give is infinite."""

    kind: str  # "revolute", "continuous" or "prismatic"
    lower: float
    upper: float
    velocity: float
    effort: float
    has_limit: bool  # the joint has a <limit> element

    def unlimited(self) -> list[str]:
        """The limits the URDF leaves out; a continuous joint has no position range by design."""
        missing = [] if self.kind == "continuous" or np.isfinite([self.lower, self.upper]).all() else ["lower/upper"]
        return missing + [name for name in ("effort", "velocity") if not np.isfinite(getattr(self, name))]


# The limits of a joint MuJoCo makes from a URDF joint of another type (a planar one becomes slides and a hinge)
NO_LIMITS = UrdfJoint("", -np.inf, np.inf, np.inf, np.inf, False)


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

    Returns {joint name: UrdfJoint} and the robot name. ElementTree reads it: a URDF parser with a scene graph
    would add a second of imports (trimesh, scipy, networkx) to every start, and MuJoCo's importer checks the rest.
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
        info[name] = UrdfJoint(kind, lower, upper, velocity, effort, limit is not None)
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
        warnings.warn(f"{message}; asset.unlimited_joints=error refuses such a robot", UnlimitedJointWarning,
                      stacklevel=3)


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


MESH_TYPES = ("plane", "heightfield")


def build_robot(asset_cfg, sim_cfg, terrain_cfg, viewer_cfg=None) -> RobotModel:
    """Build the compiled MuJoCo model of one world: robot, floor, motors, camera, options. ``viewer_cfg``
    (camera_distance, width, height) places the tracking camera and sizes the offscreen frame for videos."""
    camera_distance = viewer_cfg.camera_distance if viewer_cfg is not None else 1.0
    policy = choice("asset.unlimited_joints", asset_cfg.unlimited_joints, UNLIMITED_JOINTS)
    collision_meshes = choice("asset.collision_meshes", asset_cfg.collision_meshes, COLLISION_MESHES)
    path = asset_path(asset_cfg)
    urdf = resolve_meshes(expand_to_urdf(path, getattr(asset_cfg, "xacro_args", None)), path, asset_cfg)
    source = str(path)
    limits, robot_name = read_joint_info(urdf, source)
    _check_limits(limits, source, policy)
    spec = _urdf_to_spec(urdf, source)
    if collision_meshes == "primitives":
        _collision_meshes_to_boxes(spec, source)
    spec.modelname = asset_cfg.name or robot_name

    world = spec.worldbody
    root = world.first_body()
    if root is None:
        raise RobotDescriptionError(f"robot in {source} has no links")
    if not asset_cfg.fix_base_link:
        root.add_freejoint(name="root")

    _configure_collisions(spec, asset_cfg.self_collisions)
    terrain = _add_scene(spec, terrain_cfg)
    _add_camera(spec, root, camera_distance)

    # Actuated joints in model (tree) order, each driven by one torque motor; the env's actuator
    # (legged_lab.actuators) computes and clips the torque, so the motor is an unclipped force source.
    # Compile once to learn the model's joint order (spec.joints need not follow it).
    try:
        order = spec.compile()
    except Exception as exc:
        raise RobotDescriptionError(f"MuJoCo cannot compile the model of {source}: {exc}") from exc
    movable = [order.joint(j).name for j in range(order.njnt) if order.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
    joint_names, lower, upper, velocity, effort = [], [], [], [], []
    for name in movable:
        joint = spec.joint(name)
        limit = limits.get(name, NO_LIMITS)
        joint.armature = asset_cfg.armature
        joint.damping = [asset_cfg.joint_damping, 0.0, 0.0]
        joint.frictionloss = asset_cfg.joint_friction
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        motor = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        motor.gear[0] = 1.0
        joint_names.append(name)
        lower.append(limit.lower)
        upper.append(limit.upper)
        velocity.append(limit.velocity)
        effort.append(limit.effort)

    apply_options(spec.option, sim_cfg)
    # MuJoCo scales the camera's near plane, the viewer's contact arrows and frames by the model's extent, and its
    # viewer looks at the model's centre: a heightfield of 100 m and more would set both (the near plane 2.5 m away
    # hid an A1 from its tracking camera).
    spec.stat.center, spec.stat.extent = _robot_bounds(order)
    spec.visual.map.zfar = max(spec.visual.map.zfar, order.stat.extent / spec.stat.extent)  # the whole terrain
    # The offscreen frame bounds what mujoco.Renderer draws: at least the videos' size.
    spec.visual.global_.offwidth = max(1280, viewer_cfg.width if viewer_cfg is not None else 0)
    spec.visual.global_.offheight = max(720, viewer_cfg.height if viewer_cfg is not None else 0)

    try:
        model = spec.compile()
    except Exception as exc:
        raise RobotDescriptionError(f"MuJoCo cannot compile the model of {source}: {exc}") from exc
    joints = JointInfo(
        names=joint_names,
        lower=np.array(lower, dtype=np.float64),
        upper=np.array(upper, dtype=np.float64),
        velocity=np.array(velocity, dtype=np.float64),
        effort=np.array(effort, dtype=np.float64),
    )
    body_names = [model.body(i).name for i in range(model.nbody)]
    return RobotModel(spec=spec, model=model, joints=joints, body_names=body_names, terrain=terrain)


def _configure_collisions(spec: mujoco.MjSpec, self_collisions: bool) -> None:
    """Robot collision geoms touch the floor; with self_collisions they also touch each other."""
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            continue  # visual geom
        geom.contype = 1 | (2 if self_collisions else 0)
        geom.conaffinity = 2 if self_collisions else 0
        geom.condim = 3


def _add_scene(spec: mujoco.MjSpec, terrain_cfg):
    """Textures, light and the ground: a plane, or a heightfield (returns its Terrain) for mesh_type "heightfield"."""
    spec.add_texture(
        name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.2, 0.3, 0.4], rgb2=[0.1, 0.2, 0.3], width=512, height=512, mark=mujoco.mjtMark.mjMARK_EDGE,
        markrgb=[0.8, 0.8, 0.8],
    )
    spec.add_texture(
        name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.4, 0.6, 0.8], rgb2=[0.0, 0.0, 0.0], width=512, height=512,
    )
    grid = spec.add_material(name="grid", texrepeat=[1, 1], texuniform=True, reflectance=0.1)
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    terrain = None
    if choice("terrain.mesh_type", terrain_cfg.mesh_type, MESH_TYPES) == "heightfield":
        terrain = _add_heightfield(spec, terrain_cfg)
    else:
        spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], material="grid",
            friction=[terrain_cfg.static_friction, 0.005, 0.0001], contype=0, conaffinity=1, condim=3,
        )
    spec.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                              diffuse=[0.7, 0.7, 0.7])
    return terrain


# MuJoCo weighs two geoms' solref by their solmix: against the robot's 1, the ground's value is the contact's
# (to 1e-6).
GROUND_SOLMIX = 1e6


def _add_heightfield(spec: mujoco.MjSpec, terrain_cfg):
    """The generated terrain as a MuJoCo hfield geom named "floor".

    MuJoCo's surface height is ``geom_z + data * size[2]`` with data in [0, 1] (the compiler
    normalises the elevation data to that range), over a grid centred on the geom: row r at
    ``y = -size[1] + r * 2 size[1] / (nrow - 1)``, column c likewise along x. Our Terrain stores its
    heights in that order, so the data is the height grid rescaled.
    """
    from legged_lab.terrains import generate_terrain

    terrain = generate_terrain(terrain_cfg)
    heights = terrain.heights
    lo, hi = float(heights.min()), float(heights.max())
    span = hi - lo
    nrow, ncol = heights.shape
    sx, sy = terrain.size_xy
    if span > 0:
        data = ((heights - lo) / span).ravel()
    else:  # flat: all-zero data (the compiler cannot normalise a constant field)
        span, data = 1.0, np.zeros(heights.size)
    hfield = spec.add_hfield(name="terrain", size=[sx / 2, sy / 2, span, terrain_cfg.base_depth], nrow=nrow, ncol=ncol)
    hfield.userdata = data.astype(np.float32)
    cx, cy = terrain.center
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", pos=[cx, cy, lo], material="grid",
        friction=[terrain_cfg.static_friction, 0.005, 0.0001], contype=0, conaffinity=1, condim=3,
        solref=list(terrain_cfg.solref), solmix=GROUND_SOLMIX,
    )
    return terrain


def _robot_bounds(model: mujoco.MjModel) -> tuple[np.ndarray, float]:
    """The centre and the largest side of the robot's bounding box at its reference pose: MuJoCo's own centre and
    extent of a model whose floor is a plane (an infinite plane does not count there)."""
    robot = model.geom_bodyid > 0
    if not robot.any():  # a robot of bodies only: MuJoCo's own values
        return model.stat.center.copy(), float(model.stat.extent)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    radius = model.geom_rbound[robot, None]
    lo = (data.geom_xpos[robot] - radius).min(axis=0)
    hi = (data.geom_xpos[robot] + radius).max(axis=0)
    return 0.5 * (lo + hi), float((hi - lo).max())


def _add_camera(spec: mujoco.MjSpec, root, distance: float) -> None:
    # A camera that follows the robot from behind and to the side, used by play.py's videos.
    root.add_camera(name="track", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                    pos=[-1.6 * distance, -2.2 * distance, 1.0 * distance],
                    xyaxes=[0.81, -0.59, 0, 0.20, 0.28, 0.94])
