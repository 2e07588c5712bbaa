"""Load a trained run for play, evaluation and export."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

from legged_lab.tasks import registry


@dataclasses.dataclass
class TrainedPolicy:
    env: object
    runner: object
    policy: object  # rsl-rl MLPModel in eval mode: policy(obs TensorDict) -> actions
    checkpoint: Path

    @property
    def run_dir(self) -> Path:
        return self.checkpoint.parent


def judged_cfgs(args, keep_training_aids: bool = False):
    """The task's env and train configs as play and evaluation use them: without the training aids its
    env class names (``without_training_aids``), then the command line's flags and ``--set`` (which win).
    A task no loaded file registers is looked up in the runs, which record the config file that registered it."""
    registry.load_task_file_of_run(args.task, getattr(args, "log_root", None), getattr(args, "experiment_name", None),
                                   getattr(args, "load_run", None))
    env_cfg, train_cfg = registry.get_cfgs(args.task)
    if not keep_training_aids:
        registry.get_task(args.task).env_class.without_training_aids(env_cfg)
    registry.update_cfgs_from_args(env_cfg, train_cfg, args)
    return env_cfg, train_cfg


def load_trained(args, prepare_env_cfg: Callable | None = None, keep_training_aids: bool = False) -> TrainedPolicy:
    """Build the task's env (``judged_cfgs``, then ``prepare_env_cfg(env_cfg)``) and load the run's checkpoint
    into a runner. ``keep_training_aids`` runs it in the training configuration instead (analyses)."""
    env_cfg, train_cfg = judged_cfgs(args, keep_training_aids)
    train_cfg.runner.resume = False
    root = registry.experiment_dir(train_cfg, getattr(args, "log_root", None))
    path = registry.get_load_path(root, train_cfg.runner.load_run, train_cfg.runner.checkpoint)
    saved = path.parent / "train_cfg.json"
    task = registry.resolve_name(args.task)
    if saved.is_file():
        trained_for = json.loads(saved.read_text()).get("task")
        if trained_for and trained_for != task:
            raise registry.TaskError(f"run {path.parent} was trained for task '{trained_for}', not '{task}'; "
                                     f"pass --task={trained_for}")
    if prepare_env_cfg is not None:
        prepare_env_cfg(env_cfg)
    env, _ = registry.make_env(args.task, args, env_cfg=env_cfg, seed=train_cfg.seed)
    runner, _, _ = registry.make_alg_runner(env, args.task, args, train_cfg=train_cfg, write_logs=False)
    runner.load(str(path))  # TaskError: corrupt, or not this task's networks
    policy = runner.get_inference_policy(str(env.device))
    print(f"loaded {path}")
    return TrainedPolicy(env, runner, policy, path)
