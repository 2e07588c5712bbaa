"""The world a robot is simulated in: the robot model on a plane or the terrain's heightfield, lights, the
tracking camera and the solver options, compiled (build.py; the ground: ground.py). The terrain generator
itself is legged_lab.terrains."""

from legged_lab.scene.build import Scene, build_scene

__all__ = ["Scene", "build_scene"]
