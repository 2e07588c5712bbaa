"""legged_gym's joint control law, declared once: the policy's action -> a joint target -> a joint torque.

Once per control step the policy's output is clipped to +-clip_actions and becomes the joints' target
(``TARGETS`` by control type); once per physics step the target and that step's joint state become the torque
(``TORQUES``), clipped to the torque limits. The laws are plain arithmetic on per-joint values (float literals
only, for warp's compiler), so one definition serves every path: torch tensors in the env and the "pd_torch"
actuator, numpy arrays in plain MuJoCo (``deploy.MujocoRobot``), warp functions in the default "pd" kernel
(``actuators/pd.py``); ``describe`` writes the policy bundle's text of the law from their source.
tests/test_control_law.py holds every path to these definitions on random inputs, MuJoCo's own position and
velocity actuators (``deploy/scene.py``) included.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
from typing import Any, Callable

CONTROL_TYPES = ("P", "V", "T")  # what the target holds: joint positions, velocities or torques


# --- action -> target (once per control step) --------------------------------------------------------------------
def position_target(a: float, action_scale: float, default_pos: float) -> float:
    """P: a joint position about the default pose (rad)."""
    return default_pos + action_scale * a


def scaled_target(a: float, action_scale: float, default_pos: float) -> float:
    """V and T: a joint velocity (rad/s) or a joint torque (N m); the default pose plays no part."""
    return action_scale * a


# --- target -> torque (once per physics step, then clipped to the torque limit) ----------------------------------
def position_pd(target: float, q: float, qd: float, qd_last: float, kp: float, kd: float,
                physics_dt: float) -> float:
    """P: PD towards the target position."""
    return kp * (target - q) - kd * qd


def velocity_pd(target: float, q: float, qd: float, qd_last: float, kp: float, kd: float,
                physics_dt: float) -> float:
    """V: P towards the target velocity, damping on the velocity change since the previous physics step."""
    return kp * (target - qd) - kd * (qd - qd_last) / physics_dt


def direct_torque(target: float, q: float, qd: float, qd_last: float, kp: float, kd: float,
                  physics_dt: float) -> float:
    """T: the target is the torque."""
    return target


TARGETS: dict[str, Callable] = {"P": position_target, "V": scaled_target, "T": scaled_target}
TORQUES: dict[str, Callable] = {"P": position_pd, "V": velocity_pd, "T": direct_torque}


def clip(x: Any, limit: Any) -> Any:
    """``x`` clipped to +-``limit`` (numpy arrays and torch tensors alike; ``limit`` a number or per joint)."""
    return x.clip(-limit, limit)


CLIP_TEXT = "clip({x}, -{limit}, {limit})"  # how ``clip`` reads in the bundle's text

# What each name in the bundle's text of the law is (the contract's fields, the joint state).
SYMBOLS = {
    "policy_output": "the policy's output (policy.output)",
    "a": "the action: the policy's output clipped (once per control step)",
    "clip_actions": "control.clip_actions",
    "action_scale": "control.action_scale",
    "default_pos": "joints.default_pos",
    "target": "the joint target: position (P), velocity (V) or torque (T), set once per control step",
    "tau": "the joint torque, once per physics step",
    "q": "the joint position of this physics step",
    "qd": "the joint velocity of this physics step",
    "qd_last": "the joint velocity of the previous physics step (0 after a reset)",
    "kp": "joints.stiffness",
    "kd": "joints.damping",
    "physics_dt": "control.physics_dt",
    "torque_limit": "joints.torque_limit",
}


def _expression(law: Callable) -> str:
    """The expression a law returns, as its source reads (one return statement)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(law)))
    (returned,) = [node.value for node in ast.walk(tree) if isinstance(node, ast.Return)]
    return ast.unparse(returned)


def describe(control_type: str) -> str:
    """The law of ``control_type`` as the bundle's text: three assignments in Python syntax over ``SYMBOLS``
    (``clip(x, low, high)`` as numpy's), written from the definitions above."""
    action = CLIP_TEXT.format(x="policy_output", limit="clip_actions")
    torque = CLIP_TEXT.format(x=_expression(TORQUES[control_type]), limit="torque_limit")
    return f"a = {action}; target = {_expression(TARGETS[control_type])}; tau = {torque}"


def symbols(control_type: str) -> dict[str, str]:
    """What each name in ``describe(control_type)`` is (``SYMBOLS``, those the text names)."""
    names = {node.id for node in ast.walk(ast.parse(describe(control_type))) if isinstance(node, ast.Name)}
    return {name: meaning for name, meaning in SYMBOLS.items() if name in names}


@dataclasses.dataclass
class ControlLaw:
    """The law with its parameters: per-joint arrays in action order (numpy arrays or torch tensors) and the
    control type, action scale, action clip and physics step."""

    control_type: str  # one of CONTROL_TYPES
    action_scale: float
    clip_actions: float
    physics_dt: float  # s
    default_pos: Any  # (num_joints,)
    kp: Any  # (num_joints,)
    kd: Any  # (num_joints,)
    torque_limit: Any  # (num_joints,); inf where unlimited

    def actions(self, policy_output: Any) -> Any:
        """The policy's output clipped to +-clip_actions."""
        return clip(policy_output, self.clip_actions)

    def targets(self, actions: Any) -> Any:
        """The joint targets of (clipped) actions."""
        return TARGETS[self.control_type](actions, self.action_scale, self.default_pos)

    def torques(self, target: Any, q: Any, qd: Any, qd_last: Any) -> Any:
        """This physics step's joint torques, clipped to the limits (``qd_last``: the previous step's ``qd``)."""
        tau = TORQUES[self.control_type](target, q, qd, qd_last, self.kp, self.kd, self.physics_dt)
        return clip(tau, self.torque_limit)

    def describe(self) -> str:
        """The law as the bundle's text (module function ``describe``)."""
        return describe(self.control_type)
