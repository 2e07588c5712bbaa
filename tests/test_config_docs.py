"""docs/configuration.md and the config fields it documents: current, described, and read by the code."""

from __future__ import annotations

import ast
import importlib.util
import inspect
import re
from pathlib import Path

import pytest
from rsl_rl.utils import resolve_callable

from legged_lab import task_registry
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO, train_cfg_to_rsl_rl
from legged_lab.utils import config_docs
from legged_lab.utils.config_docs import MISSING, field_comment, leaves, task_comment, value_at

ROOT = Path(__file__).resolve().parents[1]
# Where the config fields are defined (and documented), not used.
DEFINITIONS = {ROOT / "legged_lab/envs/base/legged_robot_config.py", ROOT / "legged_lab/utils/config_docs.py",
               ROOT / "scripts/config_docs.py"}


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(f"script_{name}", ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------------------------------------------
# the page
def test_committed_page_is_what_the_configs_say():
    assert config_docs.DOC_PATH.read_text() == config_docs.generate(), \
        "docs/configuration.md is out of date: run python scripts/config_docs.py"


def test_check_flag_fails_in_one_line_on_a_stale_page(tmp_path, monkeypatch, capsys):
    script = load_script("config_docs")
    stale = tmp_path / "configuration.md"
    stale.write_text("# Configuration\n")
    monkeypatch.setattr(script, "DOC_PATH", stale)
    with pytest.raises(SystemExit) as exc:
        script.main(["--check"])
    assert exc.value.code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run python scripts/config_docs.py" in err
    stale.write_text(config_docs.generate())
    script.main(["--check"])  # current: exits normally


MY_ROBOT = """
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.task_registry import register
from legged_lab.configs.anymal_c import AnymalCFlatCfg, AnymalCFlatCfgPPO


class MyRobotCfg(AnymalCFlatCfg):
    class rewards(AnymalCFlatCfg.rewards):
        class scales(AnymalCFlatCfg.rewards.scales):
            stand_still = -0.5  # stands when told to


register("my_robot", LeggedRobot, MyRobotCfg, AnymalCFlatCfgPPO)
"""


def test_a_users_config_file_gets_its_task_section_in_a_page_of_its_own(tmp_path):
    """An installed legged_lab has no docs/ folder: the page goes where -o says, with the user's tasks."""
    import subprocess
    import sys

    config_file = tmp_path / "my_robot.py"
    config_file.write_text(MY_ROBOT)
    page = tmp_path / "reference.md"
    script = str(ROOT / "scripts" / "config_docs.py")
    subprocess.run([sys.executable, script, "--config_file", str(config_file), "-o", str(page)], check=True,
                   capture_output=True, timeout=300)
    text = page.read_text()
    assert "`my_robot`" in text and "| `rewards.scales.stand_still` |" in text and "stands when told to" in text
    assert text.startswith(config_docs.INTRO.splitlines()[0])
    missing = subprocess.run([sys.executable, script, "-o", str(tmp_path / "no_such_folder" / "page.md")],
                             capture_output=True, text=True, timeout=300)
    assert missing.returncode == 2 and missing.stderr.count("\n") == 1 and "pass -o/--output" in missing.stderr


def test_page_lists_every_task_and_the_added_fields():
    page = config_docs.DOC_PATH.read_text()
    for name in task_registry.task_names():
        assert f"`{name}`" in page
    for path in ("init_state.corner_start_fraction", "asset.reward_corner", "rewards.scales.wheel_speed",
                 "normalization.obs_scales.root_pos", "actor.distribution_cfg.init_std", "commands.ranges.heading"):
        assert f"| `{path}` |" in page


def test_comments_are_read_from_the_source():
    assert field_comment(LeggedRobotCfg.sim, "dt") == "s, physics time step"
    # a comment line above the field, and a field inherited from the base
    assert "legged_lab.terms.observations" in field_comment(LeggedRobotCfg.observations, "policy")
    env_cfg, _ = task_registry.get_cfgs("anymal_rough")
    assert field_comment(type(env_cfg.control), "decimation").startswith("legged_gym's ANYmal value")
    assert config_docs.section_comment(LeggedRobotCfg.rewards.scales).startswith("weight of each reward term")


def test_values_are_formatted_stably():
    assert config_docs.fmt(500 / 60) == "8.33333"
    assert config_docs.fmt(1e-5) == "1e-05"
    assert config_docs.fmt({"HAA": 80.0}) == '{"HAA": 80.0}'
    assert config_docs.fmt(list(range(17))) == "[0, 1, 2, ..., 15, 16] (17 values)"
    assert config_docs.text("_reward_<name> | x * y") == r"\_reward\_&lt;name&gt; \| x \* y"


# ------------------------------------------------------------------------------------------------
# descriptions
def test_every_field_has_a_description():
    missing = [f"base: {path}" for cfg in (LeggedRobotCfg(), LeggedRobotCfgPPO())
               for path, section, _value, name in leaves(cfg) if not field_comment(type(section), name)]
    bases = (LeggedRobotCfg(), LeggedRobotCfgPPO())
    for task in task_registry.task_names():
        for cfg, base in zip(task_registry.get_cfgs(task), bases, strict=True):
            for path, section, value, name in leaves(cfg):
                added = value_at(base, path) is MISSING
                if added and not task_comment(section, name, value, type(cfg).__module__, path):
                    missing.append(f"{task}: {path}")
    assert not missing, "fields without a comment where they are defined:\n" + "\n".join(missing)


# ------------------------------------------------------------------------------------------------
# every field is read by something
def _code_corpus() -> str:
    files = sorted(set(ROOT.glob("legged_lab/**/*.py")) | set(ROOT.glob("scripts/*.py")))
    return "\n".join(f.read_text() for f in files if f.resolve() not in DEFINITIONS)


def _read_in_code(name: str, corpus: str) -> bool:
    """An attribute read ``.name`` (not an assignment) or the quoted name ``"name"`` / ``'name'``."""
    attribute = re.search(rf"\.{re.escape(name)}\b(?!\s*=[^=])", corpus)
    return bool(attribute or re.search(rf"([\"']){re.escape(name)}\1", corpus))


def _rsl_rl_interface() -> tuple[set[str], set[str]]:
    """(keys of the dict train_cfg_to_rsl_rl returns, string keys it subscripts, e.g. runner["save_interval"])."""
    tree = ast.parse(inspect.getsource(train_cfg_to_rsl_rl))
    returned = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict):
            returned |= {k.value for k in node.value.keys if isinstance(k, ast.Constant)}
    named = {node.slice.value for node in ast.walk(tree)
             if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant)}
    return returned, named


