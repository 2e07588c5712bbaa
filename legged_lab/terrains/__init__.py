"""Terrains: height grids (numpy) that become MuJoCo heightfields, and their torch height lookup.

Terrain types are registered functions (``terrain_type``); see legged_lab.terrains.terrain_types."""

from legged_lab.terrains.heightfield import HeightLookup, Terrain, generate_terrain
from legged_lab.terrains.terrain_types import TERRAIN_TYPES, Tile, terrain_type

__all__ = ["TERRAIN_TYPES", "HeightLookup", "Terrain", "Tile", "generate_terrain", "terrain_type"]
