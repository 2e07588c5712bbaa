"""Robots as users bring them: URDFs whose visuals and collisions are mesh files.

The test writes its own robot into tmp_path, ROS-style:

    my_robot_pkg/urdf/robot.urdf      base: collision package://my_robot_pkg/meshes/base.stl (a 0.3 x 0.2 x 0.1 box),
                                            visual ../meshes/shell.obj (relative)
                                      arm (revolute about z): visual package://arm_pkg/arm.stl (asset.package_dirs)
    my_robot_pkg/meshes/base.stl, shell.obj
    elsewhere/arm_pkg/arm.stl

and checks that visual meshes are there and never collide, that the collision mesh collides as the box it is
(the robot rests on it with its weight on the ground), the "primitives" replacement, COLLADA conversion and the
one-line errors for a missing file or package.
"""

from __future__ import annotations

import sys

import mujoco
import numpy as np
import pytest
import torch
import trimesh
from conftest import make_deterministic

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg
from legged_lab.robots.loaders import RobotDescriptionError, meshes
from legged_lab.robots.model import build_robot
from legged_lab.scene import build_scene

BOX = (0.3, 0.2, 0.1)  # m, the base's collision mesh
BASE_MASS, ARM_MASS = 2.0, 0.5  # kg

URDF = """<?xml version="1.0"?>
<robot name="mesh_bot">
  <link name="base">
    <inertial><mass value="{base_mass}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    <visual><geometry><mesh filename="{visual}"/></geometry></visual>
    <collision><geometry><mesh filename="package://my_robot_pkg/meshes/base.stl"/></geometry></collision>
  </link>
  <joint name="arm_joint" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="5" velocity="5"/>
  </joint>
  <link name="arm">
    <inertial><mass value="{arm_mass}"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
    <visual>
      <origin xyz="0.1 0 0.02"/><geometry><mesh filename="package://arm_pkg/arm.stl" scale="2 1 1"/></geometry>
    </visual>
  </link>
</robot>
"""


@pytest.fixture
def robot_files(tmp_path):
    pkg = tmp_path / "my_robot_pkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    trimesh.creation.box(extents=BOX).export(pkg / "meshes" / "base.stl")
    trimesh.creation.icosphere(radius=0.12).export(pkg / "meshes" / "shell.obj")
    (tmp_path / "elsewhere" / "arm_pkg").mkdir(parents=True)
    trimesh.creation.box(extents=(0.2, 0.04, 0.04)).export(tmp_path / "elsewhere" / "arm_pkg" / "arm.stl")
    urdf = pkg / "urdf" / "robot.urdf"
    urdf.write_text(URDF.format(base_mass=BASE_MASS, arm_mass=ARM_MASS, visual="../meshes/shell.obj"))
    return tmp_path, urdf


def mesh_cfg(tmp_path, urdf, **asset):
    cfg = LeggedRobotCfg()
    cfg.env.num_envs = 2
    make_deterministic(cfg)
    cfg.asset.file = str(urdf)
    cfg.asset.package_dirs = {"arm_pkg": str(tmp_path / "elsewhere" / "arm_pkg")}
    cfg.asset.foot_name = "base"  # the base rests on the ground: its contact force is the weight
    cfg.init_state.pos = [0.0, 0.0, BOX[2] / 2 + 0.005]
    cfg.control.stiffness = {"arm": 5.0}
    cfg.control.damping = {"arm": 0.1}
    for key, value in asset.items():
        setattr(cfg.asset, key, value)
    return cfg


def _geoms(model, body: str):
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body(body).id]


def _extents_in_body(model, geom: int) -> np.ndarray:
    """Size of the geom's mesh along the body axes: its (recentred) vertices placed by the geom's pose."""
    mesh = model.geom_dataid[geom]
    start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
    vertices = model.mesh_vert[start:start + count] @ rotation.reshape(3, 3).T + model.geom_pos[geom]
    return vertices.max(axis=0) - vertices.min(axis=0)


def test_visual_meshes_load_and_never_collide(robot_files):
    tmp_path, urdf = robot_files
    robot = build_robot(mesh_cfg(tmp_path, urdf).asset)
    model = build_scene(robot, LeggedRobotCfg.sim, LeggedRobotCfg.terrain).model
    visual = [g for g in range(model.ngeom)
              if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and model.geom_contype[g] == 0]
    assert [model.body(model.geom_bodyid[g]).name for g in visual] == ["base", "arm"]
    for g in visual:
        assert model.geom_conaffinity[g] == 0 and model.mesh_vertnum[model.geom_dataid[g]] > 0
    (shell, arm) = visual
    np.testing.assert_allclose(_extents_in_body(model, shell), [0.24] * 3, atol=0.01)  # the icosphere, r 0.12
    np.testing.assert_allclose(_extents_in_body(model, arm), [0.4, 0.04, 0.04], atol=1e-6)  # the URDF scale 2 1 1
    assert float(model.body_mass.sum()) == pytest.approx(BASE_MASS + ARM_MASS)  # visuals add no mass


