"""The policy's observation layout: which terms, in which order, how long, with which scale.

``observation_layout`` is the one place that knows which ``normalization.obs_scales`` entry belongs to which
observation term; the bundle's contract and the plain-MuJoCo observations are built from what it returns.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class ObsTerm:
    """One term of the policy's observation: ``scale * raw quantity`` (``observations.TERMS`` defines the raw
    quantity of every known term), ``size`` values long."""

    name: str
    size: int
    scale: np.ndarray | None  # (size,) float64; None: a term whose scale is not known here (a task's own term)

    def scale_for_json(self):
        """The scale as the contract writes it: one number when every element shares it, else a list."""
        if self.scale is None:
            return None
        values = [float(v) for v in self.scale]
        return values[0] if len(set(values)) == 1 else values


def observation_layout(env, group: str = "policy") -> list[ObsTerm]:
    """The terms of the observation group ``group`` of ``env`` in order, with their sizes and scales."""
    cfg = env.cfg
    scales = cfg.normalization.obs_scales
    lin, ang = getattr(scales, "lin_vel", 1.0), getattr(scales, "ang_vel", 1.0)
    # The factor each term's method multiplies its raw quantity by (legged_robot.py, cubebot.py).
    known = {
        "base_lin_vel": lin,
        "base_ang_vel": ang,
        "projected_gravity": 1.0,
        "commands": [lin, lin, ang],
        "dof_pos": getattr(scales, "dof_pos", 1.0),
        "dof_vel": getattr(scales, "dof_vel", 1.0),
        "actions": 1.0,
        "friction": 1.0,
        "added_mass": 1.0,
        "base_height": 1.0,
        "height_scan": getattr(scales, "height_measurements", 1.0),
        "root_pos": getattr(scales, "root_pos", 1.0),
        "root_quat": 1.0,
        "root_lin_vel": lin,
        "root_ang_vel": ang,
        "wheel_vel": 1.0 / cfg.control.action_scale,  # wheel speed over its maximum, action_scale
    }
    layout = []
    for name in getattr(cfg.observations, group):
        size = int(getattr(env, f"_obs_{name}")().shape[-1])
        scale = known.get(name)
        layout.append(ObsTerm(name, size, None if scale is None else np.broadcast_to(
            np.asarray(scale, dtype=np.float64), (size,)).copy()))
    return layout
