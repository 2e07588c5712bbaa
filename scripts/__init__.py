"""The command-line tools, as ``legged_lab.scripts`` (pyproject.toml maps this folder into the package).

Each file is a command a user runs on their own robot, task or machine: in a checkout as ``python
scripts/<tool>.py``, in an installed legged_lab as ``legged-lab-<tool>`` (pyproject.toml's
``[project.scripts]``; tests/test_packaging.py checks that every file has one) and as a module (``python -m
legged_lab.scripts.train``). A script parses its flags and calls the package: what another script or a test
needs lives in legged_lab. The analyses behind docs/' figures are in benchmarks/, which is not installed.
"""
