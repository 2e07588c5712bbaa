"""A progress line at every tenth of a long loop (play, evaluation), for runs that take minutes on a CPU."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path


class Progress:
    """``advance()`` once per iteration; prints '<label>: <done>/<total> <unit>, <elapsed> s' every tenth."""

    def __init__(self, total: int, label: str, unit: str = "steps", emit: Callable[[str], None] | None = None,
                 parts: int = 10) -> None:
        self.total, self.label, self.unit = total, label, unit
        self.emit = emit or (lambda line: print(line, flush=True))
        self.every = max(1, total // parts)
        self.done = 0
        self.start = time.perf_counter()

    def advance(self, n: int = 1) -> None:
        before, self.done = self.done, self.done + n
        if self.done // self.every > before // self.every or self.done == self.total:
            self.emit(f"{self.label}: {self.done}/{self.total} {self.unit}, {time.perf_counter() - self.start:.0f} s")


def seconds_since_process_start() -> float | None:
    """How long this process has run, imports included (Linux: from /proc; None elsewhere)."""
    try:
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        # Field 22 of /proc/self/stat, counted after the command name (which may hold spaces).
        start_ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None
    return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
