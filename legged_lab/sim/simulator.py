"""The simulator boundary: the only module that talks to mujoco_warp.

It owns the mujoco_warp Model and Data of ``num_worlds`` worlds on one device, exposes zero-copy
torch views of the state, holds the per-world model fields that domain randomization writes
(friction, masses), resets a masked subset of worlds, and runs the decimated control step
(PD torque kernel -> ``mjw.step``, ``decimation`` times). On CUDA the control step and the masked
reset are each captured once as a CUDA graph and replayed; on the CPU they run eagerly.
"""

from __future__ import annotations

import ctypes.util
import gc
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

from legged_lab.utils.config import choice  # noqa: E402

CONTROL_TYPES = {"P": 0, "V": 1, "T": 2}

# Overflows that mean lost contacts or constraints (the solver's iteration cap is not one of them).
_SERIOUS_OVERFLOW = int(
    mjw.OverflowType.NEFC | mjw.OverflowType.NJMAX_NNZ | mjw.OverflowType.BROADPHASE
    | mjw.OverflowType.NARROWPHASE | mjw.OverflowType.CCD | mjw.OverflowType.HFIELD
)


@wp.kernel
def _joint_torque_kernel(
    control_type: int,
    dt: float,
    target: wp.array2d(dtype=float),
    kp: wp.array(dtype=float),
    kd: wp.array(dtype=float),
    torque_limit: wp.array(dtype=float),
    qpos_adr: wp.array(dtype=int),
    dof_adr: wp.array(dtype=int),
    qpos: wp.array2d(dtype=float),
    qvel: wp.array2d(dtype=float),
    last_qvel: wp.array2d(dtype=float),
    ctrl: wp.array2d(dtype=float),
    torques: wp.array2d(dtype=float),
):
    """legged_gym's control law per (world, joint): P = position PD, V = velocity P(D), T = torque."""
    world, j = wp.tid()
    q = qpos[world, qpos_adr[j]]
    qd = qvel[world, dof_adr[j]]
    tau = float(0.0)
    if control_type == 0:
        tau = kp[j] * (target[world, j] - q) - kd[j] * qd
    elif control_type == 1:
        tau = kp[j] * (target[world, j] - qd) - kd[j] * (qd - last_qvel[world, j]) / dt
    else:
        tau = target[world, j]
    limit = torque_limit[j]
    tau = wp.clamp(tau, -limit, limit)
    last_qvel[world, j] = qd
    ctrl[world, j] = tau
    torques[world, j] = tau


