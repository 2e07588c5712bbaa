"""The control law (action -> target -> torque) is declared once in ``actuators.control_law``: every path that runs
it gives the declaration's values on random actions, joint states, gains and limits, for P, V and T.

The paths: the env's action -> target step (torch), the "pd" warp kernel, the "pd_torch" actuator, plain MuJoCo's
``MujocoRobot`` (numpy, from a contract), the bundle's text of the law, and MuJoCo's own position / velocity
actuators that ``deploy.scene`` exports. The reference is the declaration evaluated in float64.
"""

from __future__ import annotations

import dataclasses
import types

import mujoco
import numpy as np
import pytest
import torch

from legged_lab.actuators import JointDrive, control_law, make_actuator
from legged_lab.actuators.control_law import CONTROL_TYPES, ControlLaw
from legged_lab.deploy.bundle import Bundle
from legged_lab.deploy.mujoco_robot import MujocoRobot
from legged_lab.deploy.scene import KEYFRAME, SceneExportError, scene_spec
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg

CPU = torch.device("cpu")
WORLDS, JOINTS = 64, 3


@dataclasses.dataclass
class Case:
    """Random inputs of the law: its parameters (float32 values, as the env holds them) and joint states."""

    law: ControlLaw  # float64 numpy arrays of float32 values
    policy_output: np.ndarray  # (WORLDS, JOINTS)
    q: np.ndarray
    qd: np.ndarray
    qd_last: np.ndarray

    @property
    def actions(self) -> np.ndarray:
        return self.law.actions(self.policy_output)

    @property
    def targets(self) -> np.ndarray:
        return self.law.targets(self.actions)

    @property
    def torques(self) -> np.ndarray:
        return self.law.torques(self.targets, self.q, self.qd, self.qd_last)


def f32(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float32).astype(np.float64)


def random_case(control_type: str, seed: int, kd: bool = True) -> Case:
    rng = np.random.default_rng(seed)
    u = lambda low, high, shape=(JOINTS,): f32(rng.uniform(low, high, shape))  # noqa: E731
    scale = u(20.0, 30.0, ()) if control_type == "T" else u(0.1, 2.0, ())  # N m per unit action; rad or rad/s
    law = ControlLaw(control_type=control_type, action_scale=float(scale),
                     clip_actions=float(u(1.0, 3.0, ())), physics_dt=float(u(0.002, 0.01, ())),
                     default_pos=u(-1.0, 1.0), kp=u(0.0, 100.0), kd=u(0.0, 2.0) if kd else np.zeros(JOINTS),
                     torque_limit=u(5.0, 20.0 if control_type == "T" else 60.0))
    shape = (WORLDS, JOINTS)
    case = Case(law, u(-4.0, 4.0, shape), u(-1.5, 1.5, shape), u(-5.0, 5.0, shape), u(-5.0, 5.0, shape))
    clipped = np.abs(case.torques) >= law.torque_limit * (1 - 1e-6)
    assert clipped.any() and not clipped.all()  # the inputs reach both sides of the torque limit
    assert (np.abs(case.policy_output) > law.clip_actions).any()  # and of the action clip
    return case


def assert_close(actual, expected, what: str) -> None:
    np.testing.assert_allclose(np.asarray(actual, dtype=np.float64), expected, rtol=1e-5, atol=5e-3, err_msg=what)


def t(x: np.ndarray) -> torch.Tensor:
    return torch.tensor(x, dtype=torch.float32)


CASES = [(control_type, seed) for control_type in CONTROL_TYPES for seed in range(3)]


def test_the_declaration_is_legged_gyms_law_by_hand():
    """One joint, P / V / T, against numbers worked by hand (the reference the other tests compare with)."""
    law = ControlLaw("P", action_scale=0.5, clip_actions=2.0, physics_dt=0.005, default_pos=np.array([0.4]),
                     kp=np.array([80.0]), kd=np.array([2.0]), torque_limit=np.array([30.0]))
    a = law.actions(np.array([3.0]))
    assert a == pytest.approx([2.0]) and law.targets(a) == pytest.approx([1.4])
    # 80 (0.5 - 0.3) - 2 x 1 = 14; 80 (1.4 - 0.3) = 88 clipped to 30
    assert law.torques(np.array([0.5]), np.array([0.3]), np.array([1.0]), np.array([9.0])) == pytest.approx([14.0])
    assert law.torques(np.array([1.4]), np.array([0.3]), np.array([0.0]), np.array([0.0])) == pytest.approx([30.0])
    law.control_type = "V"
    assert law.targets(np.array([1.0])) == pytest.approx([0.5])  # no default pose
    # 80 (0.5 - 0.4) - 2 (0.4 - 0.3) / 0.005 = 8 - 40 = -32, clipped to -30
    assert law.torques(np.array([0.5]), np.array([7.0]), np.array([0.4]), np.array([0.3])) == pytest.approx([-30.0])
    law.control_type = "T"
    assert law.torques(np.array([-12.5]), np.array([1.0]), np.array([3.0]), np.array([0.0])) == pytest.approx([-12.5])


