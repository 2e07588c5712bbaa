"""LeggedRobot: legged_gym's base environment as an rsl-rl VecEnv over MuJoCo Warp worlds.

Everything per world is a torch tensor on the simulation device; most of the state tensors are
zero-copy views of the simulator's warp arrays. ``step()`` never synchronizes with the host: resets,
command resampling and logging are masked tensor operations, not index lists. Its device work is one
linear sequence of stages, the same on every device (on CUDA recorded once as a CUDA graph and replayed,
legged_lab.utils.cuda_graph):

    actions -> actuator targets -> decimation x (actuator torques -> physics step) -> base state
    -> commands -> terminations -> rewards -> resets -> observations

then the host's part: step counter, pushes, the periodic overflow and finiteness checks.

Reward terms are ``_reward_<name>`` methods and observation terms ``_obs_<name>`` methods; the
config lists which are used (non-zero reward scales; observation name lists). A term's decorator
(legged_lab.envs.base.terms) declares its observation scale and noise, or its reward parameters and
the per-world buffers it keeps; the env applies them.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDict

from legged_lab.actuators import CONTROL_TYPES, JointDrive, make_actuator
from legged_lab.algorithms.rsl_rl_compat import VecEnv
from legged_lab.envs.base.legged_robot_config import ENV_RULES, LeggedRobotCfg
from legged_lab.envs.base.state_kernels import BaseFrame, Terminations
from legged_lab.envs.base.terms import (
    OBS_PREFIX,
    REWARD_PREFIX,
    Buffer,
    column_values,
    declared_buffers,
    observation,
    observation_spec,
    reads_feet,
    reward,
    reward_params,
    term_names,
)
from legged_lab.robots.description import ROOT_BODY, build_robot
from legged_lab.sim.simulator import Simulator
from legged_lab.terrains import HeightLookup
from legged_lab.utils.config import ConfigError, choice, class_to_dict
from legged_lab.utils.cuda_graph import CapturedStage
from legged_lab.utils.math import quat_rotate, random_quat, where_into, wrap_to_pi, yaw_from_quat
from legged_lab.utils.startup import STARTUP
from legged_lab.utils.validation import check_device, check_values

# The config field of each per-joint table _match_by_name reads, for its messages.
JOINT_TABLES = {"angle": "init_state.default_joint_angles", "stiffness": "control.stiffness",
                "damping": "control.damping"}


def _match_by_name(names: list[str], table: dict, what: str, required: bool) -> np.ndarray:
    """Per-joint values from a {name substring: value} table (legged_gym's convention; the first matching key
    wins). ``what`` names the table (JOINT_TABLES); a key that matches no joint is a ConfigError."""
    field = JOINT_TABLES[what]
    unmatched = [key for key in table if not any(key in name for name in names)]
    if unmatched:
        raise ConfigError(f"{field} key {unmatched[0]!r} matches no joint of the robot; joint names: "
                          f"{', '.join(names)}")
    values = np.zeros(len(names))
    for i, name in enumerate(names):
        hits = [v for key, v in table.items() if key in name]
        if hits:
            values[i] = hits[0]
        elif required:
            raise ConfigError(f"no {what} given for joint '{name}'; add a key matching it to {field} "
                              f"(keys: {list(table)})")
    return values


def joint_drive(cfg: LeggedRobotCfg, robot, device: torch.device) -> JointDrive:
    """The actuated joints of ``robot`` with ``cfg.control``'s control type and gains (matched by name), the
    URDF's torque limits and the physics step: what the env's actuator (and the DOF test's) is built from."""
    names, model = robot.joints.names, robot.model
    control_type = choice("control.control_type", cfg.control.control_type, CONTROL_TYPES)
    gains_required = control_type in ("P", "V")
    f = lambda a: torch.tensor(np.asarray(a), dtype=torch.float32, device=device)  # noqa: E731
    index = lambda a: torch.tensor(np.asarray(a), dtype=torch.long, device=device)  # noqa: E731
    effort = robot.joints.effort
    jnt = model.actuator_trnid[:, 0]  # the joint of each motor, in action order
    return JointDrive(
        names=list(names), control_type=control_type,
        kp=f(_match_by_name(names, cfg.control.stiffness, "stiffness", gains_required)),
        kd=f(_match_by_name(names, cfg.control.damping, "damping", gains_required)),
        torque_limit=f(np.where(np.isfinite(effort), effort, 1e9)), physics_dt=float(cfg.sim.dt),
        qpos_adr=index(model.jnt_qposadr[jnt]), dof_adr=index(model.jnt_dofadr[jnt]),
    )


def _bodies_matching(body_names: list[str], patterns: list[str], field: str) -> list[int]:
    """Indices of the bodies whose name contains one of ``patterns``; a pattern that matches no body is a
    ConfigError naming ``field`` (an empty list selects no body)."""
    for pattern in patterns:
        if not any(pattern in name for name in body_names):
            raise ConfigError(f"{field} pattern {pattern!r} matches no body of the robot; body names: "
                              f"{', '.join(body_names)}")
    return [i for i, name in enumerate(body_names) if any(p in name for p in patterns)]


class LeggedRobot(VecEnv):
    """Batched legged robot with an actuator per joint (PD by default), velocity commands and legged_gym's
    reward terms."""

    # (field, allowed values) of the config, checked before anything is built; a subclass adds its fields' rules
    config_rules = ENV_RULES
    # What scripts/time_to_walk.py judges a task that tracks no velocity command by: (an evaluate_policy
    # per-episode quantity, its unit, the default threshold of its mean over the evaluated episodes), checked
    # against what evaluation reports when the env is built.
    evaluation_measure: tuple[str, str, float] | None = None

    def __init__(self, cfg: LeggedRobotCfg, device: str = "cpu") -> None:
        check_device(device)
        check_values(cfg, self.config_rules)
        if cfg.commands.heading_command and cfg.commands.num_commands != 4:
            raise ConfigError(f"commands.heading_command=True needs commands.num_commands=4 (the heading is the 4th "
                              f"column), not {cfg.commands.num_commands}: set num_commands=4 or heading_command=False")
        self.cfg = cfg
        self.device = torch.device(device if device != "cuda" else "cuda:0")
        self.num_envs = int(cfg.env.num_envs)
        self.dt = cfg.control.decimation * cfg.sim.dt
        self.max_episode_length_s = cfg.env.episode_length_s
        self.max_episode_length = int(math.ceil(self.max_episode_length_s / self.dt - 1e-6))
        self.push_interval = int(math.ceil(cfg.domain_rand.push_interval_s / self.dt))
        self.resampling_interval = max(1, int(round(cfg.commands.resampling_time / self.dt)))

        with STARTUP.phase("robot"):  # description -> MjModel, terrain
            self.robot = build_robot(cfg.asset, cfg.sim, cfg.terrain, cfg.viewer)
        self.mj_model = self.robot.model
        self.terrain = self.robot.terrain  # a Terrain for mesh_type "heightfield", else None
        self.heightfield = cfg.terrain.mesh_type == "heightfield"
        self.floating_base = not cfg.asset.fix_base_link
        # On the CPU a host check skips the masked reset when no world resets; on CUDA it runs every step,
        # masked, because the check would stall the GPU queue (and cannot be captured in a graph).
        self.skip_empty_resets = self.device.type == "cpu"
        self._init_joints()
        self._init_bodies()
        randomized = []
        if cfg.domain_rand.randomize_friction:
            randomized.append("geom_friction")
        if cfg.domain_rand.randomize_base_mass:
            randomized.append("body_mass")
        with STARTUP.phase("simulator"):  # MuJoCo Warp's model and data on the device
            self.sim = Simulator(self.mj_model, self.num_envs, cfg.sim, str(self.device),
                                 per_world_fields=tuple(randomized))
        self.actuator = make_actuator(cfg.control.actuator, self.drive, self.num_envs, self.device, cfg.control)
        self._init_buffers()
        self._prepare_reward_function()
        self._prepare_observations()
        self._check_evaluation_measure()
        self._randomize_model()
        self._init_stages()
        with STARTUP.phase("first reset"):  # its kernels load (or compile) here
            self.reset()
        self._curriculum_ready.fill_(True)  # the first reset places robots; later ones update the curriculum

    # ---------------------------------------------------------------------------------------------
    # set-up
    def _init_joints(self) -> None:
        cfg, joints = self.cfg, self.robot.joints
        self.dof_names = joints.names
        self.num_dof = self.num_actions = len(joints.names)
        dev = self.device
        f = lambda a: torch.tensor(np.asarray(a), dtype=torch.float32, device=dev)  # noqa: E731
        self.default_dof_pos = f(_match_by_name(joints.names, cfg.init_state.default_joint_angles, "angle", False))
        self.drive = joint_drive(cfg, self.robot, dev)
        self.p_gains, self.d_gains = self.drive.kp, self.drive.kd
        self.torque_limits = f(joints.effort)  # the URDF's (inf where it gives none), for the torque_limits term
        self.dof_vel_limits = f(joints.velocity)
        # Soft position limits: a fraction of the range around its middle (legged_gym's soft_dof_pos_limit).
        lower, upper = f(joints.lower), f(joints.upper)
        middle, half = (lower + upper) / 2, (upper - lower) / 2 * cfg.rewards.soft_dof_pos_limit
        finite = torch.isfinite(lower) & torch.isfinite(upper)
        self.dof_pos_limits = torch.stack(
            (torch.where(finite, middle - half, lower), torch.where(finite, middle + half, upper)), dim=1
        )

    def _init_bodies(self) -> None:
        """The bodies the config names by pattern (feet, contact terms), before the simulator is allocated."""
        names, a = self.robot.body_names, self.cfg.asset
        feet = [a.foot_name] if a.foot_name else []  # "" or None: a robot without feet

        def indices(patterns, field):
            return torch.tensor(_bodies_matching(names, patterns, field), dtype=torch.long, device=self.device)

        self.feet_indices = indices(feet, "asset.foot_name")
        self.num_feet = len(self.feet_indices)
        self.penalised_contact_indices = indices(a.penalize_contacts_on, "asset.penalize_contacts_on")
        self.termination_contact_indices = indices(a.terminate_after_contacts_on, "asset.terminate_after_contacts_on")
        # A term that reads the feet (terms.reward(feet=True)) would pay nothing without them, silently.
        scales = class_to_dict(self.cfg.rewards.scales)
        feet_terms = [term for term, scale in scales.items() if scale and reads_feet(type(self), term)]
        if feet_terms and not feet:
            term = feet_terms[0]
            raise ConfigError(f"rewards.scales.{term}={scales[term]} reads the feet, but asset.foot_name is "
                              f"{a.foot_name!r} (no feet): name the foot bodies, or set the scale to 0")

    def _init_buffers(self) -> None:
        n, dev, sim = self.num_envs, self.device, self.sim
        nq0, nv0 = (7, 6) if self.floating_base else (0, 0)
        # Views into the simulator's state.
        self.dof_pos = sim.qpos[:, nq0:nq0 + self.num_dof]
        self.dof_vel = sim.qvel[:, nv0:nv0 + self.num_dof]
        self.torques = self.actuator.torques  # (n, num_dof) applied in the last physics substep
        self.contact_forces = sim.contact_forces  # (n, nbody, 3)
        self.body_pos = sim.xpos
        if self.floating_base:
            self.root_pos = sim.qpos[:, 0:3]
            self.root_quat = sim.qpos[:, 3:7]
            self.root_lin_vel_w = sim.qvel[:, 0:3]
            self.root_ang_vel_b = sim.qvel[:, 3:6]  # MuJoCo's free joint angular velocity is in the body frame
        else:
            self.root_pos = sim.xpos[:, ROOT_BODY]
            self.root_quat = sim.xquat[:, ROOT_BODY]
            self.root_lin_vel_w = torch.zeros(n, 3, device=dev)
            self.root_ang_vel_b = torch.zeros(n, 3, device=dev)

        # Made once here: a torch.tensor(list) on a GPU inside step() would wait for the device.
        s = self.cfg.init_state
        self.init_root_pos = torch.tensor(s.pos, dtype=torch.float32, device=dev)
        rot = torch.tensor(s.rot, dtype=torch.float32, device=dev)
        self.init_root_quat = rot / torch.norm(rot)
        self.init_lin_vel = torch.tensor(s.lin_vel, dtype=torch.float32, device=dev)
        self.init_ang_vel = torch.tensor(s.ang_vel, dtype=torch.float32, device=dev)
        self.forward_vec = torch.tensor([1.0, 0.0, 0.0], device=dev).repeat(n, 1)
        self.base_quat = self.root_quat.clone()
        self.base_ang_vel = torch.zeros(n, 3, device=dev)
        self.gravity_vec = torch.zeros(n, 3, device=dev)
        self.gravity_vec[:, 2] = -1.0
        self.base_lin_vel = torch.zeros(n, 3, device=dev)
        self.projected_gravity = torch.zeros(n, 3, device=dev)
        self._base_frame = BaseFrame(self.root_quat, self.root_lin_vel_w, self.root_ang_vel_b, self.gravity_vec,
                                     self.base_quat, self.base_lin_vel, self.projected_gravity, self.base_ang_vel,
                                     sim.wp_device)
        self._refresh_base_state()

        self.actions = torch.zeros(n, self.num_actions, device=dev)
        self.last_actions = torch.zeros_like(self.actions)
        self.last_dof_vel = torch.zeros(n, self.num_dof, device=dev)
        self.commands = torch.zeros(n, self.cfg.commands.num_commands, device=dev)
        r = self.cfg.commands.ranges
        bounds = torch.tensor([r.lin_vel_x, r.lin_vel_y, r.ang_vel_yaw, r.heading], device=dev)
        bounds = bounds[: self.commands.shape[1]]
        self._command_low, self._command_span = bounds[:, 0], bounds[:, 1] - bounds[:, 0]
        self.rew_buf = torch.zeros(n, device=dev)
        self.reset_buf = torch.ones(n, dtype=torch.long, device=dev)
        self.time_out_buf = torch.zeros(n, dtype=torch.bool, device=dev)
        self.unstable = torch.zeros(n, dtype=torch.bool, device=dev)  # reset this step: non-finite or out of bounds
        self.unstable_resets = torch.zeros((), dtype=torch.long, device=dev)  # unstable worlds reset since the start
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.common_step_counter = 0
        self._nonfinite_seen = torch.zeros((), dtype=torch.bool, device=dev)
        # task_metrics() of the last step, taken before its resets (evaluation reads them); overwritten by the next step
        self.step_metrics: dict[str, torch.Tensor] = {}

        self.friction_coeffs = torch.full((n, 1), self.cfg.terrain.static_friction, device=dev)
        self.added_mass = torch.zeros(n, 1, device=dev)
        self.extras: dict = {"log": {}, "time_outs": self.time_out_buf}
        self._terminations = Terminations(
            sim.qpos, sim.qvel, sim.deepest_penetration(), self.contact_forces, self.termination_contact_indices,
            self.unstable, self.time_out_buf, self.reset_buf, self.unstable_resets, sim.wp_device)
        self._init_terrain_buffers()

    def _init_terrain_buffers(self) -> None:
        """Height scan points, and on a heightfield the tiles, levels and origins of every world."""
        n, dev, t = self.num_envs, self.device, self.cfg.terrain
        # a tensor, not a Python flag: a captured reset reads its value at every replay (a Python branch would be
        # frozen at the capture, e.g. with the curriculum off during a checkpoint's restore)
        self._curriculum_ready = torch.zeros((), dtype=torch.bool, device=dev)
        gx, gy = torch.meshgrid(torch.tensor(t.measured_points_x, device=dev),
                                torch.tensor(t.measured_points_y, device=dev), indexing="ij")
        self.height_points = torch.stack((gx.flatten(), gy.flatten()), dim=1)  # (P, 2) base frame
        self.measured_heights = torch.zeros(n, self.height_points.shape[0], device=dev)
        if not self.heightfield:
            return
        self.height_lookup = HeightLookup(self.terrain, dev)
        # legged_gym's _get_env_origins: a random level up to max_init_terrain_level, types spread over envs.
        self.terrain_origins = torch.tensor(self.terrain.env_origins, dtype=torch.float32, device=dev)
        self.max_terrain_level = t.num_rows
        max_init = min(t.max_init_terrain_level, t.num_rows - 1) if t.curriculum else t.num_rows - 1
        self.terrain_levels = torch.randint(0, max_init + 1, (n,), device=dev)
        self.terrain_types = torch.div(torch.arange(n, device=dev), n / t.num_cols, rounding_mode="floor").long()
        self.env_origins = self.terrain_origins[self.terrain_levels, self.terrain_types].clone()

    def _init_term_buffers(self) -> None:
        """The per-world buffers the terms declare (terms.Buffer), as env attributes; reset_idx resets them."""
        self._term_buffers = []
        for name, (buffer, method) in declared_buffers(type(self)).items():
            if hasattr(self, name):
                raise TypeError(f"{method} declares the buffer {name!r}, but {type(self).__name__} already has an "
                                "attribute of that name: rename the buffer")
            tensor = torch.full((self.num_envs, *buffer.sizes(self)), buffer.fill, dtype=buffer.dtype,
                                device=self.device)
            setattr(self, name, tensor)
            mask_shape = (self.num_envs,) + (1,) * (tensor.dim() - 1)  # a world mask broadcast over the buffer
            self._term_buffers.append((tensor, mask_shape, buffer.fill))

    def _prepare_reward_function(self) -> None:
        """Collect _reward_<name> for every non-zero scale; scales are multiplied by dt once here. Also
        allocates the buffers of every term (observations' too: this runs first)."""
        self._init_term_buffers()
        scales = class_to_dict(self.cfg.rewards.scales)
        self.reward_scales = {k: float(v) * self.dt for k, v in scales.items() if v != 0}
        for name in self.reward_scales:
            if not hasattr(self, f"{REWARD_PREFIX}{name}"):
                known = term_names(type(self), REWARD_PREFIX)
                raise ConfigError(f"unknown reward term '{name}' in rewards.scales; known terms: {', '.join(known)}")
            for param in reward_params(type(self), name):
                if not hasattr(self.cfg.rewards, param):
                    raise ConfigError(f"reward term '{name}' reads rewards.{param}, which the config does not have: "
                                      f"add {param} to the rewards section")
        self.reward_names = [k for k in self.reward_scales if k != "termination"]
        self.reward_functions = [getattr(self, f"_reward_{k}") for k in self.reward_names]
        # One column per term (termination last, kept even at scale 0): a step's terms are combined
        # in a few batched ops. The dicts hold column views: episode_sums["torques"] is the matrix's.
        names = self.reward_names + ["termination"]
        self._reward_scale_vec = torch.tensor([self.reward_scales[k] for k in self.reward_names], device=self.device)
        shape = (self.num_envs, len(names))
        self.step_reward_matrix = torch.zeros(shape, device=self.device)
        self.episode_sum_matrix = torch.zeros(shape, device=self.device)
        # Sums of each env's last finished episode (evaluation and play read them).
        self.last_episode_sum_matrix = torch.zeros(shape, device=self.device)
        # The logged per-term means: legged_gym's, over the envs whose episode ended at this step.
        self._episode_log_means = torch.zeros(len(names), device=self.device)
        self._logged_names = names

        def columns(matrix):  # the terms in use, as in legged_gym
            return {k: matrix[:, i] for i, k in enumerate(names) if k in self.reward_scales}

        self.step_rewards = columns(self.step_reward_matrix)
        self.episode_sums = columns(self.episode_sum_matrix)
        self.last_episode_sums = columns(self.last_episode_sum_matrix)

    def _prepare_observations(self) -> None:
        """The terms of each group, and per column of each group its scale and (policy group) noise amplitude,
        from the terms' declarations (terms.observation) and their widths."""
        obs_cfg = self.cfg.observations
        for group in ("policy", "critic"):
            for name in getattr(obs_cfg, group):
                if not hasattr(self, f"{OBS_PREFIX}{name}"):
                    known = term_names(type(self), OBS_PREFIX)
                    raise ConfigError(f"unknown observation term '{name}' in observations.{group}; "
                                      f"known terms: {', '.join(known)}")
        # Each term is computed once per step, also when both groups use it (they usually are the same list).
        self._obs_names = {g: list(getattr(obs_cfg, g)) for g in ("policy", "critic")}
        self._obs_fns = {name: getattr(self, f"{OBS_PREFIX}{name}") for names in self._obs_names.values()
                         for name in names}
        self._obs_groups_shared = self._obs_names["critic"] == self._obs_names["policy"]
        obs_scales, noise_scales = self.cfg.normalization.obs_scales, self.cfg.noise.noise_scales
        scales, noise = {}, {}
        for name, fn in self._obs_fns.items():
            value = fn()
            if value.dim() != 2 or value.shape[0] != self.num_envs:
                raise ValueError(f"{OBS_PREFIX}{name} returned shape {tuple(value.shape)}; an observation term "
                                 f"returns (num_envs, k) = ({self.num_envs}, k)")
            spec = observation_spec(type(self), name)
            scales[name] = column_values(obs_scales, spec.scale, value.shape[1], name, "normalization.obs_scales")
            amplitude = 0.0 if spec.noise is None else column_values(noise_scales, spec.noise, 1, name,
                                                                     "noise.noise_scales")[0]
            noise[name] = [amplitude * scale for scale in scales[name]]  # in observation (scaled) units

        def columns(table, group):
            return torch.tensor([v for name in self._obs_names[group] for v in table[name]], device=self.device)

        # Per column of each group: the scale its term declares (the deploy bundle reads them too).
        self.observation_scales = {group: columns(scales, group) for group in ("policy", "critic")}
        self.noise_scale_vec = columns(noise, "policy") * self.cfg.noise.noise_level
        self.add_noise = self.cfg.noise.add_noise
        self.num_obs = int(self.noise_scale_vec.shape[0])

    def _check_evaluation_measure(self) -> None:
        """The class's evaluation_measure names a quantity that evaluation reports: a misspelling fails when the
        env is built, not after the training that time_to_walk.py then evaluates."""
        if self.evaluation_measure is None:
            return
        from legged_lab.runs.evaluation import episode_quantities  # runs/ builds on envs/: imported when used

        quantity, known = self.evaluation_measure[0], episode_quantities(self)
        if quantity not in known:
            raise ConfigError(f"{type(self).__name__}.evaluation_measure names {quantity!r}, which evaluation does not "
                              f"report; it reports: {', '.join(known)}")

    def _randomize_model(self) -> None:
        """Per-world friction and base mass (legged_gym's domain randomization), drawn once."""
        dr, n, dev = self.cfg.domain_rand, self.num_envs, self.device
        if dr.randomize_friction:
            lo, hi = dr.friction_range
            friction = torch.rand(n, 1, device=dev) * (hi - lo) + lo
            if dr.friction_average_with_ground:
                # PhysX (legged_gym) averages the robot's sampled friction with the ground's.
                friction = 0.5 * (friction + self.cfg.terrain.static_friction)
            self.friction_coeffs = friction
            # MuJoCo combines two geoms' friction with max(): floor and robot get the same value.
            self.sim.model_fields["geom_friction"][:, :, 0] = self.friction_coeffs
        if dr.randomize_base_mass:
            lo, hi = dr.added_mass_range
            self.added_mass = torch.rand(n, 1, device=dev) * (hi - lo) + lo
            mass = self.sim.model_fields["body_mass"]
            mass[:, ROOT_BODY] = float(self.mj_model.body_mass[ROOT_BODY]) + self.added_mass[:, 0]

    # ---------------------------------------------------------------------------------------------
    # VecEnv interface
    def get_observations(self) -> TensorDict:
        return self.obs_dict

    def reset(self) -> tuple[TensorDict, dict]:
        """Reset every world."""
        self.obs_dict, self.extras["log"] = self._reset_stage()
        return self.obs_dict, self.extras

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        self.obs_dict, self.extras["log"], self.extras["time_outs"] = self._step_stage(actions)
        self._host_step()
        return self.obs_dict, self.rew_buf, self.reset_buf, self.extras

    def _init_stages(self) -> None:
        """The step's and the reset's device work, each one CUDA graph on CUDA with sim.capture_env_step."""
        capture = bool(self.cfg.sim.capture_env_step)
        # rsl-rl replaces episode_length_buf (random initial lengths) after the graphs may have been captured.
        rebindable = ((self, "episode_length_buf"),)
        self._step_stage = CapturedStage(
            self._device_step, "the env step", "sim.capture_env_step", self.device, self.sim.wp_device, capture,
            inputs=(self.actions,), rebindable=rebindable)
        self._reset_stage = CapturedStage(
            self._reset_all, "the env reset", "sim.capture_env_step", self.device, self.sim.wp_device, capture,
            rebindable=rebindable)

    def _reset_all(self) -> tuple[TensorDict, dict]:
        self.reset_idx(torch.ones(self.num_envs, dtype=torch.bool, device=self.device))
        self._refresh_base_state()  # the observations read the base frame of the new state, as in step()
        self.compute_observations()
        return self.obs_dict, self.extras["log"]

    def _device_step(self, actions: torch.Tensor) -> tuple[TensorDict, dict, torch.Tensor]:
        """The step's device work, in order (tensor work only: no host reads, no branches on tensor values).
        Returns what the step hands out besides the persistent buffers: observations, logs, time-outs."""
        self._apply_actions(actions)
        self.simulate()
        self.episode_length_buf += 1
        self._refresh_base_state()
        self._post_physics_step_callback()
        self.check_termination()
        self.compute_reward()
        self.step_metrics = self.task_metrics()  # before the resets change the state
        self.reset_idx(self.reset_buf.bool())
        self._refresh_base_state()
        self.compute_observations()
        self.last_actions[:] = self.actions
        self.last_dof_vel[:] = self.dof_vel
        # rsl-rl's per-step NaN check costs host round trips; this one is read every check interval.
        # (A sum is non-finite when any of its terms is.)
        policy, critic = self.obs_dict["policy"], self.obs_dict["critic"]
        total = self.rew_buf.sum() + policy.sum()
        if critic is not policy:  # often one tensor (compute_observations)
            total = total + critic.sum()
        self._nonfinite_seen |= ~torch.isfinite(total)
        return self.obs_dict, self.extras["log"], self.time_out_buf

    def _apply_actions(self, actions: torch.Tensor) -> None:
        clip = self.cfg.normalization.clip_actions
        self.actions.copy_(torch.clamp(actions, -clip, clip))
        self.actuator.target.copy_(self._joint_targets(self.actions))

    def _joint_targets(self, actions: torch.Tensor) -> torch.Tensor:
        scaled = actions * self.cfg.control.action_scale
        if self.cfg.control.control_type == "P":
            return scaled + self.default_dof_pos
        return scaled

    def simulate(self) -> None:
        """One control step: decimation physics steps, each with the actuator's torques for its own state.
        Contact forces are read after the control step only: computed in its last substep alone."""
        decimation = self.cfg.control.decimation
        for substep in range(decimation):
            self.actuator.apply(self.sim)
            self.sim.step(contact_forces=substep == decimation - 1)

    # ---------------------------------------------------------------------------------------------
    # step internals
    def _refresh_base_state(self) -> None:
        """base_quat, base_lin_vel, projected_gravity and base_ang_vel from the root state (one warp kernel)."""
        self._base_frame()

    def _host_step(self) -> None:
        """The host's part of a step: counters, pushes at their interval, periodic checks."""
        self.common_step_counter += 1
        # Pushes change the base velocity after the step: the next physics step carries them.
        push_due = self.common_step_counter % self.push_interval == 0
        if self.cfg.domain_rand.push_robots and self.floating_base and push_due:
            self._push_robots()
        if self.common_step_counter % self.cfg.sim.overflow_check_interval == 0:
            self.sim.check_overflow()
            self._check_finite()

    def _check_finite(self) -> None:
        if bool(self._nonfinite_seen):
            raise ValueError(
                f"non-finite rewards or observations within the last {self.cfg.sim.overflow_check_interval} steps "
                "(unstable worlds are reset, so a reward or observation term produced NaN/inf); "
                "run with --set train.runner.check_for_nan=True to stop at the first such step")

    def _post_physics_step_callback(self) -> None:
        self._measure_heights()  # (nothing on a plane)
        resample = (self.episode_length_buf % self.resampling_interval) == 0
        self._resample_commands(resample)
        if self.cfg.commands.heading_command:
            forward = quat_rotate(self.base_quat, self.forward_vec)
            heading = torch.atan2(forward[:, 1], forward[:, 0])
            lo, hi = self.cfg.commands.ranges.ang_vel_yaw
            self.commands[:, 2] = torch.clamp(
                self.cfg.commands.heading_stiffness * wrap_to_pi(self.commands[:, 3] - heading), lo, hi)

    def _resample_commands(self, mask: torch.Tensor) -> None:
        """New commands, uniform in their ranges, for the worlds in mask; small xy commands become zero.
        (Every world draws and the mask selects: this runs every step, so it is kept to a few kernels.)"""
        if not self.commands.shape[1]:  # a task without commands (cubebot)
            return
        new = torch.addcmul(self._command_low, torch.rand_like(self.commands), self._command_span)
        xy = new[:, :2]
        xy *= (torch.linalg.vector_norm(xy, dim=1, keepdim=True) >= self.cfg.commands.small_command_threshold)
        where_into(mask.unsqueeze(1), new, self.commands)

    def _push_robots(self) -> None:
        v = self.cfg.domain_rand.max_push_vel_xy
        self.root_lin_vel_w[:, 0:2] = torch.empty(self.num_envs, 2, device=self.device).uniform_(-v, v)

    def check_termination(self) -> None:
        """reset_buf: a force over 1 N on a body of asset.terminate_after_contacts_on, the episode's time-out, or
        an unstable world (a non-finite position, a speed over sim.unstable_speed or a penetration deeper than
        sim.unstable_penetration), which ends its episode without a time-out and is counted in unstable_resets.
        One warp kernel (state_kernels.Terminations)."""
        self.sim.deepest_penetration()  # refills the per-world buffer that the kernel reads
        bounds = self.cfg.sim
        self._terminations(self.episode_length_buf, self.max_episode_length, bounds.unstable_speed,
                           bounds.unstable_penetration)

    def compute_reward(self) -> None:
        """Scaled terms into step_reward_matrix, their sum into rew_buf, and into the episode sums."""
        n_terms = len(self.reward_functions)
        if n_terms:
            terms = torch.stack([fn() for fn in self.reward_functions], dim=1) * self._reward_scale_vec
            terms.masked_fill_(self.unstable.unsqueeze(1), 0.0)
            self.step_reward_matrix[:, :n_terms] = terms
            self.rew_buf[:] = terms.sum(dim=1)
        else:
            self.rew_buf.zero_()
        if self.cfg.rewards.only_positive_rewards:
            self.rew_buf.clamp_(min=0.0)
        if "termination" in self.reward_scales:
            rew = self._reward_termination() * self.reward_scales["termination"]
            self.rew_buf += rew
            self.step_reward_matrix[:, n_terms] = rew
        self.episode_sum_matrix += self.step_reward_matrix

    def reset_idx(self, mask: torch.Tensor) -> None:
        """Reset the worlds where mask is True: joints, root state, commands, buffers, episode logs."""
        if self.skip_empty_resets and not bool(mask.any()):
            self._update_logs(mask)
            return
        if self.heightfield and self.cfg.terrain.curriculum:
            # reads where the robots got to: before the reset. An unstable world's episode ended by a physics
            # failure, not by the robot: it keeps its level.
            self._update_terrain_curriculum(mask & ~self.unstable & self._curriculum_ready)
        self.sim.reset(mask)
        self.actuator.reset(mask)
        self._reset_dofs(mask)
        self._reset_root_states(mask)
        self._resample_commands(mask)
        col = mask.unsqueeze(1)
        self.actions.masked_fill_(col, 0.0)
        self.last_actions.masked_fill_(col, 0.0)
        self.last_dof_vel.masked_fill_(col, 0.0)
        for buffer, mask_shape, fill in self._term_buffers:
            buffer.masked_fill_(mask.view(mask_shape), fill)
        self._update_logs(mask)
        self.episode_length_buf.masked_fill_(mask, 0)

    def _update_logs(self, mask: torch.Tensor) -> None:
        col = mask.unsqueeze(1)
        where_into(col, self.episode_sum_matrix, self.last_episode_sum_matrix)
        # legged_gym logs mean(episode_sums[reset envs]) / episode length in s, and keeps the last step's
        # value when no env resets. Done with a masked sum, so no host sync is needed to find the envs.
        ended = mask.sum()
        ended_mean = (self.episode_sum_matrix * col).sum(dim=0) / ended.clamp(min=1) / self.max_episode_length_s
        # A new tensor each step: rsl-rl keeps every step's log.
        means = torch.where(ended > 0, ended_mean, self._episode_log_means)
        self._episode_log_means.copy_(means)
        self.episode_sum_matrix.masked_fill_(col, 0.0)
        log = {f"Episode_Reward/{key}": means[i] for i, key in enumerate(self._logged_names)
               if key in self.reward_scales}
        log["Episode/time_outs"] = self.time_out_buf.float().mean()
        log["Episode/unstable_resets"] = self.unstable.float().sum()  # per step; rsl-rl logs its mean
        if self.heightfield:
            log["Episode/terrain_level"] = self.terrain_levels.float().mean()
        self.extras["log"] = log
        self.extras["time_outs"] = self.time_out_buf

    def _reset_dofs(self, mask: torch.Tensor) -> None:
        s = self.cfg.init_state
        n, dev = self.num_envs, self.device
        pos = self.default_dof_pos * torch.empty(n, self.num_dof, device=dev).uniform_(*s.joint_pos_scale_range)
        if s.joint_pos_noise:
            pos += torch.empty_like(pos).uniform_(-s.joint_pos_noise, s.joint_pos_noise)
        vel = torch.empty(n, self.num_dof, device=dev).uniform_(*s.joint_vel_range)
        col = mask.unsqueeze(1)
        where_into(col, pos, self.dof_pos)
        where_into(col, vel, self.dof_vel)

    def _reset_root_states(self, mask: torch.Tensor) -> None:
        if not self.floating_base:
            return
        s, n, dev = self.cfg.init_state, self.num_envs, self.device
        col = mask.unsqueeze(1)
        pos = self.init_root_pos.expand(n, 3)
        if self.heightfield:  # on the world's tile, at a random spot of its platform
            pos = pos + self.env_origins
            r = self.cfg.terrain.spawn_xy_range
            pos[:, :2] += torch.empty(n, 2, device=dev).uniform_(-r, r)
        quat = random_quat(n, dev) if s.random_orientation else self.init_root_quat.expand(n, 4)
        lo, hi = s.base_vel_range
        lin = self.init_lin_vel + torch.empty(n, 3, device=dev).uniform_(lo, hi)
        ang = self.init_ang_vel + torch.empty(n, 3, device=dev).uniform_(lo, hi)
        where_into(col, pos, self.root_pos)
        where_into(col, quat, self.root_quat)
        where_into(col, lin, self.root_lin_vel_w)
        where_into(col, ang, self.root_ang_vel_b)

    def _update_terrain_curriculum(self, mask: torch.Tensor) -> None:
        """legged_gym's terrain curriculum for the worlds in ``mask``: up a level after walking out of
        the tile's half-length, down after walking less than half the commanded distance; levels past
        the hardest restart at a random level."""
        distance = torch.norm(self.root_pos[:, :2] - self.env_origins[:, :2], dim=1)
        move_up = distance > self.cfg.terrain.terrain_length / 2
        commanded = torch.norm(self.commands[:, :2], dim=1) * self.max_episode_length_s * 0.5
        move_down = (distance < commanded) & ~move_up
        levels = self.terrain_levels + move_up.long() - move_down.long()
        levels = torch.where(levels >= self.max_terrain_level,
                             torch.randint_like(levels, self.max_terrain_level), levels.clamp(min=0))
        self.assign_tiles(torch.where(mask, levels, self.terrain_levels))

    def assign_tiles(self, levels: torch.Tensor, types: torch.Tensor | None = None) -> None:
        """Give every world the terrain tile (``levels``, ``types``; types unchanged when None) and its origin,
        in place so that a captured step keeps its buffers; each robot moves there at its next reset."""
        self.terrain_levels[:] = levels
        if types is not None:
            self.terrain_types[:] = types
        self.env_origins[:] = self.terrain_origins[self.terrain_levels, self.terrain_types]

    def _measure_heights(self) -> torch.Tensor:
        """Terrain height under every scan point (legged_gym's _get_heights); zeros on a plane."""
        if not self.heightfield:
            return self.measured_heights
        yaw = yaw_from_quat(self.root_quat)
        cos, sin = torch.cos(yaw).unsqueeze(1), torch.sin(yaw).unsqueeze(1)
        px, py = self.height_points[:, 0], self.height_points[:, 1]
        xy = torch.stack((cos * px - sin * py, sin * px + cos * py), dim=-1) + self.root_pos[:, None, :2]
        self.measured_heights[:] = self.height_lookup(xy)
        return self.measured_heights

    def compute_observations(self) -> None:
        clip = self.cfg.normalization.clip_observations
        terms = {name: fn() for name, fn in self._obs_fns.items()}  # raw quantities
        scales = self.observation_scales
        policy = torch.cat([terms[name] for name in self._obs_names["policy"]], dim=-1) * scales["policy"]
        shared = self._obs_groups_shared
        critic = policy if shared else (
            torch.cat([terms[name] for name in self._obs_names["critic"]], dim=-1) * scales["critic"])
        if self.add_noise:  # the policy's observations only: the critic sees them clean
            policy = policy + (2.0 * torch.rand_like(policy) - 1.0) * self.noise_scale_vec
        policy = torch.clamp(policy, -clip, clip)
        critic = policy if shared and not self.add_noise else torch.clamp(critic, -clip, clip)
        self.obs_dict = TensorDict({"policy": policy, "critic": critic}, batch_size=[self.num_envs], device=self.device)

    # ---------------------------------------------------------------------------------------------
    # evaluation and plots
    @classmethod
    def without_training_aids(cls, cfg: LeggedRobotCfg) -> None:
        """Turn ``cfg`` into the task as it is judged: play and evaluation build their env after this.
        Observation noise and pushes only help training; subclasses with more such aids extend this."""
        cfg.noise.add_noise = False
        cfg.domain_rand.push_robots = False

    def task_metrics(self) -> dict[str, torch.Tensor]:
        """Per-step, per-env quantities that evaluate.py averages over episodes."""
        return {
            "lin_vel_error": torch.norm(self.commands[:, :2] - self.base_lin_vel[:, :2], dim=1),
            "yaw_rate_error": torch.abs(self.commands[:, 2] - self.base_ang_vel[:, 2]),
        }

    def episode_summary(self, episode: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Task-level per-episode results derived from evaluate.py's per-episode metrics."""
        return {}

    def judged_bodies(self) -> dict[str, str]:
        """Bodies whose height the task is judged by ({label: body name}); sim2sim.py reports each one's height
        in both simulators. Command tracking needs none."""
        return {}

    def play_traces(self, num_worlds: int = 1) -> dict[str, dict[str, torch.Tensor]]:
        """Values of world 0 that play.py records every step and plots."""
        return {
            "base velocity x (m/s)": {"cmd": self.commands[0, 0], "measured": self.base_lin_vel[0, 0]},
            "base velocity y (m/s)": {"cmd": self.commands[0, 1], "measured": self.base_lin_vel[0, 1]},
            "yaw rate (rad/s)": {"cmd": self.commands[0, 2], "measured": self.base_ang_vel[0, 2]},
            "base height (m)": {"measured": self.root_pos[0, 2]},
            "joint positions (rad)": {n: self.dof_pos[0, i] for i, n in enumerate(self.dof_names)},
            "joint torques (N m)": {n: self.torques[0, i] for i, n in enumerate(self.dof_names)},
        }

    # ---------------------------------------------------------------------------------------------
    # observation terms (raw; scale and noise: normalization.obs_scales and noise.noise_scales entries)
    @observation(scale="lin_vel", noise="lin_vel")
    def _obs_base_lin_vel(self):
        return self.base_lin_vel

    @observation(scale="ang_vel", noise="ang_vel")
    def _obs_base_ang_vel(self):
        return self.base_ang_vel

    @observation(noise="gravity")
    def _obs_projected_gravity(self):
        return self.projected_gravity

    @observation(scale=("lin_vel", "lin_vel", "ang_vel"))  # x, y velocity and yaw rate; the heading is not observed
    def _obs_commands(self):
        return self.commands[:, :3]

    @observation(scale="dof_pos", noise="dof_pos")
    def _obs_dof_pos(self):
        return self.dof_pos - self.default_dof_pos

    @observation(scale="dof_vel", noise="dof_vel")
    def _obs_dof_vel(self):
        return self.dof_vel

    def _obs_actions(self):
        return self.actions

    def _obs_friction(self):
        return self.friction_coeffs

    def _obs_added_mass(self):
        return self.added_mass

    def _obs_base_height(self):
        return self.root_pos[:, 2:3]

    @observation(scale="height_measurements", noise="height_measurements")
    def _obs_height_scan(self):
        heights = self._measure_heights()
        return torch.clip(self.root_pos[:, 2:3] - 0.5 - heights, -1.0, 1.0)

    # ---------------------------------------------------------------------------------------------
    # reward terms (unscaled; legged_gym's definitions)
    def _reward_lin_vel_z(self):
        return torch.square(self.base_lin_vel[:, 2])

    def _reward_ang_vel_xy(self):
        return torch.sum(torch.square(self.base_ang_vel[:, :2]), dim=1)

    def _reward_orientation(self):
        return torch.sum(torch.square(self.projected_gravity[:, :2]), dim=1)

    @reward(params=("base_height_target",))
    def _reward_base_height(self, base_height_target):
        if self.heightfield:
            height = torch.mean(self.root_pos[:, 2:3] - self.measured_heights, dim=1)
            return torch.square(height - base_height_target)
        return torch.square(self.root_pos[:, 2] - base_height_target)

    def _reward_torques(self):
        return torch.sum(torch.square(self.torques), dim=1)

    def _reward_dof_vel(self):
        return torch.sum(torch.square(self.dof_vel), dim=1)

    def _reward_dof_acc(self):
        return torch.sum(torch.square((self.last_dof_vel - self.dof_vel) / self.dt), dim=1)

    def _reward_action_rate(self):
        return torch.sum(torch.square(self.last_actions - self.actions), dim=1)

    def _reward_collision(self):
        forces = self.contact_forces[:, self.penalised_contact_indices, :]
        return torch.sum((torch.norm(forces, dim=-1) > 0.1).float(), dim=1)

    def _reward_termination(self):
        return (self.reset_buf.bool() & ~self.time_out_buf).float()

    def _reward_dof_pos_limits(self):
        below = -(self.dof_pos - self.dof_pos_limits[:, 0]).clip(max=0.0)
        above = (self.dof_pos - self.dof_pos_limits[:, 1]).clip(min=0.0)
        return torch.sum(below + above, dim=1)

    @reward(params=("soft_dof_vel_limit",))
    def _reward_dof_vel_limits(self, soft_dof_vel_limit):
        excess = torch.abs(self.dof_vel) - self.dof_vel_limits * soft_dof_vel_limit
        return torch.sum(excess.clip(min=0.0, max=1.0), dim=1)

    @reward(params=("soft_torque_limit",))
    def _reward_torque_limits(self, soft_torque_limit):
        excess = torch.abs(self.torques) - self.torque_limits * soft_torque_limit
        return torch.sum(excess.clip(min=0.0), dim=1)

    @reward(params=("tracking_sigma",))
    def _reward_tracking_lin_vel(self, tracking_sigma):
        error = torch.sum(torch.square(self.commands[:, :2] - self.base_lin_vel[:, :2]), dim=1)
        return torch.exp(-error / tracking_sigma)

    @reward(params=("tracking_sigma",))
    def _reward_tracking_ang_vel(self, tracking_sigma):
        error = torch.square(self.commands[:, 2] - self.base_ang_vel[:, 2])
        return torch.exp(-error / tracking_sigma)

    # air time per foot, and each foot's contact of the previous step
    @reward(feet=True, buffers={"feet_air_time": Buffer("num_feet"), "last_contacts": Buffer("num_feet", torch.bool)})
    def _reward_feet_air_time(self):
        # Reward steps of more than 0.5 s, paid once at touch-down. PhysX-era contact filtering:
        # a foot counts as in contact if it was in contact now or in the previous step.
        contact = self.contact_forces[:, self.feet_indices, 2] > 1.0
        contact_filt = contact | self.last_contacts
        self.last_contacts[:] = contact
        first_contact = (self.feet_air_time > 0.0) & contact_filt
        self.feet_air_time += self.dt
        rew = torch.sum((self.feet_air_time - 0.5) * first_contact, dim=1)
        rew *= torch.norm(self.commands[:, :2], dim=1) > 0.1  # no reward for standing commands
        self.feet_air_time *= ~contact_filt
        return rew

    @reward(feet=True)
    def _reward_stumble(self):
        forces = self.contact_forces[:, self.feet_indices, :]
        return torch.any(torch.norm(forces[:, :, :2], dim=2) > 5.0 * torch.abs(forces[:, :, 2]), dim=1).float()

    def _reward_stand_still(self):
        still = torch.norm(self.commands[:, :2], dim=1) < 0.1
        return torch.sum(torch.abs(self.dof_pos - self.default_dof_pos), dim=1) * still

    @reward(params=("max_contact_force",), feet=True)
    def _reward_feet_contact_forces(self, max_contact_force):
        forces = torch.norm(self.contact_forces[:, self.feet_indices, :], dim=-1)
        return torch.sum((forces - max_contact_force).clip(min=0.0), dim=1)
