"""The simulator boundary: the only module that talks to mujoco_warp.

It owns the mujoco_warp Model and Data of ``num_worlds`` worlds on one device, exposes zero-copy
torch views of the state, holds the per-world model fields that domain randomization writes
(friction, masses), and offers the raw physics calls: one physics step, forward kinematics, a masked
reset. What drives the joints (legged_lab.actuators), how many physics steps make a control step and
whether the work is recorded as a CUDA graph (legged_lab.utils.cuda_graph) is the caller's business.
"""

from __future__ import annotations

import ctypes.util
import os
import warnings

import mujoco
import numpy as np
import torch
import warp as wp

# Warp 1.19 reports kernel compiles and its start-up banner at INFO level; keep warnings only.
wp.config.log_level = wp.LOG_WARNING


def _init_warp_quietly() -> None:
    """Initialize warp; on a machine without a CUDA driver hide its native 'no driver' warning.

    A CPU-only machine is a supported case, and the warning would be the first line of every error
    message the scripts print.
    """
    if ctypes.util.find_library("cuda") is not None:
        wp.init()
        return
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    try:
        wp.init()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


_init_warp_quietly()

import mujoco_warp as mjw  # noqa: E402

from legged_lab.sim import hfield_contacts  # noqa: E402
from legged_lab.sim.options import adapt_to_mujoco_warp  # noqa: E402
from legged_lab.utils.cuda_graph import share_stream_with_warp  # noqa: E402


@wp.kernel
def _deepest_penetration_kernel(nacon: wp.array(dtype=int), dist: wp.array(dtype=float),
                                worldid: wp.array(dtype=int), deepest: wp.array(dtype=float)):
    i = wp.tid()
    if i < nacon[0]:
        depth = -dist[i]
        if depth > 0.0:
            wp.atomic_max(deepest, worldid[i], depth)


_compile_notice_given = False


def announce_compiling() -> None:
    """One line, once per process, when Warp's kernel cache is empty: the next kernel launches compile
    (about a minute on a GPU), which would otherwise look like a silent hang."""
    global _compile_notice_given
    cache = wp.config.kernel_cache_dir
    if _compile_notice_given or (cache and os.path.isdir(cache) and os.listdir(cache)):
        return
    _compile_notice_given = True
    print(f"compiling Warp's kernels into {cache} (an empty cache: about a minute on a GPU, several on a CPU; "
          "later runs load them)", flush=True)


# The state a physics step carries to the next: MuJoCo's integration state and the solver's warm start.
STATE_FIELDS = ("qpos", "qvel", "act", "history", "plastic", "ctrl", "qacc_warmstart", "qfrc_applied", "xfrc_applied",
                "eq_active", "mocap_pos", "mocap_quat", "userdata", "time")

# Overflows that mean lost contacts or constraints (the solver's iteration cap is not one of them).
_SERIOUS_OVERFLOW = int(
    mjw.OverflowType.NEFC | mjw.OverflowType.NJMAX_NNZ | mjw.OverflowType.BROADPHASE
    | mjw.OverflowType.NARROWPHASE | mjw.OverflowType.CCD | mjw.OverflowType.HFIELD
)


def contact_capacity(model: mujoco.MjModel) -> tuple[int, int]:
    """Per-world contact and constraint capacities sized from the model.

    Every robot collision geom may touch the floor at once (a fallen robot): spheres make one
    contact with a plane, capsules two, boxes and cylinders up to four; on a heightfield every geom
    may make four. Robot geoms that collide with each other (asset.self_collisions) add pairs.
    """
    per_type = {
        int(mujoco.mjtGeom.mjGEOM_SPHERE): 1, int(mujoco.mjtGeom.mjGEOM_CAPSULE): 2,
        int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): 1, int(mujoco.mjtGeom.mjGEOM_CYLINDER): 4,
        int(mujoco.mjtGeom.mjGEOM_BOX): 4,
    }
    colliding = [g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]]
    robot = [g for g in colliding if model.geom_bodyid[g] != 0]
    ncon = sum(per_type.get(int(model.geom_type[g]), 4) for g in robot)
    if model.nhfield:  # heightfields collide through the convex path: up to 4 contacts per pair
        ncon = max(ncon, 4 * len(robot))
    # Two geoms collide when one's contype shares a bit with the other's conaffinity.
    if robot and np.bitwise_or.reduce(model.geom_contype[robot]) & np.bitwise_or.reduce(model.geom_conaffinity[robot]):
        ncon += 4 * len(robot)
    ncon = max(ncon, 4)
    # Pyramidal cones make 2 (condim - 1) rows per contact; joint limits and friction loss add rows.
    rows_per_contact = 2 * (int(model.geom_condim[robot].max()) - 1) if robot else 4
    njmax = rows_per_contact * ncon + int(model.jnt_limited.sum()) + model.nv
    return ncon, njmax


