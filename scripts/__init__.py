"""The command-line tools, as ``legged_lab.scripts`` (pyproject.toml maps this folder into the package).

In a checkout each runs as ``python scripts/<tool>.py``; an installed legged_lab has them as commands
(``legged-lab-train``, ``legged-lab-play``, ...: pyproject.toml's ``[project.scripts]``) and as modules
(``python -m legged_lab.scripts.train``).
"""
