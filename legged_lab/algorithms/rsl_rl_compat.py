"""Every difference between the rsl-rl-lib versions legged_lab runs with (5.5 and 6.1), in one place.

The rest of the code imports rsl-rl's classes from here and goes through these helpers wherever the two
versions differ:
- ``PPO.update()`` returns the mean losses (5.5) or the losses and a dict of statistics (6.1), and its
  ``"entropy"`` is the mean entropy (5.5) or the entropy loss, its negative (6.1);
- the mini-batch permutation drops the remainder of an uneven split (5.5) or covers the whole rollout (6.1);
- ``learn()`` starts at the runner's ``current_learning_iteration`` (5.5) or at the one after it, which is
  None before the first iteration (6.1); checkpoints record ``iter`` as 5.5 does, so they load in either;
- the logger copies finished episodes to the host at every step (5.5) or once per iteration (6.1), and
  names its tensorboard tags differently;
- the models (MLPModel, RNNModel) take ``network_cfg`` (6.1) or not (5.5); their recurrent keys
  (``rnn_type``, ``rnn_hidden_dim``, ``rnn_num_layers``) are the same. The train config's keys are checked
  against the installed classes' own signatures (legged_lab.algorithms.train_keys), so each version's
  parameters are accepted where it has them.
"""

from __future__ import annotations

from importlib.metadata import version

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.env import VecEnv
from rsl_rl.modules.distribution import GaussianDistribution
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.storage.rollout_storage import RolloutStorage
from rsl_rl.utils import compile_model
from rsl_rl.utils.logger import Logger

__all__ = ["PPO", "GaussianDistribution", "Logger", "OnPolicyRunner", "RolloutStorage", "VecEnv", "compile_model"]

RSL_RL_VERSION = version("rsl-rl-lib")
RSL_RL_MAJOR = int(RSL_RL_VERSION.split(".")[0])

LOGGER_DEFERS_EPISODE_STATS = RSL_RL_MAJOR >= 6
"""rsl-rl's Logger keeps finished episodes on the device until it logs (no host read per env step)."""

_TAG_NAMES = {  # meaning: (rsl-rl 5.5's tag, rsl-rl 6.1's tag)
    "mean_reward": ("Train/mean_reward", "Training/mean_reward"),
    "mean_episode_length": ("Train/mean_episode_length", "Training/mean_episode_length"),
    "fps": ("Perf/total_fps", "Performance/steps_per_second"),
    "collection_time": ("Perf/collection_time", "Performance/collection_time"),
    "learning_time": ("Perf/learning_time", "Performance/learning_time"),
    "learning_rate": ("Loss/learning_rate", "Optimizer/learning_rate"),
    "mean_std": ("Policy/mean_std", "Model/mean_policy_std"),
}
TAGS = {meaning: names[RSL_RL_MAJOR >= 6] for meaning, names in _TAG_NAMES.items()}
"""The tensorboard tags this version's Logger writes, by meaning."""
RENAMED_TAGS = tuple(_TAG_NAMES.values())
"""(5.5 tag, 6.1 tag) pairs of the same series: a run logged by either version is read under both names."""


def update_result(value: float, surrogate: float, entropy: float, learning_rate: float, mean_std: float):
    """What this version's ``PPO.update()`` returns, from the update's mean losses and mean entropy."""
    if RSL_RL_MAJOR < 6:
        return {"value": value, "surrogate": surrogate, "entropy": entropy}
    losses = {"value": value, "surrogate": surrogate, "entropy": -entropy}
    return losses, {"Optimizer/learning_rate": learning_rate, "Model/mean_policy_std": mean_std}


def losses_of(result) -> dict[str, float]:
    """The mean losses of what ``PPO.update()`` returned."""
    return result[0] if isinstance(result, tuple) else result


def mini_batch_permutation(batch_size: int, num_mini_batches: int, device) -> torch.Tensor | None:
    """The sample order of rsl-rl's ``mini_batch_generator`` (the same RNG draw), for mini-batches of
    ``batch_size // num_mini_batches`` samples each; None where this version splits unevenly."""
    if RSL_RL_MAJOR < 6:
        return torch.randperm(num_mini_batches * (batch_size // num_mini_batches), device=device)
    if batch_size % num_mini_batches:
        return None  # rsl-rl 6 makes mini-batches of unequal sizes
    return torch.randperm(batch_size, device=device)


def next_iteration(runner: OnPolicyRunner) -> int:
    """The iteration ``learn()`` runs next."""
    it = runner.current_learning_iteration
    if RSL_RL_MAJOR < 6:
        return it
    return 0 if it is None else it + 1


def set_next_iteration(runner: OnPolicyRunner, it: int) -> None:
    runner.current_learning_iteration = it if RSL_RL_MAJOR < 6 else (None if it == 0 else it - 1)



def checkpoint_iteration(runner: OnPolicyRunner) -> int:
    """The ``iter`` a checkpoint saved now records, as rsl-rl 5.5 writes it: 0 before the first iteration."""
    it = runner.current_learning_iteration
    return 0 if it is None else it
