"""The runner's logger logs exactly what rsl-rl's own does, prints an ETA from timed iterations only, and calls
its hook after each log."""

import inspect
import re

import pytest
import torch

from legged_lab.algorithms.logger import RunLogger
from legged_lab.algorithms.rsl_rl_compat import LOGGER_DEFERS_EPISODE_STATS, Logger
from legged_lab.utils.startup import CAPTURES, FIRST_RUNS, STARTUP


def _logger(cls, num_envs):
    logger = cls(log_dir=None, cfg={"algorithm": {}}, env_cfg={}, num_envs=num_envs, is_distributed=False,
                 gpu_world_size=1, gpu_global_rank=0, device="cpu")
    logger.writer = object()  # rsl-rl only keeps episode statistics while it has a writer
    return logger


@pytest.mark.skipif(LOGGER_DEFERS_EPISODE_STATS, reason="this rsl-rl's Logger defers the bookkeeping itself")
def test_deferred_bookkeeping_matches_rsl_rl():
    torch.manual_seed(0)
    reference, deferred = _logger(Logger, 6), _logger(RunLogger, 6)
    flushed = []
    for step in range(40):
        rewards = torch.randn(6)
        dones = torch.rand(6) < 0.2
        extras = {"log": {"x": torch.tensor(float(step))}}
        reference.process_env_step(rewards, dones, extras)
        deferred.process_env_step(rewards, dones, extras)
        if step % 13 == 12:  # an iteration ends: rsl-rl's log() flushes
            deferred.flush_episode_stats()
            flushed.append(len(deferred.rewbuffer))
    deferred.flush_episode_stats()
    assert len(reference.rewbuffer) > 10 and flushed[0] > 0
    assert list(deferred.rewbuffer) == list(reference.rewbuffer)
    assert list(deferred.lenbuffer) == list(reference.lenbuffer)
    assert torch.equal(deferred.cur_reward_sum, reference.cur_reward_sum)
    assert torch.equal(deferred.cur_episode_length, reference.cur_episode_length)
    assert len(deferred.ep_extras) == len(reference.ep_extras) == 40


def test_after_log_runs_once_the_iteration_is_logged(monkeypatch):
    logger = _logger(RunLogger, 2)
    calls = []
    monkeypatch.setattr(Logger, "log", lambda self, *a, **k: calls.append("log"))
    logger.after_log = lambda: calls.append("after_log")
    logger.log(0, 0, 10, 1.0, 0.5)
    assert calls == ["log", "after_log"]


class _Writer:
    def add_scalar(self, *args, **kwargs):
        pass


def _log_iteration(logger, it, total, seconds):
    """rsl-rl's log() of one iteration that took ``seconds``, with the arguments this rsl-rl takes."""
    if "stats_dict" in inspect.signature(Logger.log).parameters:  # rsl-rl 6
        extra = {"stats_dict": {}}
    else:
        extra = {"learning_rate": 1e-3, "action_std": torch.ones(2), "rnd_weight": None}
    logger.log(it, 0, total, 0.8 * seconds, 0.2 * seconds, {"value": 0.0}, **extra)


def test_eta_counts_only_the_iterations_after_the_first(capsys):
    """The first iteration compiles and captures (here 30 s), the others take 2 s: after it, rsl-rl's own ETA
    would spread the 30 s over every remaining iteration; this one counts 2 s per iteration."""
    logger = _logger(RunLogger, 2)
    logger.writer, logger.cfg["num_steps_per_env"] = _Writer(), 24
    etas = []
    for it, seconds in enumerate([30.0, 2.0, 2.0, 2.0]):
        _log_iteration(logger, it, 10, seconds)
        etas.append(re.findall(r"ETA: (.*)", capsys.readouterr().out))
    assert etas == [["after the next iteration"], ["0:00:16"], ["0:00:14"], ["0:00:12"]]  # 8, 7, 6 left x 2 s


def test_the_first_iteration_reports_its_one_off_work(capsys, monkeypatch):
    """After the first iteration: the first eager runs and captures it added to those of the env's set-up."""
    monkeypatch.setattr(STARTUP, "seconds", {FIRST_RUNS: 0.5})  # the env's first reset, before the runner
    logger = _logger(RunLogger, 2)
    logger.writer, logger.cfg["num_steps_per_env"] = _Writer(), 24
    STARTUP.seconds[FIRST_RUNS] += 2.0  # the step's first run and the update's warm-up
    STARTUP.seconds[CAPTURES] = 0.4
    _log_iteration(logger, 0, 10, 30.0)
    assert "first iteration's one-off work: first eager runs 2.00 s, CUDA-graph captures 0.40 s" in \
        capsys.readouterr().out
    _log_iteration(logger, 1, 10, 2.0)
    assert "one-off" not in capsys.readouterr().out
