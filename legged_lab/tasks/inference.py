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


def load_trained(args, prepare_env_cfg: Callable | None = None) -> TrainedPolicy:
    """Build the task's env (without its training aids, then ``prepare_env_cfg(env_cfg)``) and load the run's
    checkpoint into a runner. The command line's ``--set`` still wins over the removed aids."""
    env_cfg, train_cfg = registry.get_cfgs(args.task)
    registry.get_task(args.task).env_class.without_training_aids(env_cfg)
    registry.update_cfgs_from_args(env_cfg, train_cfg, args)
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
    env, _ = registry.make_env(args.task, args, env_cfg=env_cfg)
    runner, _, _ = registry.make_alg_runner(env, args.task, args, train_cfg=train_cfg, write_logs=False)
    registry.load_checkpoint(runner, path)
    policy = runner.get_inference_policy(str(env.device))
    print(f"loaded {path}")
    return TrainedPolicy(env, runner, policy, path)
