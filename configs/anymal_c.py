"""ANYmal C (ANYbotics): legged_gym's anymal_c_flat task and its rough-terrain anymal_c_rough task."""

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.tasks.registry import register


class AnymalCFlatCfg(LeggedRobotCfg):
    class init_state(LeggedRobotCfg.init_state):
        pos = [0.0, 0.0, 0.6]
        default_joint_angles = {
            "LF_HAA": 0.0, "LH_HAA": 0.0, "RF_HAA": 0.0, "RH_HAA": 0.0,
            "LF_HFE": 0.4, "LH_HFE": -0.4, "RF_HFE": 0.4, "RH_HFE": -0.4,
            "LF_KFE": -0.8, "LH_KFE": 0.8, "RF_KFE": -0.8, "RH_KFE": 0.8,
        }

    class control(LeggedRobotCfg.control):
        stiffness = {"HAA": 80.0, "HFE": 80.0, "KFE": 80.0}
        damping = {"HAA": 2.0, "HFE": 2.0, "KFE": 2.0}
        action_scale = 0.5
        decimation = 4

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/anymal_c/anymal_c.urdf.xacro"
        name = "anymal_c"
        foot_name = "FOOT"
        penalize_contacts_on = ["SHANK", "THIGH"]
        terminate_after_contacts_on = ["base"]
        self_collisions = False

    class commands(LeggedRobotCfg.commands):
        heading_command = False
        resampling_time = 4.0

        class ranges(LeggedRobotCfg.commands.ranges):
            ang_vel_yaw = [-1.5, 1.5]

    class domain_rand(LeggedRobotCfg.domain_rand):
        # legged_gym's range, which PhysX averaged with the ground's 1.0: contacts saw [0.5, 1.25]. Unaveraged,
        # a sixth of the worlds are near ice (run 3's policy fell in 26 % of the worlds below 0.25, 2-5 % elsewhere).
        friction_range = [0.0, 1.5]
        friction_average_with_ground = True
        randomize_base_mass = True
        added_mass_range = [-5.0, 5.0]

    class rewards(LeggedRobotCfg.rewards):
        base_height_target = 0.5
        max_contact_force = 350.0

        class scales(LeggedRobotCfg.rewards.scales):
            orientation = -5.0
            torques = -0.000025
            feet_air_time = 2.0

    class sim(LeggedRobotCfg.sim):
        # Worlds converge in 4.2 Newton iterations on average (benchmarks/profile_physics.py), but the batch
        # runs until its slowest world stops. 4/8: training 485 k -> 656 k env steps/s at 4096 worlds, learning
        # unchanged (tracking 0.86-0.90 over five seeds either way; H200, docs/results.md "Seeds").
        iterations = 4
        ls_iterations = 8
        # Same motion as implicitfast for a motor-driven robot (tests/test_sim.py), less work: training 611 k ->
        # 626 k env steps/s at 4096 worlds, tracking 0.87-0.89 over three seeds (H100, docs/results.md "Session 8").
        integrator = "euler"


class AnymalCFlatCfgPPO(LeggedRobotCfgPPO):
    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "flat_anymal_c"
        max_iterations = 300

    class actor(LeggedRobotCfgPPO.actor):
        hidden_dims = [128, 64, 32]

        class distribution_cfg(LeggedRobotCfgPPO.actor.distribution_cfg):
            # legged_gym's 1.0 left 1 in 3 seeds unable to stand: with PD torques applied at once (no actuator
            # network) nearly every step's reward is clipped to 0 at that noise (benchmarks/reward_signal.py).
            # 0.5: ten runs of ten (five seeds, two solver settings) reach tracking 0.86-0.90 in 300 iterations
            # (docs/results.md "Seeds").
            init_std = 0.5

    class critic(LeggedRobotCfgPPO.critic):
        hidden_dims = [128, 64, 32]

    class algorithm(LeggedRobotCfgPPO.algorithm):
        entropy_coef = 0.01
        capture_update = True  # CUDA: each mini-batch step one graph replay (17-40 % faster end to end, session 6)


register("anymal_flat", LeggedRobot, AnymalCFlatCfg, AnymalCFlatCfgPPO, aliases=("anymal_c_flat",))


class AnymalCRoughCfg(AnymalCFlatCfg):
    """legged_gym's AnymalCRoughCfg: curriculum terrain, height scan, base-config commands and rewards."""

    class terrain(AnymalCFlatCfg.terrain):
        mesh_type = "heightfield"
        curriculum = True

    class observations(AnymalCFlatCfg.observations):
        policy = AnymalCFlatCfg.observations.policy + ["height_scan"]  # 48 + 187
        critic = AnymalCFlatCfg.observations.critic + ["height_scan"]

    class commands(LeggedRobotCfg.commands):
        heading_command = True
        resampling_time = 10.0

    class domain_rand(AnymalCFlatCfg.domain_rand):
        friction_range = [0.5, 1.25]

    class sim(LeggedRobotCfg.sim):
        # MuJoCo's 10/20 Newton iterations and implicitfast: the flat task's 4/8 and euler are not yet
        # trained on heightfields.
        pass

    class rewards(AnymalCFlatCfg.rewards):
        max_contact_force = 500.0

        class scales(LeggedRobotCfg.rewards.scales):
            pass


class AnymalCRoughCfgPPO(LeggedRobotCfgPPO):
    """legged_gym's: the base PPO config (512-256-128 networks, 1500 iterations) under its own name."""

    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "rough_anymal_c"


register("anymal_rough", LeggedRobot, AnymalCRoughCfg, AnymalCRoughCfgPPO, aliases=("anymal_c_rough",))
