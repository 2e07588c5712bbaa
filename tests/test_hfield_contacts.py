"""The heightfield contact guard (legged_lab/sim/hfield_contacts.py): spheres resting against the steep edges of
a stepped heightfield, as a foot at a stair does, through MuJoCo Warp's collision detection with and without
the guard, against MuJoCo's C collider; and Cassie on the rough terrain under random actions, where the
unguarded contacts made worlds unstable."""

from __future__ import annotations

import mujoco
import mujoco_warp as mjw
import numpy as np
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
    """Per sphere, the deepest penetration of its contacts that make a constraint, and the up component of every
    such contact's normal (from the terrain), through MuJoCo Warp's collision detection, guarded or not."""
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
    spheres = d.contact.geom.numpy()[:n, 1][active]
    return _deepest_per_sphere(spheres.tolist(), (-dist[active]).tolist()), d.contact.frame.numpy()[:n, 0, 2][active]


def _c_deepest(model: mujoco.MjModel) -> dict[int, float]:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    contacts = data.contact[:data.ncon]
    return _deepest_per_sphere([int(c.geom[1]) for c in contacts], [-float(c.dist) for c in contacts])


def _deepest_per_sphere(spheres: list[int], depths: list[float]) -> dict[int, float]:
    deepest = {}
    for sphere, depth in zip(spheres, depths, strict=True):
        deepest[sphere] = max(deepest.get(sphere, -1.0), depth)
    return deepest


def test_unguarded_contacts_at_steep_edges_are_deeper_than_the_c_colliders():
    """The defect the guard exists for: at the steps some of MuJoCo Warp's contacts are deeper than a sphere's
    radius, where MuJoCo's C collider finds every contact shallower than the radius."""
    model = _stepped_scene()
    assert max(_c_deepest(model).values()) < RADIUS
    deepest, _ = _warp_contacts(model, guard=False)
    assert sum(depth > RADIUS for depth in deepest.values()) >= 5


def test_guarded_contacts_at_steep_edges_are_as_deep_as_the_c_colliders():
    """With the guard, every sphere the C collider finds in contact keeps a contact, none deeper than the C
    collider's, and for nearly all (291 of 300) the deepest is as deep: the contacts switched off were EPA's
    failures and the neighbouring prisms' contacts that stay are right; the other 9 are left 0.4-2 cm
    shallower."""
    model = _stepped_scene()
    expected = _c_deepest(model)
    deepest, up = _warp_contacts(model, guard=True)
    assert set(deepest) == set(expected)
    errors = np.array([deepest[s] - expected[s] for s in expected])
    assert errors.max() < 2e-3
    assert (np.abs(errors) < 2e-3).mean() >= 0.95
    assert up.min() > 0.0


def test_cassie_on_rough_terrain_under_random_actions_has_no_unstable_world():
    """Without the guard, Cassie's 2 cm toe spheres at the terrain's edges make 18 of these 16 x 150 world-steps
    unstable (speeds over the limit, or contacts 0.3-2.4 m deep); with it none."""
    env_cfg, _ = task_registry.get_cfgs("cassie")
    env_cfg.env.num_envs = 16
    torch.manual_seed(0)
    env = task_registry.get_task("cassie").env_class(cfg=env_cfg, device="cpu")
    assert collision_driver.collision is hfield_contacts._detect_and_guard  # (installed process-wide)
    env.reset()
    generator = torch.Generator().manual_seed(0)
    for _ in range(150):
        env.step(torch.randn(env.num_envs, env.num_actions, generator=generator))
    assert int(env.unstable_resets) == 0
