"""Fitting actuator networks to actuator logs (legged_lab.actuators.log), for the "mlp" and "lstm" actuators.

One network serves every column of the log (all joints share it, as they do in the env). The log's last rows
(``validation_share``) are held out: the validation error is the torque error on them, computed the way the
actuator runs in the env (the LSTM steps through them one row at a time from a zero state at each series start).

The saved TorchScript file carries ``actuator.json`` (kind, history, dt, errors) for the actuators' load checks.
"""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import nn

from legged_lab.actuators.learned import METADATA_FILE
from legged_lab.actuators.log import ActuatorLog, ActuatorLogError


class ActuatorMLP(nn.Module):
    """walk-these-ways' actuator network: Softsign MLP, (batch, 2 H) position errors and velocities -> (batch, 1)."""

    def __init__(self, history: int, hidden_dims: tuple[int, ...] = (32, 32, 32)) -> None:
        super().__init__()
        layers, width = [], 2 * history
        for dim in hidden_dims:
            layers += [nn.Linear(width, dim), nn.Softsign()]
            width = dim
        layers.append(nn.Linear(width, 1))
        self.layers = nn.Sequential(*layers)
        # the log's input spread and torque scale, so that the network learns on values of order one
        self.register_buffer("input_scale", torch.ones(2 * history))
        self.register_buffer("output_scale", torch.ones(1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.layers(x * self.input_scale) * self.output_scale


class ActuatorLSTM(nn.Module):
    """legged_gym's ANYmal C actuator network: LSTM over (position error, velocity), then a linear torque head.

    ``forward(x, (h, c)) -> (torque, (h, c))``: x (batch, steps, 2), h and c (layers, batch, hidden), torque
    (batch, steps, 1).
    """

    def __init__(self, hidden: int = 8, layers: int = 2) -> None:
        super().__init__()
        self.lstm = nn.LSTM(2, hidden, num_layers=layers, batch_first=True)
        self.head = nn.Linear(hidden, 1)
        self.register_buffer("input_scale", torch.ones(2))
        self.register_buffer("output_scale", torch.ones(1))

    def forward(self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor]
                ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        y, (h, c) = self.lstm(x * self.input_scale, state)
        return self.head(y) * self.output_scale, (h, c)


def errors_and_velocities(log: ActuatorLog) -> tuple[np.ndarray, np.ndarray]:
    """(position error target - q, velocity), each (T, J): what the "lstm" actuator feeds its network."""
    return log.target - log.q, log.qd


def history_inputs(log: ActuatorLog, history: int) -> np.ndarray:
    """(T, J, 2 H) MLP inputs ``[e_t .. e_t-H+1, v_t .. v_t-H+1]`` with e = q - target (the "mlp" actuator's, after
    walk-these-ways); steps before a series start are zero, as in the env after a reset."""
    error, velocity = log.q - log.target, log.qd
    starts = log.starts()
    # rows since the series of each column started (0 at a start)
    since = np.zeros(starts.shape, dtype=np.int64)
    for t in range(1, log.num_steps):
        since[t] = np.where(starts[t], 0, since[t - 1] + 1)
    out = np.zeros((*error.shape, 2 * history), dtype=np.float32)
    for k in range(history):
        valid = since[k:] >= k
        out[k:, :, k] = np.where(valid, error[: log.num_steps - k], 0.0)
        out[k:, :, history + k] = np.where(valid, velocity[: log.num_steps - k], 0.0)
    return out


@dataclasses.dataclass
class Fit:
    net: nn.Module
    kind: str  # "mlp" or "lstm"
    history: int  # MLP history (1 for the LSTM)
    predicted: np.ndarray  # (T, J) torques the fitted network gives on the whole log, as the actuator runs
    split: int  # first validation row
    train_rms: float  # N m
    validation_rms: float  # N m

    def metadata(self, log: ActuatorLog) -> dict:
        return {"kind": self.kind, "history": self.history, "dt": log.dt, "train_rms": self.train_rms,
                "validation_rms": self.validation_rms}


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a, dtype=np.float64))))


def _split_row(log: ActuatorLog, validation_share: float) -> int:
    split = int(round(log.num_steps * (1.0 - validation_share)))
    return min(max(split, 1), log.num_steps - 1)


def _scales(log: ActuatorLog) -> tuple[float, float, float]:
    error, velocity = errors_and_velocities(log)
    return (1.0 / max(float(error.std()), 1e-6), 1.0 / max(float(velocity.std()), 1e-6),
            max(float(log.tau.std()), 1e-6))


