"""The torch thread count the tools choose: one on a small CPU, the user's OMP_NUM_THREADS / MKL_NUM_THREADS
honoured, a GPU run and a large CPU left to torch."""

from __future__ import annotations

import pytest
import torch

from legged_lab.utils import hardware
from legged_lab.utils.cli import build_parser, parse_args


@pytest.fixture
def torch_threads():
    """Restores torch's thread count after the test."""
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def test_one_torch_thread_on_a_small_cpu_only_when_the_user_chose_none():
    assert hardware.torch_threads_for("cpu", 2, {}) == 1
    assert hardware.torch_threads_for("cpu", hardware.SMALL_CPU_CORES, {"OMP_NUM_THREADS": " "}) == 1  # blank: unset
    assert hardware.torch_threads_for("cpu", hardware.SMALL_CPU_CORES + 1, {}) is None  # torch's own choice
    assert hardware.torch_threads_for("cpu", 2, {"OMP_NUM_THREADS": "2"}) is None
    assert hardware.torch_threads_for("cpu", 2, {"MKL_NUM_THREADS": "2"}) is None
    assert hardware.torch_threads_for("cuda:0", 2, {}) is None


@pytest.mark.parametrize("variable", hardware.THREAD_VARIABLES)
def test_the_tools_set_one_thread_on_two_cores_and_keep_the_users_count(monkeypatch, torch_threads, variable):
    """Every tool parses its flags with parse_args, which sets the count: 1 on a 2-core CPU; with the user's
    variable set (torch read it at start-up, here set_num_threads(2) stands for that) the count stays."""
    monkeypatch.setattr(hardware, "available_cores", lambda: 2)
    for name in hardware.THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    torch.set_num_threads(2)
    parse_args(build_parser("a tool"), ["--device", "cpu"])
    assert torch.get_num_threads() == 1
    monkeypatch.setenv(variable, "2")
    torch.set_num_threads(2)
    parse_args(build_parser("a tool"), ["--device", "cpu"])
    assert torch.get_num_threads() == 2
