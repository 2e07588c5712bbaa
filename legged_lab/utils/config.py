"""legged_gym-style nested config classes, their conversion to dicts, and dotted-path overrides.

A config is a class whose attributes are values or nested classes. A robot overrides a few fields
by subclassing the base config and its nested classes (``class rewards(LeggedRobotCfg.rewards)``).
Instantiating a config instantiates every nested class, so each instance owns its values and
overrides on one instance never leak into the class or into another run.
"""

from __future__ import annotations

import ast
import difflib
import inspect
from typing import Any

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
