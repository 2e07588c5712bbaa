"""CUDA graphs: a stage of device work recorded once and replayed on every later call.

A graph replays the kernels of its capture on the memory they used then, so a stage reads and writes only
tensors that keep their memory: the env's state, the static inputs its arguments are copied into, the outputs
it returned during the capture. Rules every capture here follows:

- warm-up first: the stage runs eagerly before it is captured, which compiles every warp kernel and creates
  torch's lazily allocated state (neither can happen inside a capture);
- torch and warp share one stream (the Simulator makes warp's stream torch's current one), so a stage's torch
  ops and warp launches are recorded into one torch capture, which warp joins as an external capture (MuJoCo
  Warp's solver loop becomes a conditional node of the graph);
- Python's garbage collector is off during a capture: a collection could free memory the graph refers to;
- a capture that fails raises GraphCaptureError naming the stage and the switch that runs it eagerly (the
  usual cause is a host read in the stage); nothing falls back silently;
- a replay rewrites the outputs in place; callers that keep outputs across calls (rsl-rl keeps every step's
  observations and logs) get copies.

``CapturedStage`` is a stage of simulation work (the env step, the env reset, the benchmark's physics
stage): eager on its first call, captured on its second, replayed after. ``capture_training_step`` is torch's
recipe for a network's forward, backward and optimizer step (the PPO update), whose warm-up runs on a side
stream.
"""

from __future__ import annotations

import gc
from collections.abc import Callable
from typing import Any

import torch
import warp as wp
from tensordict import TensorDict

from legged_lab.utils.errors import GraphCaptureError
from legged_lab.utils.startup import CAPTURES, FIRST_RUNS, STARTUP


def capture(fn: Callable[[], Any], stage: str, switch: str | None, device: torch.device | str,
            warp_device=None) -> tuple[torch.cuda.CUDAGraph, Any]:
    """Record ``fn()`` as a CUDA graph; returns the graph and what ``fn`` returned (its outputs, which every
    replay rewrites). ``fn`` must have run eagerly before. With ``warp_device`` the capture runs on the current
    stream, which torch shares with warp, and warp joins it; without, on torch's own capture stream."""
    device = torch.device(device)  # rsl-rl's algorithms keep their device as a string
    graph = torch.cuda.CUDAGraph()
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        with STARTUP.phase(CAPTURES):
            if warp_device is None:
                with torch.cuda.graph(graph):
                    outputs = fn()
            else:
                with torch.cuda.graph(graph, stream=torch.cuda.current_stream(device)):
                    wp.capture_begin(device=warp_device, force_module_load=False, external=True)
                    try:
                        outputs = fn()
                    finally:
                        wp.capture_end(device=warp_device)
    except RuntimeError as exc:
        _release_random_generator(device)
        raise GraphCaptureError(stage, switch, exc) from exc
    finally:
        if gc_was_enabled:
            gc.enable()
    return graph, outputs


def _release_random_generator(device: torch.device) -> None:
    """A capture that fails ends before torch's CUDA generator leaves capture mode, and every later random op
    on the device would raise ("Offset increment outside graph capture"); a fresh copy of the generator's state
    (same seed and offset) leaves it usable for the eager env a user builds next."""
    generator = torch.cuda.default_generators[device.index if device.index is not None else torch.cuda.current_device()]
    generator.graphsafe_set_state(generator.clone_state())


def copy_outputs(outputs: Any) -> Any:
    """Fresh copies of a stage's outputs (tensors, TensorDicts, and dicts, tuples or lists of them)."""
    if isinstance(outputs, (torch.Tensor, TensorDict)):
        return outputs.clone()
    if isinstance(outputs, dict):
        return {key: copy_outputs(value) for key, value in outputs.items()}
    if isinstance(outputs, (tuple, list)):
        return type(outputs)(copy_outputs(value) for value in outputs)
    return outputs


class CapturedStage:
    """A stage that is a CUDA graph after its first call (on CUDA with ``enabled``; eager otherwise).

    ``stage_fn(*inputs)`` is the stage's device work and returns its outputs. The first call runs it eagerly
    on the caller's arguments (the warm-up); the second copies them into static input buffers shaped like
    ``inputs``, captures the stage on those and replays it; later calls copy and replay. A replayed call
    returns copies of the outputs (``copy_outputs``), an eager call the tensors the stage made.

    ``rebindable`` names attributes, as (object, name), that the stage reads and that a caller may replace by a
    new tensor (rsl-rl assigns ``env.episode_length_buf``): before a replay, a replaced tensor's values are
    copied into the tensor the graph reads, and that tensor is put back in the attribute.
    """

    def __init__(self, stage_fn: Callable[..., Any], stage: str, switch: str | None, device: torch.device, warp_device,
                 enabled: bool, inputs: tuple[torch.Tensor, ...] = (),
                 rebindable: tuple[tuple[object, str], ...] = ()) -> None:
        self.stage_fn = stage_fn
        self.stage, self.switch = stage, switch
        self.device, self.warp_device = device, warp_device
        self.enabled = enabled and device.type == "cuda"
        self.graph: torch.cuda.CUDAGraph | None = None
        self._inputs = tuple(torch.zeros_like(t) for t in inputs) if self.enabled else ()
        self._rebindable = rebindable
        self._bound: list[tuple[object, str, torch.Tensor]] = []  # the tensors the graph reads
        self._outputs: Any = None
        self._warmed_up = False

    def __call__(self, *args: torch.Tensor) -> Any:
        if not self.enabled:
            return self.stage_fn(*args)
        if self.graph is None:
            if not self._warmed_up:
                self._warmed_up = True
                with STARTUP.phase(FIRST_RUNS):
                    return self.stage_fn(*args)
            self._copy_inputs(args)
            self.graph, self._outputs = capture(lambda: self.stage_fn(*self._inputs), self.stage, self.switch,
                                                self.device, self.warp_device)
            self._bound = [(obj, name, getattr(obj, name)) for obj, name in self._rebindable]
        else:
            self._copy_inputs(args)
        for obj, name, tensor in self._bound:
            current = getattr(obj, name)
            if current is not tensor:
                tensor.copy_(current)
                setattr(obj, name, tensor)
        self.graph.replay()
        return copy_outputs(self._outputs)

    def _copy_inputs(self, args: tuple[torch.Tensor, ...]) -> None:
        for static, value in zip(self._inputs, args, strict=True):
            static.copy_(value)


def warm_up_on_side_stream(step: Callable[[], None], before_each: Callable[[], None], device: torch.device,
                           steps: int = 3) -> None:
    """Torch's warm-up for capturing a network's training step: a few calls on a side stream, which create
    the lazily allocated state of autograd, cuBLAS and the optimizer."""
    side = torch.cuda.Stream(device)
    side.wait_stream(torch.cuda.current_stream(device))
    with torch.cuda.stream(side):
        for _ in range(steps):
            before_each()
            step()
    torch.cuda.current_stream(device).wait_stream(side)


def capture_training_step(step: Callable[[], None], before_each: Callable[[], None], stage: str, switch: str | None,
                          device: torch.device, warmup_steps: int = 3) -> torch.cuda.CUDAGraph:
    """A CUDA graph of ``step()`` (torch's whole-network recipe): warm-up calls on a side stream, then
    ``before_each()`` (gradients to None, so that the graph's backward writes them afresh) and the capture. The
    warm-up calls change what ``step`` changes (weights, optimizer state): the caller restores them."""
    with STARTUP.phase(FIRST_RUNS):
        warm_up_on_side_stream(step, before_each, device, warmup_steps)
    before_each()
    graph, _ = capture(step, stage, switch, device)
    return graph
