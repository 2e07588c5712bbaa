"""CubeBot: resting pose and corner height, wheel axes and reaction torque, velocity control,
the evaluation table against a hand-run episode, and time-out-only episodes.

Two envs are built for the whole module (each costs a few seconds): ``cube_env``, the cubebot task
as configured (4 worlds, gravity), and ``floating_env``, the same in zero gravity (2 worlds), where
a cube placed in the air keeps its total angular momentum, so a wheel's spin-up turns the body the
other way. Every test sets the state it needs itself, so their order does not matter.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
import torch

from legged_lab import task_registry
from legged_lab.envs.cubebot.corner_balance import CornerBalancePD
from legged_lab.envs.cubebot.cubebot import CubeBot, CubeBotReport
from legged_lab.runs.evaluation import episode_quantities, evaluate_policy
from legged_lab.utils.config import ConfigError
from legged_lab.utils.math import quat_rotate

HALF = 0.15  # half the 0.3 m edge: corner centres and wheel anchors sit at +-0.15 m
BUMPER = 0.03  # corner bumper sphere radius
TORQUE_LIMIT = 2.0  # wheel effort limit (N m)
KP = 0.05  # V control gain (N m per rad/s)
WHEEL_AXES = {"px": (1, 0, 0), "nx": (-1, 0, 0), "py": (0, 1, 0), "ny": (0, -1, 0),
              "pz": (0, 0, 1), "nz": (0, 0, -1)}

# Spin inertia of a wheel about its axis: annulus 0.5 m (r1^2 + r2^2), m = 0.25 kg, r = 0.1 / 0.08 m.
I_SPIN = 0.5 * 0.25 * (0.1**2 + 0.08**2)  # 0.00205 kg m^2
# Inertia about the cube's z axis (through the centre, which is the common COM by symmetry) of
# everything that turns with the body when the +z wheel spins, i.e. all but the +z wheel's spin:
#   body cube                          0.1 * 0.3^2 / 6                     = 0.0015
#   4 wheels on the x and y faces:     own transverse inertia + m d^2, d = 0.15, m = 0.26 (marker lumped)
#                                      4 * (0.25 (3 (r1^2 + r2^2) + h^2) / 12 + 0.26 * 0.15^2)
#   -z wheel (held at 0 relative speed): its spin inertia, on the axis (no parallel-axis term)
#   +z wheel: on the axis, its spin inertia counts separately (it spins relative to the body)
#   8 corners: 0.4 m r^2 + m (0.15^2 + 0.15^2), m = 0.01
I_PERP = 0.25 * (3 * (0.1**2 + 0.08**2) + 0.01**2) / 12
I_REST_Z = (0.1 * 0.3**2 / 6 + 4 * (I_PERP + 0.26 * HALF**2) + I_SPIN
            + 8 * (0.4 * 0.01 * BUMPER**2 + 0.01 * 2 * HALF**2))  # ~0.03469 kg m^2


def _cubebot_cfg(num_envs: int, **sim):
    env_cfg, _ = task_registry.get_cfgs("cubebot")
    env_cfg.env.num_envs = num_envs
    for key, value in sim.items():
        setattr(env_cfg.sim, key, value)
    return env_cfg


@pytest.fixture(scope="module")
def cube_env() -> CubeBot:
    torch.manual_seed(0)
    return CubeBot(_cubebot_cfg(4), device="cpu")


@pytest.fixture(scope="module")
def floating_env() -> CubeBot:
    torch.manual_seed(0)
    return CubeBot(_cubebot_cfg(2, gravity=[0.0, 0.0, 0.0]), device="cpu")


def _place(env: CubeBot, z: float) -> None:
    """Every cube upright (identity orientation) with its centre at height z, all at rest."""
    torch.manual_seed(0)
    env.reset()
    env.root_pos[:] = torch.tensor([0.0, 0.0, z])
    env.root_quat[:] = torch.tensor([1.0, 0.0, 0.0, 0.0])
    env.root_lin_vel_w.zero_()
    env.root_ang_vel_b.zero_()
    env.dof_vel.zero_()
    env.sim.forward()
    env.refresh_base_state()


def _wheel(env: CubeBot, name: str) -> int:
    return env.dof_names.index(f"wheel_{name}_joint")


def _ang_vel_world(env: CubeBot) -> torch.Tensor:
    return quat_rotate(env.root_quat, env.root_ang_vel_b)


# ------------------------------------------------------------------------------------------------
# 1. resting pose and corner height
def test_resting_on_face_corner_height(cube_env):
    env = cube_env
    _place(env, HALF + BUMPER)  # bottom bumpers touch z = 0
    zero = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(int(round(0.5 / env.dt))):
        _, _, dones, _ = env.step(zero)
        assert not dones.any()
    # corner_0 is the (+,+,+) corner: on top, 0.3 m above the bottom bumper centres (at 0.03 m).
    torch.testing.assert_close(env.corner_height, torch.full((env.num_envs,), 2 * HALF + BUMPER),
                               atol=5e-3, rtol=0)
    assert torch.equal(env.reward_term("corner_height"), env.corner_height)
    # It is corner_0's body height, and it is on top of all the corners.
    assert torch.equal(env.corner_height, env.body_pos[:, env.corner_indices[0], 2])
    assert torch.all(env.body_pos[:, env.corner_indices, 2].argmax(dim=1) == 0)
    # The wheels were held at (about) zero speed, the cube stayed on its face.
    assert float(env.dof_vel.abs().max()) < 0.5
    torch.testing.assert_close(env.root_pos[:, 2], torch.full((env.num_envs,), HALF + BUMPER), atol=5e-3, rtol=0)


def test_reset_pose_rests_on_floor_with_spread_orientations(cube_env):
    env = cube_env
    torch.manual_seed(1)
    env.reset()
    env.sim.forward()
    gap = env.body_pos[:, env.corner_indices, 2].min(dim=1).values - env.bumper_radius
    assert env.bumper_radius == pytest.approx(BUMPER)
    # drop_height (2 mm) above the floor, not in it and not higher than a few mm.
    assert torch.all(gap >= 0.0) and torch.all(gap <= 5e-3), gap
    torch.testing.assert_close(gap, torch.full_like(gap, env.cfg.init_state.drop_height), atol=1e-4, rtol=0)
    # Uniform random orientations: no two alike (q and -q are the same rotation).
    q = env.root_quat
    dots = (q @ q.T).abs() - torch.eye(env.num_envs)
    assert float(dots.max()) < 0.99, q
    torch.testing.assert_close(q.norm(dim=1), torch.ones(env.num_envs))


# ------------------------------------------------------------------------------------------------
# 2. wheel axes are the outward face normals
def test_wheel_axes_are_outward_face_normals(cube_env):
    m = cube_env.mj_model
    seen = set()
    for j in range(m.njnt):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if not name.startswith("wheel_"):
            continue
        face = name.split("_")[1]
        seen.add(face)
        normal = np.array(WHEEL_AXES[face], dtype=float)
        body = m.jnt_bodyid[j]
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(m.jnt_axis[j], normal, atol=1e-9)
        assert m.body_parentid[body] == 1  # a child of the cube's root body
        np.testing.assert_allclose(m.body_quat[body], [1.0, 0.0, 0.0, 0.0], atol=1e-9)  # frames parallel
        np.testing.assert_allclose(m.body_pos[body], HALF * normal, atol=1e-9)  # anchor on the face centre
        np.testing.assert_allclose(m.jnt_pos[j], 0.0, atol=1e-9)
    assert seen == set(WHEEL_AXES)
    # The actuators drive the wheel joints in dof_names order.
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in m.actuator_trnid[:, 0]]
    assert names == cube_env.dof_names


def test_model_inertia_matches_urdf_numbers(cube_env):
    """The free joint's rotational block of the mass matrix is the whole cube's inertia about its centre."""
    m = cube_env.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    if hasattr(d, "qM"):  # older MuJoCo spells it mj_fullM(m, dst, d.qM)
        mujoco.mj_fullM(m, M, d.qM)
    else:
        mujoco.mj_fullM(m, d, M)
    pz = 6 + _wheel(cube_env, "pz")
    assert M[pz, pz] == pytest.approx(I_SPIN, rel=1e-6)
    assert M[5, pz] == pytest.approx(I_SPIN, rel=1e-6)  # the +z wheel's axis is the body's z
    assert M[5, 5] - I_SPIN == pytest.approx(I_REST_Z, rel=1e-6)
    np.testing.assert_allclose(M[3:6, 3:6], np.diag([M[5, 5]] * 3), atol=1e-9)  # cubic symmetry


def test_wheel_spin_up_turns_body_the_other_way(floating_env):
    env = floating_env
    _place(env, 1.0)
    pz = _wheel(env, "pz")
    action = torch.zeros(env.num_envs, env.num_actions)
    action[:, pz] = 1.0
    for _ in range(int(round(0.3 / env.dt))):
        env.step(action)
    w_body = _ang_vel_world(env)
    w_wheel = env.dof_vel[:, pz]
    assert torch.all(w_wheel > 50.0), w_wheel
    assert torch.all(w_body[:, 2] < 0.0), w_body
    assert float(w_body[:, :2].abs().max()) < 1e-2 * float(w_body[:, 2].abs().min()), w_body
    # Total angular momentum about z stays 0: I_rest w_b + I_spin (w_wheel + w_b) = 0.
    expected = -I_SPIN * w_wheel / (I_REST_Z + I_SPIN)
    torch.testing.assert_close(w_body[:, 2], expected, rtol=0.2, atol=0)
    ratio = w_body[:, 2].abs() / w_wheel.abs()
    assert torch.all((ratio > 0.2 * I_SPIN / I_REST_Z) & (ratio < 5.0 * I_SPIN / I_REST_Z)), ratio
    # MuJoCo's own subtree angular momentum of the cube (world 0) is ~0 next to the wheel's I w.
    mjd = env.sim.get_mjdata(0)
    mujoco.mj_subtreeVel(env.mj_model, mjd)
    assert np.abs(mjd.subtree_angmom[1]).max() < 0.02 * I_SPIN * float(w_wheel[0])
    # The other wheels were held at (about) zero speed relative to the body; the cube did not drift.
    others = [i for i in range(env.num_actions) if i != pz]
    assert float(env.dof_vel[:, others].abs().max()) < 1.0
    assert float(env.root_lin_vel_w.abs().max()) < 1e-3


def test_euler_matches_implicitfast_with_spinning_wheels():
    """cubebot integrates with euler: MuJoCo Warp's implicitfast treats the free body's gyroscopic term
    implicitly, which matters most for a tumbling body carrying fast wheels. Three wheels spun up to 200 rad/s
    in zero gravity tumble the cube at ~14 rad/s; both integrators must give the same motion and keep the
    total angular momentum (zero at the start) at zero."""
    envs = []
    for integrator in ("implicitfast", "euler"):
        torch.manual_seed(0)
        envs.append(CubeBot(_cubebot_cfg(1, gravity=[0.0, 0.0, 0.0], integrator=integrator), device="cpu"))
        _place(envs[-1], 1.0)
    implicitfast, euler = envs
    assert implicitfast.mj_model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert euler.mj_model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    action = torch.zeros(1, euler.num_actions)
    action[:, [_wheel(euler, "px"), _wheel(euler, "py"), _wheel(euler, "pz")]] = torch.tensor([1.0, -0.7, 0.5])
    for _ in range(int(round(0.4 / euler.dt))):
        for env in envs:
            env.step(action)
        torch.testing.assert_close(euler.sim.qpos, implicitfast.sim.qpos, rtol=0, atol=1e-4)
    assert float(euler.dof_vel.abs().max()) > 150.0 and float(euler.root_ang_vel_b.norm()) > 5.0  # it did tumble
    for env in envs:
        mjd = env.sim.get_mjdata(0)
        mujoco.mj_subtreeVel(env.mj_model, mjd)
        assert np.abs(mjd.subtree_angmom[1]).max() < 1e-4 * I_SPIN * float(env.dof_vel.abs().max())


# ------------------------------------------------------------------------------------------------
# 3. velocity control
def test_velocity_control_tracks_speed_within_torque_limit(floating_env):
    env = floating_env
    _place(env, 1.0)
    px = _wheel(env, "px")
    action = torch.zeros(env.num_envs, env.num_actions)
    action[:, px] = 0.5  # 0.5 x 200 = 100 rad/s
    target = 0.5 * env.cfg.control.action_scale
    assert target == pytest.approx(100.0)
    assert torch.allclose(env.torque_limits, torch.full((env.num_actions,), TORQUE_LIMIT))
    assert torch.allclose(env.p_gains, torch.full((env.num_actions,), KP))
    steps = int(round(1.0 / env.dt))
    max_torque = 0.0
    for k in range(steps):
        env.step(action)
        max_torque = max(max_torque, float(env.torques.abs().max()))
        if k == 0:
            # kp * error = 0.05 * ~90 rad/s > 2 N m: saturated at exactly the limit.
            assert float(KP * (target - env.dof_vel[:, px]).min()) > TORQUE_LIMIT
            assert torch.all(env.torques[:, px] == TORQUE_LIMIT), env.torques
    assert max_torque <= TORQUE_LIMIT + 1e-5
    torch.testing.assert_close(env.dof_vel[:, px], torch.full((env.num_envs,), target), rtol=0.05, atol=0)
    # Torque is P on the speed error (kd = 0), and what MuJoCo applies.
    err = target - env.sim.qvel[:, 6 + px]
    assert float(env.torques[:, px].abs().max()) < TORQUE_LIMIT
    torch.testing.assert_close(env.sim.ctrl, env.torques)
    assert float((env.torques[:, px] - KP * err).abs().max()) < 0.05  # last substep vs. the state after it


# ------------------------------------------------------------------------------------------------
# 4. evaluation table vs. a hand-run episode
def _linear_policy(env: CubeBot):
    gen = torch.Generator().manual_seed(1234)
    weight = torch.randn(env.num_actions, env.num_obs, generator=gen) * 0.5
    bias = torch.randn(env.num_actions, generator=gen) * 0.5

    def policy(obs):
        return torch.tanh(obs["policy"] @ weight.T + bias)

    return policy


def _hand_run(env: CubeBot, policy, seed: int) -> dict[str, torch.Tensor]:
    """One episode per world, the way a user would log it; metrics of each step's own (pre-reset) state."""
    torch.manual_seed(seed)
    obs, _ = env.reset()
    steps, n = env.max_episode_length, env.num_envs
    out = {k: torch.zeros(n, dtype=torch.float64) for k in
           ("total", "corner_height", "wheel_speed", "ch_half", "ch_sum", "ws_sum", "ws_pre_reset")}
    half = 0
    for t in range(steps):
        obs, rew, dones, _ = env.step(policy(obs))
        assert bool(dones.any()) == (t == steps - 1)
        out["total"] += rew.double()
        out["corner_height"] += env.step_rewards["corner_height"].double()
        out["wheel_speed"] += env.step_rewards["wheel_speed"].double()
        metrics = env.step_metrics
        out["ch_sum"] += metrics["corner_height"].double()
        out["ws_sum"] += metrics["wheel_speed_penalty"].double()
        # The penalty of the episode's own last state is what the reward term used.
        out["ws_pre_reset"] += env.step_rewards["wheel_speed"].double() / env.reward_scales["wheel_speed"]
        if t >= steps // 2:
            out["ch_half"] += metrics["corner_height"].double()
            half += 1
    out["ch_half"] /= half
    return out


