"""Load a trained run for play, evaluation and export."""

from __future__ import annotations

import dataclasses
import json
import shlex
from collections.abc import Callable
from pathlib import Path

from legged_lab import task_registry
from legged_lab.runs.folders import RunError, config_record, experiment_dir, get_load_path, load_task_file_of_run
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.config import leaf_values, overridden_keys

NOTED_DIFFERENCES = 6  # config values a replay's note names at most
ABSENT = "(absent)"  # a config key that one of the two configs lacks


@dataclasses.dataclass
class TrainedPolicy:
    env: object
    runner: object
    policy: object  # rsl-rl MLPModel in eval mode: policy(obs TensorDict) -> actions
    checkpoint: Path

    @property
    def run_dir(self) -> Path:
        return self.checkpoint.parent


def judged_cfgs(task: str, options: TaskOptions, keep_training_aids: bool = False):
    """The task's env and train configs as play and evaluation use them: without the training aids its
    env class names (its report's ``without_training_aids``), then ``options`` (which win). A task no loaded file
    registers is looked up in the runs, which record the config file that registered it."""
    load_task_file_of_run(task, options)
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    if not keep_training_aids:
        task_registry.get_task(task).env_class.report_class.without_training_aids(env_cfg)
    task_registry.apply_options(env_cfg, train_cfg, options)
    return env_cfg, train_cfg


def load_trained(task: str, options: TaskOptions, prepare_env_cfg: Callable | None = None,
                 keep_training_aids: bool = False) -> TrainedPolicy:
    """Build the task's env (``judged_cfgs``, then ``prepare_env_cfg(env_cfg)``) and load the checkpoint that
    ``options`` name (by default the newest run's newest) into a runner. ``keep_training_aids`` runs it in the
    training configuration instead (analyses)."""
    env_cfg, train_cfg = judged_cfgs(task, options, keep_training_aids)
    train_cfg.runner.resume = False
    root = experiment_dir(train_cfg, options.log_root)
    path = get_load_path(root, train_cfg.runner.load_run, train_cfg.runner.checkpoint)
    saved = path.parent / "train_cfg.json"
    name = task_registry.resolve_name(task)
    if saved.is_file():
        try:
            trained_for = json.loads(saved.read_text()).get("task")
        except (ValueError, AttributeError) as exc:
            raise RunError(f"{saved} is not the config a run writes ({type(exc).__name__}: {exc}): restore it, "
                           "or delete it to load the checkpoint without the task check") from exc
        if trained_for and trained_for != name:
            raise RunError(f"run {path.parent} was trained for task '{trained_for}', not '{name}'; "
                           f"pass --task={trained_for}")
    note_config_differences(path.parent, task, options)
    if prepare_env_cfg is not None:
        prepare_env_cfg(env_cfg)
    env, _ = task_registry.make_env(task, options, env_cfg=env_cfg, seed=train_cfg.seed)
    runner, _, _ = make_runner(env, task, options, train_cfg=train_cfg, write_logs=False)
    runner.load(str(path))  # RunError: corrupt, or not this task's networks
    policy = runner.get_inference_policy(str(env.device))
    print(f"loaded {path}")
    return TrainedPolicy(env, runner, policy, path)


def config_differences(run_dir: Path, task: str, options: TaskOptions) -> dict[str, tuple]:
    """The env config values a run was trained with (its env_cfg.json) that the task's training config, with
    ``options``, no longer has: {dotted key: (trained, now)}. Left out: the world count, and what ``options``
    override (set on purpose). A run without env_cfg.json has none."""
    saved_file = run_dir / "env_cfg.json"
    try:
        saved = leaf_values(json.loads(saved_file.read_text()))
    except (OSError, ValueError, AttributeError):
        return {}  # no record to compare with
    env_cfg, _ = task_registry.get_cfgs(task, options)
    now = leaf_values(config_record(env_cfg))  # as the run wrote its own
    chosen = overridden_keys(list(options.overrides)) | {"env.num_envs", "env.num_envs_cpu"}
    return {key: (saved.get(key, ABSENT), now.get(key, ABSENT)) for key in sorted(saved.keys() | now.keys())
            if saved.get(key, ABSENT) != now.get(key, ABSENT)
            and not any(key == c or key.startswith(c + ".") for c in chosen)}


def note_config_differences(run_dir: Path, task: str, options: TaskOptions) -> None:
    """One line when the run was trained with env config values that this replay does not have (a ``--set`` of
    its training, or a config edited since): which, and the ``--set`` that replays it as trained."""
    differences = config_differences(run_dir, task, options)
    if not differences:
        return
    shown = list(differences.items())[:NOTED_DIFFERENCES]
    more = f" and {len(differences) - len(shown)} more" if len(differences) > len(shown) else ""
    trained = ", ".join(f"{key}={old!r} (now {new!r})" for key, (old, new) in shown)
    flags = " ".join(f"--set {shlex.quote(f'{key}={old!r}')}" for key, (old, new) in shown
                     if ABSENT not in (old, new))  # a key that one side lacks cannot be set
    how = f" (add {flags} to replay it as trained)" if flags else ""
    print(f"note: run {run_dir.name} was trained with {trained}{more}; replaying with this config's values{how}")
