"""Unitree A1: legged_gym's a1 task (rough terrain) and its flat-ground variant a1_flat."""

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.task_registry import register


class A1RoughCfg(LeggedRobotCfg):
    """legged_gym's A1RoughCfg: curriculum terrain, height scan, the base config's commands and rewards."""

    class terrain(LeggedRobotCfg.terrain):
        mesh_type = "heightfield"  # legged_gym's rough task: the curriculum terrain
        curriculum = True  # start low, move by the distance walked: legged_gym's rough task

    class observations(LeggedRobotCfg.observations):
        policy = LeggedRobotCfg.observations.policy + ["height_scan"]  # plus the 187-point height scan: 48 + 187
        critic = LeggedRobotCfg.observations.critic + ["height_scan"]  # plus the height scan

    class init_state(LeggedRobotCfg.init_state):
        pos = [0.0, 0.0, 0.42]  # m: legged_gym's A1 start, 0.12 m above its standing base height
        # rad: legged_gym's A1 standing pose (hips spread 0.1, thighs 0.8 front / 1.0 rear, calves -1.5)
        default_joint_angles = {
            "FL_hip_joint": 0.1, "RL_hip_joint": 0.1, "FR_hip_joint": -0.1, "RR_hip_joint": -0.1,
            "FL_thigh_joint": 0.8, "RL_thigh_joint": 1.0, "FR_thigh_joint": 0.8, "RR_thigh_joint": 1.0,
            "FL_calf_joint": -1.5, "RL_calf_joint": -1.5, "FR_calf_joint": -1.5, "RR_calf_joint": -1.5,
        }

    class control(LeggedRobotCfg.control):
        stiffness = {"joint": 20.0}  # N m/rad: legged_gym's A1 PD gain, every joint
        damping = {"joint": 0.5}  # N m s/rad: legged_gym's A1 PD gain, every joint
        action_scale = 0.25  # legged_gym's A1 value
        decimation = 4  # legged_gym's A1 value: four 5 ms physics steps per 50 Hz policy step

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/a1/a1.urdf.xacro"  # our A1 description from legged_gym's numbers
        name = "a1"  # MuJoCo model name
        foot_name = "foot"  # A1's foot links are FL_foot, FR_foot, RL_foot, RR_foot
        penalize_contacts_on = ["thigh", "calf"]  # legged_gym's A1: legs touch the ground only with the feet
        terminate_after_contacts_on = ["base"]  # legged_gym's A1: a trunk contact is a fall
        self_collisions = False  # legged_gym's A1 value: the links collide with the ground only

    class rewards(LeggedRobotCfg.rewards):
        soft_dof_pos_limit = 0.9  # legged_gym's A1: dof_pos_limits pays beyond 90 % of each joint's range
        base_height_target = 0.25  # m: legged_gym's A1 value

        class scales(LeggedRobotCfg.rewards.scales):
            torques = -0.0002  # legged_gym's A1 weight: its motors are small
            dof_pos_limits = -10.0  # legged_gym's A1 weight: stay inside the soft joint ranges

    class viewer(LeggedRobotCfg.viewer):
        camera_distance = 0.7  # closer, for a 0.3 m tall robot


class A1RoughCfgPPO(LeggedRobotCfgPPO):
    """legged_gym's A1RoughCfgPPO: the base PPO config (512-256-128 networks, 1500 iterations) under its own name."""

    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "rough_a1"  # legged_gym's log folder of the task

    class algorithm(LeggedRobotCfgPPO.algorithm):
        entropy_coef = 0.01  # weight of the entropy bonus: legged_gym's A1 value
        capture_update = True  # CUDA: a mini-batch step is one graph replay, not kernels launched one by one


register("a1", LeggedRobot, A1RoughCfg, A1RoughCfgPPO, aliases=("a1_rough",))


class A1FlatCfg(A1RoughCfg):
    """The rough task on a plane without the height scan (legged_gym's recipe for flat ground: mesh_type plane,
    no height measurements)."""

    class terrain(A1RoughCfg.terrain):
        mesh_type = "plane"  # flat ground

    class observations(A1RoughCfg.observations):
        policy = LeggedRobotCfg.observations.policy  # no height scan: 48 terms
        critic = LeggedRobotCfg.observations.critic  # no height scan


class A1FlatCfgPPO(A1RoughCfgPPO):
    class runner(A1RoughCfgPPO.runner):
        experiment_name = "flat_a1"  # log folder of the flat task
        max_iterations = 500  # flat ground needs no curriculum: the length the flat tasks are judged at


register("a1_flat", LeggedRobot, A1FlatCfg, A1FlatCfgPPO)
