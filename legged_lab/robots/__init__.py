"""Robot descriptions: xacro -> URDF (+ meshes) -> MjSpec with floor, motors, lights and camera
(description.py), and the first tests of a new robot: its joints one by one (dof_test.py), its stand at the
default pose (stand_check.py)."""
