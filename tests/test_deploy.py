"""The deployable bundle and sim-to-sim: ONNX export, the contract, the scene's keyframe and actuators, the plain
MuJoCo control loop against MuJoCo Warp, and sim2sim.py end to end on a freshly trained checkpoint."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import onnx
import pytest
import torch
from tensordict import TensorDict

from legged_lab import task_registry
from legged_lab.actuators import control_law
from legged_lab.deploy import sim2sim
from legged_lab.deploy.bundle import (
    CONTRACT_FILE,
    POLICY_FILE,
    SCENE_FILE,
    build_contract,
    export_bundle,
    load_bundle,
)
from legged_lab.deploy.layout import observation_layout
from legged_lab.deploy.mujoco_robot import MujocoRobot, OnnxPolicy, Perturbation
from legged_lab.deploy.scene import write_scene
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
OPTIONS = TaskOptions(device="cpu", seed=1)
# MuJoCo Warp and MuJoCo run the same Newton solver; with the tasks' 4 iterations neither converges in a contact
# step and the two part within a few steps. Converged (50/50), they agree to float32 precision.
CONVERGED = {"sim.iterations": 50, "sim.ls_iterations": 50}


def build(task: str, num_envs: int = 1, overrides: dict | None = None, **cfg_changes):
    """(env, actor) of ``task`` as sim2sim runs it (one world, deterministic start), untrained."""
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    sim2sim.prepare_env_cfg(env_cfg, 100.0)
    env_cfg.env.num_envs = num_envs
    for key, value in {**(overrides or {}), **cfg_changes}.items():
        section, name = key.split(".")
        setattr(getattr(env_cfg, section), name, value)
    env, _ = task_registry.make_env(task, OPTIONS, env_cfg=env_cfg, seed=1)
    runner, _, _ = make_runner(env, task, OPTIONS, train_cfg=train_cfg, write_logs=False)
    return env, runner.get_inference_policy("cpu")


@pytest.fixture(scope="module")
def cubebot_bundle(tmp_path_factory):
    """CubeBot's bundle, its actor with a non-trivial observation normalizer (cubebot normalizes)."""
    env, policy = build("cubebot")
    normalizer = policy.obs_normalizer
    generator = torch.Generator().manual_seed(0)
    normalizer._mean.copy_(torch.randn(normalizer._mean.shape, generator=generator))
    normalizer._std.copy_(torch.rand(normalizer._std.shape, generator=generator) * 2.0 + 0.1)
    folder = export_bundle(env, policy, tmp_path_factory.mktemp("cubebot_bundle"), "cubebot")
    return env, policy, load_bundle(folder)


@pytest.mark.parametrize("batch", [1, 7])
def test_onnx_policy_matches_the_actor_with_its_normalizer(cubebot_bundle, batch):
    env, policy, bundle = cubebot_bundle
    obs = torch.randn(batch, env.num_obs, generator=torch.Generator().manual_seed(batch)) * 2.0
    with torch.inference_mode():
        expected = policy(TensorDict({"policy": obs}, batch_size=[batch])).numpy()
    actions = OnnxPolicy(bundle)(obs.numpy())
    assert actions.shape == (batch, env.num_actions)
    np.testing.assert_allclose(actions, expected, atol=1e-5, rtol=0)
    assert np.abs(expected).max() > 1e-2  # (a policy that outputs zeros would agree trivially)


def test_onnx_file_is_self_contained_with_a_dynamic_batch_and_the_contract(cubebot_bundle):
    env, _, bundle = cubebot_bundle
    assert sorted(p.name for p in bundle.folder.iterdir()) == sorted([POLICY_FILE, CONTRACT_FILE, SCENE_FILE])
    model = onnx.load(str(bundle.policy_path))  # weights inside: no policy.onnx.data beside it
    (obs,) = model.graph.input
    dims = obs.type.tensor_type.shape.dim
    assert dims[0].dim_param and not dims[0].dim_value and dims[1].dim_value == env.num_obs
    meta = {p.key: p.value for p in model.metadata_props}
    assert json.loads(meta["joints"])["names"] == env.dof_names
    assert json.loads(meta["observations"]) == bundle.contract["observations"]


