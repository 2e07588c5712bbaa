"""Observation and reward terms, declared where they are defined.

A term is a method of the env class: ``_obs_<name>`` returns the raw quantity of an observation term,
shape (num_envs, k); ``_reward_<name>`` returns one unscaled value per world. A decorator on the method
states what the env does around it, so that adding a term touches one place (plus its config values):

- ``@observation(scale=..., noise=...)`` names the ``normalization.obs_scales`` entry the term is
  multiplied by (one name for every column, or one per column) and the ``noise.noise_scales`` entry of
  its uniform noise (in the term's raw units: the env multiplies it by the scale and ``noise.noise_level``).
  The env scales, adds the policy group's noise and clips; the method returns the quantity itself.
- ``@reward(params=..., buffers=..., feet=...)`` names the ``rewards.<param>`` fields the method receives
  as keyword arguments, the per-world tensors it keeps between steps (env attributes, allocated when the env
  is built and reset for the worlds that reset), and whether it reads the feet (``asset.foot_name``). A
  float arrives as a 0-d tensor on the env's device, which a change of the config value after the env is
  built updates in place, so the next step reads it, captured or not (``env.live``,
  legged_lab.utils.cuda_graph.LiveValues); any other value arrives as it is and stays fixed.

Observation terms may keep ``buffers`` too. A method without a decorator is a term as well (legged_gym's
convention): an observation with scale 1 and no noise, a reward without parameters or state.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import torch

from legged_lab.utils.config import ConfigError

OBS_PREFIX, REWARD_PREFIX = "_obs_", "_reward_"


@dataclasses.dataclass(frozen=True)
class Buffer:
    """A per-world tensor a term keeps between steps, as an env attribute of the name it is declared under.

    ``shape`` is the shape per world: () for one value, or sizes that are numbers or names of int attributes
    of the env (``"num_feet"``, ``"num_dof"``). It holds ``fill`` at the start and after a world's reset."""

    shape: int | str | tuple[int | str, ...] = ()
    dtype: torch.dtype = torch.float32
    fill: float | bool = 0

    def sizes(self, env) -> tuple[int, ...]:
        shape = self.shape if isinstance(self.shape, tuple) else (self.shape,)
        sizes = []
        for size in shape:
            value = getattr(env, size, None) if isinstance(size, str) else size
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"buffer size {size!r} is not an int attribute of {type(env).__name__}")
            sizes.append(value)
        return tuple(sizes)


@dataclasses.dataclass(frozen=True)
class ObservationSpec:
    scale: str | tuple[str, ...] | None = None  # normalization.obs_scales entry, or one per column
    noise: str | None = None  # noise.noise_scales entry (raw units)
    buffers: dict[str, Buffer] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class RewardSpec:
    params: tuple[str, ...] = ()  # rewards.<name> fields, passed as keyword arguments
    buffers: dict[str, Buffer] = dataclasses.field(default_factory=dict)
    feet: bool = False  # reads the feet (asset.foot_name)


def observation(scale: str | tuple[str, ...] | None = None, noise: str | None = None,
                buffers: dict[str, Buffer] | None = None) -> Callable:
    """Declare an ``_obs_<name>`` method's scale, noise and buffers (see the module docstring)."""
    spec = ObservationSpec(scale, noise, dict(buffers or {}))

    def declare(fn: Callable) -> Callable:
        fn.term_spec = spec
        return fn

    return declare


def reward(params: tuple[str, ...] | list[str] = (), buffers: dict[str, Buffer] | None = None,
           feet: bool = False) -> Callable:
    """Declare a ``_reward_<name>`` method's parameters, buffers and use of the feet (see the module docstring).
    The method stays callable as ``env._reward_<name>()``: the parameters are filled in from ``cfg.rewards``."""
    spec = RewardSpec(tuple(params), dict(buffers or {}), feet)

    def declare(fn: Callable) -> Callable:
        if not spec.params:
            fn.term_spec = spec
            return fn

        @functools.wraps(fn)
        def with_params(env):
            return fn(env, **{name: env.live.value(f"rewards.{name}") for name in spec.params})

        with_params.term_spec = spec
        return with_params

    return declare


# ---------------------------------------------------------------------------------------------
# reading the declarations of an env class
def term_names(cls: type, prefix: str) -> list[str]:
    """Names of the terms of ``cls`` with ``prefix`` (OBS_PREFIX or REWARD_PREFIX), sorted."""
    return sorted(m[len(prefix):] for m in dir(cls) if m.startswith(prefix) and callable(getattr(cls, m)))


def specs_of(cls: type, method: str) -> list:
    """Every declaration of ``method`` along the class hierarchy, most derived first: an override without a
    decorator keeps what the method it overrides declared (its buffers, its use of the feet)."""
    found = []
    for klass in cls.__mro__:
        spec = getattr(klass.__dict__.get(method), "term_spec", None)
        if spec is not None:
            found.append(spec)
    return found


def observation_spec(cls: type, name: str) -> ObservationSpec:
    """The declaration that applies to observation term ``name``: the most derived one (none: scale 1, no noise)."""
    found = specs_of(cls, OBS_PREFIX + name)
    return found[0] if found else ObservationSpec()


def reads_feet(cls: type, name: str) -> bool:
    return any(spec.feet for spec in specs_of(cls, REWARD_PREFIX + name))


def reward_params(cls: type, name: str) -> list[str]:
    return [p for spec in specs_of(cls, REWARD_PREFIX + name) for p in spec.params]


def declared_buffers(cls: type) -> dict[str, tuple[Buffer, str]]:
    """Every buffer the terms of ``cls`` declare: name -> (buffer, the term method declaring it). Two terms may
    share a buffer only by declaring the same one."""
    out: dict[str, tuple[Buffer, str]] = {}
    for prefix in (OBS_PREFIX, REWARD_PREFIX):
        for name in term_names(cls, prefix):
            for spec in specs_of(cls, prefix + name):
                for key, buffer in spec.buffers.items():
                    if key in out and out[key][0] != buffer:
                        raise TypeError(f"{prefix}{name} and {out[key][1]} of {cls.__name__} declare buffer "
                                        f"{key!r} differently: {buffer} and {out[key][0]}")
                    out.setdefault(key, (buffer, prefix + name))
    return out


def column_values(table, entry: str | tuple[str, ...] | None, width: int, term: str, field: str) -> list[float]:
    """The per-column values of a term's ``entry`` in the config section ``table`` (``field`` names it in
    messages): 1 for None, one value for every column, or one per column. A missing entry, or a number of
    entries that is not the term's width, is a ConfigError."""
    if entry is None:
        return [1.0] * width
    names = entry if isinstance(entry, tuple) else (entry,) * width
    if len(names) != width:
        raise ConfigError(f"observation term '{term}' has {width} columns but declares {len(names)} {field} "
                          f"entries ({', '.join(names)}): declare one entry, or one per column")
    missing = [n for n in names if not hasattr(table, n)]
    if missing:
        raise ConfigError(f"observation term '{term}' reads {field}.{missing[0]}, which the config does not have: "
                          f"add {missing[0]} to {field}")
    return [float(getattr(table, n)) for n in names]
