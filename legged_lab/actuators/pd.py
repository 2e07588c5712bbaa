"""legged_gym's joint control law (``control_law``) as one warp kernel per physics substep: the default actuator
("pd")."""

from __future__ import annotations

import torch
import warp as wp

from legged_lab.actuators import control_law
from legged_lab.actuators.base import CONTROL_TYPES, Actuator, JointDrive, register_actuator
from legged_lab.sim.simulator import Simulator  # also initializes warp (quietly on a machine without CUDA)

# The control law's own definitions, compiled as warp functions (the kernel's branches follow CONTROL_TYPES).
_position_pd = wp.func(control_law.position_pd)
_velocity_pd = wp.func(control_law.velocity_pd)
_direct_torque = wp.func(control_law.direct_torque)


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
    """The control law's torque per (world, joint): P = position PD, V = velocity P(D), T = torque."""
    world, j = wp.tid()
    q = qpos[world, qpos_adr[j]]
    qd = qvel[world, dof_adr[j]]
    tau = float(0.0)
    if control_type == 0:
        tau = _position_pd(target[world, j], q, qd, last_qvel[world, j], kp[j], kd[j], dt)
    elif control_type == 1:
        tau = _velocity_pd(target[world, j], q, qd, last_qvel[world, j], kp[j], kd[j], dt)
    else:
        tau = _direct_torque(target[world, j], q, qd, last_qvel[world, j], kp[j], kd[j], dt)
    limit = torque_limit[j]
    tau = wp.clamp(tau, -limit, limit)
    last_qvel[world, j] = qd
    ctrl[world, j] = tau
    torques[world, j] = tau


@register_actuator("pd")
class PDActuator(Actuator):
    """legged_gym's ``_compute_torques`` (``control_law.TORQUES``: P, V or T), clipped to the torque limits, once
    per physics substep; qd_last, the V law's velocity of the previous substep, is per-world state."""

    def __init__(self, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> None:
        super().__init__(drive, num_worlds, device, cfg)
        self.control_code = CONTROL_TYPES.index(drive.control_type)
        self.last_qvel = torch.zeros_like(self.target)  # V: each joint's velocity in the previous substep
        # Warp views of the actuator's tensors (they alias the same memory and keep it alive).
        self._params = [wp.from_torch(t.contiguous()) for t in (drive.kp.float(), drive.kd.float(),
                        drive.torque_limit.float(), drive.qpos_adr.int(), drive.dof_adr.int())]
        self._target, self._torques, self._last_qvel = (wp.from_torch(t) for t in
                                                        (self.target, self.torques, self.last_qvel))
        self._sim_views: tuple[Simulator, list] | None = None  # the simulator's state as warp arrays

    def _state_of(self, sim: Simulator) -> list:
        if self._sim_views is None or self._sim_views[0] is not sim:
            self._sim_views = (sim, [wp.from_torch(sim.qpos), wp.from_torch(sim.qvel), wp.from_torch(sim.ctrl)])
        return self._sim_views[1]

    def apply(self, sim: Simulator) -> None:
        qpos, qvel, ctrl = self._state_of(sim)
        wp.launch(_joint_torque_kernel, dim=self.target.shape, device=sim.wp_device,
                  inputs=[self.control_code, float(self.drive.physics_dt), self._target, *self._params, qpos, qvel,
                          self._last_qvel],
                  outputs=[ctrl, self._torques])

    def reset(self, mask: torch.Tensor) -> None:
        super().reset(mask)
        self.last_qvel.masked_fill_(mask.unsqueeze(1), 0.0)
