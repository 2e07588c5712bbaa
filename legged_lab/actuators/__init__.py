"""Actuators: joint targets to joint torques, once per physics substep (see base.py for the contract)."""

from legged_lab.actuators.base import ACTUATORS, Actuator, JointDrive, TorchActuator, make_actuator, register_actuator
from legged_lab.actuators.learned import LSTMActuator, MLPActuator
from legged_lab.actuators.motor_model import MotorModel
from legged_lab.actuators.torch_pd import TorchPD

__all__ = ["ACTUATORS", "Actuator", "JointDrive", "LSTMActuator", "MLPActuator", "MotorModel", "TorchActuator",
           "TorchPD", "make_actuator", "register_actuator"]
