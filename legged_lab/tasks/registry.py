"""Task registry: a task name pairs an env class with an env config and a PPO config.

Built-in tasks are registered by the modules of ``legged_lab.configs`` (the top-level ``configs/``
folder); a user's own robot file registers its tasks the same way and is loaded with ``--config_file
my_robot.py`` (after the built-ins, so that a name it takes twice is an error, not silently replaced).
A run records the file that registered its task, so that play and evaluation find a user's task from
its run.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import importlib
import importlib.util
import json
import os
import re
import sys
from pathlib import Path

import torch

from legged_lab.envs.base.legged_robot_config import LeggedRobotCfgPPO, train_cfg_to_rsl_rl
from legged_lab.utils.config import apply_overrides, class_to_dict
from legged_lab.utils.errors import UserError

DEFAULT_LOG_ROOT = Path("logs")  # under the working directory; --log_root overrides


class TaskError(UserError, LookupError):
    """Unknown task, bad config file, or a run/checkpoint that cannot be found or loaded."""


@dataclasses.dataclass
class TaskSpec:
    name: str
    env_class: type
    env_cfg: object
    train_cfg: object
    config_file: Path | None = None  # the user's file that registered it (None: built in)


_TASKS: dict[str, TaskSpec] = {}
_ALIASES: dict[str, str] = {}
_BUILTINS_LOADED = False
_LOADED_FILES: set[Path] = set()
_loading_file: Path | None = None  # the user's config file being imported, if any


def register(name: str, env_class: type, env_cfg, train_cfg, aliases: tuple[str, ...] = (),
             override: bool = False) -> None:
    """Register a task. ``env_cfg``/``train_cfg`` may be config classes or instances. A name (or alias)
    already taken is a TaskError unless ``override=True``, which replaces that task."""
    _load_builtins()  # first, so that a name a user's file takes again is a clash, not silently replaced
    for taken in (name, *aliases):
        if (taken in _TASKS or taken in _ALIASES) and not override:
            owner = _TASKS[_ALIASES.get(taken, taken)].config_file
            raise TaskError(f"task '{taken}' is already registered (by {owner or 'the built-in configs'}); "
                            f"to replace it, pass register('{taken}', ..., override=True)")
    env_cfg = env_cfg() if isinstance(env_cfg, type) else env_cfg
    train_cfg = train_cfg() if isinstance(train_cfg, type) else train_cfg
    _ALIASES.pop(name, None)
    _TASKS[name] = TaskSpec(name, env_class, env_cfg, train_cfg, _loading_file)
    for alias in aliases:
        _TASKS.pop(alias, None)
        _ALIASES[alias] = name


def _load_builtins() -> None:
    global _BUILTINS_LOADED
    if not _BUILTINS_LOADED:
        _BUILTINS_LOADED = True
        importlib.import_module("legged_lab.configs")


def load_config_file(path: str | os.PathLike) -> None:
    """Import a user's Python file that calls ``register(...)`` (a robot outside the package), after the
    built-in tasks. A file already loaded is not imported again."""
    global _loading_file
    _load_builtins()
    path = Path(path).expanduser().resolve()
    if not path.is_file():
        raise TaskError(f"config file not found: {path} (pass --config_file path/to/my_robot.py)")
    if path in _LOADED_FILES:
        return
    spec = importlib.util.spec_from_file_location(f"legged_lab_user_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    outer, _loading_file = _loading_file, path
    try:
        spec.loader.exec_module(module)
    except UserError as exc:
        raise TaskError(f"config file {path}: {exc}") from exc
    except Exception as exc:
        raise TaskError(f"config file {path} failed to import: {type(exc).__name__}: {exc}") from exc
    finally:
        _loading_file = outer
    _LOADED_FILES.add(path)


def load_task_file_of_run(task: str, log_root: str | os.PathLike | None = None, experiment_name: str | None = None,
                          load_run: str | None = None) -> None:
    """For a task that no loaded file registers, load the config file its run recorded (the newest run
    trained for it, or ``load_run``). TaskError if that file is gone; nothing if no run names the task."""
    _load_builtins()
    if _ALIASES.get(task, task) in _TASKS:
        return
    root = Path(log_root or DEFAULT_LOG_ROOT)
    experiments = [root / experiment_name] if experiment_name else (
        [p for p in root.iterdir() if p.is_dir()] if root.is_dir() else [])
    recorded = []
    for run in (r for experiment in experiments if experiment.is_dir() for r in experiment.iterdir()):
        if load_run not in (None, "-1") and run.name != Path(str(load_run)).name:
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
        raise TaskError(f"unknown task '{task}': run {run} was trained with it from {config_file}, which is gone; "
                        "pass --config_file path/to/the/file.py")
    print(f"task '{task}': loading {config_file}, which run {run.name} was trained with")
    load_config_file(config_file)


def task_names() -> list[str]:
    _load_builtins()
    return sorted(_TASKS)


def resolve_name(name: str) -> str:
    _load_builtins()
    name = _ALIASES.get(name, name)
    if name not in _TASKS:
        names = sorted(_TASKS) + sorted(_ALIASES)
        near = difflib.get_close_matches(name, names, n=1)
        hint = f"did you mean '{near[0]}'? " if near else ""
        raise TaskError(f"unknown task '{name}'; {hint}registered tasks: {', '.join(sorted(_TASKS))}")
    return name


def get_task(name: str) -> TaskSpec:
    return _TASKS[resolve_name(name)]


def get_cfgs(name: str):
    """Fresh copies of a task's env and train configs (edits do not touch the registered ones)."""
    spec = get_task(name)
    return copy.deepcopy(spec.env_cfg), copy.deepcopy(spec.train_cfg)


