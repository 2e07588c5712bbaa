"""CUDA graphs: a stage of device work recorded once and replayed on every later call.

A graph replays the kernels of its capture on the memory they used then, so a stage reads and writes only
tensors that keep their memory: the env's state, the static inputs its arguments are copied into, the outputs
it returned during the capture. Rules every capture here follows:

- warm-up first: the stage runs eagerly before it is captured, which compiles every warp kernel and creates
  torch's lazily allocated state (neither can happen inside a capture);
- torch and warp share one stream (the Simulator calls ``share_stream_with_warp``), so a stage's torch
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

What a graph reads, and so what may change between replays:

- a tensor's memory is read at every replay: a tensor attribute that callers replace keeps its first tensor
  (``StaticTensor``: rsl-rl assigns ``env.episode_length_buf``), and a module's buffers that an update replaces
  are put back (``keeping_buffers``: rsl-rl's normalizers, in the captured PPO update);
- a Python number is read once, at the capture. So every config value the env step reads after the env is
  built is either live, carried by a device tensor that a change of the config refreshes in place, or fixed,
  and setting it raises a ConfigError (``LiveValues``, with ``legged_lab.utils.config.seal``). The rule is the
  same on every device, so an env behaves alike on the CPU and on CUDA, captured or not.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Iterable
from typing import Any

import torch
import warp as wp
from tensordict import TensorDict

from legged_lab.utils.config import ConfigError, seal
from legged_lab.utils.errors import GraphCaptureError
from legged_lab.utils.startup import CAPTURES, FIRST_RUNS, STARTUP
from legged_lab.utils.validation import Allowed, check_value, get_by_path


def share_stream_with_warp(warp_device, device: torch.device) -> None:
    """Make warp's stream on ``warp_device`` torch's current stream on ``device`` (process-wide), so that torch
    ops and warp launches run in the order they are issued, eagerly and inside one captured graph alike."""
    torch.cuda.set_device(device)
    torch.cuda.set_stream(wp.stream_to_torch(wp.get_stream(warp_device)))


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
    """

    def __init__(self, stage_fn: Callable[..., Any], stage: str, switch: str | None, device: torch.device, warp_device,
                 enabled: bool, inputs: tuple[torch.Tensor, ...] = ()) -> None:
        self.stage_fn = stage_fn
        self.stage, self.switch = stage, switch
        self.device, self.warp_device = device, warp_device
        self.enabled = enabled and device.type == "cuda"
        self.graph: torch.cuda.CUDAGraph | None = None
        self._inputs = tuple(torch.zeros_like(t) for t in inputs) if self.enabled else ()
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
        else:
            self._copy_inputs(args)
        self.graph.replay()
        return copy_outputs(self._outputs)

    def _copy_inputs(self, args: tuple[torch.Tensor, ...]) -> None:
        for static, value in zip(self._inputs, args, strict=True):
            static.copy_(value)


def keeping_buffers(modules: Iterable[torch.nn.Module], update: Callable[[], Any]) -> None:
    """Run ``update()``, then put back every buffer of ``modules`` it replaced by a new tensor, with the new
    values copied in: a captured graph reads the buffers' first tensors (rsl-rl's normalizers assign new ones)."""
    before = [(m, name, buf) for m in modules for name, buf in m._buffers.items() if buf is not None]
    update()
    with torch.no_grad():
        for module, name, buf in before:
            new = module._buffers[name]
            if new is not buf:
                buf.copy_(new)
                module._buffers[name] = buf


