"""Learned actuators: a network maps each joint's recent position error and velocity to its torque.

Both load a TorchScript file (``control.actuator_network``) and drive position targets (control_type "P"). One
network serves every joint: the worlds' joints form its batch.

- "mlp" (walk-these-ways' actuator network): input per joint ``[e_t, e_t-1, ..., e_t-H+1, v_t, ..., v_t-H+1]``,
  the position errors ``q - target`` (walk-these-ways' sign) and velocities of the last H =
  ``control.actuator_history`` physics steps, newest first, shape (batch, 2 H); output (batch, 1), the torque.
- "lstm" (legged_gym's ANYmal C actuator network): ``net(x, (h, c)) -> (torque, (h, c))`` with x = (batch, 1, 2)
  = (position error ``target - q``, legged_gym's sign; velocity) of this step and h, c = (layers, batch, hidden)
  the recurrent state of every world's joints, carried from one physics step to the next.

Each follows its source's conventions, so that their published networks run as they are.

scripts/train_actuator_net.py writes both kinds from a log of a drive (docs/actuator_networks.md). Their state is
preallocated and updated in place, so that the captured CUDA graph of the env step replays them; ``reset`` zeroes
it for the reset worlds only.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import torch

from legged_lab.actuators.base import JointDrive, TorchActuator, register_actuator
from legged_lab.actuators.torch_pd import require_position_control
from legged_lab.utils.config import ConfigError
from legged_lab.utils.paths import config_file_path

# extra file of a network saved by legged_lab.actuators.fitting: what it was fitted as (kind, history, dt, errors)
METADATA_FILE = "actuator.json"


def load_network(cfg, actuator: str, drive: JointDrive, device: torch.device) -> tuple[torch.jit.ScriptModule, Path]:
    """The TorchScript network ``control.actuator_network`` names, on ``device``, in eval mode. A network saved by
    legged_lab.actuators.fitting must have been fitted as this kind of actuator and at this physics step."""
    if not cfg.actuator_network:
        raise ConfigError(f"control.actuator={actuator!r} needs control.actuator_network, its TorchScript file "
                          "(scripts/train_actuator_net.py writes one)")
    path = config_file_path(cfg, "actuator_network")
    if not path.is_file():
        raise ConfigError(f"control.actuator_network: no such file {path} (give the TorchScript file of the "
                          "network, e.g. {LEGGED_LAB_ROOT}/resources/actuators/anymal_c_mlp.pt)")
    extra = {METADATA_FILE: ""}
    try:
        with warnings.catch_warnings():
            # recent torch deprecates TorchScript; it is the format actuator networks ship in (legged_gym's,
            # walk-these-ways') and the one the env step's CUDA graph replays
            warnings.filterwarnings("ignore", category=DeprecationWarning, message=r".*torch\.jit")
            net = torch.jit.load(str(path), map_location=device, _extra_files=extra)
    except (RuntimeError, ValueError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:200]
        raise ConfigError(f"control.actuator_network: {path} is not a TorchScript file ({first}); save the network "
                          "with torch.jit.save(torch.jit.script(net), path)") from exc
    meta = json.loads(extra[METADATA_FILE]) if extra[METADATA_FILE] else {}
    kind = meta.get("kind", actuator)
    if kind != actuator:
        raise ConfigError(f"control.actuator_network {path.name} is an {kind!r} network, but control.actuator="
                          f"{actuator!r}: set control.actuator={kind!r}")
    dt = meta.get("dt", drive.physics_dt)
    if abs(dt - drive.physics_dt) > 1e-6 * drive.physics_dt:
        raise ConfigError(f"control.actuator_network {path.name} was fitted to a log of {dt:g} s steps, but the "
                          f"physics step is sim.dt={drive.physics_dt:g} s: record and fit a log at sim.dt")
    net.eval()
    return net, path


def _lstm_shape(net: torch.jit.ScriptModule) -> tuple[int, int, int] | None:
    """(layers, hidden size, input size) of the nn.LSTM inside ``net``, from its parameters' names and shapes."""
    layers = {}
    for name, p in net.named_parameters():
        found = re.search(r"weight_hh_l(\d+)$", name)
        if found:
            layers[int(found.group(1))] = p
    if not layers:
        return None
    first_input = next(p for name, p in net.named_parameters() if name.endswith("weight_ih_l0"))
    return len(layers), int(layers[0].shape[1]), int(first_input.shape[1])


def _first_input_size(net: torch.jit.ScriptModule) -> int | None:
    """The input size of ``net``'s first linear layer (the first matrix among its parameters)."""
    return next((int(p.shape[1]) for p in net.parameters() if p.dim() == 2), None)


