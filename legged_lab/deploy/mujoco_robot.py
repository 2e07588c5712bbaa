"""A bundle's policy in plain MuJoCo: one world on the CPU, the C engine, numpy, onnxruntime (no torch work).

``MujocoRobot`` runs the contract's control loop on the bundle's MJCF: once per control step the policy's
action is clipped and turned into joint targets; before each of the ``decimation`` physics steps the law of the
env (``actuators.control_law``, on the contract's parameters) computes the torques from that step's joint state,
into the torque motors. Observations are the contract's terms, each the plain-MuJoCo definition its declaration
gives (imported by the reference the contract records, legged_lab.terms.declare.resolve) of the ``RobotState``
(legged_lab.deploy.state), times its scale, clipped. ``Perturbation`` changes the world the policy meets:
friction, added base mass, latency of the targets, pushes.
"""

from __future__ import annotations

import collections
import dataclasses

import mujoco
import numpy as np

from legged_lab.actuators.control_law import ControlLaw
from legged_lab.deploy.bundle import Bundle, BundleError
from legged_lab.deploy.ground import GroundHeight
from legged_lab.deploy.state import RobotState, scan_points_world
from legged_lab.terms.declare import plain_mujoco_missing, resolve
from legged_lab.utils.errors import UserError


def check_added_mass(base_mass: float, added_mass: float) -> None:
    """The ``added_mass`` perturbation leaves the base some mass (MuJoCo refuses a body of mass <= 0)."""
    if base_mass + added_mass <= 0:
        raise UserError(f"--added_mass {added_mass:g} kg leaves the base no mass (it has {base_mass:.3g} kg): "
                        f"add more than -{base_mass:.3g}")


@dataclasses.dataclass
class Perturbation:
    """What plain MuJoCo changes against the bundle's nominal scene (the defaults change nothing)."""

    friction: float = 1.0  # multiplies the sliding friction of every geom (MuJoCo takes the larger of a pair's)
    added_mass: float = 0.0  # kg added to the root body
    latency: float = 0.0  # s from the policy's output to its joint targets acting (whole physics steps)
    push_interval: float = 0.0  # s between pushes; 0: no pushes
    push_velocity: float = 0.0  # m/s; a push sets the root's x and y velocity to U(-this, this)
    seed: int = 0  # of the pushes' random draws

    def describe(self) -> str:
        parts = []
        if self.friction != 1.0:
            parts.append(f"friction x{self.friction:g}")
        if self.added_mass:
            parts.append(f"{self.added_mass:+g} kg on the base")
        if self.latency:
            parts.append(f"{self.latency * 1000:g} ms latency")
        if self.push_interval and self.push_velocity:
            parts.append(f"pushes of up to {self.push_velocity:g} m/s every {self.push_interval:g} s")
        return ", ".join(parts) or "none"


class OnnxPolicy:
    """The bundle's policy.onnx through onnxruntime on the CPU: ``policy(obs (obs_dim,) or (B, obs_dim))``."""

    def __init__(self, bundle: Bundle) -> None:
        try:
            import onnxruntime
        except ImportError as exc:
            raise UserError("onnxruntime is not installed: pip install onnxruntime") from exc
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = 1  # one small MLP per step: threads only add hand-over latency
        self.session = onnxruntime.InferenceSession(str(bundle.policy_path), options,
                                                    providers=["CPUExecutionProvider"])
        self.input = bundle.contract["policy"]["input"]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        batch = obs[None] if obs.ndim == 1 else obs
        actions = self.session.run(None, {self.input: batch})[0]
        return actions[0] if obs.ndim == 1 else actions


def _array(values) -> np.ndarray:
    """A contract list as float64, null (unlimited) as inf."""
    return np.array([np.inf if v is None else v for v in values], dtype=np.float64)