@pytest.mark.parametrize(("control_type", "seed"), CASES)
def test_the_bundles_text_of_the_law_computes_the_law(control_type, seed):
    """The contract's ``control.law`` is Python over ``control.symbols``: run with numpy's clip on the contract's
    names, it gives the declaration's action, target and torque."""
    case = random_case(control_type, seed)
    law = case.law
    names = {"clip": np.clip, "policy_output": case.policy_output, "clip_actions": law.clip_actions,
             "action_scale": law.action_scale, "default_pos": law.default_pos, "q": case.q, "qd": case.qd,
             "qd_last": case.qd_last, "kp": law.kp, "kd": law.kd, "physics_dt": law.physics_dt,
             "torque_limit": law.torque_limit}
    assert set(control_law.symbols(control_type)) <= set(names) | {"a", "target", "tau"}
    exec(control_law.describe(control_type), names)
    assert_close(names["a"], case.actions, "a")
    assert_close(names["target"], case.targets, "target")
    assert_close(names["tau"], case.torques, "tau")


@pytest.mark.parametrize(("control_type", "seed"), CASES)
def test_the_envs_action_step_sets_the_laws_targets(control_type, seed):
    """LeggedRobot._apply_actions (torch): the clipped actions and the actuator's targets."""
    case = random_case(control_type, seed)
    law = case.law
    cfg = LeggedRobotCfg()
    cfg.control.control_type, cfg.control.action_scale = control_type, law.action_scale
    cfg.normalization.clip_actions = law.clip_actions
    env = types.SimpleNamespace(cfg=cfg, default_dof_pos=t(law.default_pos), actions=torch.zeros(WORLDS, JOINTS),
                                actuator=types.SimpleNamespace(target=torch.zeros(WORLDS, JOINTS)))
    env._joint_targets = lambda actions: LeggedRobot._joint_targets(env, actions)
    LeggedRobot._apply_actions(env, t(case.policy_output))
    assert_close(env.actions, case.actions, "actions")
    assert_close(env.actuator.target, case.targets, "targets")


def stand_in_sim() -> types.SimpleNamespace:
    """The simulator's torch views an actuator reads and writes: a free joint's 7 qpos / 6 qvel first."""
    return types.SimpleNamespace(qpos=torch.zeros(WORLDS, 7 + JOINTS), qvel=torch.zeros(WORLDS, 6 + JOINTS),
                                 ctrl=torch.zeros(WORLDS, JOINTS), wp_device="cpu")


@pytest.mark.parametrize("actuator", ["pd", "pd_torch"])
@pytest.mark.parametrize(("control_type", "seed"), CASES)
def test_the_pd_actuators_give_the_laws_torques(actuator, control_type, seed):
    """The warp kernel ("pd") and the torch actuator ("pd_torch"): one substep at qd_last's velocity, then the
    torque of the next substep's state, in sim.ctrl and actuator.torques."""
    case = random_case(control_type, seed)
    law = case.law
    drive = JointDrive(names=[f"j{i}" for i in range(JOINTS)], control_type=control_type, kp=t(law.kp),
                       kd=t(law.kd), torque_limit=t(law.torque_limit), physics_dt=law.physics_dt,
                       qpos_adr=torch.arange(7, 7 + JOINTS), dof_adr=torch.arange(6, 6 + JOINTS))
    act = make_actuator(actuator, drive, WORLDS, CPU, LeggedRobotCfg().control)
    sim = stand_in_sim()
    sim.qvel[:, 6:] = t(case.qd_last)
    act.apply(sim)  # the substep before: its velocity is the V law's qd_last
    act.target[:] = t(case.targets)
    sim.qpos[:, 7:], sim.qvel[:, 6:] = t(case.q), t(case.qd)
    act.apply(sim)
    assert_close(sim.ctrl, case.torques, f"{actuator} ctrl")
    assert_close(act.torques, case.torques, f"{actuator} torques")


