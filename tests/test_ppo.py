"""SyncFreePPO against rsl-rl's PPO: same update from the same state, without host reads inside it."""

import copy
from types import SimpleNamespace

import pytest
import torch
from tensordict import TensorDict
from torch.profiler import ProfilerActivity, profile

from legged_lab.algorithms.ppo import SyncFreePPO
from legged_lab.algorithms.rsl_rl_compat import PPO, losses_of

NUM_ENVS, STEPS, OBS, ACTIONS = 16, 8, 10, 3


def _cfg(class_name: str, desired_kl: float, obs_normalization: bool = False) -> dict:
    mlp = {"class_name": "MLPModel", "hidden_dims": [32, 32], "activation": "elu",
           "obs_normalization": obs_normalization}
    return {
        "num_steps_per_env": STEPS,
        "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "actor": {**mlp, "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0,
                                              "std_type": "scalar"}},
        "critic": dict(mlp),
        "algorithm": {"class_name": class_name, "num_learning_epochs": 3, "num_mini_batches": 4,
                      "learning_rate": 1e-3, "schedule": "adaptive", "desired_kl": desired_kl,
                      "entropy_coef": 0.01, "max_grad_norm": 1.0},
        "multi_gpu": None,
    }


def _obs(gen: torch.Generator, device: str) -> TensorDict:
    return TensorDict({"policy": torch.randn(NUM_ENVS, OBS, generator=gen).to(device)}, batch_size=[NUM_ENVS])


def _filled_pair(desired_kl: float, device: str = "cpu", obs_normalization: bool = False) -> tuple[PPO, SyncFreePPO]:
    """Two algorithms with the same weights and the same stored rollout."""
    env = SimpleNamespace(num_envs=NUM_ENVS, num_actions=ACTIONS)
    gen = torch.Generator().manual_seed(0)
    obs = _obs(gen, device)
    torch.manual_seed(0)
    reference = PPO.construct_algorithm(obs, env, _cfg("PPO", desired_kl, obs_normalization), device)
    torch.manual_seed(0)
    ours = SyncFreePPO.construct_algorithm(
        obs, env, _cfg("legged_lab.algorithms.ppo:SyncFreePPO", desired_kl, obs_normalization), device)
    for _ in range(STEPS):
        reference.act(obs)
        obs = _obs(gen, device)
        rewards = torch.randn(NUM_ENVS, generator=gen).to(device)
        dones = (torch.rand(NUM_ENVS, generator=gen) < 0.1).float().to(device)
        reference.process_env_step(obs, rewards, dones, {"time_outs": torch.zeros(NUM_ENVS, device=device)})
    reference.compute_returns(obs)
    ours.storage = copy.deepcopy(reference.storage)
    return reference, ours


@pytest.mark.parametrize("desired_kl", [1e-7, 0.01, 10.0])  # lr falls every mini-batch / as it comes / rises
def test_update_matches_rsl_rl(desired_kl):
    reference, ours = _filled_pair(desired_kl)
    torch.manual_seed(1)  # the mini-batch permutation
    expected = reference.update()
    torch.manual_seed(1)
    got = ours.update()
    assert type(got) is type(expected)  # this rsl-rl version's return shape: losses (and statistics)
    if isinstance(expected, tuple):
        assert got[1].keys() == expected[1].keys()
        for key in expected[1]:
            assert got[1][key] == pytest.approx(expected[1][key], rel=1e-4), key
    for key in ("value", "surrogate", "entropy"):
        assert losses_of(got)[key] == pytest.approx(losses_of(expected)[key], rel=1e-4, abs=1e-6), key
    assert ours.learning_rate == pytest.approx(reference.learning_rate, rel=1e-5)
    if desired_kl == 1e-7:
        assert reference.learning_rate < 1e-3 / 1.5 ** 11  # the lr really moved, 12 mini-batches
    if desired_kl == 10.0:
        assert reference.learning_rate == pytest.approx(1e-2)
    params = zip(chain_params(reference), chain_params(ours), strict=True)
    assert all(torch.allclose(a, b, rtol=1e-4, atol=1e-6) for a, b in params)
    assert isinstance(ours.optimizer.param_groups[0]["lr"], float)  # checkpoints keep a plain float


