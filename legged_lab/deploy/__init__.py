"""Running a trained policy outside the trainer: the deployable bundle (bundle.py), its scene (scene.py), the
observation layout (layout.py), the robot state that observation terms read in plain MuJoCo (state.py) and, from
the bundle alone, the policy in plain MuJoCo (mujoco_robot.py) and its comparison with MuJoCo Warp (sim2sim.py)."""
