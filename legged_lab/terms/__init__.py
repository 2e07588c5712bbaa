"""The parts an env is composed of, one module each: observation terms (observations.py), reward terms
(rewards.py), terminations (terminations.py), velocity commands (commands.py) and the terrain curriculum
(curriculum.py); declare.py holds the decorators that make a function of the env a term."""
