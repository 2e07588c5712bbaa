"""Robots: description loaders (loaders/: a robot file -> what it says), the robot model (model.py: the
description with the config's floating base, joint dynamics and motors), name patterns applied to its joints
and bodies (selection.py), and the first tests of a new robot: its joints one by one (dof_test.py), its stand
at the default pose (stand_check.py). The scene it stands in is legged_lab.scene."""