@register_actuator("mlp")
class MLPActuator(TorchActuator):
    """walk-these-ways' MLP over the last ``control.actuator_history`` position errors and velocities."""

    def __init__(self, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> None:
        super().__init__(drive, num_worlds, device, cfg)
        require_position_control(drive, "mlp")
        self.net, path = load_network(cfg, "mlp", drive, device)
        self.history = int(cfg.actuator_history)
        inputs = 2 * self.history
        expected = _first_input_size(self.net)
        if expected is not None and expected != inputs:
            hint = f"set control.actuator_history={expected // 2}" if expected % 2 == 0 else "retrain it"
            raise ConfigError(f"control.actuator_network {path.name} takes {expected} inputs per joint, but "
                              f"control.actuator_history={self.history} gives {inputs} (that many position errors "
                              f"and velocities): {hint}")
        try:
            with torch.no_grad():
                out = self.net(torch.zeros(2, inputs, device=device))
        except RuntimeError as exc:
            raise ConfigError(f"control.actuator_network {path.name} does not take (batch, {inputs}) inputs "
                              f"(control.actuator_history={self.history}): {str(exc).strip().splitlines()[0][:200]}"
                              ) from exc
        if not isinstance(out, torch.Tensor) or out.numel() != 2:
            raise ConfigError(f"control.actuator_network {path.name} must return one torque per joint, shape "
                              "(batch, 1); for an LSTM network set control.actuator='lstm'")
        # (world, joint, [errors, velocities], step): one row per joint is the network's input, newest step first
        self._inputs = torch.zeros(num_worlds, len(drive.names), 2, self.history, device=device)

    def compute(self, target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        self._inputs[..., 1:] = self._inputs[..., :-1].clone()
        self._inputs[..., 0, 0] = q - target
        self._inputs[..., 1, 0] = qd
        with torch.no_grad():
            tau = self.net(self._inputs.view(-1, 2 * self.history))
        return tau.view(self.target.shape)

    def reset(self, mask: torch.Tensor) -> None:
        super().reset(mask)
        self._inputs.masked_fill_(mask.view(-1, 1, 1, 1), 0.0)


@register_actuator("lstm")
class LSTMActuator(TorchActuator):
    """legged_gym's ANYmal C actuator network: an LSTM over (position error, velocity), state per world and joint."""

    def __init__(self, drive: JointDrive, num_worlds: int, device: torch.device, cfg) -> None:
        super().__init__(drive, num_worlds, device, cfg)
        require_position_control(drive, "lstm")
        self.net, path = load_network(cfg, "lstm", drive, device)
        shape = _lstm_shape(self.net)
        if shape is None:
            raise ConfigError(f"control.actuator_network {path.name} holds no LSTM (no weight_hh_l0 parameter); "
                              "for an MLP network set control.actuator='mlp'")
        layers, hidden, inputs = shape
        if inputs != 2:
            raise ConfigError(f"control.actuator_network {path.name} takes {inputs} inputs per joint; the 'lstm' "
                              "actuator gives 2 (position error, velocity)")
        batch = num_worlds * len(drive.names)
        self._h = torch.zeros(layers, batch, hidden, device=device)
        self._c = torch.zeros(layers, batch, hidden, device=device)
        try:
            with torch.no_grad():
                out, (h, c) = self.net(torch.zeros(batch, 1, 2, device=device), (self._h, self._c))
        except (RuntimeError, ValueError, TypeError) as exc:
            raise ConfigError(f"control.actuator_network {path.name} must be called as net(x, (h, c)) -> "
                              f"(torque, (h, c)) with x of shape (batch, 1, 2), h and c ({layers}, batch, {hidden}): "
                              f"{str(exc).strip().splitlines()[0][:200]}") from exc
        if out.numel() != batch or h.shape != self._h.shape or c.shape != self._c.shape:
            raise ConfigError(f"control.actuator_network {path.name} must return one torque per joint and a state "
                              f"of the shape it was given ({layers}, batch, {hidden})")

    def compute(self, target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        x = torch.stack((target - q, qd), dim=-1).view(-1, 1, 2)
        with torch.no_grad():
            tau, (h, c) = self.net(x, (self._h, self._c))
        self._h.copy_(h)
        self._c.copy_(c)
        return tau.reshape(self.target.shape)

    def reset(self, mask: torch.Tensor) -> None:
        super().reset(mask)
        per_world = mask.view(1, -1, 1, 1)  # state (layers, world * joint, hidden) seen as (layers, world, joint, ...)
        self._h.view(self._h.shape[0], self.num_worlds, -1, self._h.shape[2]).masked_fill_(per_world, 0.0)
        self._c.view(self._c.shape[0], self.num_worlds, -1, self._c.shape[2]).masked_fill_(per_world, 0.0)
