"""The name of the card behind a device string, as result files record it."""

from __future__ import annotations

import platform

import torch


def card_name(device: str) -> str:
    """The GPU's name for a CUDA device ("cuda", "cuda:1"), else the CPU's (``platform.processor()``, or "cpu")."""
    if device.startswith("cuda"):
        return torch.cuda.get_device_name(torch.device(device))
    return platform.processor() or "cpu"
