"""What a result was measured on, as result files record it: the card behind a device string, the versions
of the packages that set the speed, and the code's commit."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path

import torch

MEASURED_PACKAGES = ("torch", "warp-lang", "mujoco", "mujoco-warp", "rsl-rl-lib")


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
