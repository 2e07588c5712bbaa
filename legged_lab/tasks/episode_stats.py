"""rsl-rl's per-step episode bookkeeping without a host round trip per step.

rsl-rl's ``Logger.process_env_step`` finds the finished episodes with ``nonzero()`` and copies their
returns and lengths to the host at every env step, which stalls the CPU until the GPU has finished
that step, so the next step's launches cannot overlap with its physics. Here the per-step values stay
on the device and reach the host in one copy per iteration, just before rsl-rl logs them; the
numbers logged are the same (tests/test_episode_stats.py).
"""

from __future__ import annotations

import torch


def defer_episode_bookkeeping(logger) -> None:
    """Replace ``logger.process_env_step`` with a sync-free one and flush it in ``logger.log``."""
    if logger.cfg["algorithm"].get("rnd_cfg"):
        return  # RND keeps extra buffers: leave rsl-rl's own bookkeeping
    pending: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = []

    def process_env_step(rewards, dones, extras, intrinsic_rewards=None) -> None:
        if logger.writer is None:
            return
        if "episode" in extras:
            logger.ep_extras.append(extras["episode"])
        elif "log" in extras:
            logger.ep_extras.append(extras["log"])
        logger.cur_reward_sum += rewards
        logger.cur_episode_length += 1
        done = dones > 0
        pending.append((done, logger.cur_reward_sum.clone(), logger.cur_episode_length.clone()))
        logger.cur_reward_sum.masked_fill_(done, 0.0)
        logger.cur_episode_length.masked_fill_(done, 0.0)

    def flush() -> None:
        if not pending:
            return
        done = torch.stack([p[0] for p in pending])  # (steps, envs): row-major order = rsl-rl's order
        returns = torch.stack([p[1] for p in pending])[done]
        lengths = torch.stack([p[2] for p in pending])[done]
        pending.clear()
        logger.rewbuffer.extend(returns.cpu().tolist())
        logger.lenbuffer.extend(lengths.cpu().tolist())

    original_log = logger.log

    def log(*args, **kwargs):
        flush()
        return original_log(*args, **kwargs)

    logger.process_env_step = process_env_step
    logger.log = log
    logger.flush_episode_stats = flush
