"""Terrain types: registered functions from a tile and its difficulty to the tile's heights.

A type is a function ``(tile, difficulty) -> heights`` registered by name with ``@terrain_type("name")``;
``terrain.terrain_proportions`` shares the tile columns among types by name. ``difficulty`` is the tile
row's ``level / num_rows``, in [0, 1). Heights are metres, an array of shape ``(tile.length_px,
tile.width_px)`` in legged_gym's [x, y] order (isaacgym's terrain_utils), 0 at the tile's edge. Robots
spawn at the tile's centre: a type keeps a flat platform there (``tile.platform_size`` m square), and
the terrain generator checks that ``terrain.spawn_xy_range`` stays on it.

The built-in types are legged_gym's, with its difficulty scaling (``Terrain.make_terrain``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from legged_lab.utils.config import ConfigError

TerrainFunction = Callable[["Tile", float], np.ndarray]
TERRAIN_TYPES: dict[str, TerrainFunction] = {}  # name -> function, in registration order

# legged_gym's positional terrain_proportions, in the order of its make_terrain: its first share (smooth
# slopes) is half pit_slope, half smooth_slope, and the share left up to 1 goes to pits.
LEGGED_GYM_ORDER = ("smooth_slope", "rough_slope", "stairs_up", "stairs_down", "discrete_obstacles",
                    "stepping_stones", "gaps", "pits")


@dataclasses.dataclass(frozen=True)
class Tile:
    """The tile being generated: its vertex grid, its spawn platform and the generator's random numbers."""

    length_px: int  # vertices along x
    width_px: int  # vertices along y
    horizontal_scale: float  # m between vertices
    platform_size: float  # m, side of the flat square at the centre
    rng: np.random.Generator

    def zeros(self) -> np.ndarray:
        return np.zeros((self.length_px, self.width_px))

    def px(self, length: float) -> int:
        """Vertex steps in ``length`` m, rounded down as legged_gym does, but not by float error (0.3 m / 0.1 m
        is 3, where int() gives 2)."""
        return int(length / self.horizontal_scale + 1e-6)

    def centre(self, side: float) -> tuple[slice, slice]:
        """The centred square of ``side`` m (legged_gym's platform indexing)."""
        p = self.px(side)
        nx, ny = self.length_px, self.width_px
        return slice((nx - p) // 2, (nx + p) // 2), slice((ny - p) // 2, (ny + p) // 2)


def terrain_type(name: str) -> Callable[[TerrainFunction], TerrainFunction]:
    """Register a function ``(tile, difficulty) -> heights`` as the terrain type ``name``."""

    def register(fn: TerrainFunction) -> TerrainFunction:
        if name in TERRAIN_TYPES:
            raise ConfigError(f"terrain type {name!r} is already registered (by {TERRAIN_TYPES[name].__module__}): "
                              "choose another name")
        TERRAIN_TYPES[name] = fn
        return fn

    return register


def terrain_shares(proportions: dict | list | tuple) -> dict[str, float]:
    """The types that get tile columns and their shares (summing to 1), in column order, from
    ``terrain.terrain_proportions``: a {type name: share} dict, or legged_gym's positional list
    (LEGGED_GYM_ORDER). An unknown type name is a ConfigError listing the known ones."""
    if isinstance(proportions, dict):
        named = dict(proportions)
    else:
        if len(proportions) > len(LEGGED_GYM_ORDER):
            raise ConfigError(f"terrain.terrain_proportions lists {len(proportions)} shares, but legged_gym's order "
                              f"has {len(LEGGED_GYM_ORDER)} types ({', '.join(LEGGED_GYM_ORDER)}): use a "
                              "{type name: share} dict")
        named = {}
        for name, share in zip(LEGGED_GYM_ORDER, proportions, strict=False):
            if name == "smooth_slope":
                named.update(pit_slope=share / 2, smooth_slope=share / 2)
            else:
                named[name] = share
        named["pits"] = named.get("pits", 0.0) + max(0.0, 1.0 - sum(proportions))
    unknown = [name for name in named if name not in TERRAIN_TYPES]
    if unknown:
        raise ConfigError(f"unknown terrain type {unknown[0]!r} in terrain.terrain_proportions; known types: "
                          f"{', '.join(TERRAIN_TYPES)}")
    shares = {name: float(share) for name, share in named.items() if share > 0}
    total = sum(shares.values())
    return {name: share / total for name, share in shares.items()}


# ---------------------------------------------------------------------------------------------
# building blocks (isaacgym's terrain_utils, in metres)
def pyramid_slope(tile: Tile, slope: float) -> np.ndarray:
    """A four-sided pyramid rising by ``slope`` (m/m) from the edge, flat on top over the platform."""
    h = tile.zeros()
    nx, ny = h.shape
    cx, cy = nx // 2, ny // 2
    xx = (cx - np.abs(cx - np.arange(nx))) / cx
    yy = (cy - np.abs(cy - np.arange(ny))) / cy
    h += slope * (nx * tile.horizontal_scale / 2) * xx[:, None] * yy[None, :]
    p = tile.px(tile.platform_size / 2)
    corner = h[cx - p, cy - p]
    np.clip(h, min(corner, 0.0), max(corner, 0.0), out=h)
    return h


def uniform_noise(tile: Tile, lo: float, hi: float, step: float, downsampled: float) -> np.ndarray:
    """Random heights in [lo, hi] (multiples of ``step``) on a grid of ``downsampled`` m, bilinearly upsampled."""
    nx, ny, hs = tile.length_px, tile.width_px, tile.horizontal_scale
    levels = np.arange(lo, hi + step / 2, step)
    mx, my = int(nx * hs / downsampled), int(ny * hs / downsampled)
    coarse = tile.rng.choice(levels, (mx, my))
    fx = np.linspace(0, mx - 1, nx)
    fy = np.linspace(0, my - 1, ny)
    x0, y0 = np.minimum(fx.astype(int), mx - 2), np.minimum(fy.astype(int), my - 2)
    tx, ty = (fx - x0)[:, None], (fy - y0)[None, :]
    c00, c10 = coarse[x0][:, y0], coarse[x0 + 1][:, y0]
    c01, c11 = coarse[x0][:, y0 + 1], coarse[x0 + 1][:, y0 + 1]
    up = (1 - tx) * (1 - ty) * c00 + tx * (1 - ty) * c10 + (1 - tx) * ty * c01 + tx * ty * c11
    return np.round(up / step) * step


def pyramid_stairs(tile: Tile, step_width: float, step_height: float) -> np.ndarray:
    """Square rings of ``step_width`` m, each ``step_height`` m above the outer one, up to the platform."""
    h = tile.zeros()
    w, p = tile.px(step_width), tile.px(tile.platform_size)
    x0, x1, y0, y1 = 0, h.shape[0], 0, h.shape[1]
    height = 0.0
    while (x1 - x0) > p and (y1 - y0) > p:
        x0, x1, y0, y1 = x0 + w, x1 - w, y0 + w, y1 - w
        height += step_height
        h[x0:x1, y0:y1] = height
    return h


# ---------------------------------------------------------------------------------------------
# legged_gym's types, scaled with difficulty as in its make_terrain
@terrain_type("smooth_slope")
def smooth_slope(tile: Tile, difficulty: float) -> np.ndarray:
    """A pyramid, slope 0.4 x difficulty: the robot starts on top and walks down."""
    return pyramid_slope(tile, 0.4 * difficulty)


@terrain_type("pit_slope")
def pit_slope(tile: Tile, difficulty: float) -> np.ndarray:
    """An inverted pyramid, slope 0.4 x difficulty: the robot starts in the pit and walks up
    (legged_gym's first half of the smooth slopes)."""
    return pyramid_slope(tile, -0.4 * difficulty)


@terrain_type("rough_slope")
def rough_slope(tile: Tile, difficulty: float) -> np.ndarray:
    """The smooth slope plus uniform noise of +-5 cm on a 0.2 m grid; the platform is kept flat."""
    h = pyramid_slope(tile, 0.4 * difficulty)
    noise = uniform_noise(tile, -0.05, 0.05, 0.005, 0.2)
    noise[tile.centre(tile.platform_size)] = 0.0
    return h + noise


@terrain_type("stairs_up")
def stairs_up(tile: Tile, difficulty: float) -> np.ndarray:
    """A pit of stairs, 0.31 m deep steps of 0.05 + 0.18 x difficulty m: walking out of the centre climbs."""
    return pyramid_stairs(tile, 0.31, -(0.05 + 0.18 * difficulty))


@terrain_type("stairs_down")
def stairs_down(tile: Tile, difficulty: float) -> np.ndarray:
    """A pyramid of stairs, steps of 0.05 + 0.18 x difficulty m: walking out of the centre descends."""
    return pyramid_stairs(tile, 0.31, 0.05 + 0.18 * difficulty)


@terrain_type("discrete_obstacles")
def discrete_obstacles(tile: Tile, difficulty: float) -> np.ndarray:
    """20 boxes of 1-2 m sides, each +-0.5 or +-1 times 0.05 + 0.2 x difficulty m high."""
    h = tile.zeros()
    nx, ny, rng = tile.length_px, tile.width_px, tile.rng
    max_height = 0.05 + 0.2 * difficulty
    heights = [-max_height, -max_height / 2, max_height / 2, max_height]
    sizes = range(tile.px(1.0), tile.px(2.0), 4)
    for _ in range(20):
        w, d = rng.choice(sizes), rng.choice(sizes)
        i, j = rng.choice(range(0, nx - w, 4)), rng.choice(range(0, ny - d, 4))
        h[i:i + w, j:j + d] = rng.choice(heights)
    h[tile.centre(tile.platform_size)] = 0.0
    return h


# legged_gym's stepping stones and pits keep a platform 1 m wider than its other types (4 m for 3 m)
WIDE_PLATFORM = 1.0
STONE_HOLE_DEPTH = 10.0  # m below the stones (terrain_utils' default)
GAP_DEPTH = 5.0  # m (legged_gym's -1000 height units of 5 mm)


@terrain_type("stepping_stones")
def stepping_stones(tile: Tile, difficulty: float) -> np.ndarray:
    """Square stones of 1.5 x (1.05 - difficulty) m, 0.1 m apart (touching at difficulty 0), in rows along y,
    each row shifted by a random part of a stone; holes 10 m deep."""
    nx, ny = tile.length_px, tile.width_px
    size = max(1, tile.px(1.5 * (1.05 - difficulty)))
    gap = tile.px(0.05 if difficulty == 0 else 0.1)
    h = np.full((nx, ny), -STONE_HOLE_DEPTH)
    y = 0
    while y < ny:
        rows = slice(y, min(ny, y + size))
        x = int(tile.rng.integers(0, size))
        h[0:max(0, x - gap), rows] = 0.0  # the row's first stone, cut by the tile's edge
        while x < nx:
            h[x:min(nx, x + size), rows] = 0.0
            x += size + gap
        y += size + gap
    h[tile.centre(tile.platform_size + WIDE_PLATFORM)] = 0.0
    return h


@terrain_type("gaps")
def gaps(tile: Tile, difficulty: float) -> np.ndarray:
    """A square moat, difficulty x 1 m wide and 5 m deep, around a central square of (tile - platform_size)
    side (legged_gym's gap_terrain: 5 m for an 8 m tile and a 3 m platform)."""
    h = tile.zeros()
    nx, ny = tile.length_px, tile.width_px
    gap, p = tile.px(1.0 * difficulty), tile.px(tile.platform_size)
    cx, cy = nx // 2, ny // 2
    x1, y1 = (nx - p) // 2, (ny - p) // 2  # half sides of the central square
    x2, y2 = x1 + gap, y1 + gap
    h[max(0, cx - x2):cx + x2, max(0, cy - y2):cy + y2] = -GAP_DEPTH
    h[cx - x1:cx + x1, cy - y1:cy + y1] = 0.0
    return h


@terrain_type("pits")
def pits(tile: Tile, difficulty: float) -> np.ndarray:
    """The robot starts at the bottom of a square pit, difficulty x 1 m deep, as wide as the platform + 1 m."""
    h = tile.zeros()
    p = tile.px((tile.platform_size + WIDE_PLATFORM) / 2)
    cx, cy = tile.length_px // 2, tile.width_px // 2
    h[cx - p:cx + p, cy - p:cy + p] = -1.0 * difficulty
    return h
