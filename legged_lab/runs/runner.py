"""The runner behind every run (``make_runner`` builds it for a task): rsl-rl's OnPolicyRunner with checkpoints
a kill cannot break.

- Checkpoints are written to a temporary file in the run folder and renamed over the final name
  (``os.replace``), so a process killed at any moment leaves every earlier checkpoint readable.
- A checkpoint carries the env's curriculum state (the terrain levels), which ``resume_from`` restores
  together with rsl-rl's networks, optimizer and iteration count.
- A checkpoint that cannot be read is reported as corrupt, one that reads but does not match the
  networks as not fitting them: both are ``RunError`` (one line, exit 2, in the scripts).
- SIGINT / SIGTERM during ``learn`` finish the iteration in progress, save it, flush tensorboard and
  raise ``TrainingStopped``; a second signal before that iteration ends aborts at once.
"""

from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager
from pathlib import Path

import torch

from legged_lab import task_registry
from legged_lab.algorithms.logger import RunLogger
from legged_lab.algorithms.rsl_rl_compat import OnPolicyRunner, checkpoint_iteration, next_iteration, set_next_iteration
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfgPPO, train_cfg_to_rsl_rl
from legged_lab.runs.folders import (
    RunError,
    checkpoint_name,
    experiment_dir,
    get_load_path,
    new_run_dir,
    run_name_of,
    save_configs,
)
from legged_lab.task_registry import TaskOptions

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class TrainingStopped(Exception):
    """Training ended early on a signal: after saving ``checkpoint`` (None where this process writes no logs), or
    ``aborted`` at once by a second signal."""

    def __init__(self, signum: int, iteration: int, checkpoint: Path | None = None, aborted: bool = False,
                 newest: Path | None = None) -> None:
        self.signum, self.checkpoint = signum, checkpoint
        name = signal.Signals(signum).name
        if aborted:
            message = f"aborted by a second {name}: " + (f"newest checkpoint {newest}" if newest is not None
                                                           else "no checkpoint saved in this run")
        else:
            message = f"stopped by {name} after iteration {iteration}" + (f": saved {checkpoint}" if checkpoint else "")
        super().__init__(message)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum  # the shell's code for a process ended by this signal


class _Stop(BaseException):
    """Unwinds rsl-rl's training loop (a BaseException, so that no ``except Exception`` there swallows it)."""

    def __init__(self, signum: int, at_once: bool) -> None:
        super().__init__(signum)
        self.signum, self.at_once = signum, at_once


def atomic_save(obj, path: str | os.PathLike) -> None:
    """``torch.save`` into a temporary file beside ``path``, then rename it over ``path``."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def read_checkpoint(path: str | os.PathLike, map_location: str | None = None) -> dict:
    """The state dict of an rsl-rl checkpoint; RunError if the file is corrupt or not a checkpoint."""
    try:
        state = torch.load(path, weights_only=False, map_location=map_location)
    except OSError as exc:
        raise RunError(f"cannot read checkpoint {path}: {exc.strerror or exc}") from exc
    except Exception as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0].split(". ")[0]
        raise RunError(f"checkpoint {path} is corrupt or truncated ({first[:120]}); "
                        "pick another with --checkpoint N") from exc
    if not isinstance(state, dict) or "actor_state_dict" not in state:
        raise RunError(f"{path} is not an rsl-rl checkpoint (no actor_state_dict); pick another with --checkpoint N")
    return state


def curriculum_state(env) -> dict:
    """What of the env's curriculum a checkpoint keeps: the terrain level of every world."""
    levels = getattr(env, "terrain_levels", None)
    return {"terrain_levels": levels.detach().cpu().clone()} if levels is not None else {}


def restore_curriculum(env, infos: dict | None) -> None:
    """Put the worlds back on the terrain levels a checkpoint saved, and the robots on those tiles."""
    levels = (infos or {}).get("terrain_levels")
    if levels is None or getattr(env, "terrain_levels", None) is None:
        return
    levels = levels.to(env.terrain_levels.device)
    if levels.numel() != env.num_envs:  # another world count: each world draws one of the saved levels
        levels = levels[torch.randint(levels.numel(), (env.num_envs,), device=levels.device)]
    env.assign_tiles(levels.clamp(0, env.max_terrain_level - 1))
    with env.curriculum.paused():  # this reset moves the robots, it does not end an episode to judge
        env.reset()