def test_collision_mesh_is_a_convex_hull_the_robot_stands_on(robot_files):
    tmp_path, urdf = robot_files
    env = LeggedRobot(mesh_cfg(tmp_path, urdf), device="cpu")
    model = env.mj_model
    (collision,) = [g for g in _geoms(model, "base") if model.geom_contype[g]]
    assert model.geom_type[collision] == mujoco.mjtGeom.mjGEOM_MESH
    assert model.mesh_graphadr[model.geom_dataid[collision]] >= 0  # MuJoCo built its convex hull
    np.testing.assert_allclose(_extents_in_body(model, collision), BOX, atol=1e-6)
    zeros = torch.zeros(env.num_envs, env.num_actions)
    forces = []
    for _ in range(25):  # 0.5 s
        env.step(zeros)
        forces.append(env.contact_forces[:, env.feet_indices[0], 2].clone())
    weight = (BASE_MASS + ARM_MASS) * 9.81
    torch.testing.assert_close(torch.stack(forces)[-10:].mean(0), torch.full((2,), weight), rtol=0.02, atol=0.0)
    # on the mesh's bottom face: half the box's height above the ground (a sphere or the visual would differ)
    torch.testing.assert_close(env.root_pos[:, 2], torch.full((2,), BOX[2] / 2), atol=2e-3, rtol=0.0)
    assert not bool(env.reset_buf.any())


def test_primitives_replace_a_collision_mesh_by_the_box_of_its_bounds(robot_files):
    tmp_path, urdf = robot_files
    cfg = mesh_cfg(tmp_path, urdf, collision_meshes="primitives")
    model = build_scene(build_robot(cfg.asset), cfg.sim, cfg.terrain).model
    (collision,) = [g for g in _geoms(model, "base") if model.geom_contype[g]]
    assert model.geom_type[collision] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(model.geom_size[collision], np.array(BOX) / 2, atol=1e-6)
    np.testing.assert_allclose(model.geom_pos[collision], 0.0, atol=1e-9)
    assert model.nmesh == 2  # the two visual meshes stay; the collision mesh is gone


def test_collada_mesh_is_converted(robot_files, tmp_path, monkeypatch):
    root, urdf = robot_files
    monkeypatch.setattr(meshes, "MESH_CACHE", tmp_path / "cache")
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(root / "my_robot_pkg" / "meshes" / "shell.dae")
    urdf.write_text(URDF.format(base_mass=BASE_MASS, arm_mass=ARM_MASS, visual="../meshes/shell.dae"))
    cfg = mesh_cfg(root, urdf)
    model = build_scene(build_robot(cfg.asset), cfg.sim, cfg.terrain).model
    (shell,) = [g for g in _geoms(model, "base") if model.geom_contype[g] == 0]
    np.testing.assert_allclose(_extents_in_body(model, shell), [0.1, 0.2, 0.3], atol=1e-6)
    assert len(list((tmp_path / "cache").glob("shell-*.stl"))) == 1
    build_robot(cfg.asset)  # a second build reuses the conversion
    assert len(list((tmp_path / "cache").iterdir())) == 1


def test_collada_without_pycollada_is_one_line(robot_files, tmp_path, monkeypatch):
    root, urdf = robot_files
    monkeypatch.setattr(meshes, "MESH_CACHE", tmp_path / "cache")
    monkeypatch.setitem(sys.modules, "collada", None)  # import collada raises ImportError
    (root / "my_robot_pkg" / "meshes" / "shell.dae").write_text("<COLLADA/>")
    urdf.write_text(URDF.format(base_mass=BASE_MASS, arm_mass=ARM_MASS, visual="../meshes/shell.dae"))
    cfg = mesh_cfg(root, urdf)
    with pytest.raises(RobotDescriptionError) as info:
        build_robot(cfg.asset)
    message = str(info.value)
    assert "\n" not in message and "shell.dae" in message and "pip install trimesh pycollada" in message


@pytest.mark.parametrize("break_it, named, fix", [
    ("missing_file", "base.stl", "set asset.package_dirs['my_robot_pkg'] to the package's folder"),
    ("unknown_package", "arm_pkg", "asset.package_dirs = {'arm_pkg': "),
])
def test_missing_mesh_or_package_is_one_line(robot_files, break_it, named, fix):
    tmp_path, urdf = robot_files
    cfg = mesh_cfg(tmp_path, urdf)
    if break_it == "missing_file":
        (tmp_path / "my_robot_pkg" / "meshes" / "base.stl").unlink()
    else:
        cfg.asset.package_dirs = {}
    with pytest.raises(RobotDescriptionError) as info:
        build_robot(cfg.asset)
    message = str(info.value)
    assert "\n" not in message and named in message and fix in message, message
    assert str(urdf) in message  # the robot file whose link names it


def test_package_folder_is_found_above_the_robot_file(robot_files):
    """package://my_robot_pkg/... with no package_dirs entry: the robot file sits inside my_robot_pkg/."""
    tmp_path, urdf = robot_files
    spec = build_robot(mesh_cfg(tmp_path, urdf).asset).spec
    files = sorted(mesh.file for mesh in spec.meshes)
    assert files == sorted([str(tmp_path / "my_robot_pkg" / "urdf" / ".." / "meshes" / "shell.obj"),
                            str(tmp_path / "my_robot_pkg" / "meshes" / "base.stl"),
                            str(tmp_path / "elsewhere" / "arm_pkg" / "arm.stl")])
