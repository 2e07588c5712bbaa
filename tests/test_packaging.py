"""The wheel: robot files, built-in configs and scripts inside the legged_lab package, nothing else on top.

The wheel is built once (a few seconds, with the installed setuptools: no network) from a clean copy of
the checkout, so that a stale build/ folder cannot add files. .ci/wheel trains from an installed wheel.
"""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COPY_IGNORE = shutil.ignore_patterns(".git", "build", "dist", "*.egg-info", "logs", "__pycache__", ".venv*")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    shutil.copytree(ROOT, tmp / "src", ignore=COPY_IGNORE)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp / "dist"), str(tmp / "src")], check=True, capture_output=True, timeout=300)
    (built,) = (tmp / "dist").glob("legged_lab-*.whl")
    return built


@pytest.fixture(scope="module")
def names(wheel) -> list[str]:
    with zipfile.ZipFile(wheel) as z:
        return z.namelist()


def _dist_info(names: list[str]) -> str:
    (dist_info,) = {n.split("/")[0] for n in names if n.split("/")[0].endswith(".dist-info")}
    return dist_info


def test_only_the_legged_lab_package_at_the_top(names):
    tops = {n.split("/")[0] for n in names}
    assert tops == {"legged_lab", _dist_info(names)}  # no top-level configs, scripts, resources, tests
    assert not [n for n in names if "logs" in n.split("/")[:-1] or "__pycache__" in n or n.endswith(".pyc")]


def test_robot_files_are_package_data(names):
    robots = ROOT / "resources" / "robots"
    shipped = {f"legged_lab/resources/robots/{p.relative_to(robots).as_posix()}" for p in robots.rglob("*")
               if p.is_file() and "__pycache__" not in p.parts}
    assert shipped and shipped <= set(names), sorted(shipped - set(names))
    assert "legged_lab/resources/robots/anymal_c/anymal_c.urdf.xacro" in names


def test_every_package_and_module_of_the_checkout_is_in_the_wheel(names):
    """pyproject.toml lists the packages: a new subpackage of legged_lab/ must be added there."""
    sources = {p.relative_to(ROOT).as_posix() for p in (ROOT / "legged_lab").rglob("*.py")}
    sources |= {f"legged_lab/{folder}/{p.name}" for folder in ("configs", "scripts")
                for p in (ROOT / folder).glob("*.py")}
    assert sources <= set(names), sorted(sources - set(names))
    assert "legged_lab/configs/__init__.py" in names and "legged_lab/scripts/train.py" in names


def test_commands_point_at_the_scripts(wheel, names):
    entry_points = configparser.ConfigParser()
    with zipfile.ZipFile(wheel) as z:
        entry_points.read_string(z.read(f"{_dist_info(names)}/entry_points.txt").decode())
        top_level = z.read(f"{_dist_info(names)}/top_level.txt").decode().split()
    assert top_level == ["legged_lab"]
    commands = dict(entry_points["console_scripts"])
    assert commands["legged-lab-train"] == "legged_lab.scripts.train:main"
    for target in commands.values():
        module, function = target.split(":")
        assert function == "main" and f"{module.replace('.', '/')}.py" in names, target
    # scripts/ holds the commands: each of its files is one
    scripts = {f"legged_lab.scripts.{p.stem}:main" for p in (ROOT / "scripts").glob("*.py") if p.stem != "__init__"}
    assert set(commands.values()) == scripts, sorted(scripts ^ set(commands.values()))


def test_installed_wheel_finds_its_robot_files_and_logs_under_the_working_directory(wheel, tmp_path):
    """Installed outside the checkout, legged_lab imports its own copy of the configs and robot files."""
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    code = ("import legged_lab.configs.anymal_c as a\n"
            "from legged_lab.robots.loaders import asset_path\n"
            "from legged_lab.runs.folders import experiment_dir\n"
            "print(a.__file__); print(asset_path(a.AnymalCFlatCfg.asset))\n"
            "print(experiment_dir(a.AnymalCFlatCfgPPO()).resolve())\n")
    run = tmp_path / "run"
    run.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site)}
    out = subprocess.run([sys.executable, "-c", code], cwd=run, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-3000:]
    config_module, robot_file, experiment = (Path(line) for line in out.stdout.split())
    assert config_module == site / "legged_lab" / "configs" / "anymal_c.py"
    assert robot_file == site / "legged_lab" / "resources" / "robots" / "anymal_c" / "anymal_c.urdf.xacro"
    assert robot_file.is_file()
    assert experiment == run.resolve() / "logs" / "flat_anymal_c"