@pytest.fixture(scope="module")
def evaluated(cube_env):
    env = cube_env
    policy = _linear_policy(env)
    torch.manual_seed(7)
    table = evaluate_policy(env, policy, episodes=env.num_envs)
    hand = _hand_run(env, policy, seed=7)
    return table, hand


def _close(a, b, rtol=1e-4, atol=1e-6):
    torch.testing.assert_close(a.double(), b.double(), rtol=rtol, atol=atol)


def test_evaluation_reward_sums_match_hand_run(cube_env, evaluated):
    env = cube_env
    table, hand = evaluated
    for key in ("reward/total", "reward/corner_height", "reward/wheel_speed", "corner_height/sum",
                "corner_height/second_half_mean", "wheel_speed_penalty/sum", "standing_on_corner"):
        assert key in table and table[key].shape == (env.num_envs,), key
    _close(table["reward/total"], hand["total"])
    _close(table["reward/corner_height"], hand["corner_height"])
    _close(table["reward/wheel_speed"], hand["wheel_speed"])
    _close(table["corner_height/second_half_mean"], hand["ch_half"])
    _close(table["corner_height/sum"], hand["ch_sum"])
    _close(table["wheel_speed_penalty/sum"], hand["ws_sum"])
    # The policy moves the wheels: the penalty is not negligible.
    assert float(table["reward/wheel_speed"].abs().min()) > 0.1
    # Total = sum of the terms; the scales are 1.0 and -0.1 times dt = 1/60.
    # (float32 sums of 500 steps each: a few 1e-6 apart)
    _close(table["reward/total"], table["reward/corner_height"] + table["reward/wheel_speed"], rtol=1e-5, atol=2e-5)
    assert env.dt == pytest.approx(1.0 / 60.0)
    assert env.reward_scales == pytest.approx({"corner_height": env.dt, "wheel_speed": -0.1 * env.dt})
    assert torch.equal(table["standing_on_corner"],
                       (table["corner_height/second_half_mean"] >= 0.5).float())


