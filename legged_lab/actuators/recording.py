"""Recording what an env's actuator does in every physics substep, as an actuator log (legged_lab.actuators.log).

``ActuatorRecorder`` wraps the env's actuator (``env.actuator = ActuatorRecorder(env.actuator, rows)``, before
the env's first step): it shares the actuator's ``target`` and ``torques``, and after each ``apply`` writes the
target, the joint state the actuator saw and the torque it applied into preallocated device buffers, one row per
physics substep; a reset marks the next row of the reset worlds as a series start. All of it is device work, so
the env step stays one CUDA graph. Rows beyond ``rows`` are not kept.
"""

from __future__ import annotations

import numpy as np
import torch

from legged_lab.actuators.base import Actuator
from legged_lab.actuators.log import SIGNALS, ActuatorLog


class ActuatorRecorder(Actuator):
    def __init__(self, inner: Actuator, rows: int) -> None:
        # no Actuator.__init__: the env writes the inner actuator's target and reads its torques
        self.inner = inner
        self.drive, self.num_worlds, self.device, self.cfg = inner.drive, inner.num_worlds, inner.device, inner.cfg
        self.target, self.torques = inner.target, inner.torques
        self.rows = rows
        shape = (rows + 1, *self.target.shape)  # one spare row takes the substeps beyond ``rows``
        self._signals = {name: torch.zeros(shape, device=self.device) for name in SIGNALS}
        self._starts = torch.zeros(shape, dtype=torch.bool, device=self.device)
        self._row = torch.zeros(1, dtype=torch.long, device=self.device)  # the next row to write

    def apply(self, sim) -> None:
        q = sim.qpos.index_select(1, self.drive.qpos_adr)
        qd = sim.qvel.index_select(1, self.drive.dof_adr)
        self.inner.apply(sim)
        for name, value in (("target", self.target), ("q", q), ("qd", qd), ("tau", self.torques)):
            self._signals[name].index_copy_(0, self._row, value.unsqueeze(0))
        self._row.add_(1).clamp_(max=self.rows)

    def reset(self, mask: torch.Tensor) -> None:
        self.inner.reset(mask)
        marked = self._starts.index_select(0, self._row) | mask.view(1, -1, 1)
        self._starts.index_copy_(0, self._row, marked)

    def log(self) -> ActuatorLog:
        """The rows recorded so far; a column per world and joint, named ``world<w>/<joint>`` (world-major)."""
        count = int(self._row)
        columns = self.num_worlds * len(self.drive.names)

        def host(t: torch.Tensor) -> np.ndarray:
            return t[:count].reshape(count, columns).cpu().numpy()

        names = [f"world{w}/{joint}" for w in range(self.num_worlds) for joint in self.drive.names]
        return ActuatorLog(**{name: host(t) for name, t in self._signals.items()}, dt=self.drive.physics_dt,
                           joint_names=names, episode_start=host(self._starts))
