"""The curriculum heightfield: generator, torch height lookup vs MuJoCo's surface, anymal_rough env."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch
from conftest import make_deterministic

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.robots.description import build_robot
from legged_lab.tasks import registry
from legged_lab.terrains import HeightLookup, Terrain, generate_terrain


def rough_cfg(num_envs: int = 4):
    """A small, deterministic anymal_rough config: 3 levels x 5 types, 2 m border, no randomization."""
    cfg, _ = registry.get_cfgs("anymal_rough")
    cfg.env.num_envs = num_envs
    t = cfg.terrain
    t.num_rows, t.num_cols, t.border_size = 3, 5, 2.0
    t.spawn_xy_range = 0.0
    make_deterministic(cfg)
    return cfg


def tile(terrain: Terrain, cfg, i: int, j: int) -> np.ndarray:
    """Heights of tile (level i, type j) in MuJoCo order (rows along y)."""
    hs = cfg.horizontal_scale
    b, lpx, wpx = int(cfg.border_size / hs), int(cfg.terrain_length / hs), int(cfg.terrain_width / hs)
    return terrain.heights[b + j * wpx:b + (j + 1) * wpx, b + i * lpx:b + (i + 1) * lpx]


@pytest.fixture(scope="module")
def terrain_cfg():
    cfg = rough_cfg().terrain
    cfg.num_rows, cfg.num_cols = 5, 10
    return cfg


def test_generator_is_deterministic_and_shaped(terrain_cfg):
    a, b = generate_terrain(terrain_cfg), generate_terrain(terrain_cfg)
    np.testing.assert_array_equal(a.heights, b.heights)
    np.testing.assert_array_equal(a.env_origins, b.env_origins)
    terrain_cfg.seed += 1
    try:
        assert not np.array_equal(generate_terrain(terrain_cfg).heights, a.heights)  # obstacles and noise move
    finally:
        terrain_cfg.seed -= 1
    c = terrain_cfg
    assert a.heights.shape == (c.num_cols * 80 + 2 * 20, c.num_rows * 80 + 2 * 20)
    assert a.env_origins.shape == (c.num_rows, c.num_cols, 3)
    np.testing.assert_allclose(a.env_origins[2, 3, :2], [2.5 * c.terrain_length, 3.5 * c.terrain_width])
    # Proportions [0.1, 0.1, 0.35, 0.25, 0.2] over 10 columns (legged_gym's choice = j / num_cols + 0.001).
    assert a.tile_types == ["pit_slope", "rough_slope", "stairs_up", "stairs_up", "stairs_up", "stairs_up",
                            "stairs_down", "stairs_down", "discrete_obstacles", "discrete_obstacles"]
    # Flat border at 0, flat 2 x 2 m platform at every tile centre at the origin's height.
    assert np.all(a.heights[:20] == 0) and np.all(a.heights[:, -20:] == 0)
    for i in range(c.num_rows):
        for j in range(c.num_cols):
            h = tile(a, c, i, j)
            np.testing.assert_allclose(h[30:50, 30:50], a.env_origins[i, j, 2], atol=1e-9)


def test_difficulty_grows_with_row(terrain_cfg):
    t = generate_terrain(terrain_cfg)
    c = terrain_cfg

    def max_step(h):
        return max(np.abs(np.diff(h, axis=0)).max(), np.abs(np.diff(h, axis=1)).max())

    stairs_down = [max_step(tile(t, c, i, 6)) for i in range(c.num_rows)]
    stairs_up = [max_step(tile(t, c, i, 2)) for i in range(c.num_rows)]
    np.testing.assert_allclose(stairs_down, 0.05 + 0.18 * np.arange(c.num_rows) / c.num_rows, atol=1e-9)
    np.testing.assert_allclose(stairs_up, stairs_down, atol=1e-9)
    assert np.all(np.diff(t.env_origins[:, 6, 2]) > 0) and np.all(np.diff(t.env_origins[:, 2, 2]) < 0)
    slope = [max_step(tile(t, c, i, 0)) / c.horizontal_scale for i in range(c.num_rows)]
    assert slope[0] == 0 and np.all(np.diff(slope) > 0)
    assert np.all(np.diff(t.env_origins[:, 0, 2]) < 0)  # a pit: the robot walks up out of it
    obstacles = [np.abs(tile(t, c, i, 8)).max() for i in range(c.num_rows)]
    np.testing.assert_allclose(obstacles, 0.05 + 0.2 * np.arange(c.num_rows) / c.num_rows)


def test_lookup_reads_mujoco_row_order():
    # heights[r, c] = c + 100 r grows along +x and +y, so the min of a cell's vertices is its own.
    heights = np.add.outer(100.0 * np.arange(6), np.arange(9))
    t = Terrain(heights=heights, horizontal_scale=0.5, origin=np.array([-1.0, 2.0]), env_origins=np.zeros((1, 1, 3)),
                tile_types=[], tile_difficulty=np.zeros(1))
    lookup = HeightLookup(t, "cpu")
    xy = torch.tensor([[-1.0 + 0.5 * 3 + 0.2, 2.0 + 0.5 * 4 + 0.1], [-1.0 + 0.01, 2.0 + 0.01], [-9.0, 99.0]])
    np.testing.assert_allclose(lookup(xy).numpy(), [403.0, 0.0, 400.0])


def test_lookup_matches_mujoco_surface():
    cfg = rough_cfg()
    robot = build_robot(cfg.asset, cfg.sim, cfg.terrain)
    m, terrain = robot.model, robot.terrain
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert m.geom_type[geom] == mujoco.mjtGeom.mjGEOM_HFIELD
    lookup = HeightLookup(terrain, "cpu")
    hs, (ox, oy) = terrain.horizontal_scale, terrain.origin
    nrow, ncol = terrain.heights.shape

    def surface(x, y):
        dist = mujoco.mj_rayHfield(m, d, geom, np.array([x, y, 10.0]), np.array([0.0, 0.0, -1.0]))
        return 10.0 - dist

    rng = np.random.default_rng(0)
    # At grid vertices MuJoCo's surface is the vertex height.
    for r, c in zip(rng.integers(1, nrow - 2, 40), rng.integers(1, ncol - 2, 40), strict=True):
        z = surface(ox + c * hs + 1e-5, oy + r * hs + 1e-5)
        assert abs(z - terrain.heights[r, c]) < 2e-3, (r, c)
    # Anywhere, MuJoCo interpolates a cell's vertices and the lookup takes the lowest of three.
    pts = rng.uniform([0.0, 0.0], [24.0, 40.0], size=(200, 2))
    ours = lookup(torch.tensor(pts, dtype=torch.float32)).numpy()
    for (x, y), h in zip(pts, ours, strict=True):
        c, r = int((x - ox) / hs), int((y - oy) / hs)
        cell = terrain.heights[r:r + 2, c:c + 2]
        z = surface(x, y)
        assert cell.min() - 1e-3 <= z <= cell.max() + 1e-3
        assert abs(z - h) <= cell.max() - cell.min() + 1e-3
    # Tile origins lie on MuJoCo's surface.
    for x, y, z in terrain.env_origins.reshape(-1, 3):
        assert abs(surface(x, y) - z) < 1e-3


@pytest.fixture(scope="module")
def rough_env() -> LeggedRobot:
    torch.manual_seed(0)
    return LeggedRobot(rough_cfg(4), device="cpu")


def test_rough_env_spawns_stands_and_scans(rough_env):
    env = rough_env
    torch.manual_seed(0)
    env.reset()
    assert env.num_obs == 235 and env.obs_dict["critic"].shape == (4, 235)
    assert env.terrain_types.tolist() == [0, 1, 2, 3]
    expected = env.terrain_origins[env.terrain_levels, env.terrain_types]
    torch.testing.assert_close(env.env_origins, expected)
    torch.testing.assert_close(env.root_pos, expected + torch.tensor([0.0, 0.0, 0.6]))
    zeros = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(int(1.0 / env.dt)):
        env.step(zeros)
        assert torch.all(env.root_pos[:, 2] > env.env_origins[:, 2] + 0.3)
    assert int(env.sim.overflowed_worlds()) == 0
    assert not env.reset_buf.any()
    # Standing on the flat platform every scan point sees the platform.
    scan = env.obs_dict["policy"][:, 48:]
    want = torch.clip(env.root_pos[:, 2:3] - 0.5 - env.env_origins[:, 2:3], -1, 1) * 5.0
    torch.testing.assert_close(scan, want.expand(-1, 187), atol=1e-4, rtol=0)
    assert "Episode/terrain_level" in env.extras["log"]


def test_curriculum_moves_levels(rough_env):
    env = rough_env
    torch.manual_seed(0)
    env.reset()
    env.terrain_levels[:] = torch.tensor([1, 1, 1, 2])
    env.env_origins[:] = env.terrain_origins[env.terrain_levels, env.terrain_types]
    env.commands[:, :2] = torch.tensor([[1.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    # World 0 walked 5 m (> half a tile): up. World 1 walked 1 m of a commanded 10 m: down.
    # World 2 walked 3 m with no command: stays. World 3 walked far but does not reset: unchanged.
    walked = torch.tensor([[5.0, 0.0], [1.0, 0.0], [0.0, 3.0], [4.5, 0.0]])
    env.root_pos[:, :2] = env.env_origins[:, :2] + walked
    env.reset_idx(torch.tensor([True, True, True, False]))
    assert env.terrain_levels.tolist()[:3] == [2, 0, 1] and env.terrain_levels[3] == 2  # world 3 not reset
    torch.testing.assert_close(env.env_origins, env.terrain_origins[env.terrain_levels, env.terrain_types])
    torch.testing.assert_close(env.root_pos[:3], env.env_origins[:3] + torch.tensor([0.0, 0.0, 0.6]))
    assert float(env.extras["log"]["Episode/terrain_level"]) == pytest.approx(5 / 4)
    # Down from 0 stays at 0; up from the last level restarts at a level in [0, num_rows).
    env.terrain_levels[:] = torch.tensor([0, 2, 2, 2])
    env.env_origins[:] = env.terrain_origins[env.terrain_levels, env.terrain_types]
    env.commands[:, :2] = torch.tensor([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    env.root_pos[:, :2] = env.env_origins[:, :2] + torch.tensor([[0.5, 0.0], [5.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    env.reset_idx(torch.ones(4, dtype=torch.bool))
    assert env.terrain_levels[0] == 0 and 0 <= int(env.terrain_levels[1]) < 3
