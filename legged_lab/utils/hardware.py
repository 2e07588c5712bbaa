"""The machine a run uses and what it was measured on: the torch thread count the tools set on a small CPU, and,
as result files record them, the card behind a device string, the versions of the packages that set the speed
and the code's commit."""

from __future__ import annotations

import os
import platform
import subprocess
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path

import torch

MEASURED_PACKAGES = ("torch", "warp-lang", "mujoco", "mujoco-warp", "rsl-rl-lib")
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")  # the user's choice of torch's CPU threads
SMALL_CPU_CORES = 4  # a CPU of at most this many cores gets one torch thread


def available_cores() -> int:
    """The CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def torch_threads_for(device: str, cores: int, environ: Mapping[str, str]) -> int | None:
    """The torch CPU thread count a tool sets for a run on ``device``: 1 on a CPU of at most SMALL_CPU_CORES
    ``cores``, else None (torch's own choice). None as well when ``environ`` sets OMP_NUM_THREADS or
    MKL_NUM_THREADS (the user's choice, which torch has read) and on a GPU, where torch's CPU threads hardly work.
    Why one: the env step's Warp kernels run on the calling thread and PPO's tensors are small, so more threads
    win little, while on a few cores shared with another job torch's threads wait for each other at every op
    (an iteration several times slower)."""
    if any(environ.get(name, "").strip() for name in THREAD_VARIABLES) or not device.startswith("cpu"):
        return None
    return 1 if cores <= SMALL_CPU_CORES else None


def configure_torch_threads(device: str) -> int:
    """Set torch's CPU threads for a run on ``device`` as ``torch_threads_for`` chooses (the tools call this once
    after parsing their flags; a library user's own ``torch.set_num_threads`` is left alone); returns the count
    torch now uses."""
    threads = torch_threads_for(device, available_cores(), os.environ)
    if threads is not None:
        torch.set_num_threads(threads)
    return torch.get_num_threads()


def card_name(device: str) -> str:
    """The GPU's name for a CUDA device ("cuda", "cuda:1"), else the CPU's (``platform.processor()``, or "cpu")."""
    if device.startswith("cuda"):
        return torch.cuda.get_device_name(torch.device(device))
    return platform.processor() or "cpu"


def package_versions() -> dict[str, str | None]:
    """Python's version and each of MEASURED_PACKAGES' (None where one is not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for package in MEASURED_PACKAGES:
        try:
            out[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            out[package] = None
    return out


def source_commit(folder: Path | None = None) -> str:
    """The commit of the git checkout that holds ``folder`` (default: this package's), abbreviated, with
    "-dirty" when tracked files differ from it: what a result was measured with. "unknown" outside a checkout
    (an installed wheel) or without git."""
    folder = folder or Path(__file__).resolve().parent
    try:
        done = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], capture_output=True,
                              text=True, cwd=folder, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return done.stdout.strip() if done.returncode == 0 and done.stdout.strip() else "unknown"
