"""Paths a config names: ``{LEGGED_LAB_ROOT}`` / ``{LEGGED_LAB_ROBOTS}`` placeholders, and relative paths resolved
from the config module that sets them."""

from __future__ import annotations

import os
import sys
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parents[1]
# The folder that holds resources/robots/: the installed package (pyproject.toml ships the top-level resources/
# folder as package data, legged_lab/resources), or the source checkout (an editable install, or the checkout on
# sys.path). {LEGGED_LAB_ROOT} expands to it, {LEGGED_LAB_ROBOTS} to its resources/robots.
ROOT_DIR = _PACKAGE_DIR if (_PACKAGE_DIR / "resources" / "robots").is_dir() else _PACKAGE_DIR.parent
RESOURCES_DIR = ROOT_DIR / "resources" / "robots"


def resolve_path(path: str) -> Path:
    """Expand ``{LEGGED_LAB_ROOT}`` and ``{LEGGED_LAB_ROBOTS}`` placeholders and ``~``."""
    text = str(path).replace("{LEGGED_LAB_ROOT}", str(ROOT_DIR)).replace("{LEGGED_LAB_ROBOTS}", str(RESOURCES_DIR))
    return Path(os.path.expanduser(text))


def config_file_path(section, field: str, value: str | None = None) -> Path:
    """The file a path-valued config field names (``value`` when the field holds several, e.g. a dict of
    folders), expanded (resolve_path). A relative path is relative to the Python file that defines the config
    class setting the field, so that a file next to its config module is found from any working directory; a
    value set on the config itself (--set) is relative to the working directory, as a path on the command
    line is."""
    path = resolve_path(getattr(section, field) if value is None else value)
    if path.is_absolute():
        return path
    if field not in vars(section):
        setter = next((cls for cls in type(section).__mro__ if field in vars(cls)), None)
        module_file = getattr(sys.modules.get(getattr(setter, "__module__", "")), "__file__", None)
        if module_file:  # (a class typed into an interactive session has none)
            return Path(module_file).resolve().parent / path
    return Path.cwd() / path
