"""legged_lab.utils.cuda_graph's bookkeeping on the CPU, with a stand-in for the CUDA capture (a replay that reruns
the recorded function, which is what a graph replay does): eager warm-up, static inputs, copies of the outputs,
tensor attributes that keep their tensor; and the rules of which config values stay live once an env is built
(LiveValues over a sealed config). The CUDA graphs themselves are checked against eager runs on a GPU in
test_graph_step.py."""

from __future__ import annotations

import copy
import gc
import pickle
import re
from types import SimpleNamespace

import pytest
import torch

from legged_lab.utils import cuda_graph
from legged_lab.utils.config import BaseConfig, ConfigError
from legged_lab.utils.errors import GraphCaptureError
from legged_lab.utils.validation import POSITIVE


@pytest.fixture
def fake_capture(monkeypatch):
    calls = []

    def capture(fn, stage, switch, device, warp_device=None):
        # A capture runs nothing and the replay after it runs the stage; here the "capture" runs it (to have its
        # outputs), so the first replay does nothing.
        calls.append(stage)
        replays = []

        def replay():
            if replays:
                fn()
            replays.append(1)
        return SimpleNamespace(replay=replay), fn()

    monkeypatch.setattr(cuda_graph, "capture", capture)
    return calls


class _Counter:
    """A stage over persistent state: total += inputs, and a step count that callers may assign."""

    count = cuda_graph.StaticTensor()

    def __init__(self):
        self.total = torch.zeros(3)
        self.count = torch.zeros((), dtype=torch.long)
        self.seen = []  # the input tensor of every call

    def step(self, x: torch.Tensor):
        self.seen.append(x)
        self.total += x
        self.count += 1
        return {"total": self.total, "count": self.count}


def _stage(counter, enabled=True):
    return cuda_graph.CapturedStage(counter.step, "the counter", "x.capture", torch.device("cuda"), None, enabled,
                                    inputs=(torch.zeros(3),))


def test_a_stage_runs_eagerly_first_then_is_captured_once_and_replayed_on_static_inputs(fake_capture):
    counter = _Counter()
    stage = _stage(counter)
    x = torch.ones(3)
    first = stage(x)
    assert counter.seen[-1] is x and first["total"] is counter.total  # warm-up: eager, on the caller's tensors
    assert fake_capture == [] and stage.graph is None
    outputs = [stage(torch.full((3,), float(k))) for k in (2, 3, 4)]
    assert fake_capture == ["the counter"]  # captured at the second call, never again
    static = counter.seen[-1]
    assert static is not x and all(seen is static for seen in counter.seen[1:])  # the static input buffer
    assert [float(o["total"][0]) for o in outputs] == [3.0, 6.0, 10.0]
    # Each replay hands out its own copies: an output kept from one call is not changed by the next.
    assert outputs[0]["total"] is not counter.total and outputs[0]["total"].data_ptr() != outputs[1]["total"].data_ptr()
    assert [int(o["count"]) for o in outputs] == [2, 3, 4]


def test_an_assigned_static_tensor_reaches_the_tensor_the_graph_reads(fake_capture):
    counter = _Counter()
    stage = _stage(counter)
    stage(torch.ones(3))
    stage(torch.ones(3))  # captured with counter.count
    captured = counter.count
    counter.count = torch.tensor(7)  # rsl-rl's env.episode_length_buf = torch.randint_like(...)
    assert counter.count is captured and int(captured) == 7  # the values, copied into the same tensor
    out = stage(torch.ones(3))
    assert int(out["count"]) == 8 and int(captured) == 8
    counter.count += 1  # an in-place update assigns the same tensor back
    assert counter.count is captured and int(captured) == 9


def test_a_disabled_stage_always_runs_eagerly(fake_capture):
    counter = _Counter()
    stage = _stage(counter, enabled=False)
    xs = [torch.full((3,), float(k)) for k in range(4)]
    for x in xs:
        assert stage(x)["total"] is counter.total
    assert counter.seen == xs and fake_capture == [] and stage.graph is None
    cpu = cuda_graph.CapturedStage(counter.step, "s", "x", torch.device("cpu"), None, True, inputs=(xs[0],))
    cpu(xs[0])
    cpu(xs[1])
    assert cpu.graph is None and counter.seen[-1] is xs[1]  # on the CPU a stage is never captured