def joints_xml(num_joints: int = JOINTS) -> str:
    """A fixed base with a chain of hinges, one torque motor each, and a floor."""
    bodies = "".join(f'<body name="l{i}" pos="0 0 -0.3"><joint name="j{i}" axis="0 1 0"/>'
                     f'<geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02" mass="0.5"/>'
                     for i in range(num_joints))
    motors = "".join(f'<motor name="j{i}" joint="j{i}"/>' for i in range(num_joints))
    return (f'<mujoco><option timestep="0.005"/><worldbody><geom name="floor" type="plane" size="5 5 0.1"/>'
            f'<body name="base" pos="0 0 2"><geom type="box" size="0.1 0.1 0.1" mass="2"/>{bodies}'
            f'{"</body>" * num_joints}</body></worldbody><actuator>{motors}</actuator></mujoco>')


def contract_of(case: Case, scene_file: str) -> dict:
    law = case.law
    return {
        "joints": {"names": [f"j{i}" for i in range(JOINTS)], "default_pos": law.default_pos.tolist(),
                   "stiffness": law.kp.tolist(), "damping": law.kd.tolist(), "torque_limit": law.torque_limit.tolist()},
        "control": {"type": law.control_type, "action_scale": law.action_scale, "clip_actions": law.clip_actions,
                    "dt": law.physics_dt, "physics_dt": law.physics_dt, "decimation": 1},
        "scene": {"file": scene_file, "keyframe": KEYFRAME, "floating_base": False, "root_body": "base",
                  "ground_geom": "floor", "heightfield": False},
        "observations": {"clip": 100.0, "terms": []},
        "termination": {"contact_bodies": [], "contact_force": 1.0},
    }


@pytest.mark.parametrize(("control_type", "seed"), CASES)
def test_plain_mujoco_runs_the_law_of_its_contract(control_type, seed, tmp_path):
    """MujocoRobot.step from a contract (decimation 1, no latency): the targets of the clipped policy output, and
    the torque of the joint state before the physics step, into the motors."""
    case = random_case(control_type, seed)
    spec = mujoco.MjSpec.from_string(joints_xml())
    spec.option.timestep = case.law.physics_dt
    spec.add_key(name=KEYFRAME, qpos=[0.0] * JOINTS)
    (tmp_path / "robot.xml").write_text(spec.to_xml())
    robot = MujocoRobot(Bundle(tmp_path, contract_of(case, "robot.xml")))
    for world in range(8):
        robot.reset(case.q[world], case.qd[world])
        robot.last_qvel = case.qd_last[world].copy()  # the previous physics step's velocity
        robot.step(case.policy_output[world])
        assert_close(robot.last_actions, case.actions[world], "actions")
        assert_close(robot.target, case.targets[world], "targets")
        assert_close(robot.torques, case.torques[world], "torques")
        assert_close(robot.data.ctrl, case.torques[world], "ctrl")


@pytest.mark.parametrize(("control_type", "seed"), [(c, s) for c in "PV" for s in range(3)])
def test_exported_mujoco_actuators_give_the_laws_torques(control_type, seed):
    """deploy.scene's PD actuators (export_mjcf.py --position_actuators): MuJoCo's position (kp, kv = kd) and
    velocity (kv = kp; the V law without damping) actuators, force-limited, give the declaration's torques with
    ctrl = the target."""
    case = random_case(control_type, seed, kd=control_type == "P")
    law = case.law
    spec = mujoco.MjSpec.from_string(joints_xml())
    cfg = LeggedRobotCfg()
    cfg.control.control_type = control_type
    env = types.SimpleNamespace(cfg=cfg, scene=types.SimpleNamespace(spec=spec), mj_model=spec.compile(),
                                dof_names=[f"j{i}" for i in range(JOINTS)], default_dof_pos=t(law.default_pos),
                                p_gains=t(law.kp), d_gains=t(law.kd), torque_limits=t(law.torque_limit),
                                floating_base=False)
    model = scene_spec(env, actuators="pd").compile()
    data = mujoco.MjData(model)
    for world in range(WORLDS):
        data.qpos[:], data.qvel[:], data.ctrl[:] = case.q[world], case.qd[world], case.targets[world]
        mujoco.mj_forward(model, data)
        assert_close(data.actuator_force, case.torques[world], f"world {world}")
    cfg.control.control_type = "T"
    with pytest.raises(SceneExportError, match="no gains"):
        scene_spec(env, actuators="pd")
