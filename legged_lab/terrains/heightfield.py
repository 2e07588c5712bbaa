"""legged_gym's curriculum terrain as one height grid, and a torch lookup into it.

The grid is ``num_rows x num_cols`` tiles of ``terrain_length x terrain_width`` m surrounded by a
flat border. Tile row ``i`` (along world x) is the difficulty level ``i / num_rows``; tile column
``j`` (along world y) is a terrain type chosen by ``terrain_proportions`` (cumulative, legged_gym's
order): smooth slope, rough slope, stairs up, stairs down, discrete obstacles. Every tile has a flat
square platform of ``platform_size`` m at its centre where robots spawn.

Heights are in metres and stored in MuJoCo's heightfield order: ``heights[r, c]`` is the vertex at
world ``x = origin_x + c * horizontal_scale``, ``y = origin_y + r * horizontal_scale`` (rows along y,
row 0 at -y). The vertex grid starts at ``(-border_size, -border_size)`` so tile ``(i, j)`` is
centred at ``((i + 0.5) * terrain_length, (j + 0.5) * terrain_width)``, as in legged_gym.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

# Terrain type names, in the order of cfg.terrain.terrain_proportions.
TERRAIN_TYPES = ("smooth_slope", "rough_slope", "stairs_up", "stairs_down", "discrete_obstacles")


@dataclasses.dataclass
class Terrain:
    heights: np.ndarray  # (nrow, ncol) metres, MuJoCo order (rows along y)
    horizontal_scale: float  # m between vertices
    origin: np.ndarray  # (2,) world xy of vertex [0, 0]
    env_origins: np.ndarray  # (num_rows, num_cols, 3) spawn point of every tile, z = platform height
    tile_types: list[str]  # type name of each tile column
    tile_difficulty: np.ndarray  # (num_rows,) difficulty of each tile row

    @property
    def size_xy(self) -> tuple[float, float]:
        """Extent (m) of the vertex grid along x and y."""
        nrow, ncol = self.heights.shape
        return (ncol - 1) * self.horizontal_scale, (nrow - 1) * self.horizontal_scale

    @property
    def center(self) -> np.ndarray:
        """World xy of the grid's centre (the MuJoCo hfield geom's position)."""
        sx, sy = self.size_xy
        return self.origin + 0.5 * np.array([sx, sy])


# ---------------------------------------------------------------------------------------------
# sub-terrains, in legged_gym's (isaacgym terrain_utils) [x, y] pixel order, heights in metres
def _pyramid_slope(h: np.ndarray, slope: float, platform: float, hs: float) -> None:
    nx, ny = h.shape
    cx, cy = nx // 2, ny // 2
    xx = (cx - np.abs(cx - np.arange(nx))) / cx
    yy = (cy - np.abs(cy - np.arange(ny))) / cy
    h += slope * (nx * hs / 2) * xx[:, None] * yy[None, :]
    p = int(platform / hs / 2)
    corner = h[cx - p, cy - p]
    np.clip(h, min(corner, 0.0), max(corner, 0.0), out=h)


def _uniform_noise(h: np.ndarray, rng: np.random.Generator, lo: float, hi: float, step: float,
                   downsampled: float, hs: float) -> np.ndarray:
    """Random heights on a coarse grid, bilinearly upsampled (terrain_utils.random_uniform_terrain)."""
    nx, ny = h.shape
    levels = np.arange(lo, hi + step / 2, step)
    mx, my = int(nx * hs / downsampled), int(ny * hs / downsampled)
    coarse = rng.choice(levels, (mx, my))
    fx = np.linspace(0, mx - 1, nx)
    fy = np.linspace(0, my - 1, ny)
    x0, y0 = np.minimum(fx.astype(int), mx - 2), np.minimum(fy.astype(int), my - 2)
    tx, ty = (fx - x0)[:, None], (fy - y0)[None, :]
    c00, c10 = coarse[x0][:, y0], coarse[x0 + 1][:, y0]
    c01, c11 = coarse[x0][:, y0 + 1], coarse[x0 + 1][:, y0 + 1]
    up = (1 - tx) * (1 - ty) * c00 + tx * (1 - ty) * c10 + (1 - tx) * ty * c01 + tx * ty * c11
    return np.round(up / step) * step


def _pyramid_stairs(h: np.ndarray, step_width: float, step_height: float, platform: float, hs: float) -> None:
    w, p = int(step_width / hs), int(platform / hs)
    x0, x1, y0, y1 = 0, h.shape[0], 0, h.shape[1]
    height = 0.0
    while (x1 - x0) > p and (y1 - y0) > p:
        x0, x1, y0, y1 = x0 + w, x1 - w, y0 + w, y1 - w
        height += step_height
        h[x0:x1, y0:y1] = height


def _discrete_obstacles(h: np.ndarray, rng: np.random.Generator, max_height: float, min_size: float,
                        max_size: float, num_rects: int, platform: float, hs: float) -> None:
    nx, ny = h.shape
    heights = [-max_height, -max_height / 2, max_height / 2, max_height]
    sizes = range(int(min_size / hs), int(max_size / hs), 4)
    for _ in range(num_rects):
        w, d = rng.choice(sizes), rng.choice(sizes)
        i, j = rng.choice(range(0, nx - w, 4)), rng.choice(range(0, ny - d, 4))
        h[i:i + w, j:j + d] = rng.choice(heights)
    p = int(platform / hs)
    h[(nx - p) // 2:(nx + p) // 2, (ny - p) // 2:(ny + p) // 2] = 0.0


def _make_tile(kind: str, difficulty: float, cfg, rng: np.random.Generator) -> np.ndarray:
    hs, platform = cfg.horizontal_scale, cfg.platform_size
    nx, ny = int(cfg.terrain_length / hs), int(cfg.terrain_width / hs)
    h = np.zeros((nx, ny))
    slope = 0.4 * difficulty
    step_height = 0.05 + 0.18 * difficulty
    if kind == "smooth_slope":
        # legged_gym makes half of the slope columns pits (negative slope): the robot walks up from them.
        _pyramid_slope(h, slope, platform, hs)
    elif kind == "rough_slope":
        _pyramid_slope(h, slope, platform, hs)
        noise = _uniform_noise(h, rng, -0.05, 0.05, 0.005, 0.2, hs)
        p = int(platform / hs)  # keep the spawn platform flat
        noise[(nx - p) // 2:(nx + p) // 2, (ny - p) // 2:(ny + p) // 2] = 0.0
        h += noise
    elif kind == "stairs_up":  # a pit of stairs: walking out of the centre climbs
        _pyramid_stairs(h, 0.31, -step_height, platform, hs)
    elif kind == "stairs_down":
        _pyramid_stairs(h, 0.31, step_height, platform, hs)
    elif kind == "discrete_obstacles":
        _discrete_obstacles(h, rng, 0.05 + 0.2 * difficulty, 1.0, 2.0, 20, platform, hs)
    elif kind == "pit_slope":
        _pyramid_slope(h, -slope, platform, hs)
    else:
        raise ValueError(f"unknown terrain type {kind!r}")
    return h


def _tile_kind(choice: float, proportions: np.ndarray) -> str:
    for k, bound in enumerate(proportions):
        if choice < bound:
            if k == 0 and choice < bound / 2:
                return "pit_slope"  # legged_gym: slope *= -1 for the first half of the smooth slopes
            return TERRAIN_TYPES[k]
    return TERRAIN_TYPES[-1]


def generate_terrain(cfg) -> Terrain:
    """Build the curriculum terrain of ``cfg`` (a config's ``terrain`` section). Seeded by ``cfg.seed``."""
    rng = np.random.default_rng(cfg.seed)
    hs = cfg.horizontal_scale
    lpx, wpx, border = int(cfg.terrain_length / hs), int(cfg.terrain_width / hs), int(cfg.border_size / hs)
    proportions = np.cumsum(np.asarray(cfg.terrain_proportions, dtype=float))
    hxy = np.zeros((cfg.num_rows * lpx + 2 * border, cfg.num_cols * wpx + 2 * border))
    origins = np.zeros((cfg.num_rows, cfg.num_cols, 3))
    kinds = []
    for j in range(cfg.num_cols):
        kind = _tile_kind(j / cfg.num_cols + 0.001, proportions)
        kinds.append(kind)
        for i in range(cfg.num_rows):
            tile = _make_tile(kind, i / cfg.num_rows, cfg, rng)
            x0, y0 = border + i * lpx, border + j * wpx
            hxy[x0:x0 + lpx, y0:y0 + wpx] = tile
            # Spawn height: the highest point of the central 2 x 2 m (legged_gym).
            a, b = int((cfg.terrain_length / 2 - 1) / hs), int((cfg.terrain_length / 2 + 1) / hs)
            c, d = int((cfg.terrain_width / 2 - 1) / hs), int((cfg.terrain_width / 2 + 1) / hs)
            origins[i, j] = ((i + 0.5) * cfg.terrain_length, (j + 0.5) * cfg.terrain_width, tile[a:b, c:d].max())
    return Terrain(
        heights=np.ascontiguousarray(hxy.T), horizontal_scale=hs,
        origin=np.array([-cfg.border_size, -cfg.border_size], dtype=float), env_origins=origins,
        tile_types=kinds, tile_difficulty=np.arange(cfg.num_rows) / cfg.num_rows,
    )


class HeightLookup:
    """Terrain height at world xy points, in torch, as legged_gym's ``_get_heights``.

    A point falls in the grid cell whose lower-left vertex is ``floor((p - origin) / scale)``; its
    height is the minimum of that vertex and its +x and +y neighbours (legged_gym's choice: robots
    see the lower side of an edge). Points outside the grid take the nearest border cell.
    """

    def __init__(self, terrain: Terrain, device: torch.device | str) -> None:
        self.heights = torch.tensor(terrain.heights, dtype=torch.float32, device=device)
        self.origin = torch.tensor(terrain.origin, dtype=torch.float32, device=device)
        self.inv_scale = 1.0 / terrain.horizontal_scale
        self.nrow, self.ncol = terrain.heights.shape

    def __call__(self, xy: torch.Tensor) -> torch.Tensor:
        """``xy`` (..., 2) world points -> (...) heights (m)."""
        idx = torch.floor((xy - self.origin) * self.inv_scale).long()
        c = idx[..., 0].clamp(0, self.ncol - 2)
        r = idx[..., 1].clamp(0, self.nrow - 2)
        h = self.heights
        return torch.minimum(torch.minimum(h[r, c], h[r, c + 1]), h[r + 1, c])