class StaticTensor:
    """A tensor attribute that keeps its first tensor: assigning another one copies its values into it, so a
    captured graph, which reads the first tensor's memory, sees them (rsl-rl assigns
    ``env.episode_length_buf = torch.randint_like(...)`` after the env's graphs may have been captured)."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name, self.slot = name, f"_static_{name}"

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        try:
            return obj.__dict__[self.slot]
        except KeyError:
            raise AttributeError(self.name) from None

    def __set__(self, obj: Any, value: torch.Tensor) -> None:
        current = obj.__dict__.get(self.slot)
        if current is None:
            obj.__dict__[self.slot] = value
        elif value is not current:  # ``buf += 1`` assigns the same tensor back
            current.copy_(value)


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


# ---------------------------------------------------------------------------------------------
# config values a built env goes on reading
class LiveValues:
    """Which values of an env's config may change once the env is built, and the device tensors that carry them.

    A captured stage reads a Python number once, at its capture, and a tensor's memory at every replay. So
    every config value the env step reads after the build is one of:

    - live on the device: ``scalar(path)`` is a 0-d float32 tensor of a float value, and ``watch(paths,
      refresh)`` names values that ``refresh()`` turns into device tensors of the env's, updated in place;
      setting such a value on the config type-checks it, checks it against its rule (``rules``) and refreshes
      its tensors, so the next step, captured or not, reads the new value;
    - live on the host: ``host(*paths)`` names values read at every step outside the captured stages (pushes,
      the periodic checks, the viewer);
    - fixed: every other value. After ``seal()`` setting one raises a ConfigError naming it and the switch
      (``fix(path, why)`` gives a value a reason of its own).

    A path names a value or a whole section ("viewer"). The rule is the same on every device.
    """

    def __init__(self, cfg: Any, device: torch.device | str, switch: str = "sim.capture_env_step",
                 rules: Iterable[tuple[str, Allowed]] = ()) -> None:
        self.cfg, self.device, self.switch = cfg, torch.device(device), switch
        self._rules = dict(rules)
        self._scalars: dict[str, torch.Tensor] = {}
        self._refresh: dict[str, list[Callable[[], Any]]] = {}
        self._host: set[str] = set()
        self._fixed: dict[str, str] = {}

    def scalar(self, path: str) -> torch.Tensor:
        """The config number ``path`` as a 0-d float32 tensor on the env's device, refreshed in place whenever
        the value is set (one tensor per path)."""
        tensor = self._scalars.get(path)
        if tensor is None:
            value = get_by_path(self.cfg, path)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"{path}={value!r} is not a number: only a number is a device scalar")
            tensor = self._scalars[path] = torch.tensor(float(value), dtype=torch.float32, device=self.device)
            self.watch((path,), lambda: tensor.fill_(get_by_path(self.cfg, path)))
        return tensor

    def value(self, path: str) -> torch.Tensor | Any:
        """``scalar(path)`` for a float value; any other value as it is, which stays fixed."""
        tensor = self._scalars.get(path)
        if tensor is not None:
            return tensor
        current = get_by_path(self.cfg, path)
        return self.scalar(path) if isinstance(current, float) else current

    def watch(self, paths: Iterable[str], refresh: Callable[[], Any]) -> None:
        """Make ``paths`` live: ``refresh()`` runs after any of them is set (it rewrites, in place, the device
        tensors the env made from them)."""
        for path in paths:
            self._refresh.setdefault(path, []).append(refresh)

    def host(self, *paths: str) -> None:
        """Make ``paths`` live: values the env reads on the host at every step, outside its captured stages."""
        self._host.update(paths)

    def fix(self, path: str, why: str) -> None:
        """Keep ``path`` fixed, for ``why`` (a value that would otherwise be live)."""
        self._fixed[path] = why

    @property
    def live(self) -> list[str]:
        """The live paths (values or sections), sorted."""
        paths = set(self._refresh) | self._host
        return sorted(p for p in paths if not any(self._covers(fixed, p) for fixed in self._fixed))

    def seal(self) -> None:
        """From now on the rules above apply to every assignment to the config (legged_lab.utils.config.seal)."""
        seal(self.cfg, self)

    # the guard legged_lab.utils.config.seal calls
    def check(self, path: str) -> None:
        fixed = [p for p in self._fixed if self._covers(p, path)]
        if fixed or not any(self._covers(p, path) for p in (*self._refresh, *self._host)):
            why = self._fixed[fixed[0]] if fixed else f"the captured env step, {self.switch}, reads it once"
            raise ConfigError(f"{path} is fixed when the env is built ({why}): set it before building the env")

    def changed(self, path: str) -> None:
        rule = self._rules.get(path)
        if rule is not None:
            check_value(path, get_by_path(self.cfg, path), rule)
        for live, refreshes in self._refresh.items():
            if self._covers(live, path):
                for refresh in refreshes:
                    refresh()

    @staticmethod
    def _covers(section: str, path: str) -> bool:
        """``path`` is ``section`` or lies inside it (a value, or an entry of a list)."""
        return path == section or path.startswith(section + ".") or path.startswith(section + "[")
