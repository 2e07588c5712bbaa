"""Built-in tasks: one module per robot family, each with its config subclasses and register() calls."""

from legged_lab.configs import a1, anymal_b, anymal_c, cassie, cubebot  # noqa: F401
