"""legged_gym-style nested config classes, their conversion to dicts, and dotted-path overrides.

A config is a class whose attributes are values or nested classes. A robot overrides a few fields
by subclassing the base config and its nested classes (``class rewards(LeggedRobotCfg.rewards)``).
Instantiating a config instantiates every nested class, so each instance owns its values and
overrides on one instance never leak into the class or into another run. A built env seals its config
(``seal``): from then on an assignment goes through the env's rules of which values may still change.
"""

from __future__ import annotations

import ast
import difflib
import inspect
import weakref
from typing import Any, Protocol

from legged_lab.utils.errors import UserError


class ConfigError(UserError, ValueError):
    """A config key or value given by the user is wrong. The message names the problem and the fix."""


class BaseConfig:
    """Base of all config classes: instantiation turns nested classes into nested instances."""

    def __init__(self) -> None:
        _instantiate_members(self)

    def to_dict(self) -> dict:
        return class_to_dict(self)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({class_to_dict(self)})"


def _instantiate_members(obj: Any) -> None:
    for key in dir(obj):
        if key.startswith("_"):
            continue
        value = getattr(obj, key)
        if inspect.isclass(value):
            instance = value()
            setattr(obj, key, instance)
            _instantiate_members(instance)
        elif isinstance(value, (list, dict)):
            # Copy mutable class-level defaults so that edits stay on this instance.
            setattr(obj, key, _deep_copy(value))


def _deep_copy(value: Any) -> Any:
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    if isinstance(value, dict):
        return {k: _deep_copy(v) for k, v in value.items()}
    return value


def _fields(obj: Any) -> dict[str, Any]:
    """Public data fields and nested configs of an instance (methods excluded)."""
    out = {}
    for key in dir(obj):
        if key.startswith("_"):
            continue
        value = getattr(obj, key)
        if inspect.ismethod(value) or inspect.isfunction(value) or inspect.isbuiltin(value):
            continue
        out[key] = value
    return out


def _is_section(value: Any) -> bool:
    return not isinstance(value, (int, float, str, bool, list, tuple, dict, type(None)))


def class_to_dict(obj: Any) -> Any:
    """Convert a (possibly nested) config instance into plain dicts, lists and scalars."""
    if not _is_section(obj):
        if isinstance(obj, (list, tuple)):
            return [class_to_dict(v) for v in obj]
        if isinstance(obj, dict):
            return {k: class_to_dict(v) for k, v in obj.items()}
        return obj
    return {key: class_to_dict(value) for key, value in _fields(obj).items()}


def update_from_dict(obj: Any, data: dict) -> None:
    """Write the values of a dict (as made by class_to_dict) back into a config instance."""
    for key, value in data.items():
        current = getattr(obj, key, None)
        if isinstance(value, dict) and current is not None and _is_section(current):
            update_from_dict(current, value)
        else:
            setattr(obj, key, value)


