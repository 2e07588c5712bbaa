"""docs/configuration.md, built from the config classes themselves.

A field's meaning is its source comment: the comment lines directly above its assignment, then the
comment at the end of the assignment's line(s). A comment block directly above a nested ``class``
describes that section. Defaults are the values of fresh instances of the base configs; a task's rows are
the fields whose value differs from the base's, or that the task adds, each with the comment where the
task sets it (a config class, or an assignment such as ``cfg.rewards.scales.wheel_speed = ...`` in the
module that registers a preset).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import io
import re
import sys
import tokenize
from functools import lru_cache
from pathlib import Path
from typing import Any

from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.utils.config import _fields, _is_section, class_to_dict

ROOT = Path(__file__).resolve().parents[2]
DOC_PATH = ROOT / "docs" / "configuration.md"
MISSING = object()  # a field the compared config does not have
MAX_LIST = 8  # longer lists are shown by their ends and length


# ------------------------------------------------------------------------------------------------
# source comments
@dataclasses.dataclass
class ModuleComments:
    """The comments of one module's config classes, by class ``__qualname__``."""

    fields: dict[str, dict[str, str]]  # qualname -> field -> comment
    order: dict[str, list[str]]  # qualname -> fields and nested classes in definition order
    sections: dict[str, str]  # qualname -> comment above its class statement
    assignments: dict[str, str]  # dotted path (without the object's name) -> comment of ``obj.path = value``


def _comment_lines(source: str) -> tuple[dict[int, str], dict[int, str]]:
    """(full-line comments, trailing comments) by line number, text without the ``#``."""
    full, trailing = {}, {}
    lines = source.splitlines()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            row, col = tok.start
            text = tok.string[1:].strip()
            (full if not lines[row - 1][:col].strip() else trailing)[row] = text
    return full, trailing


def _describe(node: ast.AST, full: dict[int, str], trailing: dict[int, str]) -> str:
    above = []
    row = node.lineno - 1
    while row in full:
        above.insert(0, full[row])
        row -= 1
    after = [trailing[r] for r in range(node.lineno, node.end_lineno + 1) if r in trailing]
    return " ".join(above + after)


def _attribute_path(node: ast.AST) -> str | None:
    """``cfg.rewards.scales.wheel_speed`` -> ``rewards.scales.wheel_speed`` (None for other targets)."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.insert(0, node.attr)
        node = node.value
    return ".".join(parts) if parts and isinstance(node, ast.Name) else None


@lru_cache(maxsize=None)
def module_comments(module_name: str) -> ModuleComments:
    source = inspect.getsource(sys.modules[module_name])
    full, trailing = _comment_lines(source)
    out = ModuleComments({}, {}, {}, {})

    def visit_class(node: ast.ClassDef, qualname: str) -> None:
        out.fields[qualname], out.order[qualname] = {}, []
        out.sections[qualname] = _describe(node, full, {})
        for item in node.body:
            if isinstance(item, ast.ClassDef):
                out.order[qualname].append(item.name)
                visit_class(item, f"{qualname}.{item.name}")
            elif isinstance(item, (ast.Assign, ast.AnnAssign)):
                targets = item.targets if isinstance(item, ast.Assign) else [item.target]
                for target in targets:
                    if isinstance(target, ast.Name):
                        out.order[qualname].append(target.id)
                        out.fields[qualname][target.id] = _describe(item, full, trailing)

    tree = ast.parse(source)
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            visit_class(node, node.name)
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            for target in node.targets:
                path = _attribute_path(target)
                if path and "." in path:
                    out.assignments[path] = _describe(node, full, trailing)
    return out


def field_comment(cls: type, name: str) -> str:
    """The comment of ``name`` where the first class of ``cls``'s MRO that assigns it does."""
    for klass in cls.__mro__:
        if name in vars(klass):
            return module_comments(klass.__module__).fields.get(klass.__qualname__, {}).get(name, "")
    return ""


def section_comment(cls: type) -> str:
    return module_comments(cls.__module__).sections.get(cls.__qualname__, "")


# ------------------------------------------------------------------------------------------------
# walking configs
def field_names(section: Any) -> list[str]:
    """A section's fields and nested sections in definition order (base classes first)."""
    present = _fields(section)
    names: list[str] = []
    for klass in reversed(type(section).__mro__):
        if klass.__module__ == "builtins":
            continue
        for name in module_comments(klass.__module__).order.get(klass.__qualname__, []):
            if name in present and name not in names:
                names.append(name)
    return names + sorted(set(present) - set(names))  # fields set on the instance only