def chain_params(alg):
    return [*alg.actor.parameters(), *alg.critic.parameters()]


def same_params(a, b, rtol: float, atol: float) -> bool:
    """Every actor and critic parameter of two algorithms agrees within the tolerances."""
    return all(torch.allclose(x, y, rtol=rtol, atol=atol)
               for x, y in zip(chain_params(a), chain_params(b), strict=True))


def _host_reads(fn, *args) -> int:
    """Reads of a tensor value by the host: .item() and bool() of a tensor, from Python or from an op's
    argument checks (torch.normal's std >= 0), not those inside a CPU kernel (fused Adam's scalars),
    which a CUDA kernel does not make."""
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        fn(*args)
    reads = ("aten::item", "aten::is_nonzero")
    return sum(1 for e in prof.events() if e.name in reads and (e.cpu_parent is None or e.cpu_parent.name
                                                               not in ("aten::_fused_adam_", "aten::_fused_adamw_")))


def test_update_reads_nothing_back_inside_the_loop():
    reference, ours = _filled_pair(0.01)
    assert _host_reads(reference.update) >= 5 * 12  # rsl-rl: KL test, three losses, a sample per mini-batch
    assert _host_reads(ours.update) == 0  # ours: one tolist() at the end (not an aten op)


def test_act_samples_the_policy_distribution_without_host_reads():
    reference, ours = _filled_pair(0.01)
    obs = TensorDict({"policy": torch.zeros(4096, OBS)}, batch_size=[4096])
    assert _host_reads(reference.act, obs) >= 1  # torch.normal's check of std
    assert _host_reads(ours.act, obs) == 0
    actions = ours.act(obs)
    mean, std = ours.actor.distribution.mean, ours.actor.distribution.std
    z = (actions - mean) / std  # same weights as the reference: mean and std of the policy
    assert abs(z.mean()) < 0.05 and abs(z.std() - 1.0) < 0.05
    assert torch.allclose(mean, reference.actor.distribution.mean)
    log_prob = torch.distributions.Normal(mean, std).log_prob(actions).sum(-1)
    assert torch.allclose(ours.transition.actions_log_prob.squeeze(-1), log_prob, atol=1e-5)


def test_normalizer_buffers_are_updated_in_place():
    """Observation normalization (cubebot uses it): the same statistics as rsl-rl's, in the same tensors
    (a captured update keeps reading the tensors it was recorded with)."""
    reference, ours = _filled_pair(0.01, obs_normalization=True)
    buffers = {name: buf for name, buf in ours.actor.named_buffers()}
    torch.manual_seed(1)
    reference.update()
    torch.manual_seed(1)
    ours.update()
    for name, buf in ours.actor.named_buffers():
        assert buf is buffers[name], name
    expected = dict(reference.actor.named_buffers())
    assert "obs_normalizer._std" in expected
    for name, buf in ours.actor.named_buffers():
        assert torch.allclose(buf, expected[name], rtol=1e-5), name
    assert same_params(reference, ours, rtol=1e-4, atol=1e-6)


def test_update_resumes_from_a_changed_learning_rate():
    """A checkpoint load (or the user) sets alg.learning_rate between updates: the next update uses it."""
    reference, ours = _filled_pair(10.0)
    ours.learning_rate = reference.learning_rate = 3e-4
    for alg in (reference, ours):
        for group in alg.optimizer.param_groups:
            group["lr"] = 3e-4
    torch.manual_seed(1)
    reference.update()
    torch.manual_seed(1)
    ours.update()
    assert ours.learning_rate == pytest.approx(reference.learning_rate, rel=1e-5)
    assert same_params(reference, ours, rtol=1e-4, atol=1e-6)


