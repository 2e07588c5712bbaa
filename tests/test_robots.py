"""ANYmal B, Unitree A1 and Cassie: their descriptions against the reference numbers, each standing on its
feet at its default pose (by legged_lab.robots.stand_check's criteria), every task of theirs stepping and
training, Cassie's no_fly term and its fall.

Reference values (resources/robots/<robot>/README.md): the total mass of legged_gym's description and a foot
frame's position in the base frame at zero joint angles.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest
import torch
from conftest import make_deterministic

from legged_lab import task_registry
from legged_lab.envs.cassie.cassie import Cassie
from legged_lab.robots.model import build_robot
from legged_lab.robots.stand_check import WEIGHT_TOLERANCE, format_report, stand_check
from legged_lab.runs.runner import make_runner
from legged_lab.scene import build_scene

# task -> (total mass in kg, a foot body, its position at zero joint angles in the root frame in m)
ROBOTS = {
    "a1_flat": (12.454, "FL_foot", (0.183, 0.13205, -0.4)),
    "anymal_b_flat": (30.621396462, "RH_FOOT", (-0.4405, -0.246, -0.57125)),
    "cassie_flat": (30.468, "left_toe", (-0.069, 0.1305, -1.0528)),
}
TASKS = ("a1", "a1_flat", "anymal_b", "anymal_b_flat", "cassie", "cassie_flat")
STAND_S = 2.0  # s at the default pose


def _env(task: str, num_envs: int, **init_state):
    env_cfg, _ = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = num_envs
    make_deterministic(env_cfg)
    for key, value in init_state.items():
        setattr(env_cfg.init_state, key, value)
    torch.manual_seed(0)
    return task_registry.get_task(task).env_class(cfg=env_cfg, device="cpu")


@pytest.fixture(scope="module")
def envs():
    built = {}

    def get(task):
        if task not in built:
            built[task] = _env(task, 2)
        return built[task]

    return get


@pytest.mark.parametrize("task", ROBOTS)
def test_description_matches_the_reference_numbers(task, envs):
    mass, foot, position = ROBOTS[task]
    model = envs(task).mj_model
    assert float(model.body_mass.sum()) == pytest.approx(mass, rel=1e-9)
    data = mujoco.MjData(model)  # qpos0: root at the origin, unrotated; every joint at 0
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.xpos[model.body(foot).id] - data.xpos[1], position, atol=1e-9)
    assert model.nu == 12


def _assert_stands(env, seconds: float, window_s: float) -> None:
    """Zero actions (the default pose) for ``seconds``: every world stands by the stand check's criteria (the
    feet carry the weight within 3 % over the last ``window_s``, nothing else touches the ground, the base stays
    up and upright)."""
    results = stand_check(env, seconds, window_s)
    for result in results:
        assert result.stands, format_report(result, env.cfg.asset.name)
        assert result.touching == {} and result.fell is None
        assert result.weight_share == pytest.approx(1.0, abs=WEIGHT_TOLERANCE)
    assert env.episode_length_buf.tolist() == [round(seconds / env.dt)] * env.num_envs  # nobody fell or reset


@pytest.mark.parametrize("task", ["a1_flat", "anymal_b_flat"])
def test_quadruped_stands_on_its_feet_at_the_default_pose_with_its_pd_gains(task, envs):
    env = envs(task)
    _assert_stands(env, STAND_S, 0.5)  # the last half second, the drop from the start height long settled


def test_cassie_carries_its_weight_on_its_feet_at_the_default_pose():
    # legged_gym's Cassie gains are a policy's: its ankles, 0.25 m behind 12.5 cm feet, sag at 200 N m/rad and
    # it tips over within a second (a biped on PD alone does not balance). With every gain 10 x (1 ms physics
    # keeps that PD stable) it stands long enough to weigh it: 0.3-0.7 s after a 2 mm drop.
    stiff = _env("cassie_flat", 2, pos=[0.0, 0.0, 0.857])
    cfg = copy.deepcopy(stiff.cfg)  # a built env's config is sealed; its copy is an ordinary one
    cfg.sim.dt, cfg.control.decimation = 0.001, 20
    cfg.control.stiffness = {k: 10.0 * v for k, v in cfg.control.stiffness.items()}
    cfg.control.damping = {k: math.sqrt(10.0) * v for k, v in cfg.control.damping.items()}
    torch.manual_seed(0)
    env = Cassie(cfg, device="cpu")
    _assert_stands(env, 0.7, 0.4)


@pytest.mark.parametrize("task", TASKS)
def test_task_steps_and_trains_one_iteration(task):
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 4
    train_cfg.runner.num_steps_per_env = 8
    env, _ = task_registry.make_env(task, env_cfg=env_cfg, seed=0)
    torch.manual_seed(0)
    for _ in range(10):
        obs, rewards, _, _ = env.step(2 * torch.rand(4, env.num_actions) - 1)
        assert torch.isfinite(obs["policy"]).all() and torch.isfinite(obs["critic"]).all()
        assert torch.isfinite(rewards).all()
    scan = 187 if task in ("a1", "anymal_b") else 121 if task == "cassie" else 0
    assert obs["policy"].shape == (4, 48 + scan)
    runner, _, _ = make_runner(env, task, train_cfg=train_cfg, write_logs=False)
    before = [p.detach().clone() for p in runner.alg.actor.parameters()]
    runner.learn(1)
    after = list(runner.alg.actor.parameters())
    assert all(torch.isfinite(p).all() for p in after)
    assert any(not torch.equal(a, b) for a, b in zip(after, before, strict=True))


def test_cassie_no_fly_pays_only_single_support(envs):
    env = envs("cassie_flat")
    assert isinstance(env, Cassie)
    left, right = env.feet_indices.tolist()
    env.contact_forces.zero_()
    env.contact_forces[0, left, 2] = 50.0  # world 0: left foot only
    env.contact_forces[1, left, 2] = 50.0  # world 1: both feet
    env.contact_forces[1, right, 2] = 50.0
    assert env.reward_term("no_fly").tolist() == [1.0, 0.0]
    env.contact_forces[1, left, 2] = 0.05  # a touch below legged_gym's 0.1 N is no contact: right foot only
    env.contact_forces[0, left, 2] = 0.0  # no foot on the ground
    assert env.reward_term("no_fly").tolist() == [0.0, 1.0]


def test_cassie_falling_on_its_pelvis_ends_the_episode_with_the_termination_penalty():
    # Lying on its side (90 degrees about x), 0.3 m up: the pelvis sphere (r 0.25) lands within a few steps.
    side = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]
    env = _env("cassie_flat", 2, pos=[0.0, 0.0, 0.3], rot=side)
    zeros = torch.zeros(env.num_envs, env.num_actions)
    ended = []
    for _ in range(25):
        env.step(zeros)
        ended.append(bool(env.reset_buf.all()))
        if ended[-1]:
            break
    assert ended == [False] * (len(ended) - 1) + [True] and len(ended) > 1  # it fell, not spawned in the ground
    assert not bool(env.time_out_buf.any())
    termination = env.step_rewards["termination"]
    torch.testing.assert_close(termination, torch.full((2,), -200.0 * env.dt))


def test_a_heightfield_leaves_the_model_the_robots_extent():
    """MuJoCo scales the camera's near plane (and the viewer's arrows) by the model's extent, and its viewer looks
    at the model's centre. A1's extent and centre on its rough terrain are the ones it has on a plane, its robot's,
    so the tracking camera 2 m away sees it; the far plane still reaches across the terrain."""
    models = {}
    for task in ("a1_flat", "a1"):
        env_cfg, _ = task_registry.get_cfgs(task)
        models[task] = build_scene(build_robot(env_cfg.asset), env_cfg.sim, env_cfg.terrain, env_cfg.viewer).model
    flat, rough = models["a1_flat"], models["a1"]
    assert 0.5 < flat.stat.extent < 0.7  # the robot's bounding box (0.57 m long, 0.6 m tall legs included)
    assert rough.stat.extent == pytest.approx(flat.stat.extent)
    np.testing.assert_allclose(rough.stat.center, flat.stat.center, atol=1e-9)  # where MuJoCo's viewer looks
    assert rough.vis.map.znear * rough.stat.extent < 0.02  # m
    terrain = 2.0 * np.linalg.norm(rough.hfield_size[0, :2])
    assert rough.vis.map.zfar * rough.stat.extent >= terrain


def test_the_offscreen_frame_holds_the_configured_video_size():
    """mujoco.Renderer refuses a video larger than the model's offscreen frame; play.py's and dof_test's videos
    take viewer.width x viewer.height, so the frame grows with them (and keeps 1280 x 720 for smaller ones)."""
    env_cfg, _ = task_registry.get_cfgs("anymal_flat")
    default = build_scene(build_robot(env_cfg.asset), env_cfg.sim, env_cfg.terrain, env_cfg.viewer).model
    assert (default.vis.global_.offwidth, default.vis.global_.offheight) == (1280, 720)
    env_cfg.viewer.width, env_cfg.viewer.height = 1920, 1080
    large = build_scene(build_robot(env_cfg.asset), env_cfg.sim, env_cfg.terrain, env_cfg.viewer).model
    assert (large.vis.global_.offwidth, large.vis.global_.offheight) == (1920, 1080)