def sections(cfg: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted path, section) of ``cfg`` and all its nested sections, each parent before its children."""
    out = [(prefix, cfg)]
    for name in field_names(cfg):
        value = getattr(cfg, name)
        if _is_section(value):
            out.extend(sections(value, f"{prefix}{name}."))
    return out


def leaves(cfg: Any) -> list[tuple[str, Any, Any, str]]:
    """(path, section, value, field name) of every field; a dict value is one field."""
    return [(f"{path}{name}", section, getattr(section, name), name)
            for path, section in sections(cfg) for name in field_names(section)
            if not _is_section(getattr(section, name))]


# ------------------------------------------------------------------------------------------------
# Markdown
def fmt(value: Any) -> str:
    """A value as Python would write it, floats short and stable, long lists by their ends."""
    if isinstance(value, float):
        short = repr(value)
        return short if len(short) <= 10 else format(value, ".6g")
    if isinstance(value, str):
        return '"' + value + '"'
    if isinstance(value, (list, tuple)):
        items = [fmt(v) for v in value]
        if len(items) > MAX_LIST:
            return f"[{', '.join(items[:3])}, ..., {', '.join(items[-2:])}] ({len(items)} values)"
        return "[" + ", ".join(items) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{fmt(k)}: {fmt(v)}" for k, v in value.items()) + "}"
    return repr(value)


def code(value: Any) -> str:
    """A value as inline code."""
    return literal(fmt(value))


def literal(source: str) -> str:
    """Text (a path, a name) as inline code."""
    return "`" + source.replace("|", "\\|") + "`"


def text(comment: str) -> str:
    """A comment as Markdown text: no accidental emphasis, tags or table cells."""
    comment = comment.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")
    comment = comment.replace("<", "&lt;").replace(">", "&gt;")
    return re.sub(r"(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])", r"\\_", comment)


def sentence(comment: str) -> str:
    """A comment as a sentence of Markdown text (a first word of lowercase letters capitalized)."""
    first = comment.split(" ", 1)[0]
    if first.isalpha() and first.islower():
        comment = comment[:1].upper() + comment[1:]
    return text(comment.rstrip(".") + ".")


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]


def _source_file(cls: type) -> str:
    path = Path(inspect.getsourcefile(cls)).resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name


def reference(cfg: Any, title: str) -> list[str]:
    """One table per section of a base config: field, default, meaning."""
    out = [f"## {title}", ""]
    for path, section in sections(cfg):
        rows = [[literal(f"{path}{name}"), code(getattr(section, name)), text(field_comment(type(section), name))]
                for name in field_names(section) if not _is_section(getattr(section, name))]
        if not rows:
            continue
        out += [f"### {literal(path[:-1]) if path else 'Top level'}", ""]
        about = section_comment(type(section)) if path else ""
        out += [sentence(about), ""] if about else []
        out += table(["field", "default", "meaning"], rows) + [""]
    return out


def value_at(cfg: Any, path: str) -> Any:
    """The value at a dotted path of a config, MISSING where the config has no such field."""
    node = cfg
    for part in path.split("."):
        if not hasattr(node, part):
            return MISSING
        node = getattr(node, part)
    return node


def _value_in(path: str, *cfgs: Any) -> Any:
    """The value at ``path`` in the first of ``cfgs`` that has it."""
    return next((v for v in (value_at(c, path) for c in cfgs) if v is not MISSING), MISSING)


def task_comment(section: Any, name: str, value: Any, module: str, path: str) -> str:
    """The task's comment on a field: on the class that sets it, or on an assignment in the task's module."""
    for klass in type(section).__mro__:
        if name in vars(klass):
            if vars(klass)[name] == value:
                return field_comment(klass, name)
            break
    return module_comments(module).assignments.get(path, "") or field_comment(type(section), name)


def task_section(name: str, env_cfg: Any, train_cfg: Any, bases: tuple[Any, Any]) -> list[str]:
    """A task's fields that differ from the base configs' or that the task adds; notes on the sections it
    sets as a whole (their comment, and the base fields they drop)."""
    env_cls, train_cls = type(env_cfg), type(train_cfg)
    out = [f"### {literal(name)}", "",
           f"{literal(env_cls.__name__)} and {literal(train_cls.__name__)} in {_source_file(env_cls)}.", ""]
    rows, notes = [], []
    for cfg, base in zip((env_cfg, train_cfg), bases, strict=True):
        for path, section in sections(cfg):
            if not path:
                continue
            about = section_comment(type(section)) if type(section).__module__ == env_cls.__module__ else ""
            base_section = value_at(base, path[:-1])
            gone = [] if base_section is MISSING else [n for n in field_names(base_section) if not hasattr(section, n)]
            parts = ([text(about)] if about else []) + (
                ["none of the base's " + ", ".join(literal(n) for n in gone)] if gone else [])
            if parts:
                notes.append(f"- {literal(path[:-1])}: {'; '.join(parts)}.")
        for path, section, value, field in leaves(cfg):
            base_value = value_at(base, path)
            if base_value is MISSING or class_to_dict(base_value) != class_to_dict(value):
                why = task_comment(section, field, value, env_cls.__module__, path)
                rows.append([literal(path), "—" if base_value is MISSING else code(base_value), code(value), text(why)])
    if rows:
        out += table(["field", "base", "task", "why"], rows) + [""]
    if notes:
        out += ["Sections the task sets as a whole:", ""] + notes + [""]
    return out


def variant_section(parent: str, variants: list[tuple[str, Any, Any]], parent_cfgs: tuple[Any, Any]) -> list[str]:
    """Tasks made of a task's config classes with a few fields changed: one row per task."""
    paths: list[str] = []
    for _, env_cfg, train_cfg in variants:
        for cfg, ref in zip((env_cfg, train_cfg), parent_cfgs, strict=True):
            for path, _section, value, _field in leaves(cfg):
                if value_at(ref, path) != value and path not in paths:
                    paths.append(path)
    names = ", ".join(literal(n) for n, _, _ in variants)
    out = [f"### Presets of {literal(parent)}", "", f"{names}: {literal(parent)} with these fields changed.", ""]
    rows = [[literal(n)] + [code(_value_in(p, e, t)) for p in paths] for n, e, t in variants]
    out += table(["task"] + [literal(p) for p in paths], rows) + [""]
    module = type(variants[0][1]).__module__
    for path in paths:
        why = module_comments(module).assignments.get(path, "")
        out.append(f"- {literal(path)}: {text(why)}" if why else f"- {literal(path)}")
    return out + [""]


