"""The curriculum heightfield: generator, terrain types by name, torch height lookup vs MuJoCo's surface,
anymal_rough env."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import matplotlib.image as plt_image
import mujoco
import numpy as np
import pytest
import torch
import warp as wp
from conftest import make_deterministic

from legged_lab import task_registry
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.robots.model import build_robot
from legged_lab.runs.runner import make_runner
from legged_lab.scene import build_scene
from legged_lab.task_registry import TaskOptions
from legged_lab.terrains import TERRAIN_TYPES, HeightLookup, Terrain, Tile, generate_terrain, terrain_type
from legged_lab.terrains.terrain_types import terrain_shares
from legged_lab.utils.config import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def rough_cfg(num_envs: int = 4):
    """A small, deterministic anymal_rough config: 3 levels x 5 types, 2 m border, no randomization."""
    cfg, _ = task_registry.get_cfgs("anymal_rough")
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
    # Shares 0.05, 0.05, 0.1, 0.35, 0.25, 0.2 over 10 columns (legged_gym's choice = j / num_cols + 0.001).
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
                tile_types=[], tile_difficulty=np.zeros(1), flat_half_width=np.zeros((1, 1)))
    lookup = HeightLookup(t, "cpu")
    xy = torch.tensor([[-1.0 + 0.5 * 3 + 0.2, 2.0 + 0.5 * 4 + 0.1], [-1.0 + 0.01, 2.0 + 0.01], [-9.0, 99.0]])
    np.testing.assert_allclose(lookup(xy).numpy(), [403.0, 0.0, 400.0])


def test_lookup_matches_mujoco_surface():
    cfg = rough_cfg()
    scene = build_scene(build_robot(cfg.asset), cfg.sim, cfg.terrain)
    m, terrain = scene.model, scene.terrain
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
    # Every foot contact takes the ground's solref (terrain.solref), not a mix with the robot's.
    n = int(env.sim.num_contacts[0])
    solref = wp.to_torch(env.sim.d.contact.solref)[:n]
    assert n >= 4 * 4
    torch.testing.assert_close(solref, torch.tensor(env.cfg.terrain.solref).expand(n, 2), atol=1e-6, rtol=0)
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


def test_a_world_reset_for_unstable_physics_keeps_its_level(rough_env):
    """A world whose physics failed (thrown far, or short of its command) is not judged by the curriculum."""
    env = rough_env
    env.reset()
    env.assign_tiles(torch.tensor([1, 1, 1, 1]))
    env.commands[:, :2] = torch.tensor([1.0, 0.0])
    # Worlds 0 and 1 were thrown 5 m, worlds 2 and 3 got 1 m of a commanded 10 m; 1 and 3 were unstable.
    env.root_pos[:, :2] = env.env_origins[:, :2] + torch.tensor([[5.0, 0.0], [5.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    env.unstable[:] = torch.tensor([False, True, False, True])
    env.reset_idx(torch.ones(4, dtype=torch.bool))
    assert env.terrain_levels.tolist() == [2, 1, 0, 1]
    torch.testing.assert_close(env.env_origins, env.terrain_origins[env.terrain_levels, env.terrain_types])


# ------------------------------------------------------------------------------------------------
# terrain types by name; legged_gym's stepping stones, gaps and pits
def single_type(name: str, rows: int = 10):
    """A 10-level terrain of the one type ``name``; its tiles in [x, y] order."""
    cfg = rough_cfg().terrain
    cfg.num_rows, cfg.num_cols, cfg.terrain_proportions = rows, 1, {name: 1.0}
    t = generate_terrain(cfg)
    return t, [tile(t, cfg, i, 0).T for i in range(rows)]


def runs(line: np.ndarray) -> list[tuple[float, int]]:
    """(value, length) of the runs of equal values along ``line``."""
    edges = np.flatnonzero(np.diff(line)) + 1
    return [(float(part[0]), len(part)) for part in np.split(line, edges)]


def test_stepping_stones_shrink_with_difficulty():
    t, tiles = single_type("stepping_stones")
    # legged_gym: stones of 1.5 (1.05 - d) m, 0.05 m apart at d = 0 (no vertex between them) and 0.1 m after
    stone = [15, 14, 12, 11, 9, 8, 6, 5, 3, 2]  # vertices (0.1 m): 15.75, 14.25, 12.75, ... rounded down
    assert np.all(tiles[0] == 0.0)  # level 0: the stones touch
    for level in range(1, 10):
        h = tiles[level]
        assert set(np.unique(h)) == {0.0, -10.0}
        np.testing.assert_array_equal(h[20:60, 20:60], 0.0)  # the 4 m platform
        assert t.env_origins[level, 0, 2] == 0.0
        size = stone[level]
        # rows of stones along y, one vertex apart; in a row, stones of `size` vertices one vertex apart along x
        # (cut at the tile's edges); the first two rows lie off the platform
        assert np.all(h[:, size] == -10.0)
        for y in (0, size + 1):
            inner = runs(h[:, y])[1:-1]
            assert inner and all(n == (size if v == 0.0 else 1) for v, n in inner), (level, y, inner)


def test_gaps_widen_with_difficulty():
    t, tiles = single_type("gaps")
    for level, h in enumerate(tiles):
        width = level  # legged_gym: difficulty x 1 m, i.e. `level` vertices of 0.1 m
        line = h[:, 40]  # through the centre along x
        expected = [(0.0, 15 - width), (-5.0, width), (0.0, 50), (-5.0, width), (0.0, 15 - width)]
        assert runs(line) == (expected if width else [(0.0, 80)]), level
        np.testing.assert_array_equal(h[15:65, 15:65], 0.0)  # central square: 8 m tile - 3 m platform
        assert h.min() == (-5.0 if level else 0.0) and t.env_origins[level, 0, 2] == 0.0


def test_pits_deepen_with_difficulty():
    t, tiles = single_type("pits")
    for level, h in enumerate(tiles):
        depth = level / 10  # legged_gym: difficulty x 1 m
        np.testing.assert_allclose(h[20:60, 20:60], -depth)  # the 4 m pit the robot starts in
        outside = np.ones_like(h, dtype=bool)
        outside[20:60, 20:60] = False
        assert np.all(h[outside] == 0.0)
        assert t.env_origins[level, 0, 2] == pytest.approx(-depth)


@pytest.mark.parametrize("name", ["pit_slope", "smooth_slope", "rough_slope", "stairs_up", "stairs_down",
                                  "discrete_obstacles", "stepping_stones", "gaps", "pits"])
def test_every_type_spawns_robots_on_a_flat_platform(name):
    t, tiles = single_type(name)
    for level, h in enumerate(tiles):
        z = t.env_origins[level, 0, 2]
        # the default spawn_xy_range (1 m) around the centre vertex (40, 40) is flat at the spawn height
        np.testing.assert_allclose(h[30:51, 30:51], z, atol=1e-12, err_msg=f"{name} level {level}")
        assert t.flat_half_width[level, 0] >= 1.0


def test_a_spawn_range_off_the_platform_is_one_config_error():
    cfg = rough_cfg().terrain
    cfg.spawn_xy_range = 1.3  # stairs keep 2.6 m flat at their centre (legged_gym's 3 m platform less a step)
    with pytest.raises(ConfigError, match=r"terrain\.spawn_xy_range=1\.3 .*stairs_up tiles.*at most 1\.2") as info:
        generate_terrain(cfg)
    assert "\n" not in str(info.value)
    cfg.spawn_xy_range = 1.2
    generate_terrain(cfg)


def test_unknown_terrain_type_is_one_config_error_listing_the_known_ones():
    cfg = rough_cfg().terrain
    cfg.terrain_proportions = {"stairs_up": 0.5, "stairs": 0.5}
    with pytest.raises(ConfigError) as info:
        generate_terrain(cfg)
    message = str(info.value)
    assert "unknown terrain type 'stairs'" in message and "\n" not in message
    assert all(name in message for name in ("stairs_up", "stepping_stones", "gaps", "pits"))


def test_legged_gym_positional_proportions():
    # legged_gym's order: smooth slope (half pit_slope), rough slope, stairs up, stairs down, obstacles,
    # stepping stones, gaps, and pits take what is left up to 1
    assert terrain_shares([0.2, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3]) == pytest.approx(
        {"pit_slope": 0.1, "smooth_slope": 0.1, "stepping_stones": 0.3, "gaps": 0.3, "pits": 0.2})
    cfg = rough_cfg().terrain
    cfg.num_rows, cfg.num_cols, cfg.terrain_proportions = 2, 10, [0.2, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3]
    assert generate_terrain(cfg).tile_types == ["pit_slope", "smooth_slope"] + ["stepping_stones"] * 3 + \
        ["gaps"] * 3 + ["pits"] * 2
    assert terrain_shares({"gaps": 3.0, "pits": 1.0}) == {"gaps": 0.75, "pits": 0.25}  # a dict's shares are relative


@pytest.fixture
def ramp_type():
    """A terrain type registered from outside the package: a ramp along +x beyond the platform."""
    @terrain_type("test_ramp")
    def ramp(tile: Tile, difficulty: float) -> np.ndarray:
        h = tile.zeros()
        x = np.arange(tile.length_px) * tile.horizontal_scale - tile.length_px * tile.horizontal_scale / 2
        h += np.clip(x - tile.platform_size / 2, 0.0, None)[:, None] * difficulty
        return h

    yield ramp
    TERRAIN_TYPES.pop("test_ramp")


def test_a_type_registered_outside_the_package_is_used_by_name(ramp_type):
    cfg = rough_cfg().terrain
    cfg.num_rows, cfg.num_cols, cfg.terrain_proportions = 5, 4, {"pits": 1.0, "test_ramp": 1.0}
    t = generate_terrain(cfg)
    assert t.tile_types == ["pits", "pits", "test_ramp", "test_ramp"]
    h = tile(t, cfg, 4, 3).T  # difficulty 0.8: rises 0.8 m per m from 1.5 m ahead of the centre
    np.testing.assert_allclose(h[79, :], 0.8 * (3.9 - 1.5))
    np.testing.assert_allclose(h[:56, :], 0.0)
    with pytest.raises(ConfigError, match="terrain type 'test_ramp' is already registered"):
        terrain_type("test_ramp")(ramp_type)


def test_stones_gaps_and_pits_step_and_train():
    cfg = rough_cfg(6)
    t = cfg.terrain
    t.num_rows, t.num_cols, t.terrain_proportions = 3, 3, {"stepping_stones": 1, "gaps": 1, "pits": 1}
    t.max_init_terrain_level = 2
    env, _ = task_registry.make_env("anymal_rough", TaskOptions(device="cpu", seed=0), env_cfg=cfg)
    assert env.terrain.tile_types == ["stepping_stones", "gaps", "pits"]
    for _ in range(10):
        obs, rew, _, _ = env.step(torch.randn(6, 12))
        assert torch.isfinite(obs["policy"]).all() and torch.isfinite(rew).all()
    _, train_cfg = task_registry.get_cfgs("anymal_rough")
    train_cfg.runner.num_steps_per_env = 4
    runner, _, _ = make_runner(env, "anymal_rough", train_cfg=train_cfg, write_logs=False)
    runner.learn(1)
    assert all(torch.isfinite(p).all() for p in runner.alg.actor.parameters())


def test_terrain_image_script(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("terrain_image", ROOT / "scripts" / "terrain_image.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    out = tmp_path / "terrain.png"
    script.main(["--task=anymal_rough", "-o", str(out), "--set", "terrain.num_rows=3", "--set", "terrain.num_cols=2",
                 "--set", 'terrain.terrain_proportions={"gaps": 1, "pits": 1}'])
    assert f"wrote {out}" in capsys.readouterr().out
    image = plt_image.imread(out)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 300
    with pytest.raises(SystemExit) as exc:
        script.main(["--task=anymal_flat", "-o", str(tmp_path / "flat.png")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "terrain.mesh_type='plane'" in err


def _play_script():
    spec = importlib.util.spec_from_file_location("play", ROOT / "scripts" / "play.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


def test_play_uses_legged_gyms_settings_and_five_by_five_tiles_at_random_levels_unless_set():
    from legged_lab.runs.trained import judged_cfgs
    from legged_lab.utils.config import overridden_keys

    play = _play_script()

    def played(*overrides):
        env_cfg, _ = judged_cfgs("anymal_rough", TaskOptions(device="cpu", overrides=overrides))
        play.prepare_play_cfg(env_cfg, 64, overridden_keys(list(overrides)))
        return env_cfg

    env_cfg = played()
    terrain = env_cfg.terrain
    assert (terrain.num_rows, terrain.num_cols, terrain.curriculum) == (5, 5, False)
    # the robots start on every level of the small grid, not on the curriculum's first ones
    env, _ = task_registry.make_env("anymal_rough", TaskOptions(device="cpu"), env_cfg=env_cfg)
    assert env.terrain.heights.shape[0] * env.terrain.horizontal_scale < 5 * 8.0 + 2 * 25.0 + 1.0
    assert set(env.terrain_levels.tolist()) == {0, 1, 2, 3, 4}
    terrain = played("env.terrain.num_rows=7", "terrain.curriculum=True").terrain
    assert (terrain.num_rows, terrain.num_cols, terrain.curriculum) == (7, 5, True)
    env_cfg, _ = judged_cfgs("anymal_rough", TaskOptions(device="cpu"))
    play.prepare_play_cfg(env_cfg)
    assert env_cfg.env.num_envs == min(env_cfg.env.num_envs_cpu, 16) and not env_cfg.domain_rand.randomize_friction
    kept = ("env.num_envs=40", "domain_rand.randomize_friction=True")
    env_cfg, _ = judged_cfgs("anymal_rough", TaskOptions(device="cpu", overrides=kept))
    play.prepare_play_cfg(env_cfg, None, overridden_keys(list(kept)))
    assert env_cfg.env.num_envs == 40 and env_cfg.domain_rand.randomize_friction
    flat, _ = task_registry.get_cfgs("anymal_flat")
    rows, cols = flat.terrain.num_rows, flat.terrain.num_cols
    play.prepare_play_cfg(flat, None)
    assert (flat.terrain.num_rows, flat.terrain.num_cols) == (rows, cols)  # a plane: no grid to draw