@pytest.mark.parametrize("task", ["anymal_flat", "cubebot"])
def test_contract_lists_every_observation_term_and_joint(task, tmp_path):
    env, policy = build(task)
    contract = load_bundle(export_bundle(env, policy, tmp_path, task)).contract
    terms = contract["observations"]["terms"]
    assert [t["name"] for t in terms] == list(env.cfg.observations.policy)
    assert [t["size"] for t in terms] == [t.size for t in observation_layout(env)]
    starts = [t["slice"][0] for t in terms] + [contract["observations"]["dim"]]
    assert starts[0] == 0 and all(t["slice"][1] == start for t, start in zip(terms, starts[1:], strict=True))
    assert contract["observations"]["dim"] == terms[-1]["slice"][1] == env.num_obs == contract["policy"]["obs_dim"]
    assert all(t["scale"] is not None and t["description"] for t in terms)
    joints = contract["joints"]
    assert joints["names"] == env.dof_names and contract["policy"]["action_dim"] == env.num_actions
    for key in ("default_pos", "stiffness", "damping", "torque_limit", "velocity_limit"):
        assert len(joints[key]) == len(env.dof_names), key
    control = contract["control"]
    assert control["dt"] == pytest.approx(control["physics_dt"] * control["decimation"])
    assert control["type"] == env.cfg.control.control_type
    assert control["action_scale"] == env.cfg.control.action_scale
    # the law's text and its names from the declaration (tests/test_control_law.py runs that text)
    assert control["law"] == control_law.describe(control["type"])
    assert control["symbols"] == control_law.symbols(control["type"]) and "kp" in control["symbols"]
    if task == "anymal_flat":  # hand-checked against configs/anymal_c.py
        assert joints["stiffness"] == [80.0] * 12 and joints["damping"] == [2.0] * 12
        assert joints["default_pos"][:3] == pytest.approx([0.0, 0.4, -0.8])  # LF_HAA, LF_HFE, LF_KFE
        assert [t["scale"] for t in terms] == [2.0, 0.25, 1.0, [2.0, 2.0, 0.25], 1.0, 0.05, 1.0]
        assert contract["commands"]["ranges"]["ang_vel_yaw"] == [-1.5, 1.5]
        assert contract["termination"]["contact_bodies"] == ["base"]
    else:
        assert contract["commands"]["names"] == [] and terms[-1]["scale"] == pytest.approx(1 / 200.0)


def _fixed_actions(step: int, n: int) -> np.ndarray:
    return 0.3 * np.sin(0.2 * step + np.arange(n))


@pytest.mark.parametrize("task", ["anymal_flat", "cubebot"])
def test_warp_and_plain_mujoco_follow_the_same_trajectory(task, tmp_path):
    """The same 50 control steps of fixed actions (1 s ANYmal on its feet, 0.8 s CubeBot on the floor), from the
    same state, with the solver converged: qpos and the observations agree within 2e-4 (float32 MuJoCo Warp
    against float64 MuJoCo). ANYmal checks the position PD law, CubeBot the velocity law."""
    env, policy = build(task, overrides=CONVERGED)
    robot = MujocoRobot(load_bundle(export_bundle(env, policy, tmp_path, task)))
    env.reset()
    robot.reset(env.sim.qpos[0].numpy().astype(np.float64), env.sim.qvel[0].numpy().astype(np.float64))
    for step in range(50):
        command = env.commands[0, :3].numpy() if env.commands.shape[1] else np.zeros(3)
        np.testing.assert_allclose(robot.observation(command), env.obs_dict["policy"][0].numpy(), atol=2e-4,
                                   err_msg=f"observation of step {step}")
        actions = _fixed_actions(step, env.num_actions)
        env.step(torch.tensor(actions, dtype=torch.float32)[None])
        robot.step(actions)
        np.testing.assert_allclose(robot.data.qpos, env.sim.qpos[0].numpy(), atol=2e-4, err_msg=f"qpos of step {step}")
    assert not env.reset_buf.any()  # no fall: one trajectory throughout
    moved = np.abs(robot.data.qpos[robot.qpos_adr] - robot.default_pos).max()
    assert moved > 0.05  # the joints did follow the actions


