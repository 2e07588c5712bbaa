"""Mesh files of a robot description: found through ``package://`` or relative paths, COLLADA converted to STL (a
cache), and collision meshes replaced by boxes on request (``asset.collision_meshes = "primitives"``)."""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from legged_lab.robots.loaders.description import RobotDescriptionError
from legged_lab.utils.paths import config_file_path

# "convex_hull": a collision mesh collides as its convex hull (MuJoCo's mesh collision); "primitives": it is
# replaced by the box of its bounds (in the mesh's own frame, after the URDF scale), which collides fastest.
COLLISION_MESHES = ("convex_hull", "primitives")
MESH_FILES = (".stl", ".obj")  # mesh files MuJoCo reads; .dae is converted (trimesh with pycollada)
# Where converted .dae meshes are kept, one STL per source file and modification time.
MESH_CACHE = Path(tempfile.gettempdir()) / "legged_lab_meshes"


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


def collision_meshes_to_boxes(spec: mujoco.MjSpec, source: str) -> None:
    """asset.collision_meshes = "primitives": every colliding mesh geom becomes the box of the mesh's bounds in its
    own frame (after the file's scale); meshes no geom uses any more are dropped."""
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
