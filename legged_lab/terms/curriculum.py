"""The terrain tiles of every world and legged_gym's terrain curriculum over them."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch


class TerrainCurriculum:
    """Each world's terrain tile (``levels`` rows of difficulty, ``types`` columns) and its spawn point
    ``origins``; with ``terrain.curriculum``, a world that ends an episode moves up a level after walking out of
    its tile's half-length, down after walking less than half the commanded distance, and past the hardest
    level restarts at a random one (legged_gym's). Initial levels: random up to ``terrain.max_init_terrain_level``
    (every level without the curriculum), types spread over the worlds."""

    def __init__(self, env) -> None:
        t, n, dev, self.env = env.cfg.terrain, env.num_envs, env.device, env
        self.enabled = bool(t.curriculum)
        # A device flag, not a Python bool: a captured reset reads its value at every replay.
        self._judging = torch.ones((), dtype=torch.bool, device=dev)
        self.tile_origins = torch.tensor(env.terrain.env_origins, dtype=torch.float32, device=dev)
        self.num_levels = t.num_rows
        max_init = min(t.max_init_terrain_level, t.num_rows - 1) if t.curriculum else t.num_rows - 1
        self.levels = torch.randint(0, max_init + 1, (n,), device=dev)
        self.types = torch.div(torch.arange(n, device=dev), n / t.num_cols, rounding_mode="floor").long()
        self.origins = self.tile_origins[self.levels, self.types].clone()

    def assign_tiles(self, levels: torch.Tensor, types: torch.Tensor | None = None) -> None:
        """Give every world the tile (``levels``, ``types``; types unchanged when None) and its origin, in place
        so that a captured step keeps its buffers; each robot moves there at its next reset."""
        self.levels[:] = levels
        if types is not None:
            self.types[:] = types
        self.origins[:] = self.tile_origins[self.levels, self.types]

    def update(self, mask: torch.Tensor) -> None:
        """Judge the episodes of the worlds in ``mask`` that end now, before their reset (it reads where the
        robots got to). An unstable world's episode ended by a physics failure, not by the robot: it keeps its
        level; so does every world while ``paused``."""
        if not self.enabled:
            return
        env = self.env
        mask = mask & ~env.unstable & self._judging
        distance = torch.norm(env.root_pos[:, :2] - self.origins[:, :2], dim=1)
        move_up = distance > env.cfg.terrain.terrain_length / 2
        commanded = torch.norm(env.commands[:, :2], dim=1) * env.max_episode_length_s * 0.5
        move_down = (distance < commanded) & ~move_up
        levels = self.levels + move_up.long() - move_down.long()
        levels = torch.where(levels >= self.num_levels, torch.randint_like(levels, self.num_levels),
                             levels.clamp(min=0))
        self.assign_tiles(torch.where(mask, levels, self.levels))

    @contextlib.contextmanager
    def paused(self) -> Iterator[None]:
        """Resets inside this block move robots without judging their episodes (a checkpoint's restore, the
        first placement); also a captured reset replayed here, since the flag is read on the device."""
        judging = self._judging.clone()
        self._judging.fill_(False)
        try:
            yield
        finally:
            self._judging.copy_(judging)