class MujocoRobot:
    """The bundle's robot in its MJCF scene, driven by the contract's control loop (module docstring)."""

    def __init__(self, bundle: Bundle, perturbation: Perturbation | None = None) -> None:
        c = bundle.contract
        self.contract = c
        self.perturbation = perturbation or Perturbation()
        self.model = mujoco.MjModel.from_xml_path(str(bundle.scene_path))
        self.data = mujoco.MjData(self.model)
        m = self.model
        joints = c["joints"]
        self.joint_names = joints["names"]
        ids = [self._id(mujoco.mjtObj.mjOBJ_JOINT, name, "joint") for name in self.joint_names]
        self.qpos_adr, self.dof_adr = m.jnt_qposadr[ids], m.jnt_dofadr[ids]
        self.actuator_ids = [self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, name, "actuator") for name in self.joint_names]
        ctl = c["control"]
        self.law = ControlLaw(control_type=ctl["type"], action_scale=ctl["action_scale"],
                              clip_actions=ctl["clip_actions"], physics_dt=ctl["physics_dt"],
                              default_pos=_array(joints["default_pos"]), kp=_array(joints["stiffness"]),
                              kd=_array(joints["damping"]), torque_limit=_array(joints["torque_limit"]))
        self.default_pos, self.torque_limit = self.law.default_pos, self.law.torque_limit
        self.decimation, self.physics_dt = ctl["decimation"], ctl["physics_dt"]
        self.dt = ctl["dt"]
        if abs(m.opt.timestep - self.physics_dt) > 1e-5 * self.physics_dt:  # (MJCF keeps 6 digits)
            raise BundleError(f"{bundle.scene_path.name} steps {m.opt.timestep} s but the contract's physics_dt is "
                              f"{self.physics_dt} s: export the bundle again")
        self.floating_base = c["scene"]["floating_base"]
        self.root_body = self._id(mujoco.mjtObj.mjOBJ_BODY, c["scene"]["root_body"], "body")
        self.key_id = self._id(mujoco.mjtObj.mjOBJ_KEY, c["scene"]["keyframe"], "keyframe")
        self.body_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(m.nbody)]
        obs = c["observations"]
        self.obs_clip = obs["clip"]
        self.terms = []
        for entry in obs["terms"]:
            try:
                term = resolve(entry["term"], entry.get("file"))
            except LookupError as exc:
                raise BundleError(f"{exc}: run with the module importable (PYTHONPATH, --config_file)") from None
            missing = plain_mujoco_missing(term)
            if missing:
                raise BundleError(missing)
            self.terms.append((term.plain, np.broadcast_to(np.asarray(entry["scale"], dtype=np.float64),
                                                           (entry["size"],))))
        self.scan_points = np.asarray(obs["height_scan_points"]) if "height_scan_points" in obs else None
        self.ground = GroundHeight(m, c["scene"]["ground_geom"])
        self.fall_bodies = [self._id(mujoco.mjtObj.mjOBJ_BODY, name, "body")
                            for name in c["termination"]["contact_bodies"]]
        self.fall_force = c["termination"]["contact_force"]
        self.friction = self._apply_perturbation()
        self.reset()

    def _id(self, kind, name: str, what: str) -> int:
        i = mujoco.mj_name2id(self.model, kind, name)
        if i < 0:
            raise BundleError(f"the bundle's scene has no {what} named {name!r}: export the bundle again")
        return i

    def _apply_perturbation(self) -> float:
        """Change the model as the perturbation asks; returns the ground's friction coefficient (the
        ``friction`` observation)."""
        p, m = self.perturbation, self.model
        m.geom_friction[:, 0] *= p.friction
        check_added_mass(float(m.body_mass[self.root_body]), p.added_mass)
        m.body_mass[self.root_body] += p.added_mass
        self.latency_steps = int(round(p.latency / self.physics_dt))
        self.push_steps = int(round(p.push_interval / self.dt)) if p.push_interval and p.push_velocity else 0
        self.rng = np.random.default_rng(p.seed)
        return float(m.geom_friction[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor"), 0])

    # ---------------------------------------------------------------------------------------------
    def reset(self, qpos: np.ndarray | None = None, qvel: np.ndarray | None = None) -> None:
        """To the keyframe, or to the given state; the previous action and the controller's memory are zeroed."""
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self.key_id)
        if qpos is not None:
            d.qpos[:] = qpos
        if qvel is not None:
            d.qvel[:] = qvel
        n = len(self.joint_names)
        self.last_actions = np.zeros(n)
        self.last_qvel = np.zeros(n)
        self.torques = np.zeros(n)
        self.target = self.law.targets(np.zeros(n))
        self.pending: collections.deque = collections.deque()  # (physics step due, targets) under latency
        self.physics_steps = self.control_steps = 0
        mujoco.mj_forward(m, d)
        mujoco.mj_rnePostConstraint(m, d)

    def state(self, command=(0.0, 0.0, 0.0)) -> RobotState:
        """What the observation terms read now (legged_lab.deploy.state.RobotState), with ``command``."""
        m, d = self.model, self.data
        if self.floating_base:
            pos, quat = d.qpos[0:3].copy(), d.qpos[3:7].copy()
            lin, ang = d.qvel[0:3].copy(), d.qvel[3:6].copy()
        else:
            pos, quat = d.xpos[self.root_body].copy(), d.xquat[self.root_body].copy()
            lin, ang = np.zeros(3), np.zeros(3)
        s = RobotState(root_pos=pos, root_quat=quat, lin_vel_w=lin, ang_vel_b=ang, dof_pos=d.qpos[self.qpos_adr].copy(),
                       dof_vel=d.qvel[self.dof_adr].copy(), default_dof_pos=self.default_pos,
                       last_actions=self.last_actions, command=np.asarray(command, dtype=np.float64),
                       friction=self.friction, added_mass=self.perturbation.added_mass,
                       episode_time=self.control_steps * self.dt, body_names=self.body_names,
                       body_pos_w=d.xpos.copy(), body_quat_w=d.xquat.copy())
        velocity = np.zeros(6)
        s.body_lin_vel_w, s.body_ang_vel_w = np.zeros((m.nbody, 3)), np.zeros((m.nbody, 3))
        for body in range(m.nbody):  # at the body frame's origin, world frame: (angular, linear)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, body, velocity, 0)
            s.body_ang_vel_w[body], s.body_lin_vel_w[body] = velocity[:3], velocity[3:]
        if self.scan_points is not None:
            s.ground_heights = self.ground.heights(scan_points_world(s, self.scan_points))
        return s

    def observation(self, command=(0.0, 0.0, 0.0)) -> np.ndarray:
        """The policy's input now: the contract's terms, scaled, concatenated, clipped (float32)."""
        s = self.state(command)
        obs = np.concatenate([np.asarray(plain(s), dtype=np.float64).ravel() * scale for plain, scale in self.terms])
        return np.clip(obs, -self.obs_clip, self.obs_clip).astype(np.float32)

    def _torques(self, target: np.ndarray) -> np.ndarray:
        d = self.data
        q, qd = d.qpos[self.qpos_adr], d.qvel[self.dof_adr]
        tau = self.law.torques(target, q, qd, self.last_qvel)
        self.last_qvel = qd.copy()
        return tau

    def step(self, actions: np.ndarray) -> None:
        """One control step: clip the actions, set the targets (after the latency), decimation physics steps."""
        m, d = self.model, self.data
        actions = self.law.actions(np.asarray(actions, dtype=np.float64))
        self.pending.append((self.physics_steps + self.latency_steps, self.law.targets(actions)))
        for _ in range(self.decimation):
            while self.pending and self.pending[0][0] <= self.physics_steps:
                self.target = self.pending.popleft()[1]
            self.torques = self._torques(self.target)
            d.ctrl[self.actuator_ids] = self.torques
            mujoco.mj_step(m, d)
            self.physics_steps += 1
        mujoco.mj_rnePostConstraint(m, d)  # cfrc_ext: the contact forces that decide a fall
        self.last_actions = actions
        self.control_steps += 1
        if self.push_steps and self.floating_base and self.control_steps % self.push_steps == 0:
            v = self.perturbation.push_velocity
            d.qvel[0:2] = self.rng.uniform(-v, v, 2)

    def fallen(self) -> bool:
        """A termination body (the contract's contact_bodies) touches something with more than contact_force."""
        forces = self.data.cfrc_ext[self.fall_bodies, 3:6]
        return bool(len(self.fall_bodies)) and bool((np.linalg.norm(forces, axis=1) > self.fall_force).any())
