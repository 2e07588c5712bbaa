"""LeggedRobot: legged_gym's base environment as an rsl-rl VecEnv over MuJoCo Warp worlds.

Everything per world is a torch tensor on the simulation device; most of the state tensors are
zero-copy views of the simulator's warp arrays. ``step()`` never synchronizes with the host: resets,
command resampling and logging are masked tensor operations, not index lists. Its device work is one
linear sequence of stages, the same on every device (on CUDA recorded once as a CUDA graph and replayed,
legged_lab.utils.cuda_graph):

    actions -> actuator targets -> simulate(): decimation x (actuator torques -> physics step) -> base state
    -> commands -> terminations -> rewards -> resets -> observations

then the host's part: step counter, pushes, the periodic overflow and finiteness checks.

The env composes its parts from legged_lab.terms: the observation and reward terms of its ``terms`` class
attribute and its ``_obs_<name>`` / ``_reward_<name>`` methods (declare.collect_terms), ``Observations``,
``Rewards``, ``Terminations``, ``VelocityCommands`` and, on a heightfield, ``TerrainCurriculum``; what it is
judged by is its ``report_class`` (task_report.py). A subclass changes the build through ``build_task`` and
the reset pose through ``reset_root_states`` / ``reset_dofs``.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np
import torch
from tensordict import TensorDict

from legged_lab.actuators import control_law, make_actuator
from legged_lab.actuators.control_step import step_control
from legged_lab.algorithms.rsl_rl_compat import VecEnv
from legged_lab.envs.base.domain_rand import randomize_model
from legged_lab.envs.base.legged_robot_config import ENV_RULES, LeggedRobotCfg
from legged_lab.envs.base.state_kernels import BaseFrame
from legged_lab.envs.base.task_report import VelocityTrackingReport
from legged_lab.robots.model import ROOT_BODY, build_robot
from legged_lab.robots.selection import bodies_matching, joint_drive, match_by_name
from legged_lab.scene import build_scene
from legged_lab.sim.simulator import Simulator
from legged_lab.terms import observations, rewards
from legged_lab.terms.commands import VelocityCommands
from legged_lab.terms.curriculum import TerrainCurriculum
from legged_lab.terms.declare import TermBuffers, collect_terms, evaluate
from legged_lab.terms.observations import HeightScan, Observations
from legged_lab.terms.rewards import Rewards
from legged_lab.terms.terminations import Terminations
from legged_lab.utils.cuda_graph import CapturedStage, LiveValues, StaticTensor
from legged_lab.utils.math import random_quat, where_into
from legged_lab.utils.startup import STARTUP
from legged_lab.utils.validation import check_device, check_values


class LeggedRobot(VecEnv):
    """Batched legged robot with an actuator per joint (PD by default), velocity commands and legged_gym's
    reward terms."""

    # (field, allowed values) of the config, checked before anything is built; a subclass adds its fields' rules
    config_rules = ENV_RULES
    # Where the observation and reward terms come from (term modules or @observation/@reward functions; later
    # ones replace earlier ones of the same name); a subclass extends it: terms = LeggedRobot.terms + (mine,)
    terms = (observations, rewards)
    report_class = VelocityTrackingReport  # what play, evaluation and sim2sim judge and show
    # The build after the robot is loaded, in order: each step reads only what the steps before it made.
    build_steps = ("_build_joints", "_build_bodies", "build_task", "_build_simulator", "_build_state", "_build_terms",
                   "_build_randomization", "_build_stages", "_build_first_reset", "_build_live_values")
    # rsl-rl assigns a new tensor (random initial lengths); the captured step goes on reading this one
    episode_length_buf = StaticTensor()

    def __init__(self, cfg: LeggedRobotCfg, device: str = "cpu") -> None:
        check_device(device)
        check_values(cfg, self.config_rules)
        self.cfg = cfg
        self.device = torch.device(device if device != "cuda" else "cuda:0")
        # the config values that stay live once the env is built (_build_live_values); the rest is sealed
        self.live = LiveValues(cfg, self.device, rules=self.config_rules)
        self.num_envs = int(cfg.env.num_envs)
        self.dt = cfg.control.decimation * cfg.sim.dt
        self.max_episode_length_s = cfg.env.episode_length_s
        self.max_episode_length_tensor = torch.zeros((), dtype=torch.long, device=self.device)
        self.max_episode_length = int(math.ceil(self.max_episode_length_s / self.dt - 1e-6))
        self.push_interval = int(math.ceil(cfg.domain_rand.push_interval_s / self.dt))
        self.velocity_commands = VelocityCommands(self)  # (checks commands.* before the robot loads)
        self.commands = self.velocity_commands.commands

        with STARTUP.phase("robot"):  # description -> robot model -> scene (ground or terrain) -> MjModel
            self.robot = build_robot(cfg.asset)
            self.scene = build_scene(self.robot, cfg.sim, cfg.terrain, cfg.viewer)
        self.mj_model = self.scene.model
        self.terrain = self.scene.terrain  # a Terrain for mesh_type "heightfield", else None
        self.heightfield = cfg.terrain.mesh_type == "heightfield"
        self.floating_base = not cfg.asset.fix_base_link
        # On the CPU a host check skips the masked reset when no world resets; on CUDA it runs every step,
        # masked, because the check would stall the GPU queue (and cannot be captured in a graph).
        self.skip_empty_resets = self.device.type == "cpu"
        for step in self.build_steps:
            getattr(self, step)()

    # ---------------------------------------------------------------------------------------------
    # build steps (build_steps)
    def _build_joints(self) -> None:
        """Joint names, default positions, the actuator's drive, the limits the reward terms read."""
        cfg, joints = self.cfg, self.robot.joints
        self.dof_names = joints.names
        self.num_dof = self.num_actions = len(joints.names)
        dev = self.device
        f = lambda a: torch.tensor(np.asarray(a), dtype=torch.float32, device=dev)  # noqa: E731
        self.default_dof_pos = f(match_by_name(joints.names, cfg.init_state.default_joint_angles, "angle", False))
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

    def _build_bodies(self) -> None:
        """The bodies the config names by pattern (feet, contact terms)."""
        names, a = self.robot.body_names, self.cfg.asset
        feet = [a.foot_name] if a.foot_name else []  # "" or None: a robot without feet

        def indices(patterns, field):
            return torch.tensor(bodies_matching(names, patterns, field), dtype=torch.long, device=self.device)

        self.feet_indices = indices(feet, "asset.foot_name")
        self.num_feet = len(self.feet_indices)
        self.penalised_contact_indices = indices(a.penalize_contacts_on, "asset.penalize_contacts_on")
        self.termination_contact_indices = indices(a.terminate_after_contacts_on, "asset.terminate_after_contacts_on")

    def build_task(self) -> None:
        """A subclass's own set-up: runs after the joints and bodies are known (``mj_model``, ``robot``,
        ``feet_indices``) and before the simulator is allocated, so a bad name in the config fails fast."""

    def _build_simulator(self) -> None:
        """MuJoCo Warp's model and data on the device, with per-world fields for domain randomization."""
        dr = self.cfg.domain_rand
        randomized = (("geom_friction",) if dr.randomize_friction else ()) + (
            ("body_mass",) if dr.randomize_base_mass else ())
        with STARTUP.phase("simulator"):
            self.sim = Simulator(self.mj_model, self.num_envs, self.cfg.sim, str(self.device),
                                 per_world_fields=randomized)
        self.actuator = make_actuator(self.cfg.control.actuator, self.drive, self.num_envs, self.device,
                                      self.cfg.control)

    def _build_state(self) -> None:
        """Views of the simulator's state, the base frame, actions, terminations, terrain tiles, height scan."""
        n, dev, sim = self.num_envs, self.device, self.sim
        nq0, nv0 = (7, 6) if self.floating_base else (0, 0)
        self.dof_pos = sim.qpos[:, nq0:nq0 + self.num_dof]
        self.dof_vel = sim.qvel[:, nv0:nv0 + self.num_dof]
        self.torques = self.actuator.torques  # (n, num_dof) applied in the last physics substep
        self.contact_forces = sim.contact_forces  # (n, nbody, 3)
        self.body_pos = sim.xpos
        if self.floating_base:
            self.root_pos, self.root_quat = sim.qpos[:, 0:3], sim.qpos[:, 3:7]
            self.root_lin_vel_w = sim.qvel[:, 0:3]
            self.root_ang_vel_b = sim.qvel[:, 3:6]  # MuJoCo's free joint angular velocity is in the body frame
        else:
            self.root_pos, self.root_quat = sim.xpos[:, ROOT_BODY], sim.xquat[:, ROOT_BODY]
            self.root_lin_vel_w, self.root_ang_vel_b = torch.zeros(n, 3, device=dev), torch.zeros(n, 3, device=dev)
        # Made once here: a torch.tensor(list) on a GPU inside step() would wait for the device.
        s = self.cfg.init_state
        self.init_root_pos = torch.tensor(s.pos, dtype=torch.float32, device=dev)
        rot = torch.tensor(s.rot, dtype=torch.float32, device=dev)
        self.init_root_quat = rot / torch.norm(rot)
        self.init_lin_vel = torch.tensor(s.lin_vel, dtype=torch.float32, device=dev)
        self.init_ang_vel = torch.tensor(s.ang_vel, dtype=torch.float32, device=dev)
        self.base_quat = self.root_quat.clone()
        self.gravity_vec = torch.zeros(n, 3, device=dev)
        self.gravity_vec[:, 2] = -1.0
        self.base_lin_vel, self.base_ang_vel = torch.zeros(n, 3, device=dev), torch.zeros(n, 3, device=dev)
        self.projected_gravity = torch.zeros(n, 3, device=dev)
        self._base_frame = BaseFrame(self.root_quat, self.root_lin_vel_w, self.root_ang_vel_b, self.gravity_vec,
                                     self.base_quat, self.base_lin_vel, self.projected_gravity, self.base_ang_vel,
                                     sim.wp_device)
        self.refresh_base_state()
        self.actions = torch.zeros(n, self.num_actions, device=dev)
        self.last_actions = torch.zeros_like(self.actions)
        self.last_dof_vel = torch.zeros(n, self.num_dof, device=dev)
        self.rew_buf = torch.zeros(n, device=dev)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.common_step_counter = 0
        self._nonfinite_seen = torch.zeros((), dtype=torch.bool, device=dev)
        # task_metrics() of the last step, taken before its resets (evaluation reads them); overwritten by the next step
        self.step_metrics: dict[str, torch.Tensor] = {}
        self.friction_coeffs = torch.full((n, 1), self.cfg.terrain.static_friction, device=dev)
        self.added_mass = torch.zeros(n, 1, device=dev)
        t = self.terminations = Terminations(self)
        self.reset_buf, self.time_out_buf, self.unstable, self.unstable_resets = (
            t.reset_buf, t.time_out_buf, t.unstable, t.unstable_resets)
        self.extras: dict = {"log": {}, "time_outs": self.time_out_buf}
        self.curriculum = TerrainCurriculum(self) if self.heightfield else None
        if self.curriculum is not None:  # legged_gym's names
            c = self.curriculum
            self.terrain_levels, self.terrain_types, self.env_origins = c.levels, c.types, c.origins
            self.terrain_origins, self.max_terrain_level = c.tile_origins, c.num_levels
            self.assign_tiles = c.assign_tiles
        self.height_scan = HeightScan(self)
        self.height_points, self.measured_heights = self.height_scan.points, self.height_scan.heights

    def _build_terms(self) -> None:
        """The terms' buffers, the reward sum, the observation groups, the task's report."""
        self.term_set = collect_terms(type(self))
        self.term_buffers = TermBuffers(self, self.term_set)
        self.rewards = Rewards(self, self.term_set.rewards)
        self.reward_scales = self.rewards.scales  # legged_gym's names, as views of the reward sum's
        self.step_rewards, self.episode_sums = self.rewards.step, self.rewards.episode
        self.last_episode_sums = self.rewards.last_episode
        self.observations = Observations(self, self.term_set.observations)
        self.num_obs = self.observations.num_obs
        self.report = self.report_class(self)
        self.report.check()

    def _build_randomization(self) -> None:
        """Per-world friction and base mass (legged_gym's domain randomization), drawn once."""
        randomize_model(self)

    def _build_stages(self) -> None:
        """The step's and the reset's device work, each one CUDA graph on CUDA with sim.capture_env_step."""
        capture = bool(self.cfg.sim.capture_env_step)
        self._step_stage = CapturedStage(
            self._device_step, "the env step", "sim.capture_env_step", self.device, self.sim.wp_device, capture,
            inputs=(self.actions,))
        self._reset_stage = CapturedStage(
            self._reset_all, "the env reset", "sim.capture_env_step", self.device, self.sim.wp_device, capture)

    def _build_first_reset(self) -> None:
        """Every robot placed; the curriculum judges later resets, not this one. Its kernels load (or compile)."""
        paused = self.curriculum.paused() if self.curriculum is not None else contextlib.nullcontext()
        with STARTUP.phase("first reset"), paused:
            self.reset()

    def _build_live_values(self) -> None:
        """The config values that may change once the env is built (utils.cuda_graph.LiveValues); the rest of the
        config is sealed. Read by the step on the device at every call: the parameters and scales of the reward
        terms in use, observation noise (when built with it), the command ranges and the bounds of an unstable
        world; on the host at every step: pushes, the periodic checks, the viewer."""
        self.rewards.declare_live(self.live)
        self.observations.declare_live(self.live)
        self.velocity_commands.declare_live(self.live)
        self.live.host("domain_rand.push_robots", "domain_rand.max_push_vel_xy", "sim.overflow_check_interval",
                       "viewer")
        self.live.seal()

    # ---------------------------------------------------------------------------------------------
    # VecEnv interface
    @property
    def max_episode_length(self) -> int:
        """Steps of an episode (rsl-rl's VecEnv attribute). Setting it changes the next step's time-outs: the
        termination kernel reads ``max_episode_length_tensor``, captured or not."""
        return self._max_episode_length

    @max_episode_length.setter
    def max_episode_length(self, steps: int) -> None:
        self._max_episode_length = int(steps)
        self.max_episode_length_tensor.fill_(self._max_episode_length)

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

    def _reset_all(self) -> tuple[TensorDict, dict]:
        self.reset_idx(torch.ones(self.num_envs, dtype=torch.bool, device=self.device))
        self.refresh_base_state()  # the observations read the base frame of the new state, as in step()
        self.compute_observations()
        return self.obs_dict, self.extras["log"]

    def _device_step(self, actions: torch.Tensor) -> tuple[TensorDict, dict, torch.Tensor]:
        """The step's device work, in order (tensor work only: no host reads, no branches on tensor values).
        Returns what the step hands out besides the persistent buffers: observations, logs, time-outs."""
        self._apply_actions(actions)
        self.simulate()
        self.episode_length_buf += 1
        self.refresh_base_state()
        self.update_commands()
        self.check_termination()
        self.compute_reward()
        self.step_metrics = self.report.task_metrics()  # before the resets change the state
        self.reset_idx(self.reset_buf.bool())
        self.refresh_base_state()
        self.compute_observations()
        self.last_actions[:] = self.actions
        self.last_dof_vel[:] = self.dof_vel
        # rsl-rl's per-step NaN check costs host round trips; this one is read every check interval.
        # (A sum is non-finite when any of its terms is.)
        policy, critic = self.obs_dict["policy"], self.obs_dict["critic"]
        total = self.rew_buf.sum() + policy.sum()
        if critic is not policy:  # often one tensor (Observations.compute)
            total = total + critic.sum()
        self._nonfinite_seen |= ~torch.isfinite(total)
        return self.obs_dict, self.extras["log"], self.time_out_buf

    def _apply_actions(self, actions: torch.Tensor) -> None:
        """The control law's action (the policy's output clipped) and the actuator's joint targets from it."""
        self.actions.copy_(control_law.clip(actions, self.cfg.normalization.clip_actions))
        self.actuator.target.copy_(self._joint_targets(self.actions))

    def _joint_targets(self, actions: torch.Tensor) -> torch.Tensor:
        """The control law's joint targets of (clipped) actions."""
        control = self.cfg.control
        return control_law.TARGETS[control.control_type](actions, control.action_scale, self.default_dof_pos)

    def simulate(self) -> None:
        """One control step: decimation physics steps, each with the actuator's torques for its own state.
        Contact forces are read after the control step only: computed in its last substep alone."""
        step_control(self.actuator, self.sim, self.cfg.control.decimation)

    # ---------------------------------------------------------------------------------------------
    # the step's stages
    def refresh_base_state(self) -> None:
        """base_quat, base_lin_vel, projected_gravity and base_ang_vel from the root state (one warp kernel)."""
        self._base_frame()

    def update_commands(self) -> None:
        """The height scan (nothing on a plane) and the commands' resampling and heading, after the physics."""
        self.height_scan.measure()
        self.velocity_commands.update()

    def check_termination(self) -> None:
        """reset_buf, time_out_buf and unstable of the current state (Terminations)."""
        self.terminations.check()

    def compute_reward(self) -> None:
        """The scaled terms into the step's rewards, their sum into rew_buf and the episode sums (Rewards)."""
        self.rewards.compute()

    def compute_observations(self) -> None:
        """obs_dict of the current state (Observations)."""
        self.obs_dict = self.observations.compute()

    def reward_term(self, name: str) -> torch.Tensor:
        """Reward term ``name`` of the current state, unscaled, with its parameters from the config."""
        return evaluate(self.term_set.rewards[name], self)

    def observation_term(self, name: str) -> torch.Tensor:
        """Observation term ``name`` of the current state: the raw quantity, before scale, noise and clip."""
        return evaluate(self.term_set.observations[name], self)

    def _host_step(self) -> None:
        """The host's part of a step: counters, pushes at their interval, periodic checks."""
        self.common_step_counter += 1
        # Pushes change the base velocity after the step: the next physics step carries them.
        push_due = self.common_step_counter % self.push_interval == 0
        if self.cfg.domain_rand.push_robots and self.floating_base and push_due:
            v = self.cfg.domain_rand.max_push_vel_xy
            self.root_lin_vel_w[:, 0:2] = torch.empty(self.num_envs, 2, device=self.device).uniform_(-v, v)
        if self.common_step_counter % self.cfg.sim.overflow_check_interval == 0:
            self.sim.check_overflow()
            if bool(self._nonfinite_seen):
                raise ValueError(
                    f"non-finite rewards or observations within the last {self.cfg.sim.overflow_check_interval} "
                    "steps (unstable worlds are reset, so a reward or observation term produced NaN/inf); "
                    "run with --set train.runner.check_for_nan=True to stop at the first such step")

    # ---------------------------------------------------------------------------------------------
    # resets
    def reset_idx(self, mask: torch.Tensor) -> None:
        """Reset the worlds where mask is True: joints, root state, commands, buffers, episode logs."""
        if self.skip_empty_resets and not bool(mask.any()):
            self._update_logs(mask)
            return
        if self.curriculum is not None:  # reads where the robots got to: before the reset
            self.curriculum.update(mask)
        self.sim.reset(mask)
        self.actuator.reset(mask)
        self.reset_dofs(mask)
        self.reset_root_states(mask)
        self.velocity_commands.resample(mask)
        col = mask.unsqueeze(1)
        self.actions.masked_fill_(col, 0.0)
        self.last_actions.masked_fill_(col, 0.0)
        self.last_dof_vel.masked_fill_(col, 0.0)
        self.term_buffers.reset(mask)
        self._update_logs(mask)
        self.episode_length_buf.masked_fill_(mask, 0)

    def _update_logs(self, mask: torch.Tensor) -> None:
        log = self.rewards.end_episodes(mask, self.max_episode_length_s)
        log["Episode/time_outs"] = self.time_out_buf.float().mean()
        log["Episode/unstable_resets"] = self.unstable.float().sum()  # per step; rsl-rl logs its mean
        if self.curriculum is not None:
            log["Episode/terrain_level"] = self.terrain_levels.float().mean()
        self.extras["log"] = log
        self.extras["time_outs"] = self.time_out_buf

    def reset_dofs(self, mask: torch.Tensor) -> None:
        """Joint positions and velocities of the worlds in ``mask`` (a subclass may change the draw)."""
        s = self.cfg.init_state
        n, dev = self.num_envs, self.device
        pos = self.default_dof_pos * torch.empty(n, self.num_dof, device=dev).uniform_(*s.joint_pos_scale_range)
        if s.joint_pos_noise:
            pos += torch.empty_like(pos).uniform_(-s.joint_pos_noise, s.joint_pos_noise)
        vel = torch.empty(n, self.num_dof, device=dev).uniform_(*s.joint_vel_range)
        col = mask.unsqueeze(1)
        where_into(col, pos, self.dof_pos)
        where_into(col, vel, self.dof_vel)

    def reset_root_states(self, mask: torch.Tensor) -> None:
        """Root pose and velocity of the worlds in ``mask`` (a subclass may extend it: it runs inside the
        captured step, so tensor work only)."""
        if not self.floating_base:
            return
        s, n, dev = self.cfg.init_state, self.num_envs, self.device
        col = mask.unsqueeze(1)
        pos = self.init_root_pos.expand(n, 3)
        if self.curriculum is not None:  # on the world's tile, at a random spot of its platform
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