def test_evaluation_metric_sums_are_consistent_with_reward_terms(cube_env, evaluated):
    env = cube_env
    table, hand = evaluated
    scale = -0.1 * env.dt
    # The hand-run pre-reset penalty (reward term / scale) is the episode's own; it matches the reward.
    _close(hand["ws_pre_reset"] * scale, table["reward/wheel_speed"])
    _close(table["wheel_speed_penalty/sum"] * scale, table["reward/wheel_speed"])
    _close(table["corner_height/sum"] * env.dt, table["reward/corner_height"])


def test_the_evaluation_measure_is_one_of_the_quantities_evaluation_reports(cube_env, evaluated):
    table, _ = evaluated
    assert episode_quantities(cube_env) == list(table)  # the names, in evaluate_policy's order
    assert CubeBot.report_class.evaluation_measure[0] in table


def test_a_misspelled_evaluation_measure_fails_when_the_env_is_built():
    class Misspelled(CubeBotReport):
        evaluation_measure = ("corner_hieght/second_half_mean", "m", 0.5)

    class MisspelledCube(CubeBot):
        report_class = Misspelled

    with pytest.raises(ConfigError, match=r"Misspelled.evaluation_measure names 'corner_hieght/second_half_mean', "
                                          r"which evaluation does not report; it reports: reward/total, .*"
                                          r"corner_height/second_half_mean"):
        MisspelledCube(_cubebot_cfg(1), device="cpu")


