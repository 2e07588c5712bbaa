"""Actuators on the torch side: the torch PD law, the motor model, the learned networks and their masked resets,
the actuator-log format and the network fit.

Unit tests drive an actuator through a stand-in simulator (torch tensors ``qpos``, ``qvel``, ``ctrl`` with a
floating base in front of the joints, as in the env).
"""

from __future__ import annotations

import math
import types

import numpy as np
import pytest
import torch

from legged_lab.actuators import JointDrive, make_actuator
from legged_lab.actuators.fitting import ActuatorLSTM, ActuatorMLP, fit_lstm, fit_mlp, save_network
from legged_lab.actuators.learned import METADATA_FILE
from legged_lab.actuators.log import ActuatorLog, ActuatorLogError
from legged_lab.actuators.motor_model import COULOMB_SPEED
from legged_lab.actuators.recording import ActuatorRecorder
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg
from legged_lab.utils.config import ConfigError

CPU = torch.device("cpu")
DT = 0.005


def drive(num_joints: int = 3, control_type: str = "P", kp: float = 80.0, kd: float = 2.0, limit: float = 80.0):
    return JointDrive(
        names=[f"j{i}" for i in range(num_joints)], control_type=control_type,
        kp=torch.full((num_joints,), kp), kd=torch.full((num_joints,), kd),
        torque_limit=torch.full((num_joints,), limit),
        physics_dt=DT, qpos_adr=torch.arange(7, 7 + num_joints), dof_adr=torch.arange(6, 6 + num_joints))


def stand_in(num_worlds: int, num_joints: int = 3):
    """The simulator's torch views an actuator reads and writes (a free joint's 7 qpos / 6 qvel first)."""
    return types.SimpleNamespace(qpos=torch.zeros(num_worlds, 7 + num_joints),
                                 qvel=torch.zeros(num_worlds, 6 + num_joints), ctrl=torch.zeros(num_worlds, num_joints))


def set_state(sim, q, qd):
    sim.qpos[:, 7:] = torch.as_tensor(q, dtype=torch.float32)
    sim.qvel[:, 6:] = torch.as_tensor(qd, dtype=torch.float32)


def control_cfg(**fields):
    cfg = LeggedRobotCfg().control
    for key, value in fields.items():
        setattr(cfg, key, value)
    return cfg


# --- torch PD --------------------------------------------------------------------------------------------------------
def test_torch_pd_position_law_clipped_to_the_limits():
    act = make_actuator("pd_torch", drive(), 2, CPU, control_cfg())
    sim = stand_in(2)
    set_state(sim, [[0.1, 0.0, -0.2], [0.0, 0.0, 0.0]], [[1.0, -2.0, 0.0], [0.0, 0.0, 0.0]])
    act.target[:] = torch.tensor([[0.3, 0.05, 0.0], [2.0, -2.0, 0.0]])
    act.apply(sim)
    # 80 (target - q) - 2 qd, then clipped to +-80
    expected = torch.tensor([[80 * 0.2 - 2.0, 80 * 0.05 + 4.0, 80 * 0.2], [80.0, -80.0, 0.0]])
    torch.testing.assert_close(sim.ctrl, expected)
    torch.testing.assert_close(act.torques, expected)


def test_torch_pd_velocity_law_uses_the_last_substeps_velocity_and_forgets_it_on_reset():
    act = make_actuator("pd_torch", drive(1, "V", kp=10.0, kd=0.1), 2, CPU, control_cfg())
    sim = stand_in(2, 1)
    act.target[:] = 1.0
    set_state(sim, [[0.0], [0.0]], [[0.5], [0.5]])
    act.apply(sim)  # last velocity 0: 10 (1 - 0.5) - 0.1 (0.5 - 0) / dt
    torch.testing.assert_close(sim.ctrl, torch.full((2, 1), 5.0 - 0.1 * 0.5 / DT))
    set_state(sim, [[0.0], [0.0]], [[0.7], [0.7]])
    act.reset(torch.tensor([True, False]))
    act.target[:] = 1.0
    act.apply(sim)
    torch.testing.assert_close(sim.ctrl, torch.tensor([[3.0 - 0.1 * 0.7 / DT], [3.0 - 0.1 * 0.2 / DT]]))


