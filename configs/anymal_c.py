"""ANYmal C (ANYbotics): legged_gym's anymal_c_flat task and its rough-terrain anymal_c_rough task."""

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.task_registry import register


class AnymalCFlatCfg(LeggedRobotCfg):
    class init_state(LeggedRobotCfg.init_state):
        pos = [0.0, 0.0, 0.6]  # m: legged_gym's ANYmal start, just above its standing base height
        # rad: legged_gym's ANYmal standing pose (hips 0, thighs +-0.4, knees -+0.8)
        default_joint_angles = {
            "LF_HAA": 0.0, "LH_HAA": 0.0, "RF_HAA": 0.0, "RH_HAA": 0.0,
            "LF_HFE": 0.4, "LH_HFE": -0.4, "RF_HFE": 0.4, "RH_HFE": -0.4,
            "LF_KFE": -0.8, "LH_KFE": 0.8, "RF_KFE": -0.8, "RH_KFE": 0.8,
        }

    class control(LeggedRobotCfg.control):
        stiffness = {"HAA": 80.0, "HFE": 80.0, "KFE": 80.0}  # N m/rad: legged_gym's ANYmal PD gains
        damping = {"HAA": 2.0, "HFE": 2.0, "KFE": 2.0}  # N m s/rad: legged_gym's ANYmal PD gains
        action_scale = 0.5  # legged_gym's ANYmal value (the base's too)
        decimation = 4  # legged_gym's ANYmal value (the base's too)

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/anymal_c/anymal_c.urdf.xacro"  # ANYbotics' ANYmal C description
        name = "anymal_c"  # MuJoCo model name
        foot_name = "FOOT"  # ANYmal's foot links are LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT
        penalize_contacts_on = ["SHANK", "THIGH"]  # legged_gym's ANYmal: legs touch the ground only with the feet
        terminate_after_contacts_on = ["base"]  # legged_gym's ANYmal: a base contact is a fall
        self_collisions = False  # legged_gym's ANYmal value (the base's too)

    class commands(LeggedRobotCfg.commands):
        heading_command = False  # legged_gym's flat task commands the yaw rate directly
        resampling_time = 4.0  # s: legged_gym's flat task, five commands per 20 s episode

        class ranges(LeggedRobotCfg.commands.ranges):
            ang_vel_yaw = [-1.5, 1.5]  # rad/s: legged_gym's flat-task range

    class domain_rand(LeggedRobotCfg.domain_rand):
        friction_range = [0.0, 1.5]  # legged_gym's ANYmal range; averaged with the ground's 1.0 it acts as [0.5, 1.25]
        # as PhysX did in legged_gym: unaveraged, a sixth of the worlds are near ice (docs/results.md)
        friction_average_with_ground = True
        randomize_base_mass = True  # legged_gym's ANYmal randomizes the base mass
        added_mass_range = [-5.0, 5.0]  # kg: legged_gym's ANYmal range

    class rewards(LeggedRobotCfg.rewards):
        base_height_target = 0.5  # m: ANYmal's standing base height
        max_contact_force = 350.0  # N: legged_gym's ANYmal value

        class scales(LeggedRobotCfg.rewards.scales):
            orientation = -5.0  # legged_gym's flat task: keep the base level
            torques = -0.000025  # legged_gym's flat-task weight
            feet_air_time = 2.0  # legged_gym's flat-task weight: longer steps

    class sim(LeggedRobotCfg.sim):
        iterations = 4  # 4/8 Newton iterations: 35 % faster training, same learning over five runs (docs/results.md)
        ls_iterations = 8  # cut along with iterations: 4/8 (docs/results.md)
        integrator = "euler"  # motion as implicitfast's for a motor-driven robot (tests/test_sim.py), 2-3 % faster


class AnymalCFlatCfgPPO(LeggedRobotCfgPPO):
    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "flat_anymal_c"  # legged_gym's log folder of the task
        max_iterations = 300  # legged_gym's flat-task length; tracking ends at 0.84-0.90 (docs/results.md)

    class actor(LeggedRobotCfgPPO.actor):
        hidden_dims = [128, 64, 32]  # legged_gym's flat-task networks

        class distribution_cfg(LeggedRobotCfgPPO.actor.distribution_cfg):
            # legged_gym's 1.0 leaves some runs unable to stand; 0.5 learns in ten runs of ten (docs/results.md)
            init_std = 0.5

    class critic(LeggedRobotCfgPPO.critic):
        hidden_dims = [128, 64, 32]  # legged_gym's flat-task networks

    class algorithm(LeggedRobotCfgPPO.algorithm):
        entropy_coef = 0.01  # legged_gym's value (the base's too)
        capture_update = True  # CUDA: a mini-batch step is one graph replay: 17-44 % more steps/s (docs/performance.md)


