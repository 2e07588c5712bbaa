"""The train config's keys as rsl-rl takes them: legged_gym's names moved onto rsl-rl's, rsl-rl's checked.

- legged_gym's ``policy`` section and ``runner.policy_class_name`` become rsl-rl's ``actor`` and ``critic``
  sections (``move_legged_gym_keys``); where a legged_gym key and the rsl-rl key it maps onto are both set and
  disagree, that is one ConfigError naming both. legged_gym's other train keys that legged_lab has no use for
  (``runner_class_name``, ``runner.algorithm_class_name``, ``runner.resume_path``) are accepted at the values
  that mean what legged_lab does, refused otherwise with what replaces them (``check_known_keys``).
- A section rsl-rl builds a class from (``algorithm``, ``actor``, ``critic``, any ``*_cfg`` with a
  ``class_name``) may only hold that class's parameters (``check_class_keys``): a misnamed key is one line
  naming the accepted ones, not a TypeError from inside rsl-rl. The classes' own signatures are read, so the
  check follows the installed rsl-rl version (6.1's models take ``network_cfg``, 5.5's do not).

docs/migrating_from_legged_gym.md has the table of every legged_gym train key and its counterpart.
"""

from __future__ import annotations

import difflib
import inspect
from typing import Any

from legged_lab.utils.config import ConfigError, _fields
from legged_lab.utils.validation import get_by_path

# legged_gym's runner.policy_class_name -> the rsl-rl model class of its actor and critic (legged_gym's
# ActorCriticRecurrent gives both an RNN)
POLICY_CLASSES = {"ActorCritic": "MLPModel", "ActorCriticRecurrent": "RNNModel"}
RECURRENT = "recurrent"  # a policy key that goes to whichever of actor and critic is recurrent
# legged_gym's policy.<key> -> (the models it configures, its path in each)
POLICY_KEYS = {
    "init_noise_std": (("actor",), "distribution_cfg.init_std"),
    "actor_hidden_dims": (("actor",), "hidden_dims"),
    "critic_hidden_dims": (("critic",), "hidden_dims"),
    "activation": (("actor", "critic"), "activation"),
    "rnn_type": (RECURRENT, "rnn_type"),
    "rnn_hidden_size": (RECURRENT, "rnn_hidden_dim"),
    "rnn_num_layers": (RECURRENT, "rnn_num_layers"),
}
RNN_TYPES = ("lstm", "gru")  # rsl-rl builds an LSTM for any other name

# legged_gym's train keys that need no counterpart: the value that means what legged_lab does, and what to set
# instead for any other
ACCEPTED_AS = {
    "runner_class_name": ("OnPolicyRunner", "legged_lab trains with its own OnPolicyRunner "
                          "(legged_lab.runs.runner.Runner); remove the key, and name another algorithm in "
                          "algorithm.class_name"),
    "runner.algorithm_class_name": ("PPO", "set algorithm.class_name instead (rsl-rl's class name, or "
                                    "'package.module:Class'; the default SyncFreePPO is rsl-rl's PPO update)"),
    "runner.resume_path": (None, "legged_gym fills it in itself; name the checkpoint to resume from with "
                           "runner.load_run (a run folder's name or path) and runner.checkpoint"),
}
# keys of other rsl-rl-based trainers, refused with what replaces them
REPLACED = {
    "runner.empirical_normalization": "actor.obs_normalization and critic.obs_normalization",
}

# What rsl-rl passes to the classes itself (a config key of that name would clash)
PASSED_BY_RSL_RL = {
    "algorithm": {"actor", "critic", "storage", "device", "multi_gpu_cfg"},
    "actor": {"obs", "obs_groups", "obs_set", "output_dim"},
    "critic": {"obs", "obs_groups", "obs_set", "output_dim"},
}
PASSED_TO_PARTS = {"input_dim", "output_dim"}  # to a distribution or network class
_ABSENT = object()


def _set(section: Any, path: str, value: Any) -> None:
    *parents, last = path.split(".")
    for part in parents:
        section = getattr(section, part)
    setattr(section, last, value)



def is_recurrent(class_name: Any) -> bool:
    """Whether the model class rsl-rl resolves ``class_name`` to is recurrent (False if it resolves to none)."""
    from rsl_rl.utils.utils import resolve_callable

    try:
        return bool(getattr(resolve_callable(class_name), "is_recurrent", False))
    except (ImportError, AttributeError, ValueError, TypeError):
        return False  # the class check names the field


