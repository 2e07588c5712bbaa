"""Simulator boundary and env dynamics: PD law, masked resets, time-outs, a standing ANYmal."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from conftest import DEFAULT_POSE, T, anymal_cfg, load_benchmark

from legged_lab.actuators import PDActuator
from legged_lab.sim.simulator import Simulator, contact_capacity

TOTAL_MASS = 52.13485  # URDF: base 26.37317 + 4 x (2.781 + 3.071 + 0.33842 + 0.25)


class _DrivenSim:
    """A Simulator of the ANYmal model standing at the default pose, and a PD actuator on it; ``step()`` is one
    actuator call and one physics step (decimation 1), so ``torques`` is the torque of the state before it."""

    def __init__(self, env, control_type, kp=None, kd=None, num_worlds=2):
        drive = dataclasses.replace(env.drive, control_type=control_type,
                                    kp=env.p_gains if kp is None else T(kp), kd=env.d_gains if kd is None else T(kd))
        self.sim = Simulator(env.mj_model, num_worlds, env.cfg.sim, "cpu")
        self.actuator = PDActuator(drive, num_worlds, torch.device("cpu"), env.cfg.control)
        self.joint_target, self.torques = self.actuator.target, self.actuator.torques
        self.qvel, self.ctrl = self.sim.qvel, self.sim.ctrl
        self.sim.qpos[:, 0:3] = T([0.0, 0.0, 0.6])
        self.sim.qpos[:, 3:7] = T([1.0, 0.0, 0.0, 0.0])
        self.sim.qpos[:, 7:] = T(DEFAULT_POSE)
        self.sim.qvel[:] = 0.0

    def step(self):
        self.actuator.apply(self.sim)
        self.sim.step()


# ------------------------------------------------------------------------------------------------
# (a) control law
def test_pd_torque_first_substep(anymal_env):
    sim = _DrivenSim(anymal_env, "P")
    # kp 80, kd 2 on every joint, torque limit 80.
    delta = T([0.1, -0.2, 0.3, 0.0, 0.05, -0.5, 1.0, 0.25, -0.25, 0.0, 0.0, 0.0])
    qd = T([0.0] * 9 + [5.0, -5.0, 2.0])
    sim.qvel[0, 6:] = qd
    sim.joint_target[0] = T(DEFAULT_POSE) + delta
    # world 1: far-away targets saturate at +-80 N m.
    sim.joint_target[1] = T([10.0] * 6 + [-10.0] * 6)
    sim.qvel[1, 6:] = T([-100.0] * 6 + [100.0] * 6)  # damping pushes the same way: still 80
    sim.step()
    expected0 = [8.0, -16.0, 24.0, 0.0, 4.0, -40.0, 80.0, 20.0, -20.0, -10.0, 10.0, -4.0]
    expected1 = [80.0] * 6 + [-80.0] * 6
    torch.testing.assert_close(sim.torques, T([expected0, expected1]), atol=1e-4, rtol=1e-5)
    torch.testing.assert_close(sim.ctrl, sim.torques)  # the torque is what MuJoCo's motors apply
    assert float(sim.torques.abs().max()) <= 80.0


def test_pd_torque_clip_both_signs(anymal_env):
    sim = _DrivenSim(anymal_env, "P", num_worlds=1)
    sim.joint_target[0] = T(DEFAULT_POSE) + T([3.0, -3.0] * 6)  # 240 N m requested
    sim.step()
    torch.testing.assert_close(sim.torques[0], T([80.0, -80.0] * 6))


def test_torque_and_velocity_control(anymal_env):
    sim = _DrivenSim(anymal_env, "T", num_worlds=1)
    sim.joint_target[0] = T([100.0, -100.0, 5.0, -7.5] + [0.0] * 8)
    sim.step()
    torch.testing.assert_close(sim.torques[0], T([80.0, -80.0, 5.0, -7.5] + [0.0] * 8))

    # V: tau = kp (target - qd) - kd (qd - last_qd) / dt, with last_qd = 0 at the start.
    sim = _DrivenSim(anymal_env, "V", kp=[10.0] * 12, kd=[0.01] * 12, num_worlds=1)
    sim.qvel[0, 6:] = 1.0
    sim.joint_target[0] = T([2.0] * 6 + [0.0] * 6)
    sim.step()
    # 10 (2 - 1) - 0.01 x 1 / 0.005 = 8; 10 (0 - 1) - 2 = -12.
    torch.testing.assert_close(sim.torques[0], T([8.0] * 6 + [-12.0] * 6), atol=1e-4, rtol=1e-5)


def test_velocity_control_remembers_each_worlds_last_speed_until_its_reset(anymal_env):
    """V control's damping acts on the speed change since the previous substep: that speed is the PD actuator's
    per-world state, and a masked reset forgets it (and the target) for the reset worlds only."""
    sim = _DrivenSim(anymal_env, "V", kp=[0.0] * 12, kd=[0.01] * 12, num_worlds=3)
    speeds = T([[1.0] * 12, [2.0] * 12, [-1.0] * 12])
    sim.qvel[:, 6:] = speeds
    sim.joint_target[:] = 1.0
    sim.step()  # remembers each world's speed before the step
    torch.testing.assert_close(sim.actuator.last_qvel, speeds)
    sim.qvel[:, 6:] = speeds + 0.5  # a known change since the last substep
    sim.actuator.reset(torch.tensor([False, True, False]))
    torch.testing.assert_close(sim.joint_target, T([[1.0] * 12, [0.0] * 12, [1.0] * 12]))
    sim.step()
    # -kd (qd - qd_last) / dt = -0.01 x 0.5 / 0.005 = -1 where the speed is remembered; world 1 starts afresh
    # from 0: -0.01 x 2.5 / 0.005 = -5.
    expected = T([[-1.0] * 12, [-5.0] * 12, [-1.0] * 12])
    torch.testing.assert_close(sim.torques, expected, atol=1e-4, rtol=1e-5)


def test_unknown_actuator_is_one_clear_error():
    from legged_lab.envs.base.legged_robot import LeggedRobot
    from legged_lab.utils.config import ConfigError

    with pytest.raises(ConfigError, match=r"control.actuator='pid' is not an actuator; known: .*\bpd\b"):
        LeggedRobot(anymal_cfg(1, control__actuator="pid"), device="cpu")


def test_env_torques_with_decimation_one(make_anymal):
    """Through the env: with control.decimation=1, env.torques is the PD torque of the pre-step state."""
    env = make_anymal(2, control__decimation=1)
    assert env.dt == pytest.approx(0.005)
    assert env.max_episode_length == 4000
    assert env.reward_scales["tracking_lin_vel"] == pytest.approx(0.005)
    torch.testing.assert_close(env.dof_pos, T([DEFAULT_POSE] * 2))  # reset to the default pose
    env.dof_vel[:] = 0.0
    env.dof_vel[0, 0] = 2.0  # damping: -2 x 2 = -4
    env.dof_vel[1, 5] = -10.0  # +20
    actions = torch.zeros(2, 12)
    actions[0, :4] = T([0.5, -1.0, 2.5, -0.1])  # 80 x 0.5 x a = 20, -40, 100 -> 80, -4
    actions[1, 5] = 1.0  # 40 + 20 = 60
    actions[1, 6] = -3.0  # -120 -> -80
    env.step(actions)
    expected = torch.zeros(2, 12)
    expected[0, :4] = T([20.0 - 4.0, -40.0, 80.0, -4.0])
    expected[1, 5] = 60.0
    expected[1, 6] = -80.0
    torch.testing.assert_close(env.torques, expected, atol=1e-4, rtol=1e-5)


def test_step_sets_targets_and_advances_decimation(clean_anymal):
    env = clean_anymal
    actions = torch.zeros(4, 12)
    actions[0, 0] = 1.0
    actions[1, 4] = -0.4
    actions[2, :] = 200.0  # clipped to clip_actions = 100
    time0 = env.sim.time.clone()
    env.step(actions)
    expected = T([DEFAULT_POSE] * 4)
    expected[0, 0] += 0.5  # action_scale 0.5
    expected[1, 4] -= 0.2
    expected[2] += 50.0
    torch.testing.assert_close(env.actuator.target, expected)
    assert float(env.actions[2, 0]) == 100.0
    elapsed = env.sim.time - time0
    torch.testing.assert_close(elapsed.float(), T([0.02] * 4), atol=1e-6, rtol=0)  # 4 substeps of 5 ms


# ------------------------------------------------------------------------------------------------
# (b) masked reset
def test_reset_touches_only_masked_worlds(clean_anymal):
    env = clean_anymal
    gen = torch.Generator().manual_seed(1)
    for _ in range(3):
        env.step(torch.randn(4, 12, generator=gen) * 0.5)
    assert env.episode_length_buf.tolist() == [3, 3, 3, 3]
    names = ["qpos", "qvel"]
    snap = {n: getattr(env.sim, n).clone() for n in names}
    buffers = ["episode_length_buf", "commands", "actions", "last_actions", "last_dof_vel", "feet_air_time"]
    snap.update({n: getattr(env, n).clone() for n in buffers})
    snap["joint_target"] = env.actuator.target.clone()
    assert not torch.equal(env.dof_pos[0], T(DEFAULT_POSE))  # the state did move

    mask = torch.tensor([True, False, False, True])
    env.reset_idx(mask)

    keep = ~mask
    for n in names:
        assert torch.equal(getattr(env.sim, n)[keep], snap[n][keep]), n
    for n in buffers:
        assert torch.equal(getattr(env, n)[keep], snap[n][keep]), n
    assert torch.equal(env.actuator.target[keep], snap["joint_target"][keep])

    # Masked worlds are at the initial state.
    torch.testing.assert_close(env.root_pos[mask], T([[0.0, 0.0, 0.6]] * 2))
    torch.testing.assert_close(env.root_quat[mask], T([[1.0, 0.0, 0.0, 0.0]] * 2))
    torch.testing.assert_close(env.dof_pos[mask], T([DEFAULT_POSE] * 2))
    assert torch.equal(env.sim.qvel[mask], torch.zeros(2, 18))
    assert env.episode_length_buf.tolist() == [0, 3, 3, 0]
    assert torch.equal(env.actions[mask], torch.zeros(2, 12))
    assert torch.equal(env.last_actions[mask], torch.zeros(2, 12))
    assert torch.equal(env.actuator.target[mask], torch.zeros(2, 12))
    # New commands inside the ranges (x, y in [-1, 1], yaw in [-1.5, 1.5]).
    cmd = env.commands[mask]
    assert bool((cmd[:, :2].abs() <= 1.0).all()) and bool((cmd[:, 2].abs() <= 1.5).all())


def test_a_restored_state_snapshot_repeats_the_physics_after_it(anymal_env):
    """restore_state(state_snapshot()) puts back everything the next physics step starts from (joint state,
    torques, the solver's warm start, time): the steps after a restore repeat those after the snapshot, bit for
    bit, although the state moved on in between. A snapshot of other fields is refused."""
    driven = _DrivenSim(anymal_env, "T", kp=[0.0] * 12, kd=[0.0] * 12)
    driven.sim.ctrl[:] = torch.linspace(-20.0, 20.0, 12)
    driven.sim.step()
    snapshot = driven.sim.state_snapshot()
    assert {"qpos", "qvel", "ctrl", "qacc_warmstart", "time"} <= snapshot.keys()
    for _ in range(3):
        driven.sim.step()
    after = driven.sim.state_snapshot()
    driven.sim.ctrl[:] = 0.0
    driven.sim.step()  # moves on from another state
    assert not torch.equal(driven.sim.qpos, after["qpos"])
    driven.sim.restore_state(snapshot)
    for _ in range(3):
        driven.sim.step()
    again = driven.sim.state_snapshot()
    for name in after:
        assert torch.equal(again[name], after[name]), name
    with pytest.raises(KeyError, match="a state snapshot holds"):
        driven.sim.restore_state({"qpos": snapshot["qpos"]})


# ------------------------------------------------------------------------------------------------
# (c) time-outs vs terminations
def test_time_out_vs_base_contact(clean_anymal):
    env = clean_anymal
    assert env.max_episode_length == 1000  # 20 s / 0.02 s
    env.episode_length_buf[:] = torch.tensor([env.max_episode_length + 1, 5, 0, env.max_episode_length - 1])
    env.sim.cfrc_ext.zero_()
    base = env.robot.body_names.index("base")
    env.sim.cfrc_ext[1, base, 3:6] = T([0.0, 0.0, 100.0])
    env.check_termination()
    assert env.time_out_buf.tolist() == [True, False, False, False]
    assert env.reset_buf.tolist() == [1, 1, 0, 0]
    assert env.reward_term("termination").tolist() == [0.0, 1.0, 0.0, 0.0]

    # Weak base contact (norm 1 N, not above it) does not terminate; contact on a foot neither.
    env.episode_length_buf[:] = 0
    env.sim.cfrc_ext.zero_()
    env.sim.cfrc_ext[0, base, 3:6] = T([0.6, 0.0, 0.8])
    env.sim.cfrc_ext[2, env.robot.body_names.index("LF_FOOT"), 3:6] = T([0.0, 0.0, 500.0])
    env.check_termination()
    assert env.reset_buf.tolist() == [0, 0, 0, 0]


def test_time_out_at_max_episode_length(clean_anymal):
    env = clean_anymal
    env.episode_length_buf[0] = env.max_episode_length
    env.check_termination()
    assert bool(env.time_out_buf[0])
    assert int(env.reset_buf[0]) == 1
    assert float(env.reward_term("termination")[0]) == 0.0


def test_time_out_reads_the_episode_length_buffer_that_replaced_the_first(make_anymal):
    """rsl-rl's learn() assigns env.episode_length_buf a new tensor (random initial lengths); the terminations,
    one warp kernel over views made once, follow it."""
    env = make_anymal(2)
    env.check_termination()
    env.episode_length_buf = torch.tensor([0, env.max_episode_length])
    env.check_termination()
    assert env.time_out_buf.tolist() == [False, True]
    env.episode_length_buf = torch.tensor([env.max_episode_length, 0])
    env.check_termination()
    assert env.time_out_buf.tolist() == [True, False]


def test_step_reports_time_outs(clean_anymal):
    env = clean_anymal
    env.episode_length_buf[:] = torch.tensor([env.max_episode_length, 10, 10, 10])
    _, rew, dones, extras = env.step(torch.zeros(4, 12))
    time_outs = extras["time_outs"]
    assert isinstance(time_outs, torch.Tensor)
    assert time_outs.dtype == torch.bool and time_outs.shape == (4,)
    assert time_outs.tolist() == [True, False, False, False]
    assert dones.tolist() == [1, 0, 0, 0]
    assert env.episode_length_buf.tolist() == [0, 11, 11, 11]  # world 0 was reset
    assert rew.shape == (4,)


# ------------------------------------------------------------------------------------------------
# (d) + (e) standing
def test_contact_capacity_sizing(anymal_env):
    from legged_lab.robots.model import build_robot
    from legged_lab.scene import build_scene

    # Colliding robot geoms: 1 base cylinder + 4 legs x (thigh cylinder + shank cylinder + foot sphere):
    # 4 + 4 x (4 + 4 + 1) = 40 contacts; rows: 2 (condim 3 - 1) = 4 per contact + 12 limited joints + nv 18.
    assert contact_capacity(anymal_env.mj_model) == (40, 4 * 40 + 12 + 18)
    assert (anymal_env.sim.nconmax, anymal_env.sim.njmax) == (40, 190)
    # Self-collisions (robot geoms that collide with each other) add 4 per robot geom.
    cfg = anymal_cfg(1, asset__self_collisions=True)
    ncon, njmax = contact_capacity(build_scene(build_robot(cfg.asset), cfg.sim, cfg.terrain).model)
    assert ncon == 40 + 4 * 13
    assert njmax == 4 * ncon + 30


def test_standing_anymal_carries_its_weight(clean_anymal):
    env = clean_anymal
    assert float(env.mj_model.body_mass.sum()) == pytest.approx(TOTAL_MASS, rel=1e-9)
    weight = float(env.mj_model.body_mass.sum()) * 9.81
    env.sim.overflow.zero_()
    zeros = torch.zeros(4, 12)
    forces, heights = [], []
    for _ in range(75):  # 1.5 s
        env.step(zeros)
        forces.append(env.contact_forces[:, env.feet_indices, 2].sum(1).clone())
        heights.append(env.root_pos[:, 2].clone())
    forces, heights = torch.stack(forces), torch.stack(heights)
    assert not bool(env.reset_buf.any())
    assert env.episode_length_buf.tolist() == [75] * 4  # nobody fell or reset
    mean_force = forces[-25:].mean(0)
    torch.testing.assert_close(mean_force, torch.full((4,), weight), rtol=0.05, atol=0.0)
    assert float(heights.min()) > 0.4
    # Nothing but the feet touches the floor.
    others = [i for i in range(len(env.robot.body_names)) if i not in env.feet_indices.tolist()]
    assert float(env.contact_forces[:, others].abs().max()) < 1e-3
    # (e) the contact buffers sized by contact_capacity did not overflow.
    assert env.sim.nconmax > 0
    assert int(env.sim.overflowed_worlds()) == 0
    # One sphere-plane contact per foot and world, nothing else.
    assert int(env.sim.num_contacts[0]) == 4 * env.num_envs


def test_standing_anymal_stays_put(clean_anymal):
    env = clean_anymal
    zeros = torch.zeros(4, 12)
    for _ in range(50):  # 1 s to land and settle
        env.step(zeros)
    feet_start = env.body_pos[:, env.feet_indices, :2].clone()
    height_start = env.root_pos[:, 2].clone()
    for _ in range(100):  # 2 s more
        env.step(zeros)
    slide = torch.norm(env.body_pos[:, env.feet_indices, :2] - feet_start, dim=-1)
    assert float(slide.max()) < 0.01  # feet stay within 1 cm
    assert float((height_start - env.root_pos[:, 2]).abs().max()) < 0.01  # base height within 1 cm
    torch.testing.assert_close(env.dof_pos[:, [0, 3, 6, 9]], torch.zeros(4, 4), atol=0.05, rtol=0)  # HAA


def test_physics_profile_names_warp_kernels_and_their_stage():
    """benchmarks/profile_physics.py: a warp CUDA symbol maps to its Python kernel (a factory's name for a
    closure) and that to MuJoCo Warp's module; torch's kernels are not taken for warp's."""
    module = load_benchmark("profile_physics")
    assert module.kernel_name("_solve_init_dof__locals__kernel_3f2a9b1c_cuda_kernel_forward") == "_solve_init_dof"
    assert module.kernel_name("_joint_torque_kernel_0a1b2c3d_cuda_kernel_forward") == "_joint_torque_kernel"
    torch_kernel = "void at::native::vectorized_elementwise_kernel<4, at::native::FillFunctor<float>>"
    assert module.kernel_name(torch_kernel) is None
    stages = module.kernel_stage_map()
    assert stages["_solve_init_dof"] == "solver" and stages["kinematics"] == "smooth"
    assert stages["collision"] == "collision_driver"


@pytest.mark.skipif(not torch.cuda.is_available(), reason="the profiler sees warp's kernels on CUDA only")
def test_physics_profile_on_gpu_accounts_for_the_solver():
    module = load_benchmark("profile_physics")
    result = module.profile_physics("anymal_flat", num_envs=64, steps=5, overrides=["sim.iterations=3"], warmup_steps=5)
    assert result["stages_us_per_step"]["solver"] > 0 and result["launches_per_step"] > 20
    assert 1 <= result["solver_iterations"]["max"] <= 3
    assert result["constraint_rows"]["max"] <= result["constraint_rows"]["njmax"]


def test_contact_forces_of_the_last_substep_alone_equal_those_computed_every_substep(monkeypatch):
    """The env computes contact forces (rne_postconstraint) in a control step's last substep only; the forces
    and the motion must be those of computing them in every substep."""
    from legged_lab.envs.base.legged_robot import LeggedRobot

    envs = [LeggedRobot(anymal_cfg(2), device="cpu") for _ in range(2)]
    actions = 0.5 * torch.sin(torch.arange(2 * 12, dtype=torch.float32)).reshape(2, 12)
    last_only, every = [], []
    for env, record in zip(envs, (last_only, every), strict=True):
        if record is every:
            step = Simulator.step

            def step_with_forces(sim, contact_forces=True, _step=step):
                _step(sim, contact_forces=True)
            monkeypatch.setattr(Simulator, "step", step_with_forces)
        for _ in range(30):  # falls to the ground from 0.6 m, then pushes with changing targets
            env.step(actions * (1 + len(record) % 3))
            record.append((env.contact_forces.clone(), env.sim.qpos.clone()))
    assert float(torch.stack([f for f, _ in last_only]).abs().max()) > 100.0  # the feet do carry load
    for (forces, qpos), (forces_ref, qpos_ref) in zip(last_only, every, strict=True):
        torch.testing.assert_close(forces, forces_ref, rtol=1e-5, atol=1e-4)
        torch.testing.assert_close(qpos, qpos_ref, rtol=0, atol=0)


def test_euler_matches_implicitfast_for_a_motor_driven_robot():
    """sim.integrator: with plain motors and no joint damping the two integrators' velocity updates agree
    (implicitfast's velocity derivatives are zero), and euler then skips MuJoCo's implicit damping (no dof is
    damped) as MuJoCo itself does, so MuJoCo Warp does not factor the mass matrix a second time."""
    import mujoco

    from legged_lab.envs.base.legged_robot import LeggedRobot

    eulerdamp = int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
    implicitfast, euler = (LeggedRobot(anymal_cfg(2, sim__integrator=name), device="cpu")
                           for name in ("implicitfast", "euler"))
    assert implicitfast.mj_model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert euler.mj_model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert euler.mj_model.opt.disableflags & eulerdamp and not implicitfast.mj_model.opt.disableflags & eulerdamp
    actions = 0.3 * torch.sin(torch.arange(2 * 12, dtype=torch.float32)).reshape(2, 12)
    for k in range(50):  # 1 s: the drop from 0.6 m onto the feet, then alternating joint targets
        for env in (implicitfast, euler):
            env.step(actions * (k % 2))
        torch.testing.assert_close(euler.sim.qpos, implicitfast.sim.qpos, rtol=0, atol=1e-4)
    assert float(euler.root_pos[:, 2].min()) > 0.4  # standing, not a trivially equal fall
    # A damped joint keeps Euler's implicit damping.
    damped = LeggedRobot(anymal_cfg(1, sim__integrator="euler", asset__joint_damping=1.0), device="cpu")
    assert not damped.mj_model.opt.disableflags & eulerdamp


def test_solver_accuracy_measures_the_distance_to_the_converged_step():
    """benchmarks/solver_accuracy.py: a setting equal to the reference lands on the reference's step, and
    fewer Newton iterations land farther from it; on a heightfield the worlds start off the spawn platforms."""
    module = load_benchmark("solver_accuracy")
    result = module.solver_accuracy("anymal_flat", [(1, 1), (4, 8), (30, 50)], steps=4, num_envs=4, device="cpu",
                                    overrides=[], reference=(30, 50), skip_steps=3)
    one, four, same = result["settings"]
    assert same["relative_error_p99"] < 1e-4 and same["base_speed_error_p99"] < 1e-6
    assert one["relative_error_median"] > four["relative_error_median"] + 0.05
    assert one["share_at_iteration_cap"] == 1.0 and one["samples"] == 4 * 4 * 4  # steps x decimation x worlds

    from legged_lab import task_registry
    from legged_lab.task_registry import TaskOptions

    env, _ = task_registry.make_env("anymal_rough", TaskOptions(device="cpu", num_envs=16, overrides=[
        "terrain.num_rows=4", "terrain.num_cols=4", "terrain.terrain_proportions={'stairs_up': 1.0}"]))
    module.place_on_the_terrain(env, torch.Generator().manual_seed(0))
    off_centre = (env.root_pos[:, :2] - env.env_origins[:, :2]).abs().amax(dim=1)
    assert (off_centre > env.cfg.terrain.platform_size / 2).float().mean() > 0.5  # most are off the platforms
    clearance = env.root_pos[:, 2] - env.height_scan.lookup(env.root_pos[:, :2])
    assert clearance.min() >= env.init_root_pos[2] - 1e-5  # above the ground under them, not inside a step


def test_unknown_simulator_option_is_one_clear_error():
    from legged_lab.envs.base.legged_robot import LeggedRobot
    from legged_lab.utils.config import ConfigError

    for key, value in (("sim.integrator", "rk5"), ("sim.cone", "pyramid"), ("control.control_type", "Q"),
                       ("terrain.mesh_type", "trimesh")):
        with pytest.raises(ConfigError, match=rf"unknown {key} '{value}'; use one of \["):
            LeggedRobot(anymal_cfg(1, **{key.replace(".", "__"): value}), device="cpu")


def test_an_empty_kernel_cache_is_announced_once(tmp_path, monkeypatch, capsys):
    import warp as wp

    from legged_lab.sim import simulator

    monkeypatch.setattr(simulator, "_compile_notice_given", False)
    monkeypatch.setattr(wp.config, "kernel_cache_dir", str(tmp_path / "cache"))  # not there yet: empty
    simulator.announce_compiling()
    simulator.announce_compiling()
    assert capsys.readouterr().out.count("compiling Warp's kernels into") == 1
    monkeypatch.setattr(simulator, "_compile_notice_given", False)
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "wp_module_abc").mkdir()  # a filled cache: nothing to say
    simulator.announce_compiling()
    assert capsys.readouterr().out == ""


def test_the_step_outside_the_physics_is_counted_op_by_op_with_its_warp_kernels():
    """benchmarks/count_torch_ops.py: one env step of anymal_flat runs the base frame twice (after the physics and
    after the resets) and the terminations once, each as one warp kernel, the actuator once per substep, and no
    torch op of the physics; the reward terms and resets are torch."""
    ops, phases, launches = load_benchmark("count_torch_ops").count("anymal_flat", steps=2)
    assert launches["_base_frame_kernel"] == 2 and launches["_termination_kernel"] == 1
    assert launches["actuator: _joint_torque_kernel"] == 4  # decimation 4
    assert phases["refresh_base_state"] == 0 and phases["check_termination"] <= 1  # (zeroing the deepest contact)
    assert phases["compute_reward"] > 20 and phases["reset_idx"] > 10
    assert sum(ops.values()) == sum(phases.values())
