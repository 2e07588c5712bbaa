"""The heightfield contact guard (legged_lab/sim/hfield_contacts.py): spheres resting against the steep edges of
a stepped heightfield, as a foot at a stair does, through MuJoCo Warp's collision detection with and without
the guard, against MuJoCo's C collider; and Cassie on the rough terrain under random actions, where the
unguarded contacts made worlds unstable."""

from __future__ import annotations

import mujoco
import mujoco_warp as mjw
import numpy as np
import pytest
import torch
from mujoco_warp._src import collision_driver

from legged_lab import task_registry
from legged_lab.sim import hfield_contacts

RADIUS = 0.03  # m: a foot sphere
STEP = 0.2  # m: a step between two terrain cells, 0.1 m apart
NSPHERES = 300


def _stepped_scene() -> mujoco.MjModel:
    """A 2 m x 2 m heightfield of 0.2 m steps every 0.4 m along x, and spheres at random places, each resting
    1 cm deep in the terrain below its centre (the steps' edges are steep triangles of the grid)."""
    n, spacing = 20, 0.1
    half = (n - 1) * spacing / 2
    top = 2.0  # m: the elevation scale; the steps are 10 % of it
    heights = np.tile(np.where((np.arange(n) // 4) % 2 == 0, 1.0 - STEP / top, 1.0), (n, 1))
    heights[0, 0] = 0.0  # one low corner, so that MuJoCo's normalization keeps the values
    spec = mujoco.MjSpec()
    spec.add_hfield(name="terrain", nrow=n, ncol=n, size=[half, half, top, 1.0], userdata=heights.ravel().tolist())
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", contype=2, conaffinity=1)
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-0.6 * half, 0.6 * half, size=(NSPHERES, 2)):
        ground = np.interp((x + half) / spacing, np.arange(n), heights[n // 2]) * top
        body = spec.worldbody.add_body(pos=[x, y, ground + RADIUS - 0.01])
        body.add_freejoint()
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RADIUS, 0, 0], mass=1.0, contype=1, conaffinity=2)
    return spec.compile()


def _warp_contacts(model: mujoco.MjModel, guard: bool):
    """(depth, normal from the terrain, distance of the point from the sphere's centre) of every contact that
    makes a constraint, through MuJoCo Warp's collision detection, guarded or not."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    m = mjw.put_model(model)
    d = mjw.put_data(model, data, nconmax=8 * NSPHERES, njmax=40 * NSPHERES)
    mjw.kinematics(m, d)
    hfield_contacts.unguarded_collision(m, d)  # the guard, when asked for, is applied by hand
    if guard:
        hfield_contacts.guard_contacts(m, d)
    n = int(d.nacon.numpy()[0])
    dist = d.contact.dist.numpy()[:n]
    active = dist < d.contact.includemargin.numpy()[:n]
    sphere = d.contact.geom.numpy()[:n, 1]
    normal = d.contact.frame.numpy()[:n, 0]
    offset = np.linalg.norm(d.contact.pos.numpy()[:n] - d.geom_xpos.numpy()[0, sphere], axis=1)
    return -dist[active], normal[active], offset[active]


def _c_depths(model: mujoco.MjModel) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return -np.array([c.dist for c in data.contact[:data.ncon]])


def test_unguarded_contacts_at_steep_edges_are_deeper_than_the_c_colliders():
    """The defect the guard exists for: some of MuJoCo Warp's contacts at the steps are deeper than a sphere's
    radius, with vertical normals, where MuJoCo's C collider finds every contact shallower than the radius."""
    model = _stepped_scene()
    assert _c_depths(model).max() < RADIUS
    depth, normal, _ = _warp_contacts(model, guard=False)
    bad = depth > RADIUS
    assert bad.sum() >= 5
    assert np.allclose(np.abs(normal[bad, 2]), 1.0, atol=1e-3)


def test_guarded_contacts_at_steep_edges_stay_within_the_sphere():
    model = _stepped_scene()
    depth, normal, offset = _warp_contacts(model, guard=True)
    c_depth = _c_depths(model)
    assert len(depth) > NSPHERES  # every sphere keeps its contacts: none was switched off wholesale
    assert depth.max() <= RADIUS + 1e-6
    assert normal[:, 2].min() >= 0.0  # none pushes a sphere down into the terrain
    assert offset.max() <= RADIUS + 1e-4
    # the shallow contacts (most of them) are what they were, as deep as the C collider's
    assert np.median(depth) == pytest.approx(np.median(c_depth), abs=2e-3)


def test_cassie_on_rough_terrain_under_random_actions_has_no_unstable_world():
    """Without the guard, Cassie's 2 cm toe spheres at the terrain's edges make 18 of these 16 x 150 world-steps
    unstable (contacts 0.3-2.4 m deep); with it none."""
    env_cfg, _ = task_registry.get_cfgs("cassie")
    env_cfg.env.num_envs = 16
    torch.manual_seed(0)
    env = task_registry.get_task("cassie").env_class(cfg=env_cfg, device="cpu")
    assert collision_driver.collision is hfield_contacts._detect_and_guard
    env.reset()
    generator = torch.Generator().manual_seed(0)
    for _ in range(150):
        env.step(torch.randn(env.num_envs, env.num_actions, generator=generator))
    assert int(env.unstable_resets) == 0
