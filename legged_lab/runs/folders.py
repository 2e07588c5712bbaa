"""Run folders: where a task's runs live, how a new one is named, which checkpoint to load, and the
configs (with the task and the user's config file that registered it) that each run records.

Runs are ``<log_root>/<experiment>/<date>_<time>_<run_name>/`` holding ``model_<iteration>.pt``,
tensorboard events and ``env_cfg.json`` / ``train_cfg.json``.
"""

from __future__ import annotations

import json
import os
import re
from datetime import datetime
from pathlib import Path

from legged_lab import task_registry
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.config import class_to_dict
from legged_lab.utils.errors import UserError

DEFAULT_LOG_ROOT = Path("logs")  # under the working directory; --log_root overrides
RUN_STAMP = re.compile(r"\d{4}-\d{2}-\d{2}_\d{2}-\d{2}-\d{2}(?:_(?P<name>.*?))?(?:__\d+)?")
CHECKPOINT_NAME = re.compile(r"model_(?P<iteration>\d+)\.pt")


class RunError(UserError, LookupError):
    """A run or checkpoint that cannot be found or loaded, or a run of another task."""


def _check_folder_name(field: str, name: str, flag: str) -> None:
    """``name`` is one folder below its parent: a path in it could reach, and overwrite, another run."""
    text = str(name)
    if not text or text in (".", "..") or "/" in text or "\\" in text:
        raise RunError(f"{field}={text!r} is not a folder name (one name, no '/', not '.' or '..'): "
                       f"pass {flag} a plain name")


def experiment_dir(train_cfg, log_root: str | os.PathLike | None = None) -> Path:
    root = Path(log_root or DEFAULT_LOG_ROOT)
    if root.exists() and not root.is_dir():
        raise RunError(f"the log root {root} is a file, not a folder: pass --log_root a folder")
    _check_folder_name("runner.experiment_name", train_cfg.runner.experiment_name, "--experiment_name")
    return root / train_cfg.runner.experiment_name


def new_run_dir(root: Path, run_name: str = "") -> Path:
    """``<root>/<date>_<time>_<run_name>``, with ``__N`` appended if that folder exists (not created here)."""
    if run_name:
        _check_folder_name("runner.run_name", run_name, "--run_name")
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    run_dir = root / (f"{stamp}_{run_name}" if run_name else stamp)
    suffix = 1
    while run_dir.exists():  # never write into an existing run
        run_dir = run_dir.with_name(f"{run_dir.name.split('__')[0]}__{suffix}")
        suffix += 1
    return run_dir


def run_name_of(run_dir: Path) -> str:
    """The run name a run folder was made with: its train_cfg.json's, else its folder name after the date stamp."""
    try:
        return str(json.loads((run_dir / "train_cfg.json").read_text())["runner"]["run_name"] or "")
    except (OSError, ValueError, KeyError, TypeError):
        match = RUN_STAMP.fullmatch(run_dir.name)
        return (match.group("name") or "") if match else run_dir.name


def checkpoint_name(iteration: int) -> str:
    """The file name of the checkpoint saved after ``iteration``: 'model_<iteration>.pt'."""
    return f"model_{int(iteration)}.pt"


def checkpoint_iteration(path: str | os.PathLike) -> int:
    """The iteration in a checkpoint's file name ('.../model_250.pt' -> 250); ValueError for another name."""
    match = CHECKPOINT_NAME.fullmatch(Path(path).name)
    if match is None:
        raise ValueError(f"{Path(path).name!r} is not a checkpoint name (model_<iteration>.pt)")
    return int(match["iteration"])


def checkpoints(run: Path) -> list[Path]:
    """A run's model_<iteration>.pt files, by iteration."""
    return sorted((p for p in run.glob("model_*.pt") if CHECKPOINT_NAME.fullmatch(p.name)), key=checkpoint_iteration)