def test_copies_of_outputs_are_fresh_tensors_of_the_same_values():
    from tensordict import TensorDict

    obs = TensorDict({"policy": torch.arange(6.0).reshape(2, 3)}, batch_size=[2])
    outputs = (obs, {"a": torch.ones(2)}, [torch.zeros(1)], None)
    copied = cuda_graph.copy_outputs(outputs)
    assert isinstance(copied, tuple) and isinstance(copied[0], TensorDict) and copied[3] is None
    assert torch.equal(copied[0]["policy"], obs["policy"])
    assert copied[0]["policy"].data_ptr() != obs["policy"].data_ptr()
    assert copied[1]["a"] is not outputs[1]["a"] and torch.equal(copied[1]["a"], outputs[1]["a"])
    assert copied[2][0] is not outputs[2][0]


def test_a_failed_capture_names_the_stage_and_the_switch():
    error = GraphCaptureError("the env step", "sim.capture_env_step",
                              RuntimeError("operation not permitted when stream is capturing\nmore"))
    message = str(error)
    assert "capturing the env step as a CUDA graph failed (RuntimeError: operation not permitted" in message
    assert "--set sim.capture_env_step=False" in message and "more" not in message
    assert "--set" not in str(GraphCaptureError("the bare physics step", None, RuntimeError("x")))


def test_a_failed_capture_on_a_device_named_by_a_string_releases_that_devices_generator(monkeypatch):
    """rsl-rl's PPO keeps its device as a string ("cuda:0"): a failed capture of its update still ends in the
    one-line GraphCaptureError, after releasing the generator of the device it names."""
    released = []

    class FailingCapture:
        def __init__(self, *args, **kwargs):
            pass

        def __enter__(self):
            raise RuntimeError("operation not permitted when stream is capturing")

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr(torch.cuda, "CUDAGraph", lambda: None)
    monkeypatch.setattr(torch.cuda, "graph", FailingCapture)
    monkeypatch.setattr(cuda_graph, "_release_random_generator", released.append)
    with pytest.raises(GraphCaptureError, match="the PPO update"):
        cuda_graph.capture(lambda: None, "the PPO update", "algorithm.capture_update", "cuda:0")
    assert released == [torch.device("cuda:0")]


# ---------------------------------------------------------------------------------------------
# LiveValues: which config values a built env goes on reading
class _TaskCfg(BaseConfig):
    class rewards:
        sigma = 0.25
        clip = True
        ranges = [0.0, 1.0]

    class env:
        checks = 4
        table = {"x": 1.0}


def _fixed(path: str) -> str:
    return (f"^{re.escape(path)} is fixed when the env is built \\(the captured env step, sim.capture_env_step, "
            "reads it once\\): set it before building the env$")


def _sealed(cfg):
    live = cuda_graph.LiveValues(cfg, "cpu", rules=[("rewards.sigma", POSITIVE)])
    seen = []
    live.watch(("rewards.ranges",), lambda: seen.append(list(cfg.rewards.ranges)))
    live.host("env.checks")
    live.seal()
    return live, seen


def test_a_live_value_set_on_the_sealed_config_reaches_its_device_tensor_and_a_fixed_one_is_refused():
    cfg = _TaskCfg()
    live = cuda_graph.LiveValues(cfg, "cpu", rules=[("rewards.sigma", POSITIVE)])
    sigma = live.scalar("rewards.sigma")
    live.host("env.checks")
    live.seal()
    assert live.live == ["env.checks", "rewards.sigma"] and float(sigma) == 0.25
    cfg.rewards.sigma = 1  # an int for a float field: stored as a float, the same tensor refreshed
    assert cfg.rewards.sigma == 1.0 and isinstance(cfg.rewards.sigma, float) and float(sigma) == 1.0
    assert live.scalar("rewards.sigma") is sigma and live.value("rewards.sigma") is sigma
    cfg.env.checks = 8
    assert cfg.env.checks == 8
    with pytest.raises(ConfigError, match=_fixed("rewards.clip")):
        cfg.rewards.clip = False
    with pytest.raises(ConfigError, match=_fixed("rewards")):
        cfg.rewards = None
    with pytest.raises(ConfigError, match=r"^unknown config key 'rewards.sigmaa'; did you mean rewards.sigma\?$"):
        cfg.rewards.sigmaa = 0.5
    with pytest.raises(ConfigError, match=_fixed("env.table")):
        cfg.env.table["x"] = 2.0  # in place, too
    with pytest.raises(ConfigError, match=r"^rewards.sigma=-1.0 is not allowed: it must be a number > 0$"):
        cfg.rewards.sigma = -1.0
    with pytest.raises(ConfigError, match="must be float"):
        cfg.rewards.sigma = "wide"
    assert cfg.rewards.sigma == 1.0 and float(sigma) == 1.0 and cfg.rewards.clip and cfg.env.table == {"x": 1.0}
    live.fix("env.checks", "the env counted them")
    with pytest.raises(ConfigError, match=r"^env.checks is fixed when the env is built \(the env counted them\)"):
        cfg.env.checks = 2


