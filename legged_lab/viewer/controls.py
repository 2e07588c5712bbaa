"""The viewer's keys and what they do, as plain state (no window): the velocity command, pause, reset, push,
the followed robot, the drawing switches.

Key codes are GLFW's, as MuJoCo's viewer hands them to its key callback. MuJoCo's own keys keep working
(F contact forces, C contact points, Tab the left panel, [ ] cameras, F1 help); the keys below were picked
among those MuJoCo's viewer leaves free or uses for drawing flags that have no effect here (V tendons;
H convex hulls, which only show on mesh geoms).
"""

from __future__ import annotations

import dataclasses

import numpy as np

KEY_SPACE, KEY_COMMA, KEY_PERIOD, KEY_H, KEY_V = 32, 44, 46, 72, 86
KEY_ENTER, KEY_BACKSPACE, KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 257, 259, 262, 263, 264, 265
KEY_PAGE_UP, KEY_PAGE_DOWN, KEY_HOME = 266, 267, 268

# (key names, what they do) for the help text; PLAY_KEYS only in play.py, VIEW_KEYS in play and training.
PLAY_KEYS = (
    ("Up / Down", "forward velocity command + / -"),
    ("Left / Right", "yaw-rate command: turn left / right"),
    (", / .", "sideways velocity command: left / right"),
    ("Home", "stand: zero command"),
    ("Space", "pause / resume"),
    ("Backspace", "reset every robot"),
    ("Enter", "push the followed robot"),
)
VIEW_KEYS = (
    ("Page Down / Up", "follow the next / previous robot"),
    ("V", "stop / resume drawing (the simulation runs on)"),
    ("H", "height-scan points on / off"),
    ("F / C", "contact forces / points on / off (MuJoCo's keys)"),
)


def help_text(keys) -> tuple[str, str]:
    """The two columns of MuJoCo's text overlay."""
    return "\n".join(k for k, _ in keys), "\n".join(v for _, v in keys)


@dataclasses.dataclass
class ViewControls:
    """What the keys of VIEW_KEYS set."""

    num_robots: int
    followed: int = 0
    drawing: bool = True
    draw_height_scan: bool = False

    def handle(self, key: int) -> str | None:
        """Apply ``key``; returns a line saying what changed (None for keys of no meaning here)."""
        if key in (KEY_PAGE_DOWN, KEY_PAGE_UP):
            self.followed = (self.followed + (1 if key == KEY_PAGE_DOWN else -1)) % self.num_robots
            return f"following robot {self.followed}"
        if key == KEY_V:
            self.drawing = not self.drawing
            return "drawing " + ("on" if self.drawing else "off: the simulation runs at full speed; V resumes")
        if key == KEY_H:
            self.draw_height_scan = not self.draw_height_scan
            return "height scan " + ("shown" if self.draw_height_scan else "hidden")
        return None


@dataclasses.dataclass
class PlayControls(ViewControls):
    """VIEW_KEYS and PLAY_KEYS: the velocity command (clipped to the task's ranges), pause, reset, push."""

    ranges: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((3, 2)))  # (3, [low, high])
    command: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    paused: bool = False
    reset_requested: bool = False
    push_requested: bool = False

    @property
    def steps(self) -> np.ndarray:
        """A key press changes a command by a quarter of its range's larger bound."""
        return np.abs(self.ranges).max(axis=1) / 4.0

    def handle(self, key: int) -> str | None:
        moves = {KEY_UP: (0, 1), KEY_DOWN: (0, -1), KEY_LEFT: (2, 1), KEY_RIGHT: (2, -1),
                 KEY_COMMA: (1, 1), KEY_PERIOD: (1, -1)}
        if key in moves and self.steps[moves[key][0]] > 0:  # (a task without that command: no step)
            i, sign = moves[key]
            self.command[i] = np.clip(self.command[i] + sign * self.steps[i], *self.ranges[i])
            return self.describe_command()
        if key == KEY_HOME:
            self.command[:] = 0.0
            return self.describe_command()
        if key == KEY_SPACE:
            self.paused = not self.paused
            return "paused" if self.paused else "resumed"
        if key == KEY_BACKSPACE:
            self.reset_requested = True
            return "reset"
        if key == KEY_ENTER:
            self.push_requested = True
            return f"push robot {self.followed}"
        return super().handle(key)

    def describe_command(self) -> str:
        vx, vy, yaw = self.command
        return f"command: vx={vx:+.2f} m/s vy={vy:+.2f} m/s yaw={yaw:+.2f} rad/s"
