"""One control step: ``decimation`` physics steps, each with the actuator's torques for its own state (the
env's step and the DOF test run it)."""

from __future__ import annotations

from legged_lab.actuators.base import Actuator


def step_control(actuator: Actuator, sim, decimation: int, contact_forces: bool = True) -> None:
    """Advance ``sim`` (a legged_lab.sim.Simulator) by one control step driven by ``actuator``'s targets.

    With ``contact_forces`` the last substep computes the contact forces (``sim.cfrc_ext``), read after the
    control step; the substeps before it never do."""
    for substep in range(decimation):
        actuator.apply(sim)
        sim.step(contact_forces=contact_forces and substep == decimation - 1)