INTRO = """\
# Configuration

Every field of the configs, its default and what it means. A task pairs an *env config* (a subclass of
`LeggedRobotCfg`, `legged_lab/envs/base/legged_robot_config.py`: the robot, its world, observations,
rewards and simulation) with a *train config* (a subclass of `LeggedRobotCfgPPO`: the PPO runner,
networks and algorithm). A robot's config subclasses both and overrides a few fields (`configs/anymal_c.py`,
`configs/cubebot.py`); the task tables at the end list those overrides with the reason for each.

This page is generated from the config classes and the comments beside their fields by
`python scripts/config_docs.py` (`--check` says whether it is current; the tests check it too). To change
a description, edit the comment in the config.

## Overriding a field

The scripts that build a task (`train.py`, `play.py`, `evaluate.py`, `sim2sim.py`, `dof_test.py`,
`stand_check.py`, `export_mjcf.py`, `terrain_image.py`, `record_actuator_log.py`, `benchmark.py`,
`time_to_walk.py`, and those of `benchmarks/` but `robot_gallery.py` and `count_torch_ops.py`) take
`--set KEY=VALUE`, repeatable:

    python scripts/train.py --task=anymal_flat --headless --set rewards.scales.torques=-1e-4 \\
        --set algorithm.learning_rate=5e-4

- `KEY` is the field's dotted path as in the tables (`commands.ranges.lin_vel_x`); an entry of a dict-valued
  field is one step more (`control.stiffness.HAA=60`).
- `VALUE` is read as a Python literal (`4`, `0.5`, `[0.0, 1.5]`, `True`, `None`); anything else is a string
  (`sim.integrator=euler`). It must have the type of the field's value (an int passes for a float), else the
  command stops with one line naming the field; so does an unknown key, with the nearest valid paths.
- The env config and the train config share no section name, so a key's first part finds its config.
  `env.` or `train.` in front names the config explicitly (`train.seed=2`, `env.sim.dt=0.004`); `env.num_envs`
  is the env config's own `env` section.
- `--num_envs`, `--seed`, `--max_iterations`, `--experiment_name`, `--run_name`, `--load_run`, `--checkpoint` and
  `--resume` set their fields as well; `--set` comes after them. A training writes both configs as it ran
  them to `env_cfg.json` and `train_cfg.json` in its run folder.
"""


def generate() -> str:
    from legged_lab import task_registry

    bases = (LeggedRobotCfg(), LeggedRobotCfgPPO())
    lines = INTRO.splitlines() + [""]
    lines += reference(bases[0], "Env config (`LeggedRobotCfg`)")
    lines += reference(bases[1], "Train config (`LeggedRobotCfgPPO`)")
    lines += ["## Tasks", "",
              "Per registered task (`--list_tasks`): the fields whose value differs from the base configs' and",
              "the fields the task adds (base: —), each with the reason its config gives.", ""]
    cfgs = {name: task_registry.get_cfgs(name) for name in task_registry.task_names()}
    own = {}  # task -> the task whose configs are its config classes' own values, if it is not that task
    for name, (env_cfg, train_cfg) in cfgs.items():
        fresh = (class_to_dict(type(env_cfg)()), class_to_dict(type(train_cfg)()))
        if (class_to_dict(env_cfg), class_to_dict(train_cfg)) != fresh:
            parents = [p for p, (e, t) in cfgs.items() if (type(e), type(t)) == (type(env_cfg), type(train_cfg))
                       and (class_to_dict(e), class_to_dict(t)) == fresh]
            if parents:
                own[name] = parents[0]
    for name, (env_cfg, train_cfg) in cfgs.items():
        if name in own:
            continue
        lines += task_section(name, env_cfg, train_cfg, bases)
        variants = [(v, *cfgs[v]) for v, parent in own.items() if parent == name]
        if variants:
            lines += variant_section(name, variants, (env_cfg, train_cfg))
    while lines[-1] == "":
        lines.pop()
    return "\n".join(lines) + "\n"


def check(path: Path = DOC_PATH) -> bool:
    """Whether ``path`` holds what generate() writes."""
    return path.is_file() and path.read_text() == generate()
