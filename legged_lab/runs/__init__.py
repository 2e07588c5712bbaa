"""A task's runs: their folders and checkpoints (folders.py), the runner that trains and resumes them
(runner.py), a trained policy loaded for play and export (trained.py), its evaluation over many episodes
(evaluation.py) and when its training first tracked the commands (time_to_walk.py)."""