def get_load_path(root: Path, load_run: str = "-1", checkpoint: int = -1) -> Path:
    """Path of a checkpoint: ``load_run`` -1 is the run whose newest checkpoint was written last, ``checkpoint``
    -1 the run's highest iteration. A ``load_run`` that is a folder's path is that run, wherever it lies."""
    if str(load_run) != "-1" and Path(load_run).is_dir():
        run = Path(load_run)
    elif not root.is_dir():
        raise RunError(f"no runs in {root}: train first (scripts/train.py --task=...), or pass --log_root")
    elif str(load_run) == "-1":
        written = [(max(p.stat().st_mtime for p in models), run.name, run)
                   for run in root.iterdir() if run.is_dir() and (models := checkpoints(run))]
        if not written:
            raise RunError(f"no run with a checkpoint in {root}: train first, or pass --load_run")
        run = max(written)[2]
    else:
        run = root / str(load_run)
        if not run.is_dir():
            available = sorted(p.name for p in root.iterdir() if p.is_dir())
            raise RunError(f"run '{load_run}' not found in {root}; available runs: {', '.join(available) or 'none'}")
    models = checkpoints(run)
    if not models:
        raise RunError(f"run {run} has no model_*.pt checkpoint")
    if int(checkpoint) == -1:
        return models[-1]
    path = run / checkpoint_name(checkpoint)
    if not path.is_file():
        raise RunError(f"checkpoint {path.name} not in {run}; available: {', '.join(p.name for p in models)}")
    return path


def config_record(cfg) -> dict:
    """A config as a run's env_cfg.json and train_cfg.json record it: plain JSON values, others as their str."""
    return json.loads(json.dumps(class_to_dict(cfg), default=str))


def save_configs(log_dir: Path, task: str, env_cfg, train_cfg, device: str, resumed_from: Path | None = None) -> None:
    """The resolved configs of a run, with its task, the user's config file that registered it, its device (the
    CUDA-only switches do nothing on a CPU) and the checkpoint it resumed from."""
    log_dir.mkdir(parents=True, exist_ok=True)
    (log_dir / "env_cfg.json").write_text(json.dumps(config_record(env_cfg), indent=2))
    train = config_record(train_cfg)
    train["task"] = task
    config_file = task_registry.get_task(task).config_file
    train["config_file"] = str(config_file) if config_file else None
    train["device"] = device
    train["resumed_from"] = str(resumed_from.absolute()) if resumed_from else None
    (log_dir / "train_cfg.json").write_text(json.dumps(train, indent=2))


def load_task_file_of_run(task: str, options: TaskOptions) -> None:
    """For a task that no loaded file registers, load the config file its run recorded (the newest run under
    ``options.log_root`` trained for it, or ``options.load_run``). RunError if that file is gone; nothing if no
    run names the task."""
    if task_registry.is_registered(task):
        return
    root = Path(options.log_root or DEFAULT_LOG_ROOT)
    experiments = [root / options.experiment_name] if options.experiment_name else (
        [p for p in root.iterdir() if p.is_dir()] if root.is_dir() else [])
    recorded = []
    for run in (r for experiment in experiments if experiment.is_dir() for r in experiment.iterdir()):
        if options.load_run not in (None, "-1") and run.name != Path(options.load_run).name:
            continue
        try:
            saved = json.loads((run / "train_cfg.json").read_text())
        except (OSError, ValueError):
            continue
        if isinstance(saved, dict) and saved.get("task") == task and saved.get("config_file"):
            recorded.append(((run / "train_cfg.json").stat().st_mtime, run, Path(saved["config_file"])))
    if not recorded:
        return
    _, run, config_file = max(recorded)
    if not config_file.is_file():
        raise RunError(f"unknown task '{task}': run {run} was trained with it from {config_file}, which is gone; "
                       "pass --config_file path/to/the/file.py")
    print(f"task '{task}': loading {config_file}, which run {run.name} was trained with")
    task_registry.load_config_file(config_file)