def test_torch_pd_torque_law_passes_the_target():
    act = make_actuator("pd_torch", drive(2, "T", limit=5.0), 1, CPU, control_cfg())
    sim = stand_in(1, 2)
    act.target[:] = torch.tensor([[3.0, -9.0]])
    act.apply(sim)
    torch.testing.assert_close(sim.ctrl, torch.tensor([[3.0, -5.0]]))


def test_torch_pd_gives_the_warp_kernels_trajectories(make_anymal):
    """Same env, same actions: control.actuator "pd" (the warp kernel) and "pd_torch" step alike."""
    actions = 0.8 * torch.randn(50, 2, 12, generator=torch.Generator().manual_seed(1))
    trajectories = {}
    for name in ("pd", "pd_torch"):
        env = make_anymal(2, control__actuator=name)
        assert type(env.actuator).__name__ == {"pd": "PDActuator", "pd_torch": "TorchPD"}[name]
        qpos, torques = [], []
        for step_actions in actions:
            env.step(step_actions)
            qpos.append(env.sim.qpos.clone())
            torques.append(env.torques.clone())
        trajectories[name] = torch.stack(qpos), torch.stack(torques)
    (q_pd, tau_pd), (q_torch, tau_torch) = trajectories["pd"], trajectories["pd_torch"]
    assert (q_pd[-1] - q_pd[0]).abs().max() > 0.05  # the robots moved
    torch.testing.assert_close(q_torch, q_pd, atol=1e-4, rtol=0)
    torch.testing.assert_close(tau_torch, tau_pd, atol=1e-2, rtol=0)


# --- motor model -----------------------------------------------------------------------------------------------------
def motor_cfg(latency=0, bandwidth=1e6, no_load_speed=1e6, coulomb=0.0, viscous=0.0):
    cfg = control_cfg()
    m = cfg.motor_model
    m.latency, m.bandwidth, m.no_load_speed, m.coulomb_friction, m.viscous_friction = (
        latency, bandwidth, no_load_speed, coulomb, viscous)
    return cfg


def test_motor_model_latency_acts_on_the_target_of_latency_steps_ago():
    act = make_actuator("motor_model", drive(1), 1, CPU, motor_cfg(latency=2))
    sim = stand_in(1, 1)
    out = []
    for target in (0.1, 0.1, 0.2, 0.3, 0.3, 0.3):
        act.target[:] = target
        act.apply(sim)
        out.append(float(sim.ctrl))
    # the first target fills the delay line; then each target acts two steps after it arrived
    assert out == pytest.approx([8.0, 8.0, 8.0, 8.0, 16.0, 24.0], abs=1e-4)


def test_motor_model_bandwidth_is_a_first_order_lag():
    bandwidth = 20.0
    act = make_actuator("motor_model", drive(1), 1, CPU, motor_cfg(bandwidth=bandwidth))
    sim = stand_in(1, 1)
    act.target[:] = 0.25  # PD torque 20 N m
    a = 1.0 - math.exp(-2 * math.pi * bandwidth * DT)
    for n in range(1, 6):
        act.apply(sim)
        assert float(sim.ctrl) == pytest.approx(20.0 * (1.0 - (1.0 - a) ** n), rel=1e-5)


def test_motor_model_torque_falls_with_speed_in_the_direction_of_motion_only():
    act = make_actuator("motor_model", drive(2, kd=0.0, limit=40.0), 2, CPU, motor_cfg(no_load_speed=10.0))
    sim = stand_in(2, 2)
    # world 0 moves at +5 rad/s (half the no-load speed), world 1 at +15 rad/s (beyond it)
    set_state(sim, [[0.0, 0.0], [0.0, 0.0]], [[5.0, 5.0], [15.0, 15.0]])
    act.target[:] = torch.tensor([[1.0, -1.0], [1.0, -1.0]])  # PD torques +-80 N m
    act.apply(sim)
    # driving along the motion: 40 (1 - 5/10) = 20 N m, then 0; braking against it: the full 40 N m
    torch.testing.assert_close(sim.ctrl, torch.tensor([[20.0, -40.0], [0.0, -40.0]]))


