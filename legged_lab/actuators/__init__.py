"""Actuators: joint targets to joint torques, once per physics substep (see base.py for the contract)."""

from legged_lab.actuators.base import (
    ACTUATORS,
    CONTROL_TYPES,
    Actuator,
    JointDrive,
    TorchActuator,
    make_actuator,
    register_actuator,
)
from legged_lab.actuators.pd import PDActuator  # registers "pd"

__all__ = ["ACTUATORS", "CONTROL_TYPES", "Actuator", "JointDrive", "PDActuator", "TorchActuator", "make_actuator",
           "register_actuator"]
