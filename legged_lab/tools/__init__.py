"""Stand-alone checks of a robot description and its controller (scripts/dof_test.py is one)."""
