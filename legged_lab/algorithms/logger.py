"""The runner's logger: rsl-rl's, with per-step episode bookkeeping that stays on the device, an ETA from
timed iterations only, the first iteration's one-off work (legged_lab.utils.startup), and a hook after each
iteration's log.

rsl-rl 5.5's ``Logger.process_env_step`` finds the finished episodes with ``nonzero()`` and copies their
returns and lengths to the host at every env step, which stalls the CPU until the GPU has finished
that step, so the next step's launches cannot overlap with its physics. Here the per-step values stay
on the device and reach the host in one copy per iteration, just before rsl-rl logs them; the
numbers logged are the same (tests/test_episode_stats.py). rsl-rl 6 defers them itself.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import re
from collections.abc import Callable

import torch

from legged_lab.algorithms.rsl_rl_compat import LOGGER_DEFERS_EPISODE_STATS, Logger
from legged_lab.utils.startup import CAPTURES, FIRST_RUNS, STARTUP, format_phases


class RunLogger(Logger):
    """rsl-rl's Logger; ``after_log`` (if set) is called once each iteration has been logged."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.after_log: Callable[[], None] | None = None
        # RND keeps extra buffers: it keeps rsl-rl's own bookkeeping
        self._defer = not LOGGER_DEFERS_EPISODE_STATS and not self.cfg["algorithm"].get("rnd_cfg")
        self._pending: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = []
        self._first_iteration_s = 0.0  # the first iteration's collection + learning time (see with_timed_eta)
        self._startup_before = dict(STARTUP.seconds)  # the env's set-up: its first reset ran a stage eagerly too

    def process_env_step(self, *args, **kwargs) -> None:
        if self._defer:
            self._process_env_step_deferred(*args, **kwargs)
        else:
            super().process_env_step(*args, **kwargs)

    def _process_env_step_deferred(self, rewards, dones, extras, intrinsic_rewards=None) -> None:
        """rsl-rl 5.5's process_env_step, the finished episodes kept on the device until flushed."""
        if self.writer is None:
            return
        if "episode" in extras:
            self.ep_extras.append(extras["episode"])
        elif "log" in extras:
            self.ep_extras.append(extras["log"])
        self.cur_reward_sum += rewards
        self.cur_episode_length += 1
        done = dones > 0
        self._pending.append((done, self.cur_reward_sum.clone(), self.cur_episode_length.clone()))
        self.cur_reward_sum.masked_fill_(done, 0.0)
        self.cur_episode_length.masked_fill_(done, 0.0)

    def flush_episode_stats(self) -> None:
        """Move the episodes finished since the last flush into rsl-rl's buffers (one host copy)."""
        if not self._pending:
            return
        done = torch.stack([p[0] for p in self._pending])  # (steps, envs): row-major order = rsl-rl's order
        returns = torch.stack([p[1] for p in self._pending])[done]
        lengths = torch.stack([p[2] for p in self._pending])[done]
        self._pending.clear()
        self.rewbuffer.extend(returns.cpu().tolist())
        self.lenbuffer.extend(lengths.cpu().tolist())

    def log(self, it, start_it, total_it, collect_time, learn_time, *args, **kwargs) -> None:
        self.flush_episode_stats()
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            super().log(it, start_it, total_it, collect_time, learn_time, *args, **kwargs)
        done = it + 1 - start_it
        if done == 1:
            self._first_iteration_s = collect_time + learn_time
        timed_s = self.tot_time - self._first_iteration_s
        text = with_timed_eta(printed.getvalue(), done, total_it - start_it - done, timed_s)
        print(text, end="", flush=True)
        if done == 1 and text:
            one_offs = {name: STARTUP.seconds.get(name, 0.0) - self._startup_before.get(name, 0.0)
                        for name in (FIRST_RUNS, CAPTURES)}
            if any(one_offs.values()):
                print(f"first iteration's one-off work: {format_phases(one_offs)} (Warp's kernels load, or compile, "
                      "in the first runs)", flush=True)
        if self.after_log is not None:
            self.after_log()


ETA_LINE = re.compile(r"^(\s*ETA: ).*$", re.MULTILINE)


def with_timed_eta(text: str, done: int, remaining: int, timed_s: float) -> str:
    """rsl-rl's printed log with its ETA line from the iterations after the first: the first one also compiles,
    captures the CUDA graphs and warms up, and rsl-rl's mean over all iterations overestimates the rest by it."""
    if remaining and done < 2:
        eta = "after the next iteration"
    else:
        eta = str(datetime.timedelta(seconds=int(timed_s / max(done - 1, 1) * remaining)))
    return ETA_LINE.sub(lambda m: m.group(1) + eta, text, count=1)
