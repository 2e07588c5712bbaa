"""A hand-written balance controller for CubeBot: the baseline a learned corner policy should match.

A PD on the tilt of corner 0 from the vertical gives the torque wanted on the cube; the six wheel
torques that produce it (a wheel driven with torque T about its axis a pushes the cube with -T a) come
from the pseudo-inverse of the wheel axes, and reach the wheels through the task's own velocity loop
(target = current speed + torque / gain), i.e. as actions a policy could output.
"""

from __future__ import annotations

import torch

from legged_lab.utils.math import quat_rotate


class CornerBalancePD:
    def __init__(self, env, kp: float = 17.0, kd: float = 2.4) -> None:
        self.env, self.kp, self.kd = env, kp, kd
        dev = env.device
        self.corner_up = env.corner_offsets[0] / env.corner_offsets[0].norm()
        # wheel hinge axes in the cube's frame, in actuator (dof) order; wheel frames are parallel to it
        joint_ids = env.mj_model.actuator_trnid[:, 0]
        self.axes = torch.tensor(env.mj_model.jnt_axis[joint_ids], dtype=torch.float32, device=dev)
        self.gain = env.cfg.control.stiffness["wheel"]
        self.up = torch.tensor([0.0, 0.0, 1.0], device=dev)

    def wheel_torques(self) -> torch.Tensor:
        env, n = self.env, self.env.num_envs
        q = env.root_quat
        tilt = torch.linalg.cross(quat_rotate(q, self.corner_up.expand(n, 3)), self.up.expand(n, 3))
        torque_on_cube = self.kp * tilt - self.kd * quat_rotate(q, env.root_ang_vel_b)
        axes = quat_rotate(q.unsqueeze(1).expand(-1, len(self.axes), 4), self.axes.expand(n, -1, -1))
        return -(torch.linalg.pinv(axes.transpose(1, 2)) @ torque_on_cube.unsqueeze(-1)).squeeze(-1)

    def actions(self, wheel_torques: torch.Tensor | None = None) -> torch.Tensor:
        """Actions in [-1, 1] that make the velocity loop apply ``wheel_torques`` (default: the PD's)."""
        torques = self.wheel_torques() if wheel_torques is None else wheel_torques
        target = self.env.dof_vel + torques / self.gain
        return (target / self.env.max_wheel_speed).clamp(-1.0, 1.0)
