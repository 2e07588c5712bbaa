"""legged_lab: legged_gym's workflow on MuJoCo Warp with rsl-rl's PPO.

Two subpackages live at the top level of the source tree: ``configs/`` is ``legged_lab.configs`` (the
built-in tasks) and ``scripts/`` is ``legged_lab.scripts`` (the command-line tools). pyproject.toml maps
them into the package: a wheel holds them as ``legged_lab/configs`` and ``legged_lab/scripts``, and an
editable install's import hook finds them in the checkout. For a checkout on ``sys.path`` without an
install (``PYTHONPATH=<checkout>``), the finder below maps them to the checkout's folders.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from pathlib import Path

_TOP_LEVEL_SUBPACKAGES = {"legged_lab.configs": "configs", "legged_lab.scripts": "scripts"}


class _CheckoutFinder(importlib.abc.MetaPathFinder):
    """Finds legged_lab.configs and legged_lab.scripts in the source checkout this package was imported from."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def find_spec(self, fullname, path=None, target=None):
        folder = _TOP_LEVEL_SUBPACKAGES.get(fullname)
        if folder is None:
            return None
        init = self.root / folder / "__init__.py"
        return importlib.util.spec_from_file_location(fullname, init, submodule_search_locations=[str(init.parent)])


def _find_subpackages_in_checkout() -> None:
    package = Path(__file__).resolve().parent
    root = package.parent
    if (package / "configs").is_dir() or not (root / "pyproject.toml").is_file() \
            or not (root / "configs" / "__init__.py").is_file():
        return  # an installed wheel: the subpackages are in the package
    if not any(isinstance(finder, _CheckoutFinder) for finder in sys.meta_path):
        # first: another checkout's editable install may map the same names
        sys.meta_path.insert(0, _CheckoutFinder(root))


_find_subpackages_in_checkout()
