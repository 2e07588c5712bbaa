"""Built-in tasks: one module per robot family, each with its config subclasses and register() calls."""

from legged_lab.configs import anymal_c, cubebot  # noqa: F401
