"""Actuators: joint targets to joint torques, once per physics substep (see base.py for the contract)."""

from legged_lab.actuators.base import ACTUATORS, Actuator, JointDrive, TorchActuator, make_actuator, register_actuator

__all__ = ["ACTUATORS", "Actuator", "JointDrive", "TorchActuator", "make_actuator", "register_actuator"]