def test_motor_model_friction_opposes_motion():
    coulomb, viscous = 1.5, 0.3
    act = make_actuator("motor_model", drive(1, kp=0.0, kd=0.0), 3, CPU, motor_cfg(coulomb=coulomb, viscous=viscous))
    sim = stand_in(3, 1)
    qd = torch.tensor([[4.0], [-0.2], [0.0]])
    set_state(sim, torch.zeros(3, 1), qd)
    act.apply(sim)
    torch.testing.assert_close(sim.ctrl, -coulomb * torch.tanh(qd / COULOMB_SPEED) - viscous * qd)
    assert float(sim.ctrl[0]) == pytest.approx(-coulomb - viscous * 4.0, abs=1e-3)


def test_motor_model_reset_worlds_start_from_their_new_target_and_zero_torque():
    act = make_actuator("motor_model", drive(1), 2, CPU, motor_cfg(latency=1, bandwidth=20.0))
    sim = stand_in(2, 1)
    for _ in range(5):
        act.target[:] = 0.5
        act.apply(sim)
    before = sim.ctrl.clone()
    act.reset(torch.tensor([True, False]))
    act.target[:] = 0.1
    act.apply(sim)
    a = 1.0 - math.exp(-2 * math.pi * 20.0 * DT)
    # world 0: no torque held over, the delay line filled with its new target; world 1 keeps both
    assert float(sim.ctrl[0]) == pytest.approx(a * 8.0, rel=1e-5)
    assert float(sim.ctrl[1]) == pytest.approx(float(before[1]) + a * (40.0 - float(before[1])), rel=1e-5)


