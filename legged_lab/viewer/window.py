"""MuJoCo's passive viewer on a batched env: a few worlds drawn in one window, the camera on one robot.

The env's worlds live on the simulation device (CPU or GPU); each drawn frame copies the state of the drawn
worlds to the host in one transfer, runs MuJoCo's forward kinematics (and, for the followed world, its
contacts, so that MuJoCo's contact drawing works) and hands the scene to the viewer. The followed world is the
viewer's own MjData; the other drawn worlds are added as geoms. On a plane every world stands at the origin,
so they are drawn on a grid beside each other; on a heightfield each stands on its own tile.
"""

from __future__ import annotations

import copy
import os
import queue

import mujoco
import numpy as np

from legged_lab.utils.errors import UserError
from legged_lab.utils.math import yaw_from_quat

MAX_DRAWN_WORLDS = 16
SCAN_POINT_RADIUS = 0.02  # m
SCAN_POINT_RGBA = np.array([1.0, 0.2, 0.1, 1.0], dtype=np.float32)


class ViewerUnavailable(UserError, RuntimeError):
    """No window can be opened (no display, no GLFW)."""


def require_display(fix: str) -> None:
    """ViewerUnavailable unless an X11 or Wayland display is set; ``fix`` says what to do instead."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ViewerUnavailable(f"no display for the viewer (DISPLAY is not set): {fix}")


class EnvViewer:
    """The passive viewer over ``env``'s first ``num_worlds`` worlds (at most MAX_DRAWN_WORLDS)."""

    def __init__(self, env, num_worlds: int, fix: str, overlay: tuple[str, str] = ("", "")) -> None:
        require_display(fix)
        try:
            import mujoco.viewer
        except Exception as exc:  # glfw missing, or no GLFW library
            raise ViewerUnavailable(f"MuJoCo's viewer cannot start ({exc}): {fix}") from exc
        self.env = env
        self.model = copy.copy(env.mj_model)  # the viewer's own: its drawing scales change below
        # Contact-force arrows (MuJoCo's F key): the robot's weight as long as twice the camera distance (a foot
        # of a standing quadruped: half of that); MuJoCo's default scale draws them inside the legs.
        weight = float(self.model.body_mass.sum()) * float(np.linalg.norm(self.model.opt.gravity))
        length = 2.0 * env.cfg.viewer.camera_distance
        self.model.vis.map.force = length * float(self.model.stat.meanmass) / max(weight, 1e-9)
        self.worlds = list(range(min(num_worlds, env.num_envs, MAX_DRAWN_WORLDS)))
        self.shown = mujoco.MjData(self.model)  # the viewer's own: the followed world
        self.others = [mujoco.MjData(self.model) for _ in self.worlds]
        self.offsets = self._grid_offsets()
        self.keys: queue.SimpleQueue[int] = queue.SimpleQueue()  # filled on the viewer's thread
        self.overlay = overlay
        self.status = ""
        self.followed = 0
        self.draw_height_scan = False
        mujoco.mj_forward(self.model, self.shown)
        try:
            self.handle = mujoco.viewer.launch_passive(self.model, self.shown, key_callback=self.keys.put,
                                                       show_left_ui=False, show_right_ui=False)
        except Exception as exc:  # GLFW cannot open a window on this display
            raise ViewerUnavailable(f"MuJoCo's viewer cannot open a window ({exc}): {fix}") from exc
        cam = self.handle.cam
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = 1  # the robot's root body
        cam.distance = 3.0 * env.cfg.viewer.camera_distance
        cam.elevation, cam.azimuth = -20.0, 135.0

    def _grid_offsets(self) -> np.ndarray:
        """Display offsets (worlds, 3): a grid on a plane, none on a heightfield (each world has its tile)."""
        offsets = np.zeros((len(self.worlds), 3))
        if self.env.heightfield or len(self.worlds) == 1:
            return offsets
        spacing = 2.5 * self.env.cfg.viewer.camera_distance
        columns = int(np.ceil(np.sqrt(len(self.worlds))))
        for i in range(len(self.worlds)):
            offsets[i, :2] = (i % columns) * spacing, (i // columns) * spacing
        return offsets - offsets.mean(axis=0) * np.array([1.0, 1.0, 0.0])

    @property
    def running(self) -> bool:
        return self.handle.is_running()

    def pressed(self) -> list[int]:
        """The keys pressed since the last call."""
        keys = []
        while not self.keys.empty():
            keys.append(self.keys.get())
        return keys

    def handle_keys(self, controls) -> None:
        """Pass the keys pressed since the last call to ``controls`` (a controls.ViewControls), print and show
        what each changed, and take over the followed robot and height-scan drawing they set."""
        for key in self.pressed():
            line = controls.handle(key)
            if line:
                print(line, flush=True)
                self.status = line
        self.followed, self.draw_height_scan = controls.followed, controls.draw_height_scan

    def draw(self) -> None:
        """Copy the drawn worlds' state from the env and show it."""
        env, m = self.env, self.model
        qpos = env.sim.qpos[self.worlds].detach().cpu().numpy()
        qvel = env.sim.qvel[self.worlds].detach().cpu().numpy()
        scan = self._scan_points() if self.draw_height_scan else None
        order = [self.followed] + [i for i in range(len(self.worlds)) if i != self.followed]
        with self.handle.lock():
            scene = self.handle.user_scn
            scene.ngeom = 0
            for rank, i in enumerate(order):
                d = self.shown if rank == 0 else self.others[i]
                d.qpos[:] = qpos[i]
                d.qvel[:] = qvel[i]
                if env.floating_base:
                    d.qpos[:3] += self.offsets[i]
                if rank == 0:
                    mujoco.mj_forward(m, d)  # contacts and their forces, for MuJoCo's contact drawing
                else:
                    mujoco.mj_kinematics(m, d)
                    mujoco.mjv_addGeoms(m, d, self.handle.opt, self.handle.perturb,
                                        mujoco.mjtCatBit.mjCAT_DYNAMIC, scene)
            if scan is not None:
                self._add_points(scene, scan + self.offsets[self.followed])
        texts = [(mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_TOPLEFT, *self.overlay)]
        if self.status:
            texts.append((mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, self.status, ""))
        self.handle.set_texts(texts)  # (outside the lock: it waits for the render thread)
        self.handle.sync()

    def _scan_points(self) -> np.ndarray:
        """The followed robot's height-scan points (P, 3) at the ground height its policy reads."""
        env, w = self.env, self.worlds[self.followed]
        yaw = float(yaw_from_quat(env.root_quat[w]))
        c, s = np.cos(yaw), np.sin(yaw)
        points = env.height_points.detach().cpu().numpy()
        root = env.root_pos[w].detach().cpu().numpy()
        xy = np.stack((c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]), axis=1) + root[:2]
        heights = env.measured_heights[w].detach().cpu().numpy()
        return np.concatenate((xy, heights[:, None]), axis=1)

    @staticmethod
    def _add_points(scene: mujoco.MjvScene, points: np.ndarray) -> None:
        size = np.array([SCAN_POINT_RADIUS, 0.0, 0.0])
        for p in points:
            if scene.ngeom >= scene.maxgeom:
                return
            mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, size, p, np.eye(3).ravel(),
                                SCAN_POINT_RGBA)
            scene.ngeom += 1

    def close(self) -> None:
        self.handle.close()