# ------------------------------------------------------------------------------------------------
# 5. episodes end on time-out only
def test_episodes_end_on_time_out_only(cube_env):
    env = cube_env
    torch.manual_seed(3)
    env.reset()
    steps = env.max_episode_length
    assert steps == 500
    resets = torch.zeros(env.num_envs, dtype=torch.long)
    for t in range(steps):
        actions = 2.0 * torch.rand(env.num_envs, env.num_actions) - 1.0
        _, _, dones, extras = env.step(actions)
        time_outs = extras["time_outs"].clone()
        resets += dones.long()
        if t < steps - 1:
            assert not dones.any(), f"early reset at step {t}: {dones}"
            assert not time_outs.any()
            assert torch.all(env.episode_length_buf == t + 1)
        else:
            assert torch.all(dones.bool()) and torch.all(time_outs)
    assert torch.all(resets == 1)
    assert not env.unstable.any()
    assert torch.all(env.episode_length_buf == 0)
    assert float(extras["log"]["Episode/time_outs"]) == 1.0


# ------------------------------------------------------------------------------------------------
# 5. the corner pose the task asks for is physically holdable with these wheels
def _corner_heights(env: CubeBot, actions, steps: int) -> torch.Tensor:
    """Corner-0 heights (steps, worlds) over `steps` control steps of actions()."""
    heights = []
    for _ in range(steps):
        env.step(actions())
        heights.append(env.corner_height.clone())
    return torch.stack(heights)


