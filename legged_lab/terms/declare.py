"""Observation and reward terms, declared where they are defined.

A term is a named function of the env: an observation term returns the raw quantity, shape (num_envs, k); a
reward term returns one unscaled value per world. A decorator turns the function into a ``Term`` that carries
its own settings, so that adding a term touches one place (plus its config values):

- ``@observation(scale=..., noise=..., description=...)`` names the ``normalization.obs_scales`` entry the
  term is multiplied by (one name for every column, or one per column) and the ``noise.noise_scales`` entry of
  its uniform noise (in the term's raw units: the env multiplies it by the scale and ``noise.noise_level``).
  The env scales, adds the policy group's noise and clips; the function returns the quantity itself.
  ``@<term>.plain_mujoco`` adds the term's numpy definition over a plain-MuJoCo ``RobotState``
  (legged_lab.deploy.state), which the deploy bundle names and sim2sim runs; ``no_plain_mujoco="why"``
  says a term has none.
- ``@reward(params=..., buffers=..., feet=...)`` names the ``rewards.<param>`` fields the function receives
  as keyword arguments (``param_values`` reads them from the config), the per-world tensors it keeps between
  steps (env attributes, allocated when the env is built and reset for the worlds that reset), and whether it
  reads the feet (``asset.foot_name``).

Where an env class's terms come from: the modules and terms of its ``terms`` class attribute (later entries
replace earlier ones of the same name), then its ``_obs_<name>`` / ``_reward_<name>`` methods (legged_gym's
convention; a method without a decorator is an observation with scale 1 and no noise, or a reward without
parameters, and keeps what a term of the same name that it replaces declared). ``collect_terms`` resolves them.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import importlib.util
import os
import sys
import types
from collections.abc import Callable

import torch

from legged_lab.utils.config import ConfigError

OBS_PREFIX, REWARD_PREFIX = "_obs_", "_reward_"
PREFIXES = {"observation": OBS_PREFIX, "reward": REWARD_PREFIX}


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


class Term:
    """A function of the env with its declared settings (module docstring). ``term(env, **params)`` calls the
    function; as an env class's attribute (an ``_obs_``/``_reward_`` method) ``env._reward_x()`` evaluates it
    with its parameters from the config."""

    def __init__(self, fn: Callable, kind: str, name: str | None = None, *, params: tuple[str, ...] = (),
                 buffers: dict[str, Buffer] | None = None, feet: bool = False,
                 scale: str | tuple[str, ...] | None = None, noise: str | None = None, description: str = "",
                 no_plain_mujoco: str | None = None) -> None:
        functools.update_wrapper(self, fn)
        prefix = PREFIXES[kind]
        self.fn, self.kind = fn, kind
        self.name = name or (fn.__name__[len(prefix):] if fn.__name__.startswith(prefix) else fn.__name__)
        self.params, self.buffers, self.feet = tuple(params), dict(buffers or {}), feet
        self.scale, self.noise, self.description = scale, noise, description
        self.plain: Callable | None = None  # observation terms: the numpy definition over a RobotState
        self.no_plain_mujoco = no_plain_mujoco

    def __call__(self, env, **params):
        return self.fn(env, **params)

    def __get__(self, env, owner=None):
        return self if env is None else functools.partial(evaluate, self, env)

    def __repr__(self) -> str:
        return f"<{self.kind} term {self.name!r} ({self.__module__}:{self.__qualname__})>"

    def plain_mujoco(self, fn: Callable) -> Term:
        """Declare the term's plain-MuJoCo definition: ``fn(state: RobotState) -> np.ndarray`` of the term's
        width, the raw quantity (unscaled), as the device function returns it for one world."""
        if self.kind != "observation":
            raise TypeError(f"{self!r}: only observation terms have a plain-MuJoCo definition")
        self.plain = fn
        return self

    def replaced_by(self, fn: Callable) -> Term:
        """An undecorated method ``fn`` that replaces this term: its scale, noise, buffers and use of the feet."""
        return Term(fn, self.kind, self.name, buffers=self.buffers, feet=self.feet, scale=self.scale,
                    noise=self.noise, description=self.description)


def observation(scale: str | tuple[str, ...] | None = None, noise: str | None = None,
                buffers: dict[str, Buffer] | None = None, description: str = "",
                no_plain_mujoco: str | None = None) -> Callable[[Callable], Term]:
    """Declare an observation term's scale, noise, buffers and meaning (see the module docstring)."""
    return lambda fn: Term(fn, "observation", scale=scale, noise=noise, buffers=buffers, description=description,
                           no_plain_mujoco=no_plain_mujoco)


def reward(params: tuple[str, ...] | list[str] = (), buffers: dict[str, Buffer] | None = None,
           feet: bool = False) -> Callable[[Callable], Term]:
    """Declare a reward term's parameters, buffers and use of the feet (see the module docstring)."""
    return lambda fn: Term(fn, "reward", params=tuple(params), buffers=buffers, feet=feet)


def param_values(term: Term, env) -> dict:
    """The keyword arguments of ``term``: its declared ``rewards.<param>`` fields. A float arrives as a 0-d tensor
    on the env's device that a change of the config value after the build updates in place, so the next step
    reads it, captured or not (``env.live``, legged_lab.utils.cuda_graph.LiveValues); any other value arrives as
    it is and stays fixed. The one place where a term's parameters become values."""
    return {name: env.live.value(f"rewards.{name}") for name in term.params}


def evaluate(term: Term, env):
    """``term`` of ``env``, with its parameters."""
    return term.fn(env, **param_values(term, env)) if term.params else term.fn(env)


