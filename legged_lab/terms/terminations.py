"""Terminations: which worlds end their episode at a step, and why."""

from __future__ import annotations

import torch

from legged_lab.envs.base.state_kernels import Terminations as TerminationKernel


class Terminations:
    """``reset_buf``: a force over 1 N on a body of ``asset.terminate_after_contacts_on``, the episode's time-out
    (``time_out_buf``), or an unstable world (``unstable``: a non-finite position, a speed over
    ``sim.unstable_speed`` or a penetration deeper than ``sim.unstable_penetration``), which ends its episode
    without a time-out and is counted in ``unstable_resets``. One warp kernel (state_kernels.Terminations)."""

    def __init__(self, env) -> None:
        n, dev, sim, self.env = env.num_envs, env.device, env.sim, env
        self.reset_buf = torch.ones(n, dtype=torch.long, device=dev)
        self.time_out_buf = torch.zeros(n, dtype=torch.bool, device=dev)
        self.unstable = torch.zeros(n, dtype=torch.bool, device=dev)  # reset this step: non-finite or out of bounds
        self.unstable_resets = torch.zeros((), dtype=torch.long, device=dev)  # unstable worlds reset since the start
        self._kernel = TerminationKernel(
            sim.qpos, sim.qvel, sim.deepest_penetration(), env.contact_forces, env.termination_contact_indices,
            env.episode_length_buf, env.max_episode_length_tensor, env.live.scalar("sim.unstable_speed"),
            env.live.scalar("sim.unstable_penetration"), self.unstable, self.time_out_buf, self.reset_buf,
            self.unstable_resets, sim.wp_device)

    def check(self) -> None:
        """Fill the buffers for the current state."""
        self.env.sim.deepest_penetration()  # refills the per-world buffer that the kernel reads
        self._kernel()