def default_device() -> str:
    return "cuda:0" if torch.cuda.is_available() else "cpu"


def update_cfgs_from_args(env_cfg, train_cfg, args) -> None:
    """Apply the command-line flags (and ``--set key=value`` overrides) to both configs."""
    device = getattr(args, "device", None) or default_device()
    if getattr(args, "num_envs", None) is not None:
        env_cfg.env.num_envs = args.num_envs
    elif device == "cpu":
        env_cfg.env.num_envs = env_cfg.env.num_envs_cpu
    for flag in ("seed",):
        if getattr(args, flag, None) is not None:
            train_cfg.seed = getattr(args, flag)
    runner = train_cfg.runner
    for flag in ("max_iterations", "experiment_name", "run_name", "checkpoint"):
        if getattr(args, flag, None) is not None:
            setattr(runner, flag, getattr(args, flag))
    if getattr(args, "load_run", None) is not None:
        runner.load_run = str(args.load_run)
    if getattr(args, "resume", False):
        runner.resume = True
    apply_overrides(env_cfg, train_cfg, getattr(args, "set", None) or [])


def make_env(name: str, args=None, env_cfg=None, seed: int | None = None):
    """Create the task's environment, with every random generator seeded first. Returns (env, env_cfg).

    ``seed`` defaults to the run's: the train config's seed after ``args`` (``--seed``, ``--set train.seed``)
    when the configs are built here, else ``args.seed`` or the task's registered seed."""
    spec = get_task(name)
    if env_cfg is None:
        env_cfg, train_cfg = get_cfgs(name)
        if args is not None:
            update_cfgs_from_args(env_cfg, train_cfg, args)
        seed = train_cfg.seed if seed is None else seed
    device = (getattr(args, "device", None) if args is not None else None) or default_device()
    if seed is None:
        seed = getattr(args, "seed", None) if args is not None else None
    set_seed(seed if seed is not None else spec.train_cfg.seed)
    env = spec.env_class(cfg=env_cfg, device=device, headless=getattr(args, "headless", True))
    return env, env_cfg


def set_seed(seed: int) -> None:
    import random

    import numpy as np

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def experiment_dir(train_cfg, log_root: str | os.PathLike | None = None) -> Path:
    return Path(log_root or DEFAULT_LOG_ROOT) / train_cfg.runner.experiment_name


def checkpoints(run: Path) -> list[Path]:
    """A run's model_<iteration>.pt files, by iteration."""
    return sorted((p for p in run.glob("model_*.pt") if re.fullmatch(r"model_\d+\.pt", p.name)),
                  key=lambda p: int(p.stem.split("_")[1]))


