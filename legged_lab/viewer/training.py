"""The training worlds in MuJoCo's viewer while PPO runs (``train.py`` without ``--headless``).

``WatchedEnv`` wraps the env that rsl-rl's runner steps: after every step it draws (at most DRAW_HZ frames per
second of wall time, so that a fast GPU rollout is not held back by the window); V stops drawing altogether,
and training then runs at full speed, as legged_gym's V key does. Closing the window lets training go on.
"""

from __future__ import annotations

import time

from legged_lab.viewer.controls import VIEW_KEYS, ViewControls, help_text
from legged_lab.viewer.window import MAX_DRAWN_WORLDS, EnvViewer

DRAW_HZ = 30.0
FIX = "pass --headless to train without the viewer"


class WatchedEnv:
    """The env, seen through the viewer: every attribute is the env's; ``step`` also draws."""

    def __init__(self, env, viewer: EnvViewer) -> None:
        object.__setattr__(self, "_env", env)
        object.__setattr__(self, "_viewer", viewer)
        object.__setattr__(self, "_controls", ViewControls(num_robots=len(viewer.worlds)))
        object.__setattr__(self, "_next_frame", 0.0)

    def __getattr__(self, name):
        return getattr(self._env, name)

    def __setattr__(self, name, value) -> None:  # rsl-rl sets episode_length_buf on the env
        setattr(self._env, name, value)

    def step(self, actions):
        out = self._env.step(actions)
        viewer, controls = self._viewer, self._controls
        if viewer.running:
            viewer.handle_keys(controls)
            now = time.monotonic()
            if controls.drawing and now >= self._next_frame:
                object.__setattr__(self, "_next_frame", now + 1.0 / DRAW_HZ)
                viewer.draw()
        return out


def watch_training(env) -> WatchedEnv:
    """Open the viewer on ``env``'s first worlds; ViewerUnavailable (one line: use --headless) without a display."""
    viewer = EnvViewer(env, MAX_DRAWN_WORLDS, FIX, help_text(VIEW_KEYS))
    print("viewer open: " + "; ".join(f"{k}: {v}" for k, v in VIEW_KEYS), flush=True)
    return WatchedEnv(env, viewer)