class Runner(OnPolicyRunner):
    """OnPolicyRunner with atomic checkpoints, curriculum state, clear load errors and stop signals."""

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir, device)
        self.newest_checkpoint: Path | None = None
        self._stop_signal: int | None = None
        self._saving = False
        # rsl-rl's runner has no logger-class option; its Logger's constructor only sets up buffers, so it is
        # built again as ours with the same arguments.
        self.logger = RunLogger(log_dir=log_dir, cfg=self.cfg, env_cfg=self.env.cfg, num_envs=self.env.num_envs,
                                is_distributed=self.is_distributed, gpu_world_size=self.gpu_world_size,
                                gpu_global_rank=self.gpu_global_rank, device=self.device)
        self.logger.after_log = self._stop_if_asked

    @property
    def next_iteration(self) -> int:
        """The iteration ``learn`` runs next."""
        return next_iteration(self)

    def _stop_if_asked(self) -> None:
        signum = self._stop_requested()
        if signum:  # the iteration is complete and logged
            raise _Stop(signum, at_once=False)

    def save(self, path: str, infos: dict | None = None) -> None:
        state = self.alg.save()
        state["iter"] = checkpoint_iteration(self)
        state["infos"] = {**curriculum_state(self.env), **(infos or {})}
        atomic_save(state, path)
        self.newest_checkpoint = Path(path)
        self.logger.save_model(path, state["iter"])

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True,
             map_location: str | None = None) -> dict | None:
        return self._load_state(path, load_cfg, strict, map_location)["infos"]

    def resume_from(self, path: str | os.PathLike) -> None:
        """Continue the training a checkpoint saved: networks, optimizer, curriculum, and the iteration after
        the checkpoint's."""
        state = self._load_state(path)
        set_next_iteration(self, int(state["iter"]) + 1)
        restore_curriculum(self.env, state.get("infos"))

    def _load_state(self, path, load_cfg=None, strict=True, map_location=None) -> dict:
        state = read_checkpoint(path, map_location or str(self.device))
        try:
            load_iteration = self.alg.load(state, load_cfg, strict)
        except (RuntimeError, KeyError, ValueError) as exc:
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise RunError(
                f"checkpoint {path} does not fit this task's networks ({first[:160]}); "
                "load a run trained with the same task and observation/network config"
            ) from exc
        if load_iteration:
            self.current_learning_iteration = state["iter"]
        state.setdefault("infos", None)
        return state

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """rsl-rl's training loop; on SIGINT / SIGTERM it saves the finished iteration and raises
        ``TrainingStopped`` (after a second signal: at once, without saving)."""
        self._stop_signal, self._saving = None, False
        with self._stop_signals_handled():
            try:
                super().learn(num_learning_iterations, init_at_random_ep_len)
            except _Stop as stop:
                self._saving = True  # further signals are ignored: saving and flushing take milliseconds
                saved = None
                if not stop.at_once and self.logger.writer is not None:
                    saved = Path(self.logger.log_dir) / checkpoint_name(self.current_learning_iteration)
                    self.save(str(saved))
                self._close_writer()
                raise TrainingStopped(stop.signum, self.current_learning_iteration, saved, stop.at_once,
                                      self.newest_checkpoint) from None

    def _stop_requested(self) -> int:
        """The stop signal received (0: none); under torchrun any rank's, so that all stop at the same iteration."""
        if not self.is_distributed:
            return self._stop_signal or 0
        signum = torch.tensor([self._stop_signal or 0], device=self.device)
        torch.distributed.all_reduce(signum, op=torch.distributed.ReduceOp.MAX)
        return int(signum.item())

    def _close_writer(self) -> None:
        writer = self.logger.writer
        if hasattr(writer, "close"):  # tensorboard's SummaryWriter, which rsl-rl leaves open
            writer.close()
        else:
            self.logger.stop_logging_writer()  # rsl-rl's LogWriters (wandb, neptune)

    @contextmanager
    def _stop_signals_handled(self):
        if threading.current_thread() is not threading.main_thread():  # signals reach the main thread only
            yield
            return

        def handle(signum, frame):
            if self._saving:
                return
            if self._stop_signal is not None:
                raise _Stop(signum, at_once=True)
            self._stop_signal = signum
            name = signal.Signals(signum).name
            # os.write, not print: a handler that prints while the loop prints raises a reentrant-call error
            os.write(2, f"{name}: stopping after this iteration; send it again to abort at once\n".encode())

        # A signal ignored on entry stays ignored (a shell's background job ignores SIGINT, as Python does then)
        previous = {s: signal.signal(s, handle) for s in STOP_SIGNALS if signal.getsignal(s) is not signal.SIG_IGN}
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)


def make_runner(env, task: str, options: TaskOptions | None = None, train_cfg: LeggedRobotCfgPPO | None = None,
                write_logs: bool = True):
    """Create the task's runner for ``env``. Returns (runner, train_cfg, log_dir or None).

    Without ``train_cfg`` the train config is the task's with ``options`` applied. Runs are written to
    ``<options.log_root>/<experiment>/<date_time>_<run_name>/``. With ``runner.resume`` the newest (or named)
    checkpoint is loaded first, and the run goes on in a new folder that keeps the parent's run name (unless
    ``run_name`` is set) and records the checkpoint as ``resumed_from``. A checkpoint that cannot be loaded
    raises RunError before anything is written.
    """
    if train_cfg is None:
        _, train_cfg = task_registry.get_cfgs(task, options)
    rsl_rl_cfg = train_cfg_to_rsl_rl(train_cfg)  # its errors come before anything is written
    root = experiment_dir(train_cfg, options.log_root if options is not None else None)
    resume_path = None
    if train_cfg.runner.resume:
        resume_path = get_load_path(root, train_cfg.runner.load_run, train_cfg.runner.checkpoint)
        train_cfg.runner.run_name = train_cfg.runner.run_name or run_name_of(resume_path.parent)
    log_dir = new_run_dir(root, train_cfg.runner.run_name) if write_logs else None
    runner = Runner(env, rsl_rl_cfg, str(log_dir) if log_dir else None, device=str(env.device))
    if resume_path is not None:
        runner.resume_from(resume_path)
        print(f"resumed from {resume_path}: iteration {runner.next_iteration} is next")
    if log_dir is not None:
        save_configs(log_dir, task_registry.resolve_name(task), env.cfg, train_cfg, str(env.device), resume_path)
    return runner, train_cfg, log_dir
