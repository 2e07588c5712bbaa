"""Cassie: LeggedRobot with legged_gym's biped reward term.

Everything else is the base env's: a fall is the pelvis touching the ground (``asset.terminate_after_contacts_on``),
paid by the termination term (``rewards.scales.termination``), as in legged_gym's Cassie.
"""

from __future__ import annotations

import torch

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.terms.declare import reward


@reward(feet=True)
def no_fly(env):
    """1 in a step with exactly one foot on the ground (legged_gym's Cassie)."""
    contacts = env.contact_forces[:, env.feet_indices, 2] > 0.1
    return (torch.sum(contacts, dim=1) == 1).float()


class Cassie(LeggedRobot):
    """A biped on LeggedRobot: legged_gym's ``no_fly`` term rewards steps with exactly one foot on the ground."""

    terms = LeggedRobot.terms + (no_fly,)
