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
from legged_lab.actuators.learned import LSTMActuator, MLPActuator  # registers "mlp" and "lstm"
from legged_lab.actuators.motor_model import MotorModel  # registers "motor_model"
from legged_lab.actuators.pd import PDActuator  # registers "pd"
from legged_lab.actuators.torch_pd import TorchPD  # registers "pd_torch"

__all__ = ["ACTUATORS", "CONTROL_TYPES", "Actuator", "JointDrive", "LSTMActuator", "MLPActuator", "MotorModel",
           "PDActuator", "TorchActuator", "TorchPD", "make_actuator", "register_actuator"]