def move_legged_gym_keys(train_cfg: Any, base: Any) -> None:
    """Write legged_gym's ``policy`` section and ``runner.policy_class_name`` into ``train_cfg``'s ``actor`` and
    ``critic`` sections, in place, so that what the config records is what trains. ``base`` is a fresh
    LeggedRobotCfgPPO: an actor/critic value that differs from its default was set by the user, and must then
    equal the legged_gym key's value."""
    policy = getattr(train_cfg, "policy", None)
    given = {k: v for k, v in _fields(policy).items() if v is not None} if policy is not None else {}
    unknown = sorted(set(given) - set(POLICY_KEYS))
    if unknown:
        near = difflib.get_close_matches(unknown[0], list(POLICY_KEYS), n=1)
        hint = f"did you mean policy.{near[0]}? " if near else ""
        raise ConfigError(f"unknown key policy.{unknown[0]}: {hint}legged_gym's policy section takes "
                          f"{', '.join(POLICY_KEYS)} (rsl-rl's own names go in the actor and critic sections)")
    class_name = getattr(train_cfg.runner, "policy_class_name", None)
    if class_name is not None:
        if class_name not in POLICY_CLASSES:
            raise ConfigError(
                f"runner.policy_class_name={class_name!r} is not one of legged_gym's {list(POLICY_CLASSES)}: for "
                "another network set actor.class_name and critic.class_name (rsl-rl's MLPModel, RNNModel, CNNModel "
                "or 'package.module:Class')")
        for model in ("actor", "critic"):
            _move(train_cfg, base, "runner.policy_class_name", class_name, model, "class_name",
                  POLICY_CLASSES[class_name])
    chosen_by = (f"runner.policy_class_name={class_name!r}" if class_name is not None
                 else f"actor.class_name={train_cfg.actor.class_name!r}")
    for key in (k for k in POLICY_KEYS if k in given):
        value = given[key]
        models, path = POLICY_KEYS[key]
        if models == RECURRENT:
            models = tuple(m for m in ("actor", "critic") if is_recurrent(getattr(train_cfg, m).class_name))
            if not models:
                raise ConfigError(
                    f"policy.{key}={value!r} configures a recurrent policy, and neither actor nor critic is one "
                    f"({chosen_by}): set runner.policy_class_name='ActorCriticRecurrent', or remove the key")
        for model in models:
            _move(train_cfg, base, f"policy.{key}", value, model, path, value)


def _move(train_cfg: Any, base: Any, key: str, value: Any, model: str, path: str, mapped: Any) -> None:
    """Set ``<model>.<path>`` to ``mapped``, what legged_gym's ``key=value`` means there, unless the user set it
    to something else."""
    current = get_by_path(getattr(train_cfg, model), path, _ABSENT)
    default = get_by_path(getattr(base, model), path, _ABSENT)
    target = f"{model}.{path}"
    if current is not _ABSENT and current != default and current != mapped:
        raise ConfigError(f"{key}={value!r} (legged_gym's name of {target}) and {target}={current!r} disagree: "
                          "set one of them")
    if path == "distribution_cfg.init_std" and get_by_path(train_cfg, f"{model}.distribution_cfg", None) is None:
        raise ConfigError(f"{key}={value!r} sets {target}, and {model} has no distribution_cfg section")
    _set(getattr(train_cfg, model), path, mapped)


def check_known_keys(train_cfg: Any, base: Any) -> None:
    """Every top-level and runner key of ``train_cfg`` is legged_lab's, or one of legged_gym's at the value that
    means what legged_lab does; a ConfigError naming the key and what replaces it otherwise."""
    for prefix, section, known in (("", train_cfg, _fields(base)), ("runner.", train_cfg.runner,
                                                                     _fields(base.runner))):
        for name, value in _fields(section).items():
            key = f"{prefix}{name}"
            if name in known:
                continue
            if key in ACCEPTED_AS:
                accepted, instead = ACCEPTED_AS[key]
                if value != accepted:
                    raise ConfigError(f"{key}={value!r} is legged_gym's key, which legged_lab takes only as "
                                      f"{accepted!r}: {instead}")
            elif key in REPLACED:
                raise ConfigError(f"{key} is not a key of legged_lab's train config: set {REPLACED[key]}")
            else:
                near = difflib.get_close_matches(name, list(known), n=1)
                hint = f"did you mean {prefix}{near[0]}? " if near else ""
                where = "the train config" if not prefix else "the runner section"
                raise ConfigError(f"unknown train config key {key}: {hint}{where} takes {', '.join(sorted(known))}")


def accepted_parameters(cls: type) -> set[str]:
    """The keyword arguments a class takes, following ``**kwargs`` up its bases (SyncFreePPO -> PPO); None where
    it takes any."""
    names = set()
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(vars(klass)["__init__"]).parameters.values()
        names |= {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)} - {"self"}
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            return names
    return None


def check_class_keys(field: str, section: dict) -> None:
    """Every key of ``section`` (a dict with ``class_name``) is a parameter of that class that rsl-rl does not pass
    itself; nested ``*_cfg`` dicts with a ``class_name`` are checked the same way."""
    from rsl_rl.utils.utils import resolve_callable

    from legged_lab.algorithms.rsl_rl_compat import RSL_RL_VERSION

    cls = resolve_callable(section["class_name"])  # the class check before this one names a wrong class_name
    accepted = accepted_parameters(cls)
    if accepted is None:
        return
    takes = sorted(accepted - PASSED_BY_RSL_RL.get(field, PASSED_TO_PARTS))
    for key, value in section.items():
        if key == "class_name":
            continue
        if key not in takes:
            legged_gym = [f"legged_gym's policy.{k} is {field}.{path}" for k, (_, path) in POLICY_KEYS.items()
                          if k == key]
            near = difflib.get_close_matches(key, takes, n=1)
            hint = "; ".join(legged_gym or ([f"did you mean {field}.{near[0]}?"] if near else []))
            raise ConfigError(f"{field}.{key} is not a parameter of {cls.__name__} (rsl-rl-lib {RSL_RL_VERSION})"
                              f"{': ' + hint if hint else ''}; it takes {', '.join(takes)}")
        if isinstance(value, dict) and "class_name" in value:
            check_class_keys(f"{field}.{key}", value)
