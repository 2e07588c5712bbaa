"""A progress line with the time left at every tenth of a long loop (play, evaluation, dof_test's video, sim2sim),
for runs that take minutes on a CPU."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path


class Progress:
    """``advance()`` once per iteration; every tenth prints '<label>: <done>/<total> <unit>, <elapsed> s, about
    <remaining> s left' (the remaining time at the mean pace so far), and '..., done' at the end."""

    def __init__(self, total: int, label: str, unit: str = "steps", emit: Callable[[str], None] | None = None,
                 parts: int = 10, clock: Callable[[], float] = time.perf_counter) -> None:
        self.total, self.label, self.unit = total, label, unit
        self.emit = emit or (lambda line: print(line, flush=True))
        self.every = max(1, total // parts)
        self.done = 0
        self.clock = clock
        self.start = clock()

    def advance(self, n: int = 1) -> None:
        before, self.done = self.done, self.done + n
        if self.done // self.every > before // self.every or self.done == self.total:
            elapsed = self.clock() - self.start
            left = "done" if self.done >= self.total else \
                f"about {elapsed * (self.total - self.done) / self.done:.0f} s left"
            self.emit(f"{self.label}: {self.done}/{self.total} {self.unit}, {elapsed:.0f} s, {left}")


def seconds_since_process_start() -> float | None:
    """How long this process has run, imports included (Linux: from /proc; None elsewhere)."""
    try:
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        # Field 22 of /proc/self/stat, counted after the command name (which may hold spaces).
        start_ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None
    return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
