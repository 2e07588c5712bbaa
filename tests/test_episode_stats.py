"""The sync-free episode bookkeeping logs exactly what rsl-rl's own does."""

import torch
from rsl_rl.utils.logger import Logger

from legged_lab.tasks.episode_stats import defer_episode_bookkeeping


def _logger(num_envs):
    logger = Logger(log_dir=None, cfg={"algorithm": {}}, env_cfg={}, num_envs=num_envs, is_distributed=False,
                    gpu_world_size=1, gpu_global_rank=0, device="cpu")
    logger.writer = object()  # rsl-rl only keeps episode statistics while it has a writer
    return logger


def test_deferred_bookkeeping_matches_rsl_rl():
    torch.manual_seed(0)
    reference, deferred = _logger(6), _logger(6)
    defer_episode_bookkeeping(deferred)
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
