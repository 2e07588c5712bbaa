"""Actuator logs: what drives were told and what they did, one row per physics step, as .npz or .csv.

A log holds J columns, each the time series of one drive (one joint of one robot; a log of several robots
has a column per joint and robot). In an ``.npz`` file (numpy.savez):

====================  ==========  =============================================================================
key                   shape       meaning
====================  ==========  =============================================================================
``target``            (T, J)      position target the drive received at this step, rad
``q``                 (T, J)      joint position measured at this step (before the torque acts), rad
``qd``                (T, J)      joint velocity measured at this step, rad/s
``tau``               (T, J)      torque the drive applied during this step, N m
``dt``                ()          s between rows (the physics step)
``joint_names``       (J,)        name of each column (str)
``episode_start``     (T, J)      optional, bool: the column's series starts anew at this row (the robot was
                                  reset or the recording resumed); the rows before it do not lead up to it
====================  ==========  =============================================================================

A ``.csv`` file holds the same: a header ``time,target/<name>,...,q/<name>,...,qd/<name>,...,tau/<name>,...``
(plus ``episode_start/<name>`` columns, 0 or 1, if any), one row per step; dt is the step of the time column.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from legged_lab.utils.errors import UserError

SIGNALS = ("target", "q", "qd", "tau")


class ActuatorLogError(UserError, ValueError):
    """An actuator log file is missing or not in the documented format (legged_lab.actuators.log)."""


@dataclasses.dataclass
class ActuatorLog:
    target: np.ndarray  # (T, J) rad
    q: np.ndarray  # (T, J) rad
    qd: np.ndarray  # (T, J) rad/s
    tau: np.ndarray  # (T, J) N m
    dt: float  # s between rows
    joint_names: list[str]  # (J,)
    episode_start: np.ndarray | None = None  # (T, J) bool, or None: every column is one series

    def __post_init__(self) -> None:
        self.joint_names = [str(n) for n in self.joint_names]
        shape = (self.target.shape[0], len(self.joint_names))
        for name in SIGNALS:
            value = np.asarray(getattr(self, name), dtype=np.float32)
            if value.ndim != 2 or value.shape != shape:
                raise ActuatorLogError(f"actuator log: {name} has shape {value.shape}, expected (T, J) = {shape} "
                                       "(J = the number of joint_names)")
            if not np.isfinite(value).all():
                raise ActuatorLogError(f"actuator log: {name} holds non-finite values")
            setattr(self, name, value)
        if self.episode_start is not None:
            self.episode_start = np.asarray(self.episode_start, dtype=bool)
            if self.episode_start.shape != shape:
                raise ActuatorLogError(f"actuator log: episode_start has shape {self.episode_start.shape}, "
                                       f"expected {shape}")
        if not self.dt > 0:
            raise ActuatorLogError(f"actuator log: dt must be positive, got {self.dt}")
        self.dt = float(self.dt)

    @property
    def num_steps(self) -> int:
        return self.target.shape[0]

    def starts(self) -> np.ndarray:
        """(T, J) bool: where each column's series starts, row 0 included."""
        starts = np.zeros(self.target.shape, dtype=bool) if self.episode_start is None else self.episode_start.copy()
        starts[0] = True
        return starts

    def save(self, path: str | Path) -> Path:
        """Write the log as ``.npz`` or ``.csv`` (by the file's suffix)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".csv":
            header = ["time"] + [f"{s}/{n}" for s in SIGNALS for n in self.joint_names]
            columns = [np.arange(self.num_steps) * self.dt] + [getattr(self, s) for s in SIGNALS]
            if self.episode_start is not None:
                header += [f"episode_start/{n}" for n in self.joint_names]
                columns.append(self.episode_start.astype(np.float32))
            table = np.column_stack([c.reshape(self.num_steps, -1) for c in columns])
            np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.7g")
        elif path.suffix == ".npz":
            arrays = {s: getattr(self, s) for s in SIGNALS}
            if self.episode_start is not None:
                arrays["episode_start"] = self.episode_start
            np.savez_compressed(path, dt=np.float64(self.dt), joint_names=np.array(self.joint_names), **arrays)
        else:
            raise ActuatorLogError(f"actuator log {path}: write a .npz or .csv file")
        return path

    @classmethod
    def load(cls, path: str | Path) -> ActuatorLog:
        """Read a ``.npz`` or ``.csv`` log in the format of this module's docstring."""
        path = Path(path)
        if not path.is_file():
            raise ActuatorLogError(f"actuator log not found: {path} (scripts/record_actuator_log.py writes one)")
        if path.suffix == ".csv":
            return cls._load_csv(path)
        if path.suffix != ".npz":
            raise ActuatorLogError(f"actuator log {path}: expected a .npz or .csv file")
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ActuatorLogError(f"actuator log {path} is not a readable .npz file ({exc})") from exc
        missing = [k for k in (*SIGNALS, "dt", "joint_names") if k not in data.files]
        if missing:
            raise ActuatorLogError(f"actuator log {path} lacks {', '.join(missing)} (see docs/actuator_networks.md)")
        return cls(*(data[s] for s in SIGNALS), dt=float(data["dt"]), joint_names=list(data["joint_names"]),
                   episode_start=data["episode_start"] if "episode_start" in data.files else None)

    @classmethod
    def _load_csv(cls, path: Path) -> ActuatorLog:
        with open(path) as f:
            header = f.readline().strip().split(",")
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        if header[0] != "time" or table.shape[1] != len(header) or len(table) < 2:
            raise ActuatorLogError(f"actuator log {path}: expected a header time,target/<joint>,...,tau/<joint> and "
                                   "at least two rows (see docs/actuator_networks.md)")
        kinds = [h.split("/", 1) for h in header[1:]]
        names = [n for kind, n in kinds if kind == "target"]
        columns = {}
        for kind in (*SIGNALS, "episode_start"):
            picked = [i + 1 for i, (k, _) in enumerate(kinds) if k == kind]
            if kind == "episode_start" and not picked:
                continue
            if [kinds[i - 1][1] for i in picked] != names:
                raise ActuatorLogError(f"actuator log {path}: the {kind}/<joint> columns do not name the joints of "
                                       "the target/<joint> columns in the same order")
            columns[kind] = table[:, picked]
        start = columns.pop("episode_start", None)
        return cls(**columns, dt=float(table[1, 0] - table[0, 0]), joint_names=names,
                   episode_start=None if start is None else start > 0.5)
