"""Terrains: height grids (numpy) that become MuJoCo heightfields, and their torch height lookup."""

from legged_lab.terrains.heightfield import HeightLookup, Terrain, generate_terrain

__all__ = ["HeightLookup", "Terrain", "generate_terrain"]