def test_optimizer_states_load_across_the_two_algorithms():
    """A checkpoint of either algorithm resumes in the other (--set train.algorithm.class_name=PPO)."""
    reference, ours = _filled_pair(0.01)
    storage = copy.deepcopy(reference.storage)
    ours.update()
    reference.optimizer.load_state_dict(ours.optimizer.state_dict())
    reference.storage = storage
    reference.update()  # rsl-rl's foreach Adam runs on the fused one's state
    ours.storage = copy.deepcopy(storage)
    ours.optimizer.load_state_dict(reference.optimizer.state_dict())
    ours.learning_rate = reference.learning_rate
    before = [p.detach().clone() for p in chain_params(ours)]
    ours.update()
    assert any(not torch.equal(a, b) for a, b in zip(before, chain_params(ours), strict=True))
    # three updates of 12 mini-batches, one state
    assert ours.optimizer.state[next(iter(ours.actor.parameters()))]["step"].item() == 3 * 12


def _fake_cuda_graph(step, before_each, stage, switch, device, warmup_steps=3):
    """A stand-in for cuda_graph.capture_training_step on the CPU: the same warm-up calls, and a replay that
    reruns the recorded step on the same static buffers with fresh gradients, which is what a graph replay does."""
    for _ in range(warmup_steps):
        before_each()
        step()
    before_each()
    return SimpleNamespace(replay=lambda: (before_each(), step()))


@pytest.mark.parametrize("normalize_per_mini_batch", [False, True])
def test_captured_update_matches_the_eager_one(monkeypatch, normalize_per_mini_batch):
    """The captured path's bookkeeping (static mini-batch gathers in rsl-rl's permutation, warm-up
    steps undone, recapture after an optimizer-state load) gives the eager update's result. The CUDA
    graph itself is checked against eager on a GPU in tests/test_graph_step.py."""
    import legged_lab.algorithms.ppo as ppo_module
    from legged_lab.utils import cuda_graph

    monkeypatch.setattr(ppo_module, "CAPTURE_DEVICES", ("cpu",))
    monkeypatch.setattr(cuda_graph, "capture_training_step", _fake_cuda_graph)
    _, eager = _filled_pair(0.01)
    _, captured = _filled_pair(0.01)
    captured.capture_update = True
    eager.normalize_advantage_per_mini_batch = captured.normalize_advantage_per_mini_batch = normalize_per_mini_batch
    storage = copy.deepcopy(eager.storage)
    graphs = []
    for round_ in range(2):  # the second update reuses the graph (same optimizer state tensors)
        eager.storage, captured.storage = copy.deepcopy(storage), copy.deepcopy(storage)
        torch.manual_seed(round_)
        expected = losses_of(eager.update())
        torch.manual_seed(round_)
        got = losses_of(captured.update())
        assert got == pytest.approx(expected, rel=1e-5, abs=1e-7)
        assert captured.learning_rate == pytest.approx(eager.learning_rate, rel=1e-6)
        assert same_params(eager, captured, rtol=1e-5, atol=1e-7)
        graphs.append(captured._update_graph)
    assert graphs[0] is graphs[1]  # captured once
    graph = graphs[1]
    assert not captured.optimizer.param_groups[0]["capturable"]  # checkpoints load on the CPU too
    captured.optimizer.load_state_dict(eager.optimizer.state_dict())  # a resume: new state tensors
    captured.storage = copy.deepcopy(storage)
    captured.update()
    assert captured._update_graph is not graph


def test_captured_update_with_an_uneven_split_matches_the_eager_one(monkeypatch):
    """num_mini_batches not dividing the rollout: rsl-rl 5.5 drops the remainder (captured), 6 makes
    mini-batches of unequal sizes (run eagerly); either way the eager update's result."""
    import legged_lab.algorithms.ppo as ppo_module
    from legged_lab.utils import cuda_graph

    monkeypatch.setattr(ppo_module, "CAPTURE_DEVICES", ("cpu",))
    monkeypatch.setattr(cuda_graph, "capture_training_step", _fake_cuda_graph)
    _, eager = _filled_pair(0.01)
    _, captured = _filled_pair(0.01)
    captured.capture_update = True
    eager.num_mini_batches = captured.num_mini_batches = 3  # 128 samples
    torch.manual_seed(0)
    expected = losses_of(eager.update())
    torch.manual_seed(0)
    got = losses_of(captured.update())
    assert got == pytest.approx(expected, rel=1e-5, abs=1e-7)
    assert same_params(eager, captured, rtol=1e-5, atol=1e-7)