class Simulator:
    """Batched MuJoCo Warp simulation of one compiled model in ``num_worlds`` worlds.

    ``sim_cfg`` is the config's ``sim`` section (the contact and constraint capacities; the physics options are
    in the model, legged_lab.sim.options). ``per_world_fields`` names the model fields that get one value per
    world (domain randomization writes them through ``model_fields``). Torch views (shape (num_worlds, ...),
    float32, on ``device``) alias the simulator's memory: reading them costs nothing and writing them changes
    the simulation.
    """

    def __init__(self, model: mujoco.MjModel, num_worlds: int, sim_cfg, device: str,
                 per_world_fields: tuple[str, ...] = ()) -> None:
        adapt_to_mujoco_warp(model)
        if model.nhfield:
            hfield_contacts.install()  # MuJoCo Warp's heightfield contacts at steep edges need a guard
        announce_compiling()
        self.mj_model = model
        self.num_worlds = num_worlds
        self.wp_device = wp.get_device(device)
        self.device = torch.device(str(device) if device != "cuda" else "cuda:0")
        self.nu = model.nu
        auto_ncon, auto_njmax = contact_capacity(model)
        self.nconmax = sim_cfg.nconmax or auto_ncon
        self.njmax = sim_cfg.njmax or auto_njmax

        mjd = mujoco.MjData(model)
        if model.nhfield:
            # At qpos0 the robot may sit inside the terrain, with more hfield contacts than the
            # buffers hold; the initial data needs none (the env resets every world first).
            flags = model.opt.disableflags
            model.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
            mujoco.mj_forward(model, mjd)
            model.opt.disableflags = flags
        else:
            mujoco.mj_forward(model, mjd)
        with wp.ScopedDevice(self.wp_device):
            self.m = mjw.put_model(model, batch_sizes={f: num_worlds for f in per_world_fields})
            # Print only overflows that lose contacts; the solver's iteration cap is routine.
            self.m.opt.warn_overflow = _SERIOUS_OVERFLOW
            self.d = mjw.put_data(model, mjd, nworld=num_worlds, nconmax=self.nconmax, njmax=self.njmax)
            self._reset_mask = wp.zeros(num_worlds, dtype=bool)

        t = wp.to_torch
        # State.
        self.qpos = t(self.d.qpos)
        self.qvel = t(self.d.qvel)
        self.ctrl = t(self.d.ctrl)  # (N, nu) motor torques of the next physics step (the actuator writes them)
        self.xpos = t(self.d.xpos)  # (N, nbody, 3) body frame origins, world frame
        self.xquat = t(self.d.xquat)  # (N, nbody, 4)
        self.cfrc_ext = t(self.d.cfrc_ext)  # (N, nbody, 6): (torque, force) on each body, world frame
        self.time = t(self.d.time)  # (N,) s of simulated time
        self.overflow = t(self.d.overflow)
        # Solver statistics of the last physics step, per world (benchmarks/profile_physics.py reads them).
        self.solver_iterations = t(self.d.solver_niter)
        self.constraint_rows = t(self.d.nefc)
        # Contacts of the last physics step, all worlds in one list (the first nacon entries are in use).
        self.num_contacts = t(self.d.nacon)  # (1,) contacts in use, all worlds together
        self._deepest = torch.zeros(num_worlds, device=self.qpos.device)
        self._deepest_wp = wp.from_torch(self._deepest)
        self.reset_mask = t(self._reset_mask)
        # Per-world model fields (present only if listed in per_world_fields).
        self.model_fields = {name: t(getattr(self.m, name)) for name in per_world_fields}
        # The STATE_FIELDS this model has (an empty one, e.g. act without actuator states, is left out).
        self._state = {name: view for name in STATE_FIELDS if (view := t(getattr(self.d, name))).numel()}

        if self.wp_device.is_cuda:
            share_stream_with_warp(self.wp_device, self.device)  # what a captured step's order relies on

    # ----------------------------------------------------------------------------------------------
    @property
    def contact_forces(self) -> torch.Tensor:
        """Net contact force on every body, world frame, shape (N, nbody, 3)."""
        return self.cfrc_ext[..., 3:6]

    def step(self, contact_forces: bool = True) -> None:
        """Advance every world by one physics step with the torques in ``ctrl``.

        ``contact_forces=False`` skips computing ``cfrc_ext`` (rne_postconstraint, ~4 % of a step) in a step
        whose forces nobody reads: the substeps of a control step before its last one.
        """
        self.m.opt.run_rne_postconstraint = contact_forces
        with wp.ScopedDevice(self.wp_device):
            mjw.step(self.m, self.d)

    def forward(self) -> None:
        """Recompute derived quantities (positions, contacts, forces) from qpos/qvel without stepping."""
        self.m.opt.run_rne_postconstraint = True
        with wp.ScopedDevice(self.wp_device):
            mjw.forward(self.m, self.d)

    def reset(self, mask: torch.Tensor) -> None:
        """Reset the worlds where ``mask`` is True to the model's default state (qpos0, zero velocity).

        The caller then writes their qpos/qvel through the views. No host synchronization.
        """
        self.reset_mask.copy_(mask)
        with wp.ScopedDevice(self.wp_device):
            mjw.reset_data(self.m, self.d, reset=self._reset_mask)

    def deepest_penetration(self) -> torch.Tensor:
        """Per world, the deepest penetration of its contacts in the last physics step (m; 0 without contacts).
        One kernel over the contacts in use, no host sync (it runs inside a captured step). The unused slots of
        the contact list all carry world 0: a reduction over every slot made the GPU serialize that many
        atomic updates of world 0's entry."""
        self._deepest.zero_()
        wp.launch(_deepest_penetration_kernel, dim=self.d.contact.dist.shape[0], device=self.wp_device,
                  inputs=[self.d.nacon, self.d.contact.dist, self.d.contact.worldid], outputs=[self._deepest_wp])
        return self._deepest

    def overflowed_worlds(self) -> torch.Tensor:
        """Number of worlds whose contact or constraint buffers overflowed (a tensor; no host sync)."""
        return ((self.overflow & _SERIOUS_OVERFLOW) != 0).sum()

    def check_overflow(self) -> None:
        """Warn (host sync) when any world overflowed: its contacts were dropped, so its physics is wrong."""
        count = int(self.overflowed_worlds().item())
        if count:
            warnings.warn(
                f"{count} of {self.num_worlds} worlds overflowed their contact/constraint buffers "
                f"(nconmax={self.nconmax}, njmax={self.njmax} per world); raise sim.nconmax / sim.njmax",
                RuntimeWarning, stacklevel=2,
            )
            self.overflow.zero_()

    def state_snapshot(self) -> dict[str, torch.Tensor]:
        """A copy of every world's state that the next physics step starts from (STATE_FIELDS this model has,
        by name): ``restore_state`` of it makes the following steps repeat the ones after the copy."""
        return {name: view.clone() for name, view in self._state.items()}

    def restore_state(self, snapshot: dict[str, torch.Tensor]) -> None:
        """Write a ``state_snapshot`` (or tensors of its shapes, e.g. one of several stacked snapshots) back into
        the simulator. Derived quantities (positions, contacts) follow at the next step or ``forward()``. No host
        synchronization: it can run inside a captured CUDA graph."""
        if snapshot.keys() != self._state.keys():
            raise KeyError(f"a state snapshot holds {sorted(self._state)}; got {sorted(snapshot)}")
        for name, view in self._state.items():
            view.copy_(snapshot[name])

    def get_mjdata(self, world: int = 0) -> mujoco.MjData:
        """Copy one world's state into a host MjData (for rendering)."""
        mjd = mujoco.MjData(self.mj_model)
        mjd.qpos[:] = self.qpos[world].detach().cpu().numpy()
        mjd.qvel[:] = self.qvel[world].detach().cpu().numpy()
        mujoco.mj_forward(self.mj_model, mjd)
        return mjd
