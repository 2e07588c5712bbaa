"""A guard on MuJoCo Warp's heightfield contacts, between its collision detection and its constraints.

MuJoCo Warp 4.0 collides a geom with a heightfield prism by prism (GJK and EPA). Where the terrain has a
steep edge (a stair, an obstacle, a gap: one grid cell from one height to the next), EPA sometimes settles on
the prism's top or bottom instead of its steep face: the contact comes back with a vertical normal and a depth
of up to the step's height (tens of cm on a foot sphere of 2-3 cm), or with a normal pointing down into the
terrain, or with its point far from the geom. MuJoCo's C collider finds the shallow contact with the step's
face in the same states. One such contact fires a foot at hundreds of rad/s: the world goes unstable and is
reset, and a robot that steps near edges all the time (Cassie's toes, A1's feet) barely learns.

The guard runs once per physics step over the contacts in use (one kernel, no host sync, inside the captured
step) and switches off a heightfield contact that shows EPA's failure: a normal pointing down (a heightfield's
surface faces up), a penetration deeper than the geom's own thickness (a sphere's, capsule's or cylinder's
radius, a box's smallest half-size), or a point beyond the geom's bounding sphere. MuJoCo Warp writes up to four
contacts per geom and heightfield; the others, from the neighbouring prisms, stay, and on a stepped test terrain
they are as deep as the C collider's for 291 of 300 spheres (the rest shallower, never deeper). The price: a
geom that really sinks deeper than its own thickness loses that contact (the env's speed check still catches
a world that blows up). Contacts of every other pair are untouched. tests/test_hfield_contacts.py sets spheres
against steps and compares with MuJoCo's C collider.
"""

from __future__ import annotations

import mujoco
import warp as wp
from mujoco_warp._src import collision_driver

HFIELD = wp.constant(int(mujoco.mjtGeom.mjGEOM_HFIELD))
SPHERE = wp.constant(int(mujoco.mjtGeom.mjGEOM_SPHERE))
CAPSULE = wp.constant(int(mujoco.mjtGeom.mjGEOM_CAPSULE))
ELLIPSOID = wp.constant(int(mujoco.mjtGeom.mjGEOM_ELLIPSOID))
CYLINDER = wp.constant(int(mujoco.mjtGeom.mjGEOM_CYLINDER))
BOX = wp.constant(int(mujoco.mjtGeom.mjGEOM_BOX))


@wp.func
def _thickness(geom_type: int, size: wp.vec3, rbound: float) -> float:
    if geom_type == SPHERE or geom_type == CAPSULE or geom_type == CYLINDER:
        return size[0]
    if geom_type == BOX or geom_type == ELLIPSOID:
        return wp.min(size[0], wp.min(size[1], size[2]))
    return rbound


@wp.kernel
def _guard_kernel(nacon: wp.array(dtype=int), geom_type: wp.array(dtype=int),
                  geom_size: wp.array2d(dtype=wp.vec3), geom_rbound: wp.array2d(dtype=float),
                  contact_geom: wp.array(dtype=wp.vec2i), contact_worldid: wp.array(dtype=int),
                  geom_xpos: wp.array2d(dtype=wp.vec3), contact_frame: wp.array(dtype=wp.mat33),
                  contact_includemargin: wp.array(dtype=float), contact_dist: wp.array(dtype=float),
                  contact_pos: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    if i >= nacon[0]:
        return
    g = contact_geom[i]
    if g[0] < 0 or g[1] < 0:  # a flex contact: no geom pair
        return
    if geom_type[g[0]] == HFIELD:
        other = g[1]
        sign = 1.0  # the normal points from geom 0 (the terrain) to geom 1
    elif geom_type[g[1]] == HFIELD:
        other = g[0]
        sign = -1.0
    else:
        return
    if sign * contact_frame[i][0, 2] < 0.0:  # the normal, from the terrain to the geom, points down
        contact_dist[i] = contact_includemargin[i]  # not below the margin: no constraint is made of it
        return
    w = contact_worldid[i]
    rbound = geom_rbound[w % geom_rbound.shape[0], other]
    thickness = _thickness(geom_type[other], geom_size[w % geom_size.shape[0], other], rbound)
    if -contact_dist[i] > thickness or wp.length(contact_pos[i] - geom_xpos[w, other]) > rbound:
        contact_dist[i] = contact_includemargin[i]  # EPA's failure: deeper than the geom, or away from it


def guard_contacts(m, d) -> None:
    """Apply the guard to the contacts of the last collision detection of ``d`` (MuJoCo Warp model ``m``)."""
    wp.launch(_guard_kernel, dim=d.naconmax, inputs=[
        d.nacon, m.geom_type, m.geom_size, m.geom_rbound, d.contact.geom, d.contact.worldid, d.geom_xpos,
        d.contact.frame, d.contact.includemargin, d.contact.dist, d.contact.pos])


unguarded_collision = collision_driver.collision  # MuJoCo Warp's own, kept for comparison


def _detect_and_guard(m, d, *args, **kwargs):
    unguarded_collision(m, d, *args, **kwargs)
    if m.nhfield:
        guard_contacts(m, d)


def install() -> None:
    """Make MuJoCo Warp's collision detection (which its step and forward call) apply the guard to every model
    with a heightfield; models without one skip it. Idempotent."""
    collision_driver.collision = _detect_and_guard