register("anymal_flat", LeggedRobot, AnymalCFlatCfg, AnymalCFlatCfgPPO, aliases=("anymal_c_flat",))


class AnymalCRoughCfg(AnymalCFlatCfg):
    """legged_gym's AnymalCRoughCfg: curriculum terrain, height scan, base-config commands and rewards."""

    class terrain(AnymalCFlatCfg.terrain):
        mesh_type = "heightfield"  # legged_gym's rough task: the curriculum terrain
        curriculum = True  # legged_gym's rough task (the base's too)

    class observations(AnymalCFlatCfg.observations):
        policy = AnymalCFlatCfg.observations.policy + ["height_scan"]  # plus the 187-point height scan: 48 + 187
        critic = AnymalCFlatCfg.observations.critic + ["height_scan"]  # plus the height scan

    # legged_gym's rough task keeps the base commands: a heading, resampled every 10 s
    class commands(LeggedRobotCfg.commands):
        heading_command = True  # the base's value, which the flat task changes
        resampling_time = 10.0  # s: the base's value, which the flat task changes

    class domain_rand(AnymalCFlatCfg.domain_rand):
        friction_range = [0.5, 1.25]  # legged_gym's base range; averaged with the ground it acts as [0.75, 1.125]

    # the flat task's solver (4/8 Newton iterations, euler): on the curriculum terrain a 4/8 step lands as close to
    # a converged one as on flat ground (benchmarks/solver_accuracy.py, docs/performance.md)
    class sim(AnymalCFlatCfg.sim):
        pass

    class rewards(AnymalCFlatCfg.rewards):
        max_contact_force = 500.0  # N: legged_gym's rough-task value

        # legged_gym's rough task keeps the base reward scales, not the flat task's
        class scales(LeggedRobotCfg.rewards.scales):
            pass


class AnymalCRoughCfgPPO(LeggedRobotCfgPPO):
    """legged_gym's: the base PPO config (512-256-128 networks, 1500 iterations) under its own name."""

    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "rough_anymal_c"  # legged_gym's log folder of the task

    class actor(LeggedRobotCfgPPO.actor):
        class distribution_cfg(LeggedRobotCfgPPO.actor.distribution_cfg):
            # at legged_gym's 1.0, 99 % of a fresh policy's rewards clip to 0 on this terrain (ANYmal C and B alike;
            # 77-86 % at 0.5), as on flat ground, where 1.0 learned late or not at all (benchmarks/reward_signal.py)
            init_std = 0.5

    class algorithm(LeggedRobotCfgPPO.algorithm):
        capture_update = True  # CUDA: the same update as one graph replay per mini-batch step, as anymal_flat's


register("anymal_rough", LeggedRobot, AnymalCRoughCfg, AnymalCRoughCfgPPO, aliases=("anymal_c_rough",))


class AnymalCFlatActuatorNetCfg(AnymalCFlatCfg):
    """anymal_flat with legged_gym's ANYmal C idea: the drives are a network fitted to a drive's log, not a PD law
    (the MLP docs/actuator_networks.md fits to control.motor_model's log)."""

    class control(AnymalCFlatCfg.control):
        actuator = "mlp"  # walk-these-ways' actuator network
        # fitted to the motor model's log (docs/actuator_networks.md has the commands)
        actuator_network = "{LEGGED_LAB_ROOT}/resources/actuators/anymal_c_mlp.pt"
        actuator_history = 3  # the history the network was fitted with


class AnymalCFlatActuatorNetCfgPPO(AnymalCFlatCfgPPO):
    class runner(AnymalCFlatCfgPPO.runner):
        experiment_name = "flat_anymal_c_actuator_net"  # its own log folder


register("anymal_flat_actuator_net", LeggedRobot, AnymalCFlatActuatorNetCfg, AnymalCFlatActuatorNetCfgPPO)


class AnymalCRoughActuatorNetCfg(AnymalCRoughCfg):
    """anymal_rough with the fitted actuator network of anymal_flat_actuator_net."""

    control = AnymalCFlatActuatorNetCfg.control


class AnymalCRoughActuatorNetCfgPPO(AnymalCRoughCfgPPO):
    class runner(AnymalCRoughCfgPPO.runner):
        experiment_name = "rough_anymal_c_actuator_net"  # its own log folder


register("anymal_rough_actuator_net", LeggedRobot, AnymalCRoughActuatorNetCfg, AnymalCRoughActuatorNetCfgPPO)