def test_pd_on_the_wheels_holds_the_cube_on_its_corner():
    """The hand-written PD (wheel torques through the velocity loop) holds the cube on its corner from
    0.15 rad; with zero wheel torque the same start falls to a face."""
    env = CubeBot(_cubebot_cfg(4), device="cpu")
    pd = CornerBalancePD(env)
    tilt = torch.tensor([[0.15, 0.0, 0.0], [0.0, 0.15, 0.0], [-0.1, 0.1, 0.0], [0.0, -0.15, 0.0]])
    env.place_on_corner(tilt)
    held = _corner_heights(env, pd.actions, 300)
    assert float(held[-100:].min()) > 0.54  # corner 0 at 0.3 * sqrt(3) + 0.03 = 0.55 m, all worlds
    env.place_on_corner(tilt)
    fallen = _corner_heights(env, lambda: pd.actions(torch.zeros_like(env.dof_vel)), 300)
    assert float(fallen[-1].max()) < 0.5


def test_corner_starts_take_the_configured_share_of_resets():
    """init_state.corner_start_fraction: that share of the reset worlds starts on the corner pose, resting
    on the opposite corner; the others keep the uniformly random orientation."""
    torch.manual_seed(0)
    cfg = _cubebot_cfg(64)
    cfg.init_state.corner_start_fraction = 0.5
    cfg.init_state.corner_start_tilt = 0.0
    env = CubeBot(cfg, device="cpu")  # built worlds are reset worlds
    up = env.corner_offsets[0] / env.corner_offsets[0].norm()
    on_corner = quat_rotate(env.root_quat, up.expand(64, 3))[:, 2] > 0.9999
    assert 16 < int(on_corner.sum()) < 48
    rest_height = HALF * 3**0.5 + BUMPER + cfg.init_state.drop_height  # centre above the bottom corner
    torch.testing.assert_close(env.root_pos[on_corner, 2], torch.full((int(on_corner.sum()),), rest_height))
    cfg = copy.deepcopy(cfg)  # a built env's config is sealed; its copy is an ordinary one
    cfg.init_state.corner_start_fraction = 0.0
    torch.manual_seed(0)
    plain = CubeBot(cfg, device="cpu")
    assert not (quat_rotate(plain.root_quat, up.expand(64, 3))[:, 2] > 0.9999).any()


