"""The ground of an exported scene in numpy: its height under given points, and how low the robot reaches.

A plane floor is flat at its z. A heightfield floor is read back from the MjModel's hfield (the MJCF carries
its elevation data): MuJoCo's surface is ``geom z + data * size[2]`` over a grid centred on the geom, row r at
``y = -size[1] + 2 r size[1] / (nrow - 1)``, column c likewise along x, so the grid is the env's terrain grid
and ``heights`` answers as the env's height scan does (``terrains.HeightLookup``: the minimum of the cell's
lower-left vertex and its +x and +y neighbours).
"""

from __future__ import annotations

import mujoco
import numpy as np


class GroundHeight:
    """Height of the geom named ``floor`` of a model at world xy points."""

    def __init__(self, model: mujoco.MjModel, floor: str = "floor") -> None:
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, floor)
        if gid < 0:
            raise ValueError(f"the model has no geom named {floor!r}")
        self.z = float(model.geom_pos[gid, 2])
        self.grid = None
        if model.geom_type[gid] == mujoco.mjtGeom.mjGEOM_HFIELD:
            h = model.geom_dataid[gid]
            nrow, ncol = int(model.hfield_nrow[h]), int(model.hfield_ncol[h])
            sx, sy, top = (float(v) for v in model.hfield_size[h, :3])
            adr = int(model.hfield_adr[h])
            data = model.hfield_data[adr:adr + nrow * ncol].astype(np.float64).reshape(nrow, ncol)
            self.grid = self.z + data * top
            cx, cy = (float(v) for v in model.geom_pos[gid, :2])
            self.origin = np.array([cx - sx, cy - sy])
            self.scale = 2.0 * sx / (ncol - 1)

    def heights(self, xy: np.ndarray) -> np.ndarray:
        """``xy`` (..., 2) world points -> (...) ground heights (m)."""
        xy = np.asarray(xy, dtype=np.float64)
        if self.grid is None:
            return np.full(xy.shape[:-1], self.z)
        nrow, ncol = self.grid.shape
        idx = np.floor((xy - self.origin) / self.scale).astype(np.int64)
        c = np.clip(idx[..., 0], 0, ncol - 2)
        r = np.clip(idx[..., 1], 0, nrow - 2)
        g = self.grid
        return np.minimum(np.minimum(g[r, c], g[r, c + 1]), g[r + 1, c])


def lowest_point(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """World z of the lowest point of the robot's collision geoms (after ``mj_kinematics``): exact for spheres,
    capsules, cylinders, boxes and ellipsoids, the bounding box for other shapes."""
    lowest = np.inf
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue  # the floor, or a visual geom
        z, axes, size = data.geom_xpos[g, 2], data.geom_xmat[g].reshape(3, 3)[2], model.geom_size[g]
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            reach = size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            reach = abs(axes[2]) * size[1] + size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            reach = abs(axes[2]) * size[1] + size[0] * np.sqrt(max(0.0, 1.0 - axes[2] ** 2))
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            reach = float(np.abs(axes) @ size)
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            reach = float(np.sqrt(np.sum((axes * size) ** 2)))
        else:  # a mesh: its axis-aligned box in the geom frame
            center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            z, reach = z + axes @ center, float(np.abs(axes) @ half)
        lowest = min(lowest, z - reach)
    return float(lowest)
