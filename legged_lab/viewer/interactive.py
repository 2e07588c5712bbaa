"""Steering a policy by hand: the play loop behind ``play.py`` without ``--headless``.

Every world gets the keyboard's velocity command (written into the env's commands after each step, and the
observations recomputed, so that the policy acts on it at once), the loop keeps real time, and it ends when
the window closes (or after ``steps`` control steps). Each change of the command is printed.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch

from legged_lab.viewer.controls import PLAY_KEYS, VIEW_KEYS, PlayControls, help_text
from legged_lab.viewer.window import EnvViewer

FIX = "pass --headless to record a video and plots instead"


def command_ranges(env) -> np.ndarray:
    """(3, 2) [low, high] of lin_vel_x, lin_vel_y, ang_vel_yaw; zeros for commands the task has not."""
    r, n = env.cfg.commands.ranges, min(env.commands.shape[1], 3)
    ranges = np.zeros((3, 2))
    ranges[:n] = [list(getattr(r, name)) for name in ("lin_vel_x", "lin_vel_y", "ang_vel_yaw")[:n]]
    return ranges


def push(env, world: int, speed: float, rng: np.random.Generator) -> None:
    """Set the xy base velocity of ``world`` to ``speed`` in a random direction (legged_gym's push, one robot)."""
    angle = rng.uniform(0.0, 2.0 * np.pi)
    velocity = torch.tensor([speed * np.cos(angle), speed * np.sin(angle)], device=env.device)
    env.root_lin_vel_w[world, 0:2] = velocity


def play_interactive(env, policy, steps: int | None = None, on_step: Callable[[], None] | None = None) -> int:
    """Run ``policy`` in ``env`` under the viewer until the window closes (or ``steps``); returns the steps run.
    ``on_step`` is called after every control step (play.py records its traces there)."""
    keys = PLAY_KEYS + VIEW_KEYS if env.commands.shape[1] else PLAY_KEYS[4:] + VIEW_KEYS
    viewer = EnvViewer(env, env.num_envs, FIX, help_text(keys))
    controls = PlayControls(num_robots=len(viewer.worlds), ranges=command_ranges(env))
    rng = np.random.default_rng(0)
    print("viewer open: " + "; ".join(f"{k}: {v}" for k, v in keys), flush=True)
    print(controls.describe_command(), flush=True)
    done, start = 0, time.monotonic()
    obs = _commanded_observations(env, controls.command)
    while viewer.running and (steps is None or done < steps):
        viewer.handle_keys(controls)
        if controls.reset_requested:
            controls.reset_requested = False
            env.reset()
            obs = _commanded_observations(env, controls.command)
        if controls.push_requested:
            controls.push_requested = False
            push(env, viewer.worlds[controls.followed], env.cfg.domain_rand.max_push_vel_xy, rng)
        if controls.paused:
            viewer.draw()
            time.sleep(env.dt)
            start = time.monotonic() - done * env.dt  # real time resumes from here
            continue
        with torch.inference_mode():
            env.step(policy(obs))
        obs = _commanded_observations(env, controls.command)
        done += 1
        if on_step is not None:
            on_step()
        if controls.drawing:
            viewer.draw()
        lag = start + done * env.dt - time.monotonic()
        if lag > 0:
            time.sleep(lag)
    if viewer.running:
        viewer.close()
    return done


def _commanded_observations(env, command: np.ndarray):
    """The env's observations with ``command`` as every world's velocity command."""
    n = min(env.commands.shape[1], 3)
    if n:
        env.commands[:, :n] = torch.as_tensor(command[:n], dtype=torch.float32, device=env.device)
        env.compute_observations()
    return env.get_observations()