def leaf_values(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Every leaf value by its dotted path (dict entries count as leaves' parents), of a config or plain dicts."""
    values = {}
    items = obj.items() if isinstance(obj, dict) else _fields(obj).items()
    for key, value in items:
        path = f"{prefix}{key}"
        if _is_section(value) or isinstance(value, dict):
            values.update(leaf_values(value, path + "."))
        else:
            values[path] = value
    return values


def all_paths(obj: Any, prefix: str = "") -> list[str]:
    """Every dotted path to a leaf value (dict entries count as leaves' parents)."""
    return list(leaf_values(obj, prefix))


def parse_value(text: str) -> Any:
    """Parse a command-line value: Python literals (numbers, lists, True/None); anything else is a string."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


# {name: value} tables that may also be given as a positional list (legged_gym's form of the field). The config that
# owns such a field adds its path here, and its value rules check either form.
TABLES_ALSO_AS_LISTS: set[str] = set()


def _check_type(path: str, current: Any, value: Any) -> Any:
    if current is None or value is None:
        return value
    if isinstance(current, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(current, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(current, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(current, str):
        if isinstance(value, str):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return str(value)  # a run name or number written without quotes
    elif isinstance(current, (list, tuple)):
        if isinstance(value, (list, tuple)):
            return type(current)(value)
    elif isinstance(current, dict):
        if isinstance(value, (list, tuple)) and path in TABLES_ALSO_AS_LISTS:
            return list(value)
        if isinstance(value, dict):
            # Each value as its entry's (a new key as the first entry's: a table's values share a type).
            like = next(iter(current.values()), None)
            return {k: _check_type(f"{path}.{k}", current.get(k, like), v) for k, v in value.items()}
    else:
        return value
    raise ConfigError(
        f"config value for '{path}' must be {type(current).__name__} (current: {current!r}), got {value!r}"
    )


def set_by_path(root: Any, path: str, value: Any) -> None:
    """Set ``root.a.b.c = value`` for ``path='a.b.c'``, type-checked against the current value.

    Unknown keys raise ConfigError naming the nearest valid paths.
    """
    parts = path.split(".")
    node = root
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, dict):
            exists = part in node
        else:
            exists = not part.startswith("_") and hasattr(node, part) and part in _fields(node)
        if not exists:
            _raise_unknown(root, path)
        if last:
            current = node[part] if isinstance(node, dict) else getattr(node, part)
            if _is_section(current):
                raise ConfigError(f"'{path}' is a config section, not a value; set one of its fields instead")
            checked = _check_type(path, current, value)
            if isinstance(node, dict):
                node[part] = checked
            else:
                setattr(node, part, checked)
        else:
            node = node[part] if isinstance(node, dict) else getattr(node, part)
            if not (_is_section(node) or isinstance(node, dict)):
                _raise_unknown(root, path)


def choice(key: str, value: Any, choices: dict | tuple) -> Any:
    """``value`` checked against the valid values of the config field ``key`` (a ConfigError naming them
    otherwise); for a dict of choices, what ``value`` maps to."""
    if value not in choices:
        raise ConfigError(f"unknown {key} {value!r}; use one of {list(choices)}")
    return choices[value] if isinstance(choices, dict) else value


def _raise_unknown(root: Any, path: str) -> None:
    candidates = all_paths(root)
    near = difflib.get_close_matches(path, candidates, n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(near)}?" if near else "; see the task's saved env_cfg.json for valid keys"
    raise ConfigError(f"unknown config key '{path}'{hint}")


def _set_in(cfg: Any, path: str, value: Any, name: str, other: Any) -> None:
    """``set_by_path`` into the config a prefix chose; a key of the other config says so."""
    if path not in all_paths(cfg) and path in all_paths(other):
        wrong = {"env": "train", "train": "env"}[name]
        raise ConfigError(f"'{name}.{path}' is not a key of the {name} config: {path} is in the {wrong} config "
                          f"(write {wrong}.{path}, or {path})")
    set_by_path(cfg, path, value)


def overridden_keys(overrides: list[str]) -> set[str]:
    """The dotted keys that ``key=value`` overrides name: as written, and without a leading ``env.``."""
    keys = {item.split("=", 1)[0].strip() for item in overrides or [] if "=" in item}
    return keys | {key[4:] for key in keys if key.startswith("env.")}


def apply_overrides(env_cfg: Any, train_cfg: Any, overrides: list[str]) -> None:
    """Apply ``key=value`` overrides. A key may start with ``env.`` or ``train.``; otherwise it is looked up
    in the env config first and then in the train config."""
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"override '{item}' must look like key=value, e.g. rewards.scales.torques=-1e-4")
        key, text = item.split("=", 1)
        key, value = key.strip(), parse_value(text.strip())
        # "env." and "train." pick a config, except where the env config's own "env" section is meant.
        if key.startswith("train."):
            _set_in(train_cfg, key[6:], value, "train", env_cfg)
        elif key.startswith("env.") and key not in all_paths(env_cfg):
            _set_in(env_cfg, key[4:], value, "env", train_cfg)
        else:
            head = key.split(".")[0]
            in_env, in_train = head in _fields(env_cfg), head in _fields(train_cfg)
            if in_env and in_train:
                raise ConfigError(f"'{key}' exists in both env and train configs; write env.{key} or train.{key}")
            if in_train:
                set_by_path(train_cfg, key, value)
            elif in_env:
                set_by_path(env_cfg, key, value)
            else:
                near = difflib.get_close_matches(key, all_paths(env_cfg) + all_paths(train_cfg), n=3, cutoff=0.5)
                hint = f"; did you mean {', '.join(near)}?" if near else ""
                raise ConfigError(f"unknown config key '{key}'{hint}")


# ---------------------------------------------------------------------------------------------
# sealed configs: what may change once an env is built from a config
class SealGuard(Protocol):
    """The rules a sealed config's assignments go through (legged_lab.utils.cuda_graph.LiveValues)."""

    def check(self, path: str) -> None:
        """Raise a ConfigError unless the value ``path`` may be set now."""

    def changed(self, path: str) -> None:
        """The value ``path`` was set: check it and apply it (a ConfigError puts the old value back)."""


def seal(cfg: Any, guard: SealGuard) -> None:
    """From now on an assignment to a value of ``cfg`` or of its sections goes through ``guard``:
    ``guard.check(path)`` refuses a value that may not change; one that may is type-checked against the value
    it replaces (as ``set_by_path`` checks it), stored, and handed to ``guard.changed(path)``. Lists and dicts
    of a sealed config refuse changes in place (a live one is assigned whole). Sealing a config again (a second
    env built from it) adds that env's guard; a guard that is gone (its env was collected) no longer counts, and
    a config left with none takes any value. A copy of a sealed config (copy.deepcopy, pickle) is an ordinary config."""
    _seal_section(cfg, "", weakref.ref(guard))


_SEAL = "_sealed_by"  # a sealed section's (list of weak references to guards, its path prefix)
_SEALED_CLASSES: dict[type, type] = {}


def _seal_section(section: Any, prefix: str, guard: weakref.ref) -> None:
    sealed = section.__dict__.get(_SEAL)
    guards = sealed[0] if sealed else []
    guards.append(guard)
    for key, value in _fields(section).items():
        path = prefix + key
        if _is_section(value) and hasattr(value, "__dict__"):
            _seal_section(value, path + ".", guard)
        elif isinstance(value, (list, dict)) and not isinstance(value, (_SealedList, _SealedDict)):
            object.__setattr__(section, key, _sealed_value(value, path, guards))
    object.__setattr__(section, _SEAL, (guards, prefix))
    if not isinstance(section, _Sealed):
        object.__setattr__(section, "__class__", _sealed_class(type(section)))


def _live_guards(guards: list[weakref.ref]) -> list[SealGuard]:
    alive = [ref() for ref in guards]
    return [guard for guard in alive if guard is not None]


class _Sealed:
    """Mixed into a sealed section's class: assignments go through the guards."""

    def __setattr__(self, name: str, value: Any) -> None:
        guards, prefix = self.__dict__[_SEAL]
        live = _live_guards(guards)
        if name.startswith("_") or not live:
            object.__setattr__(self, name, value)
            return
        path = prefix + name
        if name not in _fields(self):
            near = difflib.get_close_matches(name, list(_fields(self)), n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(prefix + n for n in near)}?" if near else ""
            raise ConfigError(f"unknown config key '{path}'{hint}")
        for guard in live:
            guard.check(path)
        old = getattr(self, name)
        if _is_section(old):
            raise ConfigError(f"{path} is a config section: set its values one by one")
        object.__setattr__(self, name, _sealed_value(_check_type(path, old, value), path, guards))
        try:
            for guard in live:
                guard.changed(path)
        except ConfigError:
            object.__setattr__(self, name, old)
            raise

    def __delattr__(self, name: str) -> None:
        guards, prefix = self.__dict__[_SEAL]
        for guard in _live_guards(guards):
            guard.check(prefix + name)
        object.__delattr__(self, name)

    def __reduce_ex__(self, protocol: int):
        state = {key: value for key, value in self.__dict__.items() if key != _SEAL}
        return _unsealed_instance, (type(self).__mro__[2],), state


def _unsealed_instance(cls: type) -> Any:
    return cls.__new__(cls)


def _sealed_class(cls: type) -> type:
    """``cls`` with _Sealed's assignment rules, under the same name."""
    if cls not in _SEALED_CLASSES:
        _SEALED_CLASSES[cls] = type(cls.__name__, (_Sealed, cls), {
            "__module__": cls.__module__, "__qualname__": cls.__qualname__, "__doc__": cls.__doc__})
    return _SEALED_CLASSES[cls]


def _sealed_value(value: Any, path: str, guards: list[weakref.ref]) -> Any:
    if isinstance(value, list):
        sealed = _SealedList(_sealed_value(v, f"{path}[{i}]", guards) for i, v in enumerate(value))
    elif isinstance(value, dict):
        sealed = _SealedDict({k: _sealed_value(v, f"{path}.{k}", guards) for k, v in value.items()})
    else:
        return value
    sealed._sealed_by = (guards, path)
    return sealed


def _refuse_in_place(container: Any) -> None:
    guards, path = container._sealed_by
    live = _live_guards(guards)
    for guard in live:
        guard.check(path)
    if live:
        raise ConfigError(f"{path} cannot be changed in place once the env is built: assign it whole "
                          f"({path} = ...)")


def _guarded(method):
    def guarded(self, *args, **kwargs):
        if getattr(self, "_sealed_by", None) is not None:
            _refuse_in_place(self)
        return method(self, *args, **kwargs)
    guarded.__name__ = method.__name__
    return guarded


class _SealedList(list):
    """A list of a sealed config: refuses changes in place while its config's env lives; copies are lists."""

    _sealed_by = None

    def __reduce_ex__(self, protocol: int):
        return list, (list(self),)


class _SealedDict(dict):
    """A dict of a sealed config: refuses changes in place while its config's env lives; copies are dicts."""

    _sealed_by = None

    def __reduce_ex__(self, protocol: int):
        return dict, (dict(self),)


for _name in ("__setitem__", "__delitem__", "__iadd__", "__imul__", "append", "extend", "insert", "pop", "remove",
              "clear", "sort", "reverse"):
    setattr(_SealedList, _name, _guarded(getattr(list, _name)))
for _name in ("__setitem__", "__delitem__", "__ior__", "clear", "pop", "popitem", "setdefault", "update"):
    setattr(_SealedDict, _name, _guarded(getattr(dict, _name)))
