"""Cassie (Agility Robotics): legged_gym's cassie task (rough terrain, a biped with its own reward terms) and
its flat-ground variant cassie_flat."""

from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.envs.cassie.cassie import Cassie
from legged_lab.task_registry import register


class CassieRoughCfg(LeggedRobotCfg):
    """legged_gym's CassieRoughCfg: curriculum terrain, a 1 m x 1 m height scan, biped rewards."""

    class terrain(LeggedRobotCfg.terrain):
        mesh_type = "heightfield"  # legged_gym's rough task: the curriculum terrain
        curriculum = True  # start low, move by the distance walked: legged_gym's rough task
        # m: legged_gym's Cassie scans an 11 x 11 grid over 1 m x 1 m (121 points)
        measured_points_x = [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
        measured_points_y = [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]  # m: legged_gym's Cassie

    class observations(LeggedRobotCfg.observations):
        policy = LeggedRobotCfg.observations.policy + ["height_scan"]  # plus the height scan: 48 + 121, as legged_gym's
        critic = LeggedRobotCfg.observations.critic + ["height_scan"]  # plus the height scan

    class init_state(LeggedRobotCfg.init_state):
        pos = [0.0, 0.0, 1.0]  # m: legged_gym's Cassie start, 0.15 m above its standing pelvis height
        # rad: legged_gym's Cassie standing pose (knees bent, feet flat under the hips)
        default_joint_angles = {
            "hip_abduction_left": 0.1, "hip_rotation_left": 0.0, "hip_flexion_left": 1.0,
            "thigh_joint_left": -1.8, "ankle_joint_left": 1.57, "toe_joint_left": -1.57,
            "hip_abduction_right": -0.1, "hip_rotation_right": 0.0, "hip_flexion_right": 1.0,
            "thigh_joint_right": -1.8, "ankle_joint_right": 1.57, "toe_joint_right": -1.57,
        }

    class control(LeggedRobotCfg.control):
        # N m/rad: legged_gym's Cassie PD gains
        stiffness = {"hip_abduction": 100.0, "hip_rotation": 100.0, "hip_flexion": 200.0, "thigh_joint": 200.0,
                     "ankle_joint": 200.0, "toe_joint": 40.0}
        # N m s/rad: legged_gym's Cassie PD gains
        damping = {"hip_abduction": 3.0, "hip_rotation": 3.0, "hip_flexion": 6.0, "thigh_joint": 6.0,
                   "ankle_joint": 6.0, "toe_joint": 1.0}
        action_scale = 0.5  # legged_gym's Cassie value: rad of joint target per unit of action
        decimation = 4  # legged_gym's Cassie value: four 5 ms physics steps per 50 Hz policy step

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/cassie/cassie.urdf.xacro"  # our Cassie description from legged_gym's numbers
        name = "cassie"  # MuJoCo model name
        foot_name = "toe"  # Cassie's feet are the left_toe and right_toe links
        # legged_gym's Cassie has no leg collision shapes; ours has shin and tarsus capsules, penalized as the
        # quadrupeds' legs are (a knee on the ground is no step)
        penalize_contacts_on = ["shin", "tarsus"]
        terminate_after_contacts_on = ["pelvis"]  # legged_gym's Cassie: a pelvis contact is a fall
        self_collisions = False  # legged_gym's Cassie value: the links collide with the ground only

    class rewards(LeggedRobotCfg.rewards):
        soft_dof_pos_limit = 0.95  # legged_gym's Cassie value
        soft_dof_vel_limit = 0.9  # legged_gym's Cassie value
        soft_torque_limit = 0.9  # legged_gym's Cassie value
        max_contact_force = 300.0  # N: legged_gym's Cassie value
        only_positive_rewards = False  # legged_gym's Cassie: the termination penalty must count

        class scales(LeggedRobotCfg.rewards.scales):
            termination = -200.0  # legged_gym's Cassie weight: falling costs more than any episode earns
            tracking_ang_vel = 1.0  # legged_gym's Cassie weight
            torques = -5.0e-6  # legged_gym's Cassie weight
            dof_acc = -2.0e-7  # legged_gym's Cassie weight
            lin_vel_z = -0.5  # legged_gym's Cassie weight
            feet_air_time = 5.0  # legged_gym's Cassie weight: long steps
            dof_pos_limits = -1.0  # legged_gym's Cassie weight
            no_fly = 0.25  # legged_gym's Cassie weight: one foot on the ground at a time
            dof_vel = -0.0  # legged_gym's Cassie: joint speeds are free
            ang_vel_xy = -0.0  # legged_gym's Cassie: roll and pitch rates are free
            feet_contact_forces = -0.0  # legged_gym's Cassie: off

    class viewer(LeggedRobotCfg.viewer):
        camera_distance = 2.0  # farther, for a 1 m tall robot


class CassieRoughCfgPPO(LeggedRobotCfgPPO):
    """legged_gym's CassieRoughCfgPPO: the base PPO config (512-256-128 networks, 1500 iterations), its own name."""

    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "rough_cassie"  # legged_gym's log folder of the task

    class algorithm(LeggedRobotCfgPPO.algorithm):
        entropy_coef = 0.01  # weight of the entropy bonus: legged_gym's Cassie value
        capture_update = True  # CUDA: a mini-batch step is one graph replay, not kernels launched one by one


register("cassie", Cassie, CassieRoughCfg, CassieRoughCfgPPO, aliases=("cassie_rough",))


class CassieFlatCfg(CassieRoughCfg):
    """The rough task on a plane without the height scan (legged_gym's recipe for flat ground: mesh_type plane,
    no height measurements)."""

    class terrain(CassieRoughCfg.terrain):
        mesh_type = "plane"  # flat ground

    class observations(CassieRoughCfg.observations):
        policy = LeggedRobotCfg.observations.policy  # no height scan: 48 terms
        critic = LeggedRobotCfg.observations.critic  # no height scan


class CassieFlatCfgPPO(CassieRoughCfgPPO):
    class runner(CassieRoughCfgPPO.runner):
        experiment_name = "flat_cassie"  # log folder of the flat task
        max_iterations = 500  # flat ground needs no curriculum: the length the flat tasks are judged at


register("cassie_flat", Cassie, CassieFlatCfg, CassieFlatCfgPPO)