def fit_mlp(log: ActuatorLog, history: int = 3, hidden_dims: tuple[int, ...] = (32, 32, 32), epochs: int = 30,
            batch_size: int = 1024, learning_rate: float = 3e-3, validation_share: float = 0.2, seed: int = 0,
            report: Callable[[str], None] = print) -> Fit:
    """Fit an ActuatorMLP to ``log`` (Adam on the mean squared torque error, the learning rate decaying to a tenth)."""
    torch.manual_seed(seed)
    split = _split_row(log, validation_share)
    inputs = torch.from_numpy(history_inputs(log, history))
    torques = torch.from_numpy(log.tau).unsqueeze(-1)
    x_train, y_train = inputs[:split].reshape(-1, 2 * history), torques[:split].reshape(-1, 1)
    x_val, y_val = inputs[split:].reshape(-1, 2 * history), torques[split:].reshape(-1, 1)
    net = ActuatorMLP(history, hidden_dims)
    error_scale, velocity_scale, torque_scale = _scales(log)
    net.input_scale.copy_(torch.tensor([error_scale] * history + [velocity_scale] * history))
    net.output_scale.fill_(torque_scale)
    optimizer = torch.optim.Adam(net.parameters(), lr=learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, epochs, eta_min=learning_rate / 10)
    generator = torch.Generator().manual_seed(seed)
    for epoch in range(epochs):
        net.train()
        order = torch.randperm(len(x_train), generator=generator)
        for start in range(0, len(order), batch_size):
            batch = order[start:start + batch_size]
            loss = torch.mean(((net(x_train[batch]) - y_train[batch]) / torque_scale) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        schedule.step()
        train_rms, val_rms = (_mlp_rms(net, x, y) for x, y in ((x_train, y_train), (x_val, y_val)))
        report(f"epoch {epoch + 1}/{epochs}: train {train_rms:.3f} N m, validation {val_rms:.3f} N m (RMS torque "
               "error)")
    predicted = predict_mlp(net, log, history)
    return Fit(net.eval(), "mlp", history, predicted, split, rms(predicted[:split] - log.tau[:split]),
               rms(predicted[split:] - log.tau[split:]))


@torch.no_grad()
def _mlp_rms(net: nn.Module, x: torch.Tensor, y: torch.Tensor) -> float:
    net.eval()
    squared = sum(float(((net(x[i:i + 65536]) - y[i:i + 65536]) ** 2).double().sum()) for i in range(0, len(x), 65536))
    return math.sqrt(squared / max(len(x), 1))


@torch.no_grad()
def predict_mlp(net: nn.Module, log: ActuatorLog, history: int) -> np.ndarray:
    """(T, J) torques of the MLP on every row of the log."""
    net.eval()
    x = torch.from_numpy(history_inputs(log, history)).reshape(-1, 2 * history)
    y = torch.cat([net(x[i:i + 65536]) for i in range(0, len(x), 65536)])
    return y.reshape(log.tau.shape).numpy()


def _sequences(log: ActuatorLog, rows: slice, length: int, warmup: int) -> tuple[torch.Tensor, ...]:
    """Windows of ``length`` rows of every column within ``rows`` that cross no series start: every ``length // 2``
    rows and at every series start. Returns inputs (n, length, 2), torques (n, length, 1) and the loss mask
    (n, length, 1): a window that begins at a series start starts where the actuator does (zero state after a
    reset), so all its rows count; in another one the first ``warmup`` rows do not (its zero state is not the
    actuator's there)."""
    error, velocity = errors_and_velocities(log)
    starts = log.starts()
    first, last = rows.start, rows.stop
    stride = max(1, length // 2)
    begins = set(range(first, last - length + 1, stride))
    begins |= set((np.flatnonzero(starts[first:last - length + 1].any(axis=1)) + first).tolist())
    xs, ys, masks = [], [], []
    for begin in sorted(begins):
        inside = starts[begin + 1:begin + length].any(axis=0)  # a start after the first row breaks the window
        keep = np.flatnonzero(~inside & (starts[begin] | ((begin - first) % stride == 0)))
        if keep.size == 0:
            continue
        window = slice(begin, begin + length)
        xs.append(np.stack((error[window][:, keep], velocity[window][:, keep]), axis=-1).transpose(1, 0, 2))
        ys.append(log.tau[window][:, keep].T[..., None])
        mask = np.ones((keep.size, length, 1), dtype=np.float32)
        mask[~starts[begin, keep], :warmup] = 0.0
        masks.append(mask)
    if not xs:
        raise ActuatorLogError(f"actuator log: no series of {length} rows without a restart in rows {first}..{last}; "
                               "record a longer log or fit with a shorter sequence length")
    return tuple(torch.from_numpy(np.concatenate(a)) for a in (xs, ys, masks))


def fit_lstm(log: ActuatorLog, hidden: int = 8, layers: int = 2, sequence_length: int = 64, warmup: int = 16,
             epochs: int = 30, batch_size: int = 64, learning_rate: float = 3e-3, validation_share: float = 0.2,
             seed: int = 0, report: Callable[[str], None] = print) -> Fit:
    """Fit an ActuatorLSTM on windows of ``sequence_length`` rows from a zero state (``_sequences``: windows at
    series starts, and others whose first ``warmup`` rows carry no loss)."""
    torch.manual_seed(seed)
    split = _split_row(log, validation_share)
    x_train, y_train, m_train = _sequences(log, slice(0, split), sequence_length, warmup)
    x_val, y_val, m_val = _sequences(log, slice(split, log.num_steps), sequence_length, warmup)
    net = ActuatorLSTM(hidden, layers)
    error_scale, velocity_scale, torque_scale = _scales(log)
    net.input_scale.copy_(torch.tensor([error_scale, velocity_scale]))
    net.output_scale.fill_(torque_scale)
    optimizer = torch.optim.Adam(net.parameters(), lr=learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, epochs, eta_min=learning_rate / 10)
    generator = torch.Generator().manual_seed(seed)

    def run(x: torch.Tensor) -> torch.Tensor:
        state = torch.zeros(layers, len(x), hidden)
        return net(x, (state, state.clone()))[0]

    def masked_rms(x: torch.Tensor, y: torch.Tensor, mask: torch.Tensor) -> float:
        return math.sqrt(float((((run(x) - y) ** 2) * mask).sum() / mask.sum()))

    for epoch in range(epochs):
        net.train()
        order = torch.randperm(len(x_train), generator=generator)
        for start in range(0, len(order), batch_size):
            batch = order[start:start + batch_size]
            squared = ((run(x_train[batch]) - y_train[batch]) / torque_scale) ** 2
            loss = (squared * m_train[batch]).sum() / m_train[batch].sum()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        schedule.step()
        with torch.no_grad():
            net.eval()
            train_rms = masked_rms(x_train[:4096], y_train[:4096], m_train[:4096])
            val_rms = masked_rms(x_val, y_val, m_val)
        report(f"epoch {epoch + 1}/{epochs}: train {train_rms:.3f} N m, validation {val_rms:.3f} N m (RMS torque "
               f"error on {sequence_length}-step windows)")
    predicted = predict_lstm(net, log)
    return Fit(net.eval(), "lstm", 1, predicted, split, rms(predicted[:split] - log.tau[:split]),
               rms(predicted[split:] - log.tau[split:]))


@torch.no_grad()
def predict_lstm(net: nn.Module, log: ActuatorLog) -> np.ndarray:
    """(T, J) torques of the LSTM stepping through the log one row at a time, its state zeroed at series starts
    (what the "lstm" actuator does in the env)."""
    net.eval()
    error, velocity = (torch.from_numpy(a) for a in errors_and_velocities(log))
    starts = torch.from_numpy(log.starts())
    layers, hidden = net.lstm.num_layers, net.lstm.hidden_size
    h = torch.zeros(layers, error.shape[1], hidden)
    c = torch.zeros_like(h)
    out = torch.empty_like(error)
    for t in range(log.num_steps):
        keep = (~starts[t]).float().view(1, -1, 1)
        y, (h, c) = net(torch.stack((error[t], velocity[t]), dim=-1).unsqueeze(1), (h * keep, c * keep))
        out[t] = y.view(-1)
    return out.numpy()


def save_network(fit: Fit, log: ActuatorLog, path: str | Path) -> Path:
    """The fitted network as TorchScript, with its metadata (METADATA_FILE)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():  # TorchScript is what the actuators load (legged_lab.actuators.learned)
        warnings.filterwarnings("ignore", category=DeprecationWarning, message=r".*torch\.jit")
        scripted = torch.jit.script(fit.net.cpu().eval())
        torch.jit.save(scripted, str(path), _extra_files={METADATA_FILE: json.dumps(fit.metadata(log))})
    return path