def test_a_watched_value_refreshes_when_assigned_whole_and_refuses_changes_in_place():
    cfg = _TaskCfg()
    live, seen = _sealed(cfg)
    cfg.rewards.ranges = (0.5, 2.0)  # a tuple for a list field: stored as a list
    assert seen == [[0.5, 2.0]] and cfg.rewards.ranges == [0.5, 2.0] and type(cfg.rewards.ranges) is not tuple
    with pytest.raises(ConfigError, match=r"^rewards.ranges cannot be changed in place once the env is built: "
                                          r"assign it whole \(rewards.ranges = \.\.\.\)$"):
        cfg.rewards.ranges[0] = 3.0
    with pytest.raises(ConfigError, match="in place"):
        cfg.rewards.ranges.append(3.0)
    assert seen == [[0.5, 2.0]] and cfg.rewards.ranges == [0.5, 2.0]


def test_a_copy_of_a_sealed_config_is_an_ordinary_one_and_a_config_whose_env_is_gone_takes_any_value():
    cfg = _TaskCfg()
    live, _ = _sealed(cfg)
    for copied in (copy.deepcopy(cfg), pickle.loads(pickle.dumps(cfg))):
        assert type(copied) is _TaskCfg and type(copied.rewards) is type(_TaskCfg().rewards)
        assert type(copied.rewards.ranges) is list and type(copied.env.table) is dict
        copied.rewards.clip = False
        copied.rewards.ranges[0] = 3.0
        copied.env.table["x"] = 2.0
    assert cfg.rewards.clip and cfg.rewards.ranges == [0.0, 1.0]
    assert isinstance(cfg, _TaskCfg) and type(cfg).__name__ == "_TaskCfg"  # a sealed config is still its class
    del live
    gc.collect()
    cfg.rewards.clip = False
    cfg.rewards.ranges[0] = 3.0
    assert not cfg.rewards.clip and cfg.rewards.ranges == [3.0, 1.0]


def test_a_config_two_envs_were_built_from_refreshes_both():
    cfg = _TaskCfg()
    first, second = (cuda_graph.LiveValues(cfg, "cpu") for _ in range(2))
    tensors = [live.scalar("rewards.sigma") for live in (first, second)]
    first.seal()
    second.seal()
    cfg.rewards.sigma = 0.5
    assert [float(t) for t in tensors] == [0.5, 0.5]
    with pytest.raises(ConfigError, match=_fixed("rewards.clip")):
        cfg.rewards.clip = False


def test_an_episode_length_set_after_the_build_ends_the_next_episodes(make_anymal):
    # rsl-rl's VecEnv attribute: the termination kernel reads it from device memory, so the step (captured or
    # not) times the worlds out at the new length.
    env = make_anymal(2)
    env.reset()
    built = env.max_episode_length
    try:
        env.max_episode_length = 3
        zeros = torch.zeros(env.num_envs, env.num_actions)
        ends = []
        for _ in range(6):
            env.step(zeros)
            ends.append(env.time_out_buf.tolist())
        assert ends == [[False, False], [False, False], [True, True]] * 2
    finally:
        env.max_episode_length = built
    assert int(env.max_episode_length_tensor) == built


def test_a_reward_scale_that_was_zero_at_the_build_stays_fixed(make_anymal):
    # anymal_flat builds with scales.termination = -0.0: the step computes no such term, so a scale set later
    # could not take effect and is refused, naming why; a scale in use stays live.
    env = make_anymal(2)
    with pytest.raises(ConfigError, match=r"^rewards.scales.termination is fixed when the env is built \(it was 0, "
                                          r"so the step does not compute the term\)"):
        env.cfg.rewards.scales.termination = -1.0
    assert env.cfg.rewards.scales.termination == 0.0
    env.cfg.rewards.scales.torques = 2 * env.cfg.rewards.scales.torques  # live: no error
