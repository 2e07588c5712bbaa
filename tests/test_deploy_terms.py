"""Observation terms written outside legged_lab (here, as a user writes them in their own file) train, export and
run in plain MuJoCo with no patching: the bundle names each term by reference and the plain-MuJoCo runner imports
its plain-MuJoCo definition. The terms read what such terms need: episode time, the previous action, the command
and body states. A term without a plain-MuJoCo definition stops the export with one line naming it."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
import types

import numpy as np
import pytest
import torch
from conftest import make_deterministic

from legged_lab.configs.anymal_c import AnymalCFlatCfg, AnymalCFlatCfgPPO
from legged_lab.deploy.bundle import CONTRACT_FILE, POLICY_FILE, SCENE_FILE, ExportError, build_contract, load_bundle
from legged_lab.deploy.mujoco_robot import MujocoRobot
from legged_lab.deploy.scene import write_scene
from legged_lab.deploy.state import quat_rotate, quat_rotate_inverse
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.runs.runner import make_runner
from legged_lab.terms.declare import observation, reference, resolve, source_file
from legged_lab.utils.math import quat_rotate_inverse as torch_quat_rotate_inverse

PERIOD = 0.8  # s of the gait phase


@observation(scale="gait_phase", description="sin and cos of the gait phase: episode time / 0.8 s")
def gait_phase(env):
    phase = (2 * math.pi / PERIOD) * env.dt * env.episode_length_buf.unsqueeze(1).float()
    return torch.cat((torch.sin(phase), torch.cos(phase)), dim=1)


@gait_phase.plain_mujoco
def _(state):
    phase = 2 * math.pi / PERIOD * state.episode_time
    return np.array([np.sin(phase), np.cos(phase)])


@observation(description="foot positions relative to the base, base frame (m), LF, RF, LH, RH")
def feet_in_base(env):
    offsets = env.body_pos[:, env.feet_indices] - env.root_pos.unsqueeze(1)
    quat = env.root_quat.unsqueeze(1).expand(-1, env.num_feet, 4)
    return torch_quat_rotate_inverse(quat.reshape(-1, 4), offsets.reshape(-1, 3)).reshape(env.num_envs, -1)


@feet_in_base.plain_mujoco
def _(state):
    feet = state.bodies("FOOT")
    return np.concatenate([quat_rotate_inverse(state.root_quat, state.body_pos_w[i] - state.root_pos) for i in feet])


@observation(description="the first joint's previous action and the commanded xy speed (m/s)")
def action_and_speed(env):
    return torch.cat((env.actions[:, :1], torch.norm(env.commands[:, :2], dim=1, keepdim=True)), dim=1)


@action_and_speed.plain_mujoco
def _(state):
    return np.array([state.last_actions[0], np.linalg.norm(state.command[:2])])


@observation(description="a term this test leaves without a plain-MuJoCo definition")
def undeployable(env):
    return env.root_pos[:, :1]


USER_TERMS = ["gait_phase", "feet_in_base", "action_and_speed"]


class DeployableAnymal(LeggedRobot):
    terms = LeggedRobot.terms + (gait_phase, feet_in_base, action_and_speed, undeployable)


def user_cfg(extra: list[str]) -> AnymalCFlatCfg:
    cfg = AnymalCFlatCfg()
    cfg.env.num_envs = 2
    make_deterministic(cfg)
    cfg.observations.policy = cfg.observations.policy + extra
    cfg.observations.critic = cfg.observations.critic + extra
    cfg.normalization.obs_scales.gait_phase = 0.5
    return cfg


@pytest.fixture(scope="module")
def env() -> DeployableAnymal:
    torch.manual_seed(0)
    return DeployableAnymal(user_cfg(USER_TERMS), device="cpu")


def test_user_terms_step_export_and_match_in_plain_mujoco(env, tmp_path):
    generator = torch.Generator().manual_seed(1)
    for _ in range(7):
        env.step(torch.rand(2, 12, generator=generator) * 2 - 1)
    assert env.episode_length_buf[0] == 7
    train_cfg = AnymalCFlatCfgPPO()
    train_cfg.runner.num_steps_per_env = 4
    runner, _, _ = make_runner(env, "anymal_flat", train_cfg=train_cfg, write_logs=False)
    runner.learn(1)
    assert runner.alg.actor.mlp[0].in_features == 48 + 2 + 12 + 2

    write_scene(env, tmp_path / SCENE_FILE)
    contract = build_contract(env, "anymal_flat")
    terms = {t["name"]: t for t in contract["observations"]["terms"]}
    assert terms["gait_phase"]["term"] == f"{__name__}:gait_phase" and terms["gait_phase"]["scale"] == 0.5
    assert terms["base_lin_vel"]["term"] == "legged_lab.terms.observations:base_lin_vel"
    assert terms["feet_in_base"]["description"].startswith("foot positions relative to the base")
    (tmp_path / CONTRACT_FILE).write_text(json.dumps(contract))
    (tmp_path / POLICY_FILE).write_bytes(b"")  # not run here
    robot = MujocoRobot(load_bundle(tmp_path))

    env.sim.forward()  # body positions of the current joint state, as plain MuJoCo computes them
    env.compute_observations()
    robot.reset(env.sim.qpos[0].numpy().astype(np.float64), env.sim.qvel[0].numpy().astype(np.float64))
    robot.control_steps = int(env.episode_length_buf[0])
    robot.last_actions = env.actions[0].numpy().astype(np.float64)
    observed = robot.observation(env.commands[0, :3].numpy())
    expected = env.obs_dict["policy"][0].numpy()
    for name in USER_TERMS:
        start, end = terms[name]["slice"]
        assert np.ptp(expected[start:end]) > 1e-3 or name == "action_and_speed", name  # not all zeros
        np.testing.assert_allclose(observed[start:end], expected[start:end], atol=1e-5, err_msg=name)
    np.testing.assert_allclose(observed, expected, atol=1e-5)

    state = robot.state(env.commands[0, :3].numpy())  # the body velocities agree with the root's
    root = state.bodies(contract["scene"]["root_body"])[0]
    np.testing.assert_allclose(state.body_lin_vel_w[root], state.lin_vel_w, atol=1e-9)
    np.testing.assert_allclose(state.body_ang_vel_w[root], quat_rotate(state.root_quat, state.ang_vel_b), atol=1e-9)
    np.testing.assert_allclose(state.body_quat_w[root], state.root_quat, atol=1e-9)


class UndecoratedAnymal(DeployableAnymal):
    def _obs_base_z(self):  # legged_gym's style: a term, without a plain-MuJoCo definition
        return self.root_pos[:, 2:3]


@pytest.mark.parametrize(("env_class", "term", "fix"), [
    (DeployableAnymal, "undeployable", "@undeployable.plain_mujoco"),
    (UndecoratedAnymal, "base_z", "@_obs_base_z.plain_mujoco"),
])
def test_a_term_without_a_plain_mujoco_definition_stops_the_export_in_one_line(env_class, term, fix):
    env = env_class(user_cfg([term]), device="cpu")
    with pytest.raises(ExportError) as error:
        build_contract(env, "anymal_flat")
    message = str(error.value)
    assert "\n" not in message and f"observation term '{term}'" in message and fix in message, message


USER_FILE = '''
import numpy as np
from legged_lab.terms.declare import observation, reference, resolve, source_file

@observation(description="base height (m)")
def base_z(env):
    return env.root_pos[:, 2:3]

@base_z.plain_mujoco
def _(state):
    return state.root_pos[2:3]
'''


def test_a_term_of_a_config_file_is_found_again_by_its_file(tmp_path, monkeypatch):
    """A --config_file module has a made-up name that another process cannot import: the recorded file loads it."""
    path = tmp_path / "my_terms.py"
    path.write_text(USER_FILE)
    spec = importlib.util.spec_from_file_location("legged_lab_user_my_terms", path)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)
    spec.loader.exec_module(module)
    ref, file = reference(module.base_z), source_file(module.base_z)
    assert (ref, file) == ("legged_lab_user_my_terms:base_z", str(path))
    monkeypatch.delitem(sys.modules, spec.name)  # as in a fresh process
    term = resolve(ref, file)
    assert term is not module.base_z and term.name == "base_z"
    state = types.SimpleNamespace(root_pos=np.array([0.0, 0.0, 0.6]))
    assert term.plain(state).tolist() == [0.6]
    monkeypatch.delitem(sys.modules, spec.name)
    with pytest.raises(LookupError, match="cannot be imported and .*gone.py does not exist"):
        resolve(ref, str(tmp_path / "gone.py"))
