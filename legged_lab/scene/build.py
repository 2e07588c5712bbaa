"""The scene of one world: a robot model (legged_lab.robots.model) on the ground, with a light, a tracking camera,
the ``sim`` section's solver options and the viewer's framing; compiled."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from legged_lab.robots.model import RobotModel, compile_model
from legged_lab.scene.ground import add_ground
from legged_lab.sim.options import apply_options


@dataclasses.dataclass
class Scene:
    """The compiled world the simulator steps, the spec it was compiled from (legged_lab.deploy.scene writes it as
    MJCF), and the terrain under it."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    terrain: object = None  # legged_lab.terrains.Terrain when terrain.mesh_type == "heightfield", else None


def build_scene(robot: RobotModel, sim_cfg, terrain_cfg, viewer_cfg=None) -> Scene:
    """``robot`` (its spec is copied, not changed) on the ground of ``terrain_cfg``, with a light, the tracking
    camera, ``sim_cfg``'s options; ``viewer_cfg`` (camera_distance, width, height) places the camera and sizes
    the offscreen frame for videos."""
    camera_distance = viewer_cfg.camera_distance if viewer_cfg is not None else 1.0
    spec = robot.spec.copy()
    terrain = add_ground(spec, terrain_cfg)
    spec.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                              diffuse=[0.7, 0.7, 0.7])
    _add_camera(spec.worldbody.first_body(), camera_distance)
    apply_options(spec.option, sim_cfg)

    # MuJoCo scales the camera's near plane, the viewer's contact arrows and frames by the model's extent, and its
    # viewer looks at the model's centre: a heightfield of 100 m and more would set both (the near plane 2.5 m away
    # hid an A1 from its tracking camera).
    whole = compile_model(spec, robot.source)
    spec.stat.center, spec.stat.extent = _robot_bounds(whole)
    spec.visual.map.zfar = max(spec.visual.map.zfar, whole.stat.extent / spec.stat.extent)  # the whole terrain
    # The offscreen frame bounds what mujoco.Renderer draws: at least the videos' size.
    spec.visual.global_.offwidth = max(1280, viewer_cfg.width if viewer_cfg is not None else 0)
    spec.visual.global_.offheight = max(720, viewer_cfg.height if viewer_cfg is not None else 0)
    return Scene(spec=spec, model=compile_model(spec, robot.source), terrain=terrain)


def _robot_bounds(model: mujoco.MjModel) -> tuple[np.ndarray, float]:
    """The centre and the largest side of the robot's bounding box at its reference pose: MuJoCo's own centre and
    extent of a model whose floor is a plane (an infinite plane does not count there)."""
    robot = model.geom_bodyid > 0
    if not robot.any():  # a robot of bodies only: MuJoCo's own values
        return model.stat.center.copy(), float(model.stat.extent)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    radius = model.geom_rbound[robot, None]
    lo = (data.geom_xpos[robot] - radius).min(axis=0)
    hi = (data.geom_xpos[robot] + radius).max(axis=0)
    return 0.5 * (lo + hi), float((hi - lo).max())


def _add_camera(root, distance: float) -> None:
    # A camera that follows the robot from behind and to the side, used by play.py's videos.
    root.add_camera(name="track", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                    pos=[-1.6 * distance, -2.2 * distance, 1.0 * distance],
                    xyaxes=[0.81, -0.59, 0, 0.20, 0.28, 0.94])