def test_sim2sim_reports_the_judged_corner_height_in_both_simulators(tmp_path):
    """CubeBot is judged by its corner's height: sim2sim records corner_0's height in MuJoCo Warp (the env's own
    corner_height) and in plain MuJoCo (the bundle's body of that name), and reports its second-half mean."""
    env, policy = build("cubebot", overrides=CONVERGED)
    bundle = load_bundle(export_bundle(env, policy, tmp_path, "cubebot"))
    lines = []
    result, traces = sim2sim.compare(env, policy, bundle, "cubebot", tmp_path / "model_0.pt", 0.2, 0.6,
                                     progress=lines.append)
    warp, plain = (traces[name].arrays()["body_heights"][:, 0] for name in sim2sim.SIMULATORS)
    steps = 2 * len(warp)  # both simulators' steps, with the time left
    label = "running the script in MuJoCo Warp and then MuJoCo"
    assert lines[0].startswith(f"{label}: {steps // 10}/{steps} steps, ") and lines[0].endswith("s left")
    assert lines[-1].startswith(f"{label}: {steps}/{steps} steps, ") and lines[-1].endswith("done")
    assert warp[-1] == pytest.approx(float(env.corner_height[0]))
    assert warp[-1] != pytest.approx(float(env.root_pos[0, 2]), abs=1e-2)  # a corner, not the cube's centre
    np.testing.assert_allclose(plain, warp, atol=1e-3)
    key = "corner height, 2nd half (m)"
    assert result["MuJoCo Warp"]["metrics"][key] == pytest.approx(warp[len(warp) // 2:].mean())
    assert result["judged_bodies"] == {"corner height": "corner_0"}


def test_plain_mujoco_height_scan_matches_the_env_on_a_heightfield(tmp_path):
    """anymal_rough's 187-point height scan from the MJCF's hfield (the grid rule) equals the env's, also off the
    flat spawn platform, on rough ground."""
    small = {"terrain.num_rows": 4, "terrain.num_cols": 4, "terrain.border_size": 2.0, "terrain.curriculum": False}
    env, _ = build("anymal_rough", **small)
    write_scene(env, tmp_path / SCENE_FILE)
    (tmp_path / CONTRACT_FILE).write_text(json.dumps(build_contract(env, "anymal_rough")))
    (tmp_path / POLICY_FILE).write_bytes(b"")  # not run here
    robot = MujocoRobot(load_bundle(tmp_path))
    scan = slice(env.num_obs - 187, env.num_obs)
    spread = []
    for step, shift in enumerate((0.0, 1.7, 2.6, -2.3)):  # onto the tile's rough ground around the platform
        env.step(torch.tensor(_fixed_actions(step, 12), dtype=torch.float32)[None])
        env.root_pos[0, 0] += shift
        env.compute_observations()
        robot.reset(env.sim.qpos[0].numpy().astype(np.float64), env.sim.qvel[0].numpy().astype(np.float64))
        observed = robot.observation(env.commands[0, :3].numpy())[scan]
        np.testing.assert_allclose(observed, env.obs_dict["policy"][0, scan].numpy(), atol=1e-5)
        spread.append(np.ptp(observed))
    assert max(spread) > 0.05, spread  # the scans saw uneven ground


@pytest.mark.parametrize("task", ["anymal_flat", "cubebot"])
def test_exported_scene_stands_in_plain_mujoco_with_pd_actuators(task, tmp_path):
    """export_mjcf.py --position_actuators: from the keyframe (resting on the floor, not in it) the model holds
    its pose for 2 s in plain MuJoCo; with the torque motors and no controller ANYmal folds."""
    path = tmp_path / "scene.xml"
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "export_mjcf.py"), f"--task={task}", "-o", str(path),
                          "--position_actuators"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "keyframe 'home'" in out.stdout
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert data.ncon > 0 and min(data.contact[i].dist for i in range(data.ncon)) > -1e-3  # touching, not inside
    start = data.qpos[2]
    for _ in range(int(round(2.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
    assert data.qpos[2] > 0.85 * start, (start, data.qpos[2])
    up = data.xmat[1].reshape(3, 3)[:, 2]
    assert up[2] > 0.95  # upright (the cube on its face)
    if task == "anymal_flat":
        limp = mujoco.MjModel.from_xml_path(str(path))
        limp.actuator_gainprm[:] = 0.0
        limp.actuator_biasprm[:] = 0.0
        d = mujoco.MjData(limp)
        mujoco.mj_resetDataKeyframe(limp, d, 0)
        for _ in range(int(round(2.0 / limp.opt.timestep))):
            mujoco.mj_step(limp, d)
        assert d.qpos[2] < 0.5 * start


def test_perturbations_change_the_plain_mujoco_world(tmp_path):
    env, policy = build("anymal_flat")
    bundle = load_bundle(export_bundle(env, policy, tmp_path, "anymal_flat"))
    nominal = MujocoRobot(bundle)
    p = Perturbation(friction=0.5, added_mass=3.0, latency=0.01, push_interval=0.04, push_velocity=1.0)
    robot = MujocoRobot(bundle, p)
    assert robot.model.geom_friction[0, 0] == pytest.approx(0.5 * nominal.model.geom_friction[0, 0])
    assert robot.model.body_mass[1] == pytest.approx(nominal.model.body_mass[1] + 3.0)
    assert robot.latency_steps == 2  # 10 ms at 5 ms physics steps
    actions = np.full(12, 0.5)
    robot.step(actions)  # the new targets act from the third physics step: the first two keep the default pose
    assert robot.target == pytest.approx(robot.default_pos + 0.5 * 0.5)
    robot.step(actions)  # two control steps: a push at 0.04 s sets the base's xy velocity
    assert np.abs(robot.data.qvel[:2]).max() > 0.0 and "latency" in p.describe()
    base = nominal.model.body_mass[1]
    with pytest.raises(UserError, match=r"--added_mass -\S+ kg leaves the base no mass"):  # not NaN metrics
        MujocoRobot(bundle, Perturbation(added_mass=-base))


def test_sim2sim_script_runs_both_simulators_from_a_trained_checkpoint(tmp_path):
    """train (1 iteration) -> sim2sim.py (export, plain MuJoCo from the bundle, MuJoCo Warp) -> table, JSON, plot.
    With the solver converged the two simulators' metrics agree (the closed loop of policy and physics)."""
    logs = tmp_path / "logs"
    common = ["--task=anymal_flat", "--device=cpu", f"--log_root={logs}"]
    subprocess.run([sys.executable, str(ROOT / "scripts" / "train.py"), *common, "--num_envs=2", "--max_iterations=1",
                    "--headless", "--set", "runner.num_steps_per_env=4"], check=True, capture_output=True, cwd=ROOT,
                   timeout=600)
    run = next((logs / "flat_anymal_c").iterdir())
    mistake = subprocess.run([sys.executable, str(ROOT / "scripts" / "sim2sim.py"), *common, "--added_mass=-1000"],
                             capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert mistake.returncode == 2 and "leaves the base no mass" in mistake.stderr, mistake.stderr[-3000:]
    assert not (run / "exported").exists()  # a mistake writes nothing
    converged = [arg for key, value in CONVERGED.items() for arg in ("--set", f"{key}={value}")]
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "sim2sim.py"), *common, "--segment_s=0.2",
                          *converged], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (run / "exported" / POLICY_FILE).is_file() and not (run / "exported" / "policy.onnx.data").exists()
    lines = out.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("quantity"))
    assert lines[header].split()[1:] == ["MuJoCo", "Warp", "MuJoCo"]
    assert lines[header + 1].startswith("lin_vel_error (m/s)") and any(line.startswith("falls") for line in lines)
    assert any(line.startswith("running the script in MuJoCo Warp and then MuJoCo: ") for line in lines[:header])
    result = json.loads((run / "sim2sim" / "sim2sim_0.json").read_text())
    assert (run / "sim2sim" / "sim2sim_0.png").stat().st_size > 10_000
    assert [s["label"] for s in result["segments"]] == [label for label, _ in sim2sim.SCRIPT]
    assert result["segments"][2]["command"] == [1.0, 0.0, 0.0]  # fast forward: the range's maximum
    warp, plain = result["MuJoCo Warp"]["metrics"], result["MuJoCo"]["metrics"]
    assert warp.keys() == plain.keys() and warp["falls"] == plain["falls"]
    for key in ("lin_vel_error (m/s)", "yaw_rate_error (rad/s)", "mean |torque| (N m)", "mean base height (m)"):
        assert plain[key] == pytest.approx(warp[key], rel=2e-3, abs=1e-3), key
