"""The ground of a scene: a plane, or the generated terrain (legged_lab.terrains) as a heightfield, with its
checker material."""

from __future__ import annotations

import mujoco
import numpy as np

from legged_lab.robots.model import GROUND
from legged_lab.utils.config import choice

MESH_TYPES = ("plane", "heightfield")
# MuJoCo weighs two geoms' solref by their solmix: against the robot's 1, the ground's value is the contact's
# (to 1e-6).
GROUND_SOLMIX = 1e6


def add_ground(spec: mujoco.MjSpec, terrain_cfg):
    """Textures (the floor's checker, the sky) and the ground geom "floor": a plane, or a heightfield (returns
    its Terrain) for ``terrain.mesh_type`` "heightfield"; None for a plane."""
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
    if choice("terrain.mesh_type", terrain_cfg.mesh_type, MESH_TYPES) == "heightfield":
        return _add_heightfield(spec, terrain_cfg)
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], material="grid",
        friction=[terrain_cfg.static_friction, 0.005, 0.0001], contype=0, conaffinity=GROUND, condim=3,
    )
    return None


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
        friction=[terrain_cfg.static_friction, 0.005, 0.0001], contype=0, conaffinity=GROUND, condim=3,
        solref=list(terrain_cfg.solref), solmix=GROUND_SOLMIX,
    )
    return terrain