def test_corner_pose_tilts_the_corner_by_the_tilt_angle():
    """_corner_quat(tilt): corner 0 straight up for no tilt; a horizontal axis-angle tilt leans it from the
    vertical by exactly |tilt| (the matmul form agrees with the Hamilton product it replaces)."""
    from legged_lab.utils.math import quat_mul, quat_mul_matrix

    env = CubeBot(_cubebot_cfg(2), device="cpu")
    torch.manual_seed(1)
    a, b = torch.nn.functional.normalize(torch.randn(2, 5, 4), dim=-1)
    for i in range(5):
        torch.testing.assert_close(a[i] @ quat_mul_matrix(b[i]), quat_mul(a[i], b[i]))
    tilt = torch.tensor([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, -0.2, 0.0], [0.1, 0.25, 0.0]])
    up = (env.corner_offsets[0] / env.corner_offsets[0].norm()).expand(len(tilt), 3)
    corner_dir = quat_rotate(env._corner_quat(tilt), up)
    torch.testing.assert_close(torch.acos(corner_dir[:, 2].clamp(max=1.0)), tilt.norm(dim=1), atol=2e-3, rtol=0)


def test_corner_start_share_outside_0_1_is_a_config_error():
    cfg = _cubebot_cfg(2)
    cfg.init_state.corner_start_fraction = 1.5
    with pytest.raises(ConfigError, match=r"corner_start_fraction=1.5 .* in \[0, 1\]"):
        CubeBot(cfg, device="cpu")