def get_load_path(root: Path, load_run: str = "-1", checkpoint: int = -1) -> Path:
    """Path of a checkpoint: ``load_run`` -1 is the run whose newest checkpoint was written last, ``checkpoint``
    -1 the run's highest iteration."""
    if not root.is_dir():
        raise TaskError(f"no runs in {root}: train first (scripts/train.py --task=...), or pass --log_root")
    if str(load_run) == "-1":
        written = [(max(p.stat().st_mtime for p in models), run.name, run)
                   for run in root.iterdir() if run.is_dir() and (models := checkpoints(run))]
        if not written:
            raise TaskError(f"no run with a checkpoint in {root}: train first, or pass --load_run")
        run = max(written)[2]
    else:
        run = Path(load_run) if Path(load_run).is_dir() else root / str(load_run)
        if not run.is_dir():
            available = sorted(p.name for p in root.iterdir() if p.is_dir())
            raise TaskError(f"run '{load_run}' not found in {root}; available runs: {', '.join(available) or 'none'}")
    models = checkpoints(run)
    if not models:
        raise TaskError(f"run {run} has no model_*.pt checkpoint")
    if int(checkpoint) == -1:
        return models[-1]
    path = run / f"model_{int(checkpoint)}.pt"
    if not path.is_file():
        raise TaskError(f"checkpoint {path.name} not in {run}; available: {', '.join(p.name for p in models)}")
    return path


def save_configs(log_dir: Path, task: str, env_cfg, train_cfg, device: str, resumed_from: Path | None = None) -> None:
    """The resolved configs of a run, with its task, the user's config file that registered it, its device (the
    CUDA-only switches do nothing on a CPU) and the checkpoint it resumed from."""
    log_dir.mkdir(parents=True, exist_ok=True)
    (log_dir / "env_cfg.json").write_text(json.dumps(class_to_dict(env_cfg), indent=2, default=str))
    train = class_to_dict(train_cfg)
    train["task"] = task
    config_file = get_task(task).config_file
    train["config_file"] = str(config_file) if config_file else None
    train["device"] = device
    train["resumed_from"] = str(resumed_from.absolute()) if resumed_from else None
    (log_dir / "train_cfg.json").write_text(json.dumps(train, indent=2, default=str))


def make_alg_runner(env, name: str, args=None, train_cfg: LeggedRobotCfgPPO | None = None, log_root=None,
                    write_logs: bool = True):
    """Create the task's runner (``runs.Runner``, rsl-rl's OnPolicyRunner). Returns (runner, train_cfg, log_dir
    or None).

    Runs are written to ``<log_root>/<experiment>/<date_time>_<run_name>/``. With ``resume`` the newest (or
    named) checkpoint is loaded first, and the run goes on in a new folder that keeps the parent's run name
    (unless ``run_name`` is set) and records the checkpoint as ``resumed_from``. A checkpoint that cannot be
    loaded raises TaskError before anything is written.
    """
    from legged_lab.tasks.runs import Runner, new_run_dir, run_name_of

    if train_cfg is None:
        env_cfg_unused, train_cfg = get_cfgs(name)
        if args is not None:
            update_cfgs_from_args(env_cfg_unused, train_cfg, args)
    rsl_rl_cfg = train_cfg_to_rsl_rl(train_cfg)  # its errors come before anything is written
    log_root = log_root or (getattr(args, "log_root", None) if args is not None else None)
    root = experiment_dir(train_cfg, log_root)
    resume_path = None
    if train_cfg.runner.resume:
        resume_path = get_load_path(root, train_cfg.runner.load_run, train_cfg.runner.checkpoint)
        train_cfg.runner.run_name = train_cfg.runner.run_name or run_name_of(resume_path.parent)
    log_dir = new_run_dir(root, train_cfg.runner.run_name) if write_logs else None
    runner = Runner(env, rsl_rl_cfg, str(log_dir) if log_dir else None, device=str(env.device))
    if resume_path is not None:
        runner.resume_from(resume_path)
        print(f"resumed from {resume_path}: iteration {runner.next_iteration} is next")
    if log_dir is not None:
        save_configs(log_dir, resolve_name(name), env.cfg, train_cfg, str(env.device), resume_path)
    return runner, train_cfg, log_dir
