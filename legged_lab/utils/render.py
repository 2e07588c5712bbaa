"""Offscreen videos with MuJoCo's renderer.

MUJOCO_GL must be chosen before mujoco is first imported: scripts call ``select_gl_backend()``
at the top. EGL serves both cases: NVIDIA's EGL on a GPU machine, Mesa's software EGL on a CPU one
(set MUJOCO_GL=osmesa yourself to use OSMesa instead).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def select_gl_backend() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")


class VideoRecorder:
    """Renders world 0 of a Simulator from the camera that follows the robot and writes an mp4."""

    def __init__(self, sim, width: int = 640, height: int = 360, camera: str = "track", world: int = 0) -> None:
        import mujoco

        self._mujoco = mujoco
        if mujoco.mj_name2id(sim.mj_model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            cameras = [sim.mj_model.camera(i).name for i in range(sim.mj_model.ncam)]
            raise ValueError(f"camera {camera!r} is not a camera of the model; its cameras: {cameras}")
        self.sim, self.world, self.camera = sim, world, camera
        self.renderer = mujoco.Renderer(sim.mj_model, height=height, width=width)
        self.frames = []

    def capture(self) -> None:
        mjd = self.sim.get_mjdata(self.world)
        self.renderer.update_scene(mjd, camera=self.camera)
        self.frames.append(self.renderer.render().copy())

    def save(self, path: str | Path, fps: float) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            import imageio.v2 as imageio
            import imageio_ffmpeg  # noqa: F401  (without it imageio picks a non-video plugin for .mp4)

            imageio.mimsave(path, self.frames, fps=fps, macro_block_size=1)
        except ImportError:
            # No ffmpeg plugin here: OpenCV's writer, where it is installed, also makes mp4.
            import cv2

            h, w = self.frames[0].shape[:2]
            writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
            for frame in self.frames:
                writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
            writer.release()
        return path

    def save_frame(self, path: str | Path, index: int = -1) -> Path:
        import imageio.v2 as imageio

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        imageio.imwrite(path, self.frames[index])
        return path

    def save_contact_sheet(self, path: str | Path, dt: float, count: int = 12, columns: int = 4,
                           title: str = "") -> Path:
        """``count`` frames spread evenly over the recording (first to last) in a grid, each labelled with its
        time (``dt`` s between frames): a run judged at a glance."""
        from legged_lab.utils.plots import pyplot, save_figure

        plt = pyplot()
        picks = np.unique(np.linspace(0, len(self.frames) - 1, min(count, len(self.frames))).round().astype(int))
        rows = -(-len(picks) // columns)
        h, w = self.frames[0].shape[:2]
        fig, axes = plt.subplots(rows, columns, figsize=(columns * 3.2, rows * 3.2 * h / w + 0.4), squeeze=False)
        for ax in axes.flat:
            ax.axis("off")
        for ax, index in zip(axes.flat, picks, strict=False):
            ax.imshow(self.frames[index])
            ax.set_title(f"t = {(index + 1) * dt:.2f} s", fontsize=9)  # frames follow the steps
        if title:
            fig.suptitle(title)
        return save_figure(fig, path)

    def close(self) -> None:
        self.renderer.close()
