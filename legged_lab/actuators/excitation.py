"""Excitation signals for recording actuator logs: random steps and chirps, per world and joint, in action units.

Half the worlds get random steps (a new level U(-amplitude, amplitude) held for U(0.1, 0.5) s), the other half
a chirp of amplitude ``amplitude`` whose frequency sweeps linearly from ``low_hz`` to ``high_hz`` over the
recording, with a random phase per joint. Steps show the drive's response to large errors at low speed, chirps
its behaviour across frequencies and speeds.
"""

from __future__ import annotations

import numpy as np


def excitation(num_steps: int, num_worlds: int, num_joints: int, dt: float, amplitude: float, low_hz: float = 0.2,
               high_hz: float = 4.0, seed: int = 0) -> np.ndarray:
    """(num_steps, num_worlds, num_joints) actions, one row per control step of ``dt`` seconds."""
    rng = np.random.default_rng(seed)
    out = np.zeros((num_steps, num_worlds, num_joints), dtype=np.float32)
    steps = np.arange(num_worlds) % 2 == 0
    t = np.arange(num_steps) * dt
    for w in np.flatnonzero(steps):
        for j in range(num_joints):
            row = 0
            while row < num_steps:
                hold = max(1, int(round(rng.uniform(0.1, 0.5) / dt)))
                out[row:row + hold, w, j] = rng.uniform(-amplitude, amplitude)
                row += hold
    duration = max(t[-1], dt)
    phase_of_time = low_hz * t + 0.5 * (high_hz - low_hz) / duration * t**2  # cycles of the linear sweep
    chirps = np.flatnonzero(~steps)
    offsets = rng.uniform(0.0, 1.0, size=(len(chirps), num_joints))
    out[:, chirps, :] = amplitude * np.sin(2 * np.pi * (phase_of_time[:, None, None] + offsets[None]))
    return out
