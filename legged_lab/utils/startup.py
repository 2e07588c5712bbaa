"""Where a training's start-up goes: the env's build in named phases (robot description, simulator, first
reset), the runner, and the one-off work of the first iteration on CUDA: each captured stage's first, eager
run (which loads Warp's kernels, or compiles them when the cache is empty) and its CUDA-graph capture.

Host wall times: Warp loads and compiles kernels, and records captures, on the host; the device work these
phases queue is small. train.py prints them (set-up after the env is built, the one-offs after the first
iteration); scripts/time_to_walk.py records them.
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Iterator

FIRST_RUNS = "first eager runs"  # of the captured stages: Warp's kernels load (or compile) here
CAPTURES = "CUDA-graph captures"


class StartupTimes:
    """Seconds per named phase, summed over the phase's occurrences, in the order first seen."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextlib.contextmanager
    def phase(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start

    def describe(self, names: list[str] | None = None) -> str:
        """'robot 0.31 s, simulator 0.52 s' for ``names`` (default: every phase) that were timed."""
        names = list(self.seconds) if names is None else [n for n in names if n in self.seconds]
        return format_phases({name: self.seconds[name] for name in names})


def format_phases(seconds: dict[str, float]) -> str:
    """{'robot': 0.314, 'first reset': 1.5} -> 'robot 0.31 s, first reset 1.50 s' (parse_phases reads it back)."""
    return ", ".join(f"{name} {s:.2f} s" for name, s in seconds.items())


def parse_phases(text: str) -> dict[str, float]:
    """The phases of a ``format_phases`` text: 'robot 0.31 s, first reset 0.20 s' -> {'robot': 0.31, ...}."""
    return {m["name"].strip(): float(m["s"]) for m in re.finditer(r"(?P<name>[^,]+?) (?P<s>[0-9.]+) s", text)}


STARTUP = StartupTimes()  # this process's
