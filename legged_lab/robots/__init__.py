"""Robot descriptions: xacro -> URDF (+ meshes) -> MjSpec with floor, motors, lights and camera
(description.py), and the DOF test of a new robot (dof_test.py)."""
