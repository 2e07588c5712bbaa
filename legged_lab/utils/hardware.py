"""What a result was measured on, as result files record it: the card behind a device string, and the versions
of the packages that set the speed."""

from __future__ import annotations

import platform
from importlib import metadata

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
