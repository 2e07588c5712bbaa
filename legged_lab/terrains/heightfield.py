"""legged_gym's curriculum terrain as one height grid, and a torch lookup into it.

The grid is ``num_rows x num_cols`` tiles of ``terrain_length x terrain_width`` m surrounded by a
flat border. Tile row ``i`` (along world x) is the difficulty level ``i / num_rows``; tile column
``j`` (along world y) is a terrain type (legged_lab.terrains.terrain_types), the columns shared among
the types of ``terrain_proportions`` in its order. Every tile has a flat platform at its centre where
robots spawn.

Heights are in metres and stored in MuJoCo's heightfield order: ``heights[r, c]`` is the vertex at
world ``x = origin_x + c * horizontal_scale``, ``y = origin_y + r * horizontal_scale`` (rows along y,
row 0 at -y). The vertex grid starts at ``(-border_size, -border_size)`` so tile ``(i, j)`` is
centred at ``((i + 0.5) * terrain_length, (j + 0.5) * terrain_width)``, as in legged_gym.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from legged_lab.terrains.terrain_types import TERRAIN_TYPES, Tile, terrain_shares
from legged_lab.utils.config import ConfigError


@dataclasses.dataclass
class Terrain:
    heights: np.ndarray  # (nrow, ncol) metres, MuJoCo order (rows along y)
    horizontal_scale: float  # m between vertices
    origin: np.ndarray  # (2,) world xy of vertex [0, 0]
    env_origins: np.ndarray  # (num_rows, num_cols, 3) spawn point of every tile, z = platform height
    tile_types: list[str]  # type name of each tile column
    tile_difficulty: np.ndarray  # (num_rows,) difficulty of each tile row
    flat_half_width: np.ndarray  # (num_rows, num_cols) m, half side of the flat square at each tile's centre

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


def flat_half_width(tile: np.ndarray, horizontal_scale: float) -> float:
    """m, half side of the largest square around the tile's centre vertex at the centre's height."""
    nx, ny = tile.shape
    cx, cy = nx // 2, ny // 2
    k = 0
    while cx - k > 0 and cy - k > 0 and cx + k + 1 < nx and cy + k + 1 < ny:
        square = tile[cx - k - 1:cx + k + 2, cy - k - 1:cy + k + 2]
        if np.abs(square - tile[cx, cy]).max() > 1e-9:
            break
        k += 1
    return k * horizontal_scale


def generate_terrain(cfg) -> Terrain:
    """Build the curriculum terrain of ``cfg`` (a config's ``terrain`` section). Seeded by ``cfg.seed``.
    A ``spawn_xy_range`` that would put robots off a tile's flat platform is a ConfigError."""
    rng = np.random.default_rng(cfg.seed)
    hs = cfg.horizontal_scale
    lpx, wpx, border = int(cfg.terrain_length / hs), int(cfg.terrain_width / hs), int(cfg.border_size / hs)
    shares = terrain_shares(cfg.terrain_proportions)
    names, bounds = list(shares), np.cumsum(list(shares.values()))
    hxy = np.zeros((cfg.num_rows * lpx + 2 * border, cfg.num_cols * wpx + 2 * border))
    origins = np.zeros((cfg.num_rows, cfg.num_cols, 3))
    flat = np.zeros((cfg.num_rows, cfg.num_cols))
    kinds = []
    for j in range(cfg.num_cols):
        # legged_gym's column choice: the first type whose cumulative share exceeds j / num_cols + 0.001
        kind = names[min(int(np.searchsorted(bounds, j / cfg.num_cols + 0.001, side="right")), len(names) - 1)]
        kinds.append(kind)
        for i in range(cfg.num_rows):
            tile = TERRAIN_TYPES[kind](Tile(lpx, wpx, hs, cfg.platform_size, rng), i / cfg.num_rows)
            if tile.shape != (lpx, wpx):
                raise ValueError(f"terrain type {kind!r} returned heights of shape {tile.shape}, not ({lpx}, {wpx})")
            x0, y0 = border + i * lpx, border + j * wpx
            hxy[x0:x0 + lpx, y0:y0 + wpx] = tile
            # Spawn height: the highest point of the central 2 x 2 m (legged_gym).
            a, b = int((cfg.terrain_length / 2 - 1) / hs), int((cfg.terrain_length / 2 + 1) / hs)
            c, d = int((cfg.terrain_width / 2 - 1) / hs), int((cfg.terrain_width / 2 + 1) / hs)
            origins[i, j] = ((i + 0.5) * cfg.terrain_length, (j + 0.5) * cfg.terrain_width, tile[a:b, c:d].max())
            flat[i, j] = flat_half_width(tile, hs)
    terrain = Terrain(
        heights=np.ascontiguousarray(hxy.T), horizontal_scale=hs,
        origin=np.array([-cfg.border_size, -cfg.border_size], dtype=float), env_origins=origins,
        tile_types=kinds, tile_difficulty=np.arange(cfg.num_rows) / cfg.num_rows, flat_half_width=flat,
    )
    _check_spawn_range(cfg, terrain)
    return terrain


def _check_spawn_range(cfg, terrain: Terrain) -> None:
    """Resets put the root within spawn_xy_range of a tile's centre (in x and y): that must be flat ground."""
    i, j = np.unravel_index(np.argmin(terrain.flat_half_width), terrain.flat_half_width.shape)
    flat = float(terrain.flat_half_width[i, j])
    if cfg.spawn_xy_range > flat + 1e-9:
        raise ConfigError(
            f"terrain.spawn_xy_range={cfg.spawn_xy_range!r} would spawn robots off the flat platform of the "
            f"{terrain.tile_types[j]} tiles (level {i}: flat within {flat:g} m of the centre with "
            f"terrain.platform_size={cfg.platform_size!r}): set spawn_xy_range to at most {flat:g}, or a larger "
            "platform_size")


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