# --- learned actuators -----------------------------------------------------------------------------------------------
class Linear(torch.nn.Module):
    """A network whose torque is a known weighted sum of its inputs."""

    def __init__(self, weights):
        super().__init__()
        self.weight = torch.nn.Parameter(torch.tensor([weights], dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x @ self.weight.T


def save_script(module, path, metadata=None):
    extra = {METADATA_FILE: __import__("json").dumps(metadata)} if metadata else {}
    torch.jit.save(torch.jit.script(module), str(path), _extra_files=extra)
    return str(path)


@pytest.fixture
def weighted_mlp(tmp_path):
    # errors newest first weigh 1, 10, 100; velocities newest first 1000, 1e4, 1e5
    return save_script(Linear([1.0, 10.0, 100.0, 1000.0, 1e4, 1e5]), tmp_path / "mlp.pt")


def test_mlp_reads_the_last_steps_newest_first_and_zeroes_the_history_of_reset_worlds_only(weighted_mlp):
    act = make_actuator("mlp", drive(1, limit=1e9), 2, CPU, control_cfg(actuator_network=weighted_mlp))
    sim = stand_in(2, 1)
    errors, speeds = [0.1, 0.2, 0.3], [0.001, 0.002, 0.003]  # errors q - target (walk-these-ways' sign)
    for e, v in zip(errors, speeds, strict=True):
        act.target[:] = 0.5
        set_state(sim, torch.full((2, 1), 0.5 + e), torch.full((2, 1), v))
        act.apply(sim)
    full = 0.3 + 10 * 0.2 + 100 * 0.1 + 1000 * 0.003 + 1e4 * 0.002 + 1e5 * 0.001
    torch.testing.assert_close(sim.ctrl, torch.full((2, 1), full))
    act.reset(torch.tensor([True, False]))
    act.target[:] = -0.4
    set_state(sim, torch.zeros(2, 1), torch.full((2, 1), 0.004))
    act.apply(sim)
    reset_world = 0.4 + 1000 * 0.004
    other_world = 0.4 + 10 * 0.3 + 100 * 0.2 + 1000 * 0.004 + 1e4 * 0.003 + 1e5 * 0.002
    torch.testing.assert_close(sim.ctrl, torch.tensor([[reset_world], [other_world]]))


def test_mlp_input_size_not_matching_the_history_is_a_config_error(weighted_mlp):
    with pytest.raises(ConfigError, match=r"takes 6 inputs per joint.*actuator_history=4 gives 8.*actuator_history=3"):
        make_actuator("mlp", drive(), 2, CPU, control_cfg(actuator_network=weighted_mlp, actuator_history=4))


def test_network_file_errors_are_config_errors(tmp_path, weighted_mlp):
    with pytest.raises(ConfigError, match="needs control.actuator_network"):
        make_actuator("mlp", drive(), 1, CPU, control_cfg())
    with pytest.raises(ConfigError, match="no such file"):
        make_actuator("lstm", drive(), 1, CPU, control_cfg(actuator_network=str(tmp_path / "missing.pt")))
    (tmp_path / "junk.pt").write_bytes(b"not a network")
    with pytest.raises(ConfigError, match="is not a TorchScript file"):
        make_actuator("mlp", drive(), 1, CPU, control_cfg(actuator_network=str(tmp_path / "junk.pt")))
    with pytest.raises(ConfigError, match="holds no LSTM.*control.actuator='mlp'"):
        make_actuator("lstm", drive(), 1, CPU, control_cfg(actuator_network=weighted_mlp))
    with pytest.raises(ConfigError, match="control.control_type='P'"):
        make_actuator("mlp", drive(control_type="T"), 1, CPU, control_cfg(actuator_network=weighted_mlp))


def test_network_metadata_names_the_actuator_kind_and_physics_step(tmp_path):
    lstm = save_script(ActuatorLSTM(), tmp_path / "lstm.pt", {"kind": "lstm", "history": 1, "dt": DT})
    with pytest.raises(ConfigError, match="is an 'lstm' network.*set control.actuator='lstm'"):
        make_actuator("mlp", drive(), 1, CPU, control_cfg(actuator_network=lstm))
    coarse = save_script(ActuatorMLP(3), tmp_path / "mlp.pt", {"kind": "mlp", "history": 3, "dt": 0.01})
    with pytest.raises(ConfigError, match="fitted to a log of 0.01 s steps.*sim.dt=0.005"):
        make_actuator("mlp", drive(), 1, CPU, control_cfg(actuator_network=coarse))


def test_lstm_input_size_other_than_two_is_a_config_error(tmp_path):
    class ThreeInputs(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.lstm = torch.nn.LSTM(3, 4, batch_first=True)

        def forward(self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor]):
            return self.lstm(x, state)

    path = save_script(ThreeInputs(), tmp_path / "three.pt")
    with pytest.raises(ConfigError, match="takes 3 inputs per joint.*gives 2"):
        make_actuator("lstm", drive(), 1, CPU, control_cfg(actuator_network=path))


def test_lstm_state_is_zeroed_for_the_reset_worlds_only(tmp_path):
    torch.manual_seed(0)
    path = save_script(ActuatorLSTM(hidden=5, layers=2), tmp_path / "lstm.pt")
    cfg = control_cfg(actuator_network=path)
    act = make_actuator("lstm", drive(limit=1e9), 3, CPU, cfg)
    fresh = make_actuator("lstm", drive(limit=1e9), 3, CPU, cfg)  # never stepped: the state a reset must give
    sim = stand_in(3)
    for _ in range(4):
        act.target[:] = torch.randn(3, 3)
        set_state(sim, torch.randn(3, 3), torch.randn(3, 3))
        act.apply(sim)
    h, c = act._h.clone().view(2, 3, 3, 5), act._c.clone().view(2, 3, 3, 5)
    assert h.abs().min() > 0 and c.abs().min() > 0
    act.reset(torch.tensor([False, True, False]))
    torch.testing.assert_close(act._h.view(2, 3, 3, 5)[:, 1], torch.zeros(2, 3, 5))
    torch.testing.assert_close(act._c.view(2, 3, 3, 5)[:, 1], torch.zeros(2, 3, 5))
    torch.testing.assert_close(act._h.view(2, 3, 3, 5)[:, [0, 2]], h[:, [0, 2]])
    torch.testing.assert_close(act._c.view(2, 3, 3, 5)[:, [0, 2]], c[:, [0, 2]])
    # the reset world now answers as a fresh actuator does, the others as before the reset
    act.target[:] = fresh.target[:] = torch.randn(3, 3)
    set_state(sim, torch.randn(3, 3), torch.randn(3, 3))
    act.apply(sim)
    mine = sim.ctrl.clone()
    fresh.apply(sim)
    torch.testing.assert_close(mine[1], sim.ctrl[1])
    assert not torch.allclose(mine[[0, 2]], sim.ctrl[[0, 2]])


@pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA graphs need a GPU")
@pytest.mark.parametrize("kind", ["mlp", "lstm", "motor_model", "pd_torch"])
def test_torch_actuators_replay_in_a_cuda_graph_as_they_run_eagerly(tmp_path, kind):
    torch.manual_seed(0)
    network = {"mlp": ActuatorMLP(3), "lstm": ActuatorLSTM()}.get(kind)
    cfg = control_cfg(actuator_network=save_script(network, tmp_path / "net.pt") if network else "")
    cuda = torch.device("cuda")
    d = drive(12)
    d = JointDrive(d.names, d.control_type, *(t.to(cuda) for t in (d.kp, d.kd, d.torque_limit)), d.physics_dt,
                   d.qpos_adr.to(cuda), d.dof_adr.to(cuda))
    eager, captured = (make_actuator(kind, d, 64, cuda, cfg) for _ in range(2))
    sims = [types.SimpleNamespace(**{k: v.to(cuda) for k, v in vars(stand_in(64, 12)).items()}) for _ in range(2)]
    mask = torch.arange(64, device=cuda) % 3 == 0

    def step(act, sim):
        act.apply(sim)
        sim.qvel[:, 6:] += 0.1 * sim.ctrl  # something that depends on the torques
        sim.qpos[:, 7:] += DT * sim.qvel[:, 6:]

    stream = torch.cuda.Stream()
    stream.wait_stream(torch.cuda.current_stream())
    with torch.cuda.stream(stream):
        step(captured, sims[1])  # warm-up, as the env's capture does
    torch.cuda.current_stream().wait_stream(stream)
    step(eager, sims[0])
    graph = torch.cuda.CUDAGraph()
    with torch.cuda.graph(graph):
        step(captured, sims[1])
        captured.reset(mask)
    for i in range(5):
        target = 0.3 * torch.sin(torch.arange(12, device=cuda) + i).expand(64, 12)
        eager.target.copy_(target)
        captured.target.copy_(target)
        step(eager, sims[0])
        eager.reset(mask)
        graph.replay()
    torch.testing.assert_close(sims[1].ctrl, sims[0].ctrl)
    torch.testing.assert_close(sims[1].qpos, sims[0].qpos)


def test_the_recorder_logs_every_substep_of_the_envs_actuator_and_marks_resets(make_anymal):
    env = make_anymal(2, control__actuator="motor_model", control__decimation=2)
    recorder = env.actuator = ActuatorRecorder(env.actuator, rows=9)
    seen = []
    for step in range(5):
        q_before = env.dof_pos.clone()
        env.step(torch.full((2, 12), 0.3 * step))
        seen.append((q_before, env.actuator.target.clone(), env.torques.clone()))
        if step == 2:
            env.reset_idx(torch.tensor([False, True]))
    log = recorder.log()
    assert log.num_steps == 9 and log.dt == env.cfg.sim.dt and log.target.shape == (9, 24)  # the 10th row is dropped
    assert log.joint_names[:2] == ["world0/LF_HAA", "world0/LF_HFE"] and log.joint_names[12] == "world1/LF_HAA"
    for step, (q_before, target, torques) in enumerate(seen[:4]):
        first, second = 2 * step, 2 * step + 1  # the two substeps of the step
        np.testing.assert_allclose(log.q[first], q_before.reshape(-1).numpy(), atol=1e-6)
        np.testing.assert_allclose(log.target[second], target.reshape(-1).numpy(), atol=1e-6)
        np.testing.assert_allclose(log.tau[second], torques.reshape(-1).numpy(), atol=1e-5)
    starts = log.episode_start
    assert starts[6, 12:].all() and not starts[6, :12].any()  # world 1 reset after step 2 (rows 4, 5)
    assert not starts[1:6].any() and not starts[7:].any()


@pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA graphs need a GPU")
@pytest.mark.parametrize("kind", ["pd_torch", "motor_model", "mlp", "lstm"])
def test_env_step_with_a_torch_actuator_is_one_cuda_graph_without_host_syncs(tmp_path, make_anymal_cfg, kind):
    """The captured env step (with its resets) replays the actuator as the eager step runs it."""
    torch.manual_seed(0)
    network = {"mlp": ActuatorMLP(3), "lstm": ActuatorLSTM()}.get(kind)
    path = save_script(network, tmp_path / "net.pt") if network else ""
    actions = 0.5 * torch.sin(torch.arange(16 * 12, device="cuda", dtype=torch.float32).reshape(16, 12))
    runs = {}
    for capture in (False, True):
        torch.manual_seed(0)
        cfg = make_anymal_cfg(16, sim__capture_env_step=capture, control__actuator=kind,
                              control__actuator_network=path, env__episode_length_s=0.2)  # resets every 10 steps
        env = LeggedRobot(cfg, device="cuda")
        env.step(actions)  # the warm-up step (eager) may sync; the captured ones must not
        torch.cuda.set_sync_debug_mode("error")
        try:
            for _ in range(24):
                env.step(actions)
        finally:
            torch.cuda.set_sync_debug_mode(0)
        assert (env._step_stage.graph is not None) == capture
        runs[capture] = env.sim.qpos.clone(), env.torques.clone()
    torch.testing.assert_close(runs[True][0], runs[False][0], atol=1e-3, rtol=0)
    torch.testing.assert_close(runs[True][1], runs[False][1], atol=1e-2, rtol=0)


# --- logs and fitting ------------------------------------------------------------------------------------------------
def pendulum_log(num_steps: int = 6000, columns: int = 8, seed: int = 0, cfg=None) -> ActuatorLog:
    """The motor model driving pendulums (inertia 0.05-0.2 kg m^2, gravity torque up to 10 N m) through random
    target steps, every substep logged; every 1500 rows a column restarts at rest."""
    rng = np.random.default_rng(seed)
    cfg = cfg or control_cfg()
    act = make_actuator("motor_model", drive(columns), 1, CPU, cfg)
    sim = stand_in(1, columns)
    inertia = torch.from_numpy(rng.uniform(0.05, 0.2, columns)).float()
    gravity = torch.from_numpy(rng.uniform(0.0, 10.0, columns)).float()
    logged = {k: np.zeros((num_steps, columns), np.float32) for k in ("target", "q", "qd", "tau")}
    starts = np.zeros((num_steps, columns), bool)
    for t in range(num_steps):
        if t % 1500 == 0:
            act.reset(torch.ones(1, dtype=torch.bool))
            set_state(sim, torch.zeros(1, columns), torch.zeros(1, columns))
            starts[t] = True
        if t % 4 == 0 and rng.random() < 0.15:
            act.target[:] = torch.from_numpy(rng.uniform(-0.6, 0.6, (1, columns))).float()
        q, qd = sim.qpos[:, 7:].clone(), sim.qvel[:, 6:].clone()
        act.apply(sim)
        logged["target"][t], logged["q"][t], logged["qd"][t], logged["tau"][t] = (
            act.target[0], q[0], qd[0], sim.ctrl[0])
        sim.qvel[:, 6:] += DT * (sim.ctrl - gravity * torch.sin(sim.qpos[:, 7:])) / inertia
        sim.qpos[:, 7:] += DT * sim.qvel[:, 6:]
    return ActuatorLog(**logged, dt=DT, joint_names=[f"j{i}" for i in range(columns)], episode_start=starts)


@pytest.fixture(scope="module")
def log():
    return pendulum_log()


@pytest.fixture
def one_thread():
    """Networks this small train an order of magnitude faster on one thread than on a busy machine's several."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_log_round_trip(tmp_path, log, suffix):
    back = ActuatorLog.load(log.save(tmp_path / f"log{suffix}"))
    assert back.joint_names == log.joint_names and back.dt == pytest.approx(log.dt)
    for name in ("target", "q", "qd", "tau"):
        np.testing.assert_allclose(getattr(back, name), getattr(log, name), rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(back.episode_start, log.episode_start)


def test_bad_logs_are_one_line_errors(tmp_path, log):
    with pytest.raises(ActuatorLogError, match="not found"):
        ActuatorLog.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "partial.npz", target=log.target, q=log.q, dt=log.dt)
    with pytest.raises(ActuatorLogError, match="lacks qd, tau, joint_names"):
        ActuatorLog.load(tmp_path / "partial.npz")
    with pytest.raises(ActuatorLogError, match=r"tau has shape \(6000, 3\), expected \(T, J\) = \(6000, 8\)"):
        ActuatorLog(log.target, log.q, log.qd, log.tau[:, :3], log.dt, log.joint_names)


def test_mlp_fit_recovers_the_motor_models_torques_on_held_out_rows(tmp_path, log, one_thread):
    lines = []
    fit = fit_mlp(log, history=3, epochs=10, batch_size=256, report=lines.append)
    torque_rms = float(np.sqrt(np.mean(log.tau[fit.split:] ** 2)))
    assert len(lines) == 10 and "validation" in lines[-1]
    assert fit.validation_rms < 0.1 * torque_rms, (fit.validation_rms, torque_rms)
    assert_actuator_replays_the_fit(fit, log, tmp_path / "mlp.pt")


def assert_actuator_replays_the_fit(fit, log, path):
    """The saved network is what the actuator runs: row by row, reset where the log's series restart, it gives
    the torques the fit predicted (rows 0..1530 cross the restart at 1500)."""
    cfg = control_cfg(actuator_network=str(save_network(fit, log, path)), actuator_history=fit.history)
    act = make_actuator(fit.kind, drive(log.target.shape[1], limit=1e9), 1, CPU, cfg)
    sim = stand_in(1, log.target.shape[1])
    for t in range(1530):
        if t and log.episode_start[t].any():
            act.reset(torch.ones(1, dtype=torch.bool))
        act.target[:] = torch.from_numpy(log.target[t])
        set_state(sim, log.q[t][None], log.qd[t][None])
        act.apply(sim)
        np.testing.assert_allclose(sim.ctrl[0].numpy(), fit.predicted[t], rtol=1e-4, atol=1e-4, err_msg=f"row {t}")


def test_lstm_fit_recovers_the_motor_models_torques_and_runs_as_the_actuator(tmp_path, log, one_thread):
    fit = fit_lstm(log, epochs=25, batch_size=32, report=lambda line: None)
    torque_rms = float(np.sqrt(np.mean(log.tau[fit.split:] ** 2)))
    assert fit.validation_rms < 0.15 * torque_rms, (fit.validation_rms, torque_rms)
    assert_actuator_replays_the_fit(fit, log, tmp_path / "lstm.pt")


def test_record_fit_and_compare_from_the_command_line(tmp_path, capsys, one_thread):
    """The workflow of docs/actuator_networks.md, tiny: record the motor model, fit a network, record the network
    with the same actions and compare."""
    from legged_lab.scripts import record_actuator_log, train_actuator_net

    small = ["--task=anymal_flat", "--device", "cpu", "--num_envs", "2", "--seconds", "0.4"]
    record_actuator_log.main(small + ["--out", str(tmp_path / "motor.npz")])
    assert "wrote" in capsys.readouterr().out
    log = ActuatorLog.load(tmp_path / "motor.npz")
    assert log.target.shape == (80, 24) and log.dt == 0.005
    train_actuator_net.main(["--log", str(tmp_path / "motor.npz"), "--out", str(tmp_path / "net.pt"), "--epochs", "2"])
    out = capsys.readouterr().out
    assert "epoch 2/2: train" in out and "held-out rows" in out and (tmp_path / "net.png").is_file()
    record_actuator_log.main(small + ["--actuator", "mlp", "--set", f"control.actuator_network={tmp_path / 'net.pt'}",
                                      "--out", str(tmp_path / "mlp.npz"), "--compare", str(tmp_path / "motor.npz")])
    out = capsys.readouterr().out
    assert "'mlp' actuator" in out and "joint positions differ by" in out
    assert (tmp_path / "mlp_compare.png").is_file()
    with pytest.raises(SystemExit) as exit_:
        record_actuator_log.main(small + ["--actuator", "mlp", "--set", "control.actuator_history=4", "--set",
                                          f"control.actuator_network={tmp_path / 'net.pt'}", "--out",
                                          str(tmp_path / "x.npz")])
    assert exit_.value.code == 2 and "set control.actuator_history=3" in capsys.readouterr().err
