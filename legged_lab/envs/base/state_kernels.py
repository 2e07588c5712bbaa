"""Warp kernels for the env step's fixed per-world bookkeeping: the base frame and the termination checks.

Each is one launch over the worlds where torch needs 10-25 small kernels (the base frame runs twice a step:
after the physics and after the resets). On a GPU the env step's torch work is launch-bound, each small kernel
costing a few microseconds whatever its size, so these two stages are the cheapest to fuse; the reward and
observation terms stay torch, where a task adds its own. The kernels read and write the env's torch tensors in
place (zero-copy warp views made once, so a captured step keeps them), on the CPU as on CUDA.
"""

from __future__ import annotations

import torch
import warp as wp


@wp.kernel
def _base_frame_kernel(root_quat: wp.array2d(dtype=float), lin_vel_w: wp.array2d(dtype=float),
                       ang_vel_b: wp.array2d(dtype=float), gravity_w: wp.array2d(dtype=float),
                       base_quat: wp.array2d(dtype=float), base_lin_vel: wp.array2d(dtype=float),
                       projected_gravity: wp.array2d(dtype=float), base_ang_vel: wp.array2d(dtype=float)):
    i = wp.tid()
    # MuJoCo's quaternions are (w, x, y, z); warp's are (x, y, z, w)
    q = wp.quat(root_quat[i, 1], root_quat[i, 2], root_quat[i, 3], root_quat[i, 0])
    v = wp.quat_rotate_inv(q, wp.vec3(lin_vel_w[i, 0], lin_vel_w[i, 1], lin_vel_w[i, 2]))
    g = wp.quat_rotate_inv(q, wp.vec3(gravity_w[i, 0], gravity_w[i, 1], gravity_w[i, 2]))
    for k in range(4):
        base_quat[i, k] = root_quat[i, k]
    for k in range(3):
        base_lin_vel[i, k] = v[k]
        projected_gravity[i, k] = g[k]
        base_ang_vel[i, k] = ang_vel_b[i, k]


@wp.kernel
def _termination_kernel(qpos: wp.array2d(dtype=float), qvel: wp.array2d(dtype=float),
                        deepest_penetration: wp.array(dtype=float), contact_forces: wp.array3d(dtype=float),
                        contact_bodies: wp.array(dtype=wp.int64), episode_length: wp.array(dtype=wp.int64),
                        max_episode_length: wp.array(dtype=wp.int64), unstable_speed_bound: wp.array(dtype=float),
                        unstable_penetration_bound: wp.array(dtype=float),
                        unstable: wp.array(dtype=wp.bool), time_out: wp.array(dtype=wp.bool),
                        reset: wp.array(dtype=wp.int64), unstable_count: wp.array(dtype=wp.int64)):
    i = wp.tid()
    unstable_speed, unstable_penetration = unstable_speed_bound[0], unstable_penetration_bound[0]
    # NaN fails every "<": a non-finite velocity or penetration counts as unstable
    stable = int(0)
    if deepest_penetration[i] < unstable_penetration:
        stable = 1
    for j in range(qpos.shape[1]):
        if not wp.isfinite(qpos[i, j]):
            stable = 0
    for j in range(qvel.shape[1]):
        if not (wp.abs(qvel[i, j]) < unstable_speed):
            stable = 0
    contact = int(0)
    for k in range(contact_bodies.shape[0]):
        b = int(contact_bodies[k])
        force = wp.vec3(contact_forces[i, b, 0], contact_forces[i, b, 1], contact_forces[i, b, 2])
        if wp.length(force) > 1.0:
            contact = 1
    timed_out = int(0)
    if episode_length[i] >= max_episode_length[0] and stable == 1:
        timed_out = 1
    unstable[i] = stable == 0
    time_out[i] = timed_out == 1
    reset[i] = wp.int64(wp.max(contact, wp.max(timed_out, 1 - stable)))
    if stable == 0:
        wp.atomic_add(unstable_count, 0, wp.int64(1))


def _view(tensor: torch.Tensor) -> wp.array:
    """A zero-copy warp array of a torch tensor or view (strides kept); a 0-d tensor becomes shape (1,)."""
    return wp.from_torch(tensor.view(1) if tensor.dim() == 0 else tensor)


class BaseFrame:
    """Writes the base quaternion, the base-frame linear velocity and gravity and the angular velocity
    (MuJoCo's free joint gives it in the base frame already) from the root state, in one launch."""

    def __init__(self, root_quat: torch.Tensor, lin_vel_w: torch.Tensor, ang_vel_b: torch.Tensor,
                 gravity_w: torch.Tensor, base_quat: torch.Tensor, base_lin_vel: torch.Tensor,
                 projected_gravity: torch.Tensor, base_ang_vel: torch.Tensor, device: wp.context.Device) -> None:
        self.device = device
        self.num_worlds = root_quat.shape[0]
        self.arrays = [_view(t) for t in (root_quat, lin_vel_w, ang_vel_b, gravity_w, base_quat, base_lin_vel,
                                          projected_gravity, base_ang_vel)]

    def __call__(self) -> None:
        wp.launch(_base_frame_kernel, dim=self.num_worlds, inputs=self.arrays, device=self.device)


class Terminations:
    """legged_gym's terminations (a force over 1 N on a termination body, the episode's time-out) and the
    unstable worlds (a non-finite position, a speed or a penetration out of bounds), in one launch: writes
    ``unstable``, ``time_out`` and ``reset`` and adds the unstable worlds to ``unstable_count``.

    ``max_episode_length`` and the bounds of an unstable world are 0-d device tensors the kernel reads at every
    launch (live values: the env's ``max_episode_length`` and config values, utils.cuda_graph.LiveValues).
    ``episode_length`` must stay the same tensor (utils.cuda_graph.StaticTensor)."""

    def __init__(self, qpos: torch.Tensor, qvel: torch.Tensor, deepest_penetration: torch.Tensor,
                 contact_forces: torch.Tensor, contact_bodies: torch.Tensor, episode_length: torch.Tensor,
                 max_episode_length: torch.Tensor, unstable_speed: torch.Tensor, unstable_penetration: torch.Tensor,
                 unstable: torch.Tensor, time_out: torch.Tensor, reset: torch.Tensor, unstable_count: torch.Tensor,
                 device: wp.context.Device) -> None:
        self.device = device
        self.num_worlds = qpos.shape[0]
        self._contact_bodies = contact_bodies.to(torch.int64)  # kept: the warp view below is of its memory
        self._inputs = [_view(qpos), _view(qvel), _view(deepest_penetration), _view(contact_forces),
                        _view(self._contact_bodies), _view(episode_length), _view(max_episode_length),
                        _view(unstable_speed), _view(unstable_penetration),
                        _view(unstable), _view(time_out), _view(reset), _view(unstable_count)]

    def __call__(self) -> None:
        wp.launch(_termination_kernel, dim=self.num_worlds, device=self.device, inputs=self._inputs)
