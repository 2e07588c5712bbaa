"""The policy's observation layout: which terms, in which order, how long, with which scale.

The terms and scales are the env's own (``env.observations``, legged_lab.terms.observations), as the env applies
them; the bundle's contract and the plain-MuJoCo observations are built from what ``observation_layout`` returns.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from legged_lab.terms.declare import Term


@dataclasses.dataclass
class ObsTerm:
    """One term of the policy's observation: ``scale * raw quantity`` (``term`` defines the raw quantity, on the
    device and, where it declares one, in plain MuJoCo), ``size`` values long."""

    name: str
    size: int
    scale: np.ndarray  # (size,) float32, as the env applies it
    term: Term

    def scale_for_json(self):
        """The scale as the contract writes it: one number when every element shares it, else a list (each in
        its shortest form that reads back as the same float32: 0.05, not 0.05000000074505806)."""
        values = [float(str(v)) for v in self.scale]
        return values[0] if len(set(values)) == 1 else values


def observation_layout(env, group: str = "policy") -> list[ObsTerm]:
    """The terms of the observation group ``group`` of ``env`` in order, with their sizes and scales."""
    obs = env.observations
    scales = obs.scales[group].detach().cpu().numpy()
    layout, start = [], 0
    for name in obs.names[group]:
        size = obs.widths[name]
        layout.append(ObsTerm(name, size, scales[start:start + size].copy(), obs.terms[name]))
        start += size
    return layout
