"""Command-line flags shared by the scripts (legged_gym's names), checked value types, and the one-line
error exit."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from legged_lab.utils.errors import UserError
from legged_lab.utils.hardware import configure_torch_threads
from legged_lab.utils.validation import check_device


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose mistakes (an unknown flag, a missing or ill-typed value) are one line and exit 2. A flag
    must be spelled out: argparse's prefix matching took ``--num_env 2`` for ``--num_envs``."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, allow_abbrev=False, **kwargs)

    def error(self, message: str) -> NoReturn:
        fail(f"{message} (see {self.prog} --help)")


def _checked(kind: type, test: Callable, text: str) -> Callable[[str], int | float]:
    """An argparse ``type`` that parses ``kind`` and refuses a value ``test`` rejects, NaN and inf included."""
    def parse(value: str):
        try:
            number = kind(value)
        except ValueError:
            number = None
        if number is None or not math.isfinite(number) or not test(number):
            raise argparse.ArgumentTypeError(f"{value!r} is not {text}")
        return number

    parse.__name__ = text
    return parse


positive_int = _checked(int, lambda v: v >= 1, "an integer >= 1")
non_negative_int = _checked(int, lambda v: v >= 0, "an integer >= 0")
positive_float = _checked(float, lambda v: v > 0, "a number > 0")
non_negative_float = _checked(float, lambda v: v >= 0, "a number >= 0")
finite_float = _checked(float, lambda v: True, "a finite number")
open_share = _checked(float, lambda v: 0 < v < 1, "a number in (0, 1)")


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def output_file(*suffixes: str) -> Callable[[str], Path]:
    """An argparse ``type`` for a file to write: one of ``suffixes``, and not an existing folder."""
    def parse(value: str) -> Path:
        path = Path(value)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{value} is a folder: name a {' or '.join(suffixes)} file")
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{value}: name a {' or '.join(suffixes)} file")
        return path

    parse.__name__ = "output file"
    return parse


def output_folder(value: str) -> Path:
    """An argparse ``type`` for a folder to write into: not an existing file."""
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{value} is a file: name a folder")
    return path


TRAINING_FLAGS = ("--resume", "--run_name", "--max_iterations")  # what only train.py does
LOADING_FLAGS = ("--experiment_name", "--load_run", "--checkpoint", "--log_root")  # which run's checkpoint


def build_parser(description: str, default_task: str = "anymal_flat",
                 without: tuple[str, ...] = ()) -> argparse.ArgumentParser:
    """legged_gym's flags, less those in ``without`` (a script offers only the flags it uses: a flag it ignored
    would be a silent mistake); the options of an omitted flag keep their defaults."""
    p = ArgumentParser(description=description)

    def add(flag: str, **kwargs) -> None:
        if flag in without:
            p.set_defaults(**{flag[2:]: False if kwargs.get("action") == "store_true" else None})
        else:
            p.add_argument(flag, **kwargs)

    add("--task", default=default_task, help="registered task name (see --list_tasks)")
    add("--list_tasks", action="store_true", help="print the registered tasks and exit")
    add("--config_file", action="append", default=[],
        help="a Python file of your own that registers tasks (repeatable)")
    add("--resume", action="store_true", help="resume training from a checkpoint")
    add("--experiment_name", type=str, help="folder under logs/ (default: the task's)")
    add("--run_name", type=str, help="suffix of the run folder")
    add("--load_run", type=str, help="run folder to load; -1 = newest")
    add("--checkpoint", type=int, help="checkpoint number to load; -1 = newest")
    add("--headless", action="store_true",
        help="no viewer window: play.py records a video and plots, train.py trains without drawing")
    add("--num_envs", type=int, help="number of parallel worlds")
    add("--seed", type=int, help="random seed")
    add("--max_iterations", type=int, help="training iterations")
    add("--device", type=str, help="cpu, cuda or cuda:N (default: cuda when present)")
    add("--log_root", type=str, help="root folder of the runs (default: logs/ under the working directory)")
    add("--set", action="append", default=[], metavar="KEY=VALUE",
        help="override any config field by dotted path, e.g. --set rewards.scales.torques=-1e-4")
    return p


def parse_args(parser: argparse.ArgumentParser, argv=None) -> argparse.Namespace:
    from legged_lab import task_registry

    args = parser.parse_args(argv)
    run_or_exit(lambda: [task_registry.load_config_file(f) for f in args.config_file])
    if args.list_tasks:
        print("\n".join(task_registry.task_names()))
        sys.exit(0)
    if args.device is not None:
        run_or_exit(lambda: check_device(args.device))
    configure_torch_threads(args.device or task_registry.default_device())
    return args


def fail(message: str, code: int = 2) -> None:
    print(f"error: {message}", file=sys.stderr)
    sys.exit(code)


def run_or_exit(fn: Callable):
    """Run fn; a user error (bad task, key, file, checkpoint) becomes one line on stderr and exit 2.
    Any other exception is a bug: it propagates with its traceback (exit 1)."""
    try:
        return fn()
    except UserError as exc:
        message = exc.args[0] if exc.args else str(exc)
        fail(str(message))