def _accepted(cls) -> set[str]:
    """Keyword arguments a class takes, following ``**kwargs`` up its bases (SyncFreePPO -> PPO)."""
    names = set()
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(vars(klass)["__init__"]).parameters.values()
        names |= {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return names


def _unaccepted(section: dict, where: str) -> list[str]:
    """Fields of a section rsl-rl builds a class from (``class_name``) that the class does not take."""
    cls = resolve_callable(section["class_name"])
    out = []
    for key, value in section.items():
        if key == "class_name":
            continue
        if key not in _accepted(cls):
            out.append(f"{where}.{key} (not an argument of {cls.__name__})")
        elif isinstance(value, dict) and "class_name" in value:
            out += _unaccepted(value, f"{where}.{key}")
    return out


def unread_fields(cfgs: list[tuple[object, object]]) -> list[str]:
    """Fields of (env config, train config) pairs that nothing reads: the code (outside the config definitions)
    names none of them, or, for what train_cfg_to_rsl_rl hands to rsl-rl, rsl-rl does not take them."""
    corpus = _code_corpus()
    returned, named = _rsl_rl_interface()
    unread = set()
    for env_cfg, train_cfg in cfgs:
        for path, _section, _value, name in leaves(env_cfg):
            # reward scales are checked by name against the env's reward terms when it is built
            if not path.startswith("rewards.scales.") and not _read_in_code(name, corpus):
                unread.add(f"env {path}")
        rsl_rl = train_cfg.to_dict()
        whole = {s for s in returned & named if isinstance(rsl_rl.get(s), dict)}  # sections passed as they are
        for path, _section, _value, name in leaves(train_cfg):
            head = path.split(".")[0]
            if head in whole:
                continue  # checked below against the classes rsl-rl builds from them
            # a runner field train_cfg_to_rsl_rl reads (runner["..."]), passed on or turned into an entry
            passed = (head == "runner" and name in named) or path in returned
            if not (passed or _read_in_code(name, corpus)):
                unread.add(f"train {path}")
        for section in sorted(whole & {"algorithm", "actor", "critic"}):
            unread |= {f"train {f}" for f in _unaccepted(rsl_rl[section], section)}
        if "obs_groups" in whole:
            # rsl-rl looks its observation sets up by name when it builds the actor and critic
            uses = inspect.getsource(resolve_callable(train_cfg.algorithm.class_name).construct_algorithm)
            unread |= {f"train obs_groups.{k} (no such observation set in rsl-rl)" for k in rsl_rl["obs_groups"]
                       if f'"{k}"' not in uses}
    return sorted(unread)


def test_every_config_field_is_read_by_something():
    unread = unread_fields([task_registry.get_cfgs(task) for task in task_registry.task_names()])
    assert not unread, "config fields that nothing reads (remove them, or use them):\n" + "\n".join(unread)


def test_a_field_nothing_reads_is_found(monkeypatch):
    monkeypatch.setattr(LeggedRobotCfg.env, "send_timeouts", True, raising=False)
    monkeypatch.setattr(LeggedRobotCfgPPO.algorithm, "normalize_value", True, raising=False)
    monkeypatch.setattr(LeggedRobotCfgPPO.runner, "upload_model", True, raising=False)
    assert unread_fields([(LeggedRobotCfg(), LeggedRobotCfgPPO())]) == [
        "env env.send_timeouts",
        "train algorithm.normalize_value (not an argument of SyncFreePPO)",
        "train runner.upload_model",
    ]
