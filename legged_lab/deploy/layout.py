"""The policy's observation layout: which terms, in which order, how long, with which scale.

The scales are the ones the terms declare (``@observation(scale=...)``, legged_lab.envs.base.terms), as the
env applies them; the bundle's contract and the plain-MuJoCo observations are built from what
``observation_layout`` returns.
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
    scale: np.ndarray  # (size,) float32, as the env applies it

    def scale_for_json(self):
        """The scale as the contract writes it: one number when every element shares it, else a list (each in
        its shortest form that reads back as the same float32: 0.05, not 0.05000000074505806)."""
        values = [float(str(v)) for v in self.scale]
        return values[0] if len(set(values)) == 1 else values


def observation_layout(env, group: str = "policy") -> list[ObsTerm]:
    """The terms of the observation group ``group`` of ``env`` in order, with their sizes and scales."""
    scales = env.observation_scales[group].detach().cpu().numpy()
    layout, start = [], 0
    for name in getattr(env.cfg.observations, group):
        size = int(getattr(env, f"_obs_{name}")().shape[-1])
        layout.append(ObsTerm(name, size, scales[start:start + size].copy()))
        start += size
    return layout
