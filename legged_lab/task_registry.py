"""Task registry: a task name pairs an env class with an env config and a PPO config.

Built-in tasks are registered by the modules of ``legged_lab.configs`` (the top-level ``configs/``
folder); a user's own robot file registers its tasks the same way and is loaded with ``--config_file
my_robot.py`` (after the built-ins, so that a name it takes twice is an error, not silently replaced).

``TaskOptions`` is what a command line sets on top of a task's configs (worlds, device, seed, run names,
``--set`` overrides): ``get_cfgs`` applies it and ``make_env`` builds the task's env with it. What
happens to a task's runs (folders, the runner, checkpoints, loading a trained policy) is legged_lab.runs.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import difflib
import importlib
import importlib.util
import os
import sys
from pathlib import Path

import torch

from legged_lab.utils.config import apply_overrides
from legged_lab.utils.errors import UserError


class TaskError(UserError, LookupError):
    """Unknown task, a name registered twice, or a config file that cannot be loaded."""


@dataclasses.dataclass
class TaskSpec:
    name: str
    env_class: type
    env_cfg: object
    train_cfg: object
    config_file: Path | None = None  # the user's file that registered it (None: built in)


@dataclasses.dataclass(frozen=True)
class TaskOptions:
    """What a command line sets on top of a task's registered configs; None keeps the config's value.

    The scripts build it from their flags (``from_args``); other code passes the fields it needs."""

    device: str | None = None  # cpu, cuda or cuda:N; None: cuda:0 when present, else cpu
    num_envs: int | None = None  # None: the task's env.num_envs (env.num_envs_cpu on the CPU)
    seed: int | None = None  # the train config's seed, which also seeds the env
    overrides: tuple[str, ...] = ()  # KEY=VALUE config overrides (--set), applied after the fields above
    max_iterations: int | None = None
    experiment_name: str | None = None  # folder of the task's runs under log_root
    run_name: str | None = None  # suffix of a new run's folder
    load_run: str | None = None  # run to load, a folder name or path; "-1": the newest
    checkpoint: int | None = None  # checkpoint iteration to load; -1: the run's newest
    resume: bool = False  # training goes on from the loaded checkpoint
    log_root: str | os.PathLike | None = None  # None: logs/ under the working directory

    def __post_init__(self) -> None:
        object.__setattr__(self, "overrides", tuple(self.overrides))
        if self.load_run is not None:
            object.__setattr__(self, "load_run", str(self.load_run))

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> TaskOptions:
        """The options of a command line parsed with legged_lab.utils.cli.build_parser's flags."""
        return cls(device=args.device, num_envs=args.num_envs, seed=args.seed, overrides=args.set,
                   max_iterations=args.max_iterations, experiment_name=args.experiment_name, run_name=args.run_name,
                   load_run=args.load_run, checkpoint=args.checkpoint, resume=args.resume, log_root=args.log_root)

    @property
    def resolved_device(self) -> str:
        return self.device or default_device()

    def replace(self, **changes) -> TaskOptions:
        return dataclasses.replace(self, **changes)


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
        raise TaskError(f"config file {path} failed to import{_line_in(path, exc)}: {type(exc).__name__}: {exc}"
                        ) from exc
    finally:
        _loading_file = outer
    _LOADED_FILES.add(path)


def _line_in(path: Path, exc: BaseException) -> str:
    """", line N": the user's line that raised (a syntax error's own, else the last frame in the file)."""
    import traceback

    if isinstance(exc, SyntaxError) and exc.lineno:
        return f", line {exc.lineno}"
    lines = [frame.lineno for frame in traceback.extract_tb(exc.__traceback__) if Path(frame.filename) == path]
    return f", line {lines[-1]}" if lines else ""


def is_registered(name: str) -> bool:
    """Whether ``name`` is a task or an alias of one (no error, unlike ``resolve_name``)."""
    _load_builtins()
    return _ALIASES.get(name, name) in _TASKS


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


def get_cfgs(name: str, options: TaskOptions | None = None):
    """Fresh copies of a task's env and train configs (edits do not touch the registered ones), with
    ``options`` applied (``apply_options``) if given."""
    spec = get_task(name)
    env_cfg, train_cfg = copy.deepcopy(spec.env_cfg), copy.deepcopy(spec.train_cfg)
    if options is not None:
        apply_options(env_cfg, train_cfg, options)
    return env_cfg, train_cfg


def check_cfgs(name: str, env_cfg, train_cfg) -> None:
    """Every check of a task's configs that needs no robot: the env class's value rules and the train config as
    rsl-rl gets it. Tools call it before anything slow is built or anything is printed."""
    from legged_lab.envs.base.legged_robot_config import train_cfg_to_rsl_rl
    from legged_lab.utils.validation import check_values

    check_values(env_cfg, get_task(name).env_class.config_rules)
    train_cfg_to_rsl_rl(train_cfg)


def default_device() -> str:
    return "cuda:0" if torch.cuda.is_available() else "cpu"


def apply_options(env_cfg, train_cfg, options: TaskOptions) -> None:
    """Set the options' fields on both configs, then apply their ``--set`` overrides (which win)."""
    if options.num_envs is not None:
        env_cfg.env.num_envs = options.num_envs
    elif options.resolved_device == "cpu":
        env_cfg.env.num_envs = env_cfg.env.num_envs_cpu
    if options.seed is not None:
        train_cfg.seed = options.seed
    runner = train_cfg.runner
    for field in ("max_iterations", "experiment_name", "run_name", "load_run", "checkpoint"):
        if getattr(options, field) is not None:
            setattr(runner, field, getattr(options, field))
    if options.resume:
        runner.resume = True
    apply_overrides(env_cfg, train_cfg, list(options.overrides))


def make_env(name: str, options: TaskOptions | None = None, env_cfg=None, seed: int | None = None):
    """Create the task's environment on ``options.device``, with every random generator seeded first.
    Returns (env, env_cfg).

    Without ``env_cfg`` the configs are the task's with ``options`` applied. ``seed`` defaults to the run's: the
    train config's seed after ``options`` (``seed``, ``--set train.seed``) when the configs are built here, else
    ``options.seed`` or the task's registered seed."""
    spec = get_task(name)
    if env_cfg is None:
        env_cfg, train_cfg = get_cfgs(name, options)
        seed = train_cfg.seed if seed is None else seed
    if seed is None and options is not None:
        seed = options.seed
    set_seed(seed if seed is not None else spec.train_cfg.seed)
    device = options.resolved_device if options is not None else default_device()
    return spec.env_class(cfg=env_cfg, device=device), env_cfg


def set_seed(seed: int) -> None:
    import random

    import numpy as np

    from legged_lab.utils.validation import SEED, check_value

    check_value("seed", seed, SEED)  # one ConfigError, not numpy's ValueError

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
