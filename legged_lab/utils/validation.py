"""Checks of what the user gives before anything is built from it: config values and the device.

A config's rules are a table of (dotted field path, what the value may be), run once where the config is
resolved (an env's ``config_rules`` when it is built, the train config's in ``train_cfg_to_rsl_rl``). A value
outside its range is one ConfigError naming the field, the value and what is allowed, instead of a shape
error or a warp traceback deep in the set-up, or a simulation that runs and silently means something else.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from collections.abc import Callable, Iterable
from typing import Any

from legged_lab.utils.config import ConfigError

_MISSING = object()


@dataclasses.dataclass(frozen=True)
class Allowed:
    """What a config value may be: a test, and its description for the error message."""

    text: str
    test: Callable[[Any], bool]


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_vector(value: Any, size: int) -> bool:
    return isinstance(value, (list, tuple)) and len(value) == size and all(_is_number(v) for v in value)


POSITIVE_INT = Allowed("an integer >= 1", lambda v: _is_int(v) and v >= 1)
NON_NEGATIVE_INT = Allowed("an integer >= 0", lambda v: _is_int(v) and v >= 0)
POSITIVE = Allowed("a number > 0", lambda v: _is_number(v) and v > 0)
SEED = Allowed("an integer in [0, 2**32 - 1]", lambda v: _is_int(v) and 0 <= v < 2**32)  # numpy's range
NON_NEGATIVE = Allowed("a number >= 0", lambda v: _is_number(v) and v >= 0)
FRACTION = Allowed("a number in [0, 1]", lambda v: _is_number(v) and 0 <= v <= 1)
SHARE = Allowed("a number in (0, 1]", lambda v: _is_number(v) and 0 < v <= 1)
VECTOR3 = Allowed("a list of 3 numbers (x, y, z)", lambda v: _is_vector(v, 3))
QUATERNION = Allowed("a list of 4 numbers (w, x, y, z), not all 0",
                     lambda v: _is_vector(v, 4) and any(c != 0 for c in v))
RANGE = Allowed("a list [low, high] of 2 numbers with low <= high", lambda v: _is_vector(v, 2) and v[0] <= v[1])
NON_NEGATIVE_RANGE = Allowed("a list [low, high] of 2 numbers with 0 <= low <= high",
                             lambda v: _is_vector(v, 2) and 0 <= v[0] <= v[1])
SOLREF = Allowed("a list [time constant, damping ratio] of 2 numbers > 0",
                 lambda v: _is_vector(v, 2) and v[0] > 0 and v[1] > 0)
POSITIVE_INTS = Allowed("a list of integers >= 1",
                        lambda v: isinstance(v, (list, tuple)) and all(_is_int(n) and n >= 1 for n in v))


def non_negative_shares(max_list: int) -> Allowed:
    """A {name: share >= 0} dict, or a positional list of at most ``max_list`` shares >= 0; some share > 0."""
    def test(v: Any) -> bool:
        values = list(v.values()) if isinstance(v, dict) else v
        return (isinstance(values, (list, tuple)) and (isinstance(v, dict) or len(values) <= max_list)
                and all(_is_number(c) and c >= 0 for c in values) and any(c > 0 for c in values))

    return Allowed(f"a {{name: share >= 0}} dict, or a list of at most {max_list} shares >= 0, with a share > 0", test)


def one_of(*values: Any) -> Allowed:
    return Allowed(f"one of {', '.join(map(repr, values))}",
                   lambda v: not isinstance(v, bool) and any(v == x for x in values))


def optional(allowed: Allowed) -> Allowed:
    return Allowed(f"{allowed.text}, or None", lambda v: v is None or allowed.test(v))


def get_by_path(cfg: Any, path: str, default: Any = _MISSING) -> Any:
    """``cfg.a.b`` for ``path='a.b'``; ``default`` (if given) where a part is missing."""
    try:
        return functools.reduce(getattr, path.split("."), cfg)
    except AttributeError:
        if default is _MISSING:
            raise
        return default


def check_values(cfg: Any, rules: Iterable[tuple[str, Allowed]]) -> None:
    """Raise a ConfigError for the first value of ``cfg`` its rule does not allow. A field the config does not
    have is skipped (a section rsl-rl makes optional, or a user's config without it). A later rule for a field
    replaces an earlier one, so a subclass's ``config_rules`` can narrow or widen the base's."""
    absent = object()
    for path, allowed in dict(rules).items():
        value = get_by_path(cfg, path, absent)
        if value is not absent:
            check_value(path, value, allowed)


def check_value(path: str, value: Any, allowed: Allowed) -> None:
    """A ConfigError naming the field ``path``, the value and what is allowed, where ``allowed`` refuses it."""
    if not allowed.test(value):
        raise ConfigError(f"{path}={value!r} is not allowed: it must be {allowed.text}")


def check_device(device: str) -> None:
    """``device`` is "cpu", or a CUDA device this machine has; a ConfigError naming the fix otherwise."""
    kind, _, index = device.partition(":")
    if device == "cpu":
        return
    if kind != "cuda" or (index and not index.isdigit()):
        raise ConfigError(f"unknown device '{device}'; use cpu, cuda or cuda:N")
    import torch

    if not torch.cuda.is_available():
        raise ConfigError(f"device '{device}' is not available: this machine has no CUDA device (or PyTorch was "
                          "built without CUDA); use --device cpu")
    count = torch.cuda.device_count()
    if index and int(index) >= count:
        cards = ", ".join(f"cuda:{i}" for i in range(count))
        raise ConfigError(f"device '{device}' is not available: this machine has {count} CUDA device(s) ({cards}); "
                          "use one of them or --device cpu")