def contact_capacity(model: mujoco.MjModel, self_collisions: bool) -> tuple[int, int]:
    """Per-world contact and constraint capacities sized from the model.

    Every robot collision geom may touch the floor at once (a fallen robot): spheres make one
    contact with a plane, capsules two, boxes and cylinders up to four; on a heightfield every geom
    may make four. Self-collisions add pairs.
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
    if self_collisions:
        ncon += 4 * len(robot)
    ncon = max(ncon, 4)
    # Pyramidal cones make 2 (condim - 1) rows per contact; joint limits and friction loss add rows.
    rows_per_contact = 2 * (int(model.geom_condim[robot].max()) - 1) if robot else 4
    njmax = rows_per_contact * ncon + int(model.jnt_limited.sum()) + model.nv
    return ncon, njmax


class Simulator:
    """Batched MuJoCo Warp simulation of one compiled model in ``num_worlds`` worlds.

    Torch views (shape (num_worlds, ...), float32, on ``device``) alias the simulator's memory:
    reading them costs nothing and writing them changes the simulation.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        num_worlds: int,
        device: str,
        decimation: int,
        control_type: str,
        kp: np.ndarray,
        kd: np.ndarray,
        torque_limit: np.ndarray,
        randomized_fields: tuple[str, ...] = (),
        nconmax: int | None = None,
        njmax: int | None = None,
        self_collisions: bool = False,
        use_cuda_graph: bool = True,
    ) -> None:
        self.mj_model = model
        self.num_worlds = num_worlds
        self.decimation = decimation
        self.control_type = choice("control.control_type", control_type, CONTROL_TYPES)
        self.wp_device = wp.get_device(device)
        self.device = torch.device(str(device) if device != "cuda" else "cuda:0")
        self.nu = model.nu
        auto_ncon, auto_njmax = contact_capacity(model, self_collisions)
        self.nconmax = nconmax or auto_ncon
        self.njmax = njmax or auto_njmax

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
            self.m = mjw.put_model(model, batch_sizes={f: num_worlds for f in randomized_fields})
            # cfrc_ext (per-body contact force) is only filled when this is on.
            self.m.opt.run_rne_postconstraint = True
            # Print only overflows that lose contacts; the solver's iteration cap is routine.
            self.m.opt.warn_overflow = _SERIOUS_OVERFLOW
            self.d = mjw.put_data(model, mjd, nworld=num_worlds, nconmax=self.nconmax, njmax=self.njmax)

            jnt = model.actuator_trnid[:, 0]
            self._qpos_adr = wp.array(model.jnt_qposadr[jnt].astype(np.int32), dtype=int)
            self._dof_adr = wp.array(model.jnt_dofadr[jnt].astype(np.int32), dtype=int)
            self._kp = wp.array(np.asarray(kp, dtype=np.float32), dtype=float)
            self._kd = wp.array(np.asarray(kd, dtype=np.float32), dtype=float)
            limit = np.where(np.isfinite(torque_limit), torque_limit, 1e9).astype(np.float32)
            self._torque_limit = wp.array(limit, dtype=float)
            self._target = wp.zeros((num_worlds, self.nu), dtype=float)
            self._torques = wp.zeros((num_worlds, self.nu), dtype=float)
            self._last_qvel = wp.zeros((num_worlds, self.nu), dtype=float)
            self._reset_mask = wp.zeros(num_worlds, dtype=bool)

        t = wp.to_torch
        # State.
        self.qpos = t(self.d.qpos)
        self.qvel = t(self.d.qvel)
        self.ctrl = t(self.d.ctrl)
        self.xpos = t(self.d.xpos)  # (N, nbody, 3) body frame origins, world frame
        self.xquat = t(self.d.xquat)  # (N, nbody, 4)
        self.cfrc_ext = t(self.d.cfrc_ext)  # (N, nbody, 6): (torque, force) on each body, world frame
        self.overflow = t(self.d.overflow)
        # Contacts of the last physics step, all worlds in one list (the first nacon entries are in use).
        self._contact_dist = t(self.d.contact.dist)
        self._contact_world = t(self.d.contact.worldid)
        self._nacon = t(self.d.nacon)
        self._contact_slots = torch.arange(self._contact_dist.shape[0], device=self._contact_dist.device)
        self._deepest = torch.zeros(num_worlds, device=self._contact_dist.device)
        # Control.
        self.joint_target = t(self._target)  # P: positions, V: velocities, T: torques
        self.torques = t(self._torques)  # torques applied in the last substep
        self.reset_mask = t(self._reset_mask)
        # Per-world model fields (present only if listed in randomized_fields).
        self.model_fields = {name: t(getattr(self.m, name)) for name in randomized_fields}

        self._graphs: dict[str, object] = {}
        self._use_graph = use_cuda_graph and self.wp_device.is_cuda
        self._inside_torch_capture = False  # launch kernels one by one into a capture someone else owns
        if self.wp_device.is_cuda:
            # One stream for warp and torch: ordering between torch ops and graph launches is implied.
            torch.cuda.set_device(self.device)
            torch.cuda.set_stream(wp.stream_to_torch(wp.get_stream(self.wp_device)))

    # ----------------------------------------------------------------------------------------------
    @property
    def contact_forces(self) -> torch.Tensor:
        """Net contact force on every body, world frame, shape (N, nbody, 3)."""
        return self.cfrc_ext[..., 3:6]

    def _control_step(self) -> None:
        for substep in range(self.decimation):
            wp.launch(
                _joint_torque_kernel,
                dim=(self.num_worlds, self.nu),
                inputs=[self.control_type, float(self.mj_model.opt.timestep), self._target, self._kp, self._kd,
                        self._torque_limit, self._qpos_adr, self._dof_adr, self.d.qpos, self.d.qvel,
                        self._last_qvel],
                outputs=[self.d.ctrl, self._torques],
            )
            # Contact forces (cfrc_ext) are read after the control step only: compute them in its last
            # substep alone (rne_postconstraint, ~4 % of a physics step), not in every one.
            self.m.opt.run_rne_postconstraint = substep == self.decimation - 1
            mjw.step(self.m, self.d)
        self.m.opt.run_rne_postconstraint = True  # forward() and other callers get contact forces

    def _masked_reset(self) -> None:
        mjw.reset_data(self.m, self.d, reset=self._reset_mask)

    def _capture(self, fn):
        # Kernels compile on first use, which cannot happen inside a capture: run once eagerly first.
        with wp.ScopedDevice(self.wp_device):
            fn()
            gc_was_enabled = gc.isenabled()
            gc.disable()  # a collection during capture could free arrays the graph refers to
            try:
                with wp.ScopedCapture() as capture:
                    fn()
            finally:
                if gc_was_enabled:
                    gc.enable()
        return capture.graph

    def _launch(self, fn, graph_name: str) -> None:
        """Run fn: on CUDA as a graph captured on first use and replayed after, on the CPU eagerly."""
        if self._use_graph and not self._inside_torch_capture:
            graph = self._graphs.get(graph_name)
            if graph is None:
                graph = self._graphs[graph_name] = self._capture(fn)
            wp.capture_launch(graph)
        else:
            with wp.ScopedDevice(self.wp_device):
                fn()

    def step(self) -> None:
        """Advance every world by one control step (decimation physics steps)."""
        self._launch(self._control_step, "step")

    def reset(self, mask: torch.Tensor) -> None:
        """Reset the worlds where ``mask`` is True to the model's default state (qpos0, zero velocity).

        The caller then writes their qpos/qvel through the views. No host synchronization.
        """
        self.reset_mask.copy_(mask)
        self._launch(self._masked_reset, "reset")
        self.joint_target.masked_fill_(mask[:, None], 0.0)
        t_last = wp.to_torch(self._last_qvel)
        t_last.masked_fill_(mask[:, None], 0.0)

    def capture_with_torch(self, fn) -> torch.cuda.CUDAGraph:
        """Capture fn (torch ops and this simulator's steps and resets) as one torch CUDA graph.

        A warp graph cannot be launched inside another capture, so the physics kernels are recorded
        one by one into torch's capture, which warp joins as an external capture (its solver loop
        becomes a conditional node of the torch graph). fn must have run eagerly once before, so that
        every kernel is compiled.
        """
        graph = torch.cuda.CUDAGraph()
        stream = torch.cuda.current_stream(self.device)
        self._inside_torch_capture = True
        try:
            with torch.cuda.graph(graph, stream=stream):
                wp.capture_begin(device=self.wp_device, force_module_load=False, external=True)
                try:
                    fn()
                finally:
                    wp.capture_end(device=self.wp_device)
        finally:
            self._inside_torch_capture = False
        return graph

    def forward(self) -> None:
        """Recompute derived quantities (positions, contacts, forces) from qpos/qvel without stepping."""
        with wp.ScopedDevice(self.wp_device):
            mjw.forward(self.m, self.d)

    def deepest_penetration(self) -> torch.Tensor:
        """Per world, the deepest penetration of its contacts in the last physics step (m; 0 without contacts).
        Tensor work only: no host sync, so it runs inside a captured step."""
        in_use = self._contact_slots < self._nacon
        depth = torch.where(in_use, -self._contact_dist, 0.0).clamp(min=0.0)
        return self._deepest.zero_().scatter_reduce_(0, self._contact_world.long(), depth, "amax")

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

    def get_mjdata(self, world: int = 0) -> mujoco.MjData:
        """Copy one world's state into a host MjData (for rendering)."""
        mjd = mujoco.MjData(self.mj_model)
        mjd.qpos[:] = self.qpos[world].detach().cpu().numpy()
        mjd.qvel[:] = self.qvel[world].detach().cpu().numpy()
        mujoco.mj_forward(self.mj_model, mjd)
        return mjd