# ---------------------------------------------------------------------------------------------
# the terms of an env class
@dataclasses.dataclass
class TermSet:
    """The observation and reward terms of an env class, by name."""

    observations: dict[str, Term]
    rewards: dict[str, Term]

    def of_kind(self, kind: str) -> dict[str, Term]:
        return self.observations if kind == "observation" else self.rewards


def collect_terms(cls: type) -> TermSet:
    """The terms of env class ``cls``: those of ``cls.terms`` (modules, whose module-level Terms count, or Term
    objects), then its ``_obs_<name>`` / ``_reward_<name>`` methods, each replacing a term of its name."""
    found = TermSet({}, {})
    for source in getattr(cls, "terms", ()):
        members = vars(source).values() if isinstance(source, types.ModuleType) else (source,)
        for term in members:
            if isinstance(term, Term):
                found.of_kind(term.kind)[term.name] = term
            elif not isinstance(source, types.ModuleType):
                raise TypeError(f"{cls.__name__}.terms holds {source!r}: list term modules or @observation/@reward "
                                "functions")
    for kind, prefix in PREFIXES.items():
        table = found.of_kind(kind)
        for attr in sorted(dir(cls)):
            method = getattr(cls, attr)
            if not attr.startswith(prefix) or not callable(method):
                continue
            name = attr[len(prefix):]
            declared = next((k.__dict__[attr] for k in cls.__mro__ if isinstance(k.__dict__.get(attr), Term)), None)
            if isinstance(method, Term):
                table[method.name] = method
            elif declared is not None or name in table:  # an undecorated override keeps the declaration
                table[name] = (declared or table[name]).replaced_by(method)
            else:
                table[name] = Term(method, kind, name)
    return found


def declared_buffers(terms: TermSet) -> dict[str, tuple[Buffer, str]]:
    """Every buffer ``terms`` declare: name -> (buffer, the term declaring it). Two terms may share a buffer only
    by declaring the same one."""
    out: dict[str, tuple[Buffer, str]] = {}
    for term in (*terms.observations.values(), *terms.rewards.values()):
        label = PREFIXES[term.kind] + term.name
        for key, buffer in term.buffers.items():
            if key in out and out[key][0] != buffer:
                raise TypeError(f"{label} and {out[key][1]} declare buffer {key!r} differently: {buffer} and "
                                f"{out[key][0]}")
            out.setdefault(key, (buffer, label))
    return out


class TermBuffers:
    """The per-world buffers ``terms`` declare, allocated as attributes of ``env``; ``reset(mask)`` refills them
    for the worlds in ``mask``."""

    def __init__(self, env, terms: TermSet) -> None:
        self._buffers = []
        for name, (buffer, label) in declared_buffers(terms).items():
            if hasattr(env, name):
                raise TypeError(f"{label} declares the buffer {name!r}, but {type(env).__name__} already has an "
                                "attribute of that name: rename the buffer")
            tensor = torch.full((env.num_envs, *buffer.sizes(env)), buffer.fill, dtype=buffer.dtype, device=env.device)
            setattr(env, name, tensor)
            mask_shape = (env.num_envs,) + (1,) * (tensor.dim() - 1)  # a world mask broadcast over the buffer
            self._buffers.append((tensor, mask_shape, buffer.fill))

    def reset(self, mask: torch.Tensor) -> None:
        for tensor, mask_shape, fill in self._buffers:
            tensor.masked_fill_(mask.view(mask_shape), fill)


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


# ---------------------------------------------------------------------------------------------
# finding a term again: the deploy bundle names each observation term by reference
def reference(term: Term) -> str:
    """``module:qualname`` of ``term``, by which ``resolve`` imports it again."""
    return f"{term.__module__}:{term.__qualname__}"


def source_file(term: Term) -> str | None:
    """The file of the module defining ``term`` (a ``--config_file`` module is imported under a made-up name)."""
    return getattr(sys.modules.get(term.__module__), "__file__", None)


def resolve(ref: str, file: str | None = None) -> Term:
    """The term ``reference`` named: its module imported (or, failing that, loaded from ``file``), then its
    qualname looked up. LookupError (one line) when neither finds it."""
    module_name, _, qualname = ref.partition(":")
    module = sys.modules.get(module_name)
    if module is None:
        try:
            module = importlib.import_module(module_name)
        except ImportError:
            if not file or not os.path.isfile(file):
                raise LookupError(f"observation term {ref}: module {module_name!r} cannot be imported"
                                  + (f" and {file} does not exist" if file else "")) from None
            spec = importlib.util.spec_from_file_location(module_name, file)
            module = importlib.util.module_from_spec(spec)
            sys.modules[module_name] = module
            spec.loader.exec_module(module)
    found = module
    for part in qualname.split("."):
        found = getattr(found, part, None)
    if not isinstance(found, Term):
        raise LookupError(f"observation term {ref}: {module_name} has no term {qualname!r}")
    return found


def plain_mujoco_missing(term: Term) -> str | None:
    """Why ``term`` cannot run in plain MuJoCo (one line naming the term and what to add), or None when it can."""
    label = f"observation term '{term.name}' ({reference(term)})"
    if "<locals>" in term.__qualname__:
        return f"{label} is defined inside a function: define it at module level so plain MuJoCo can import it"
    if term.plain is not None:
        return None
    if term.no_plain_mujoco:
        return f"{label} has no plain-MuJoCo definition ({term.no_plain_mujoco}): leave it out of observations.policy"
    decorated = term.fn.__name__ if term.fn.__name__.startswith(OBS_PREFIX) else term.name
    return (f"{label} has no plain-MuJoCo definition: add one with @{decorated}.plain_mujoco on a function of the "
            f"RobotState (legged_lab.deploy.state), after declaring the term with @observation")
