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
        action_scale = 0.5  # legged_gym's ANYmal value: rad of joint target per unit of action
        decimation = 4  # legged_gym's ANYmal value: four 5 ms physics steps per 50 Hz policy step

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/anymal_c/anymal_c.urdf.xacro"  # ANYbotics' ANYmal C description
        name = "anymal_c"  # MuJoCo model name
        foot_name = "FOOT"  # ANYmal's foot links are LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT
        penalize_contacts_on = ["SHANK", "THIGH"]  # legged_gym's ANYmal: legs touch the ground only with the feet
        terminate_after_contacts_on = ["base"]  # legged_gym's ANYmal: a base contact is a fall
        self_collisions = False  # legged_gym's ANYmal value: the links collide with the ground only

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
        # Newton iterations per physics step: a batched solve runs until its slowest world stops, so the cap sets
        # the cost; learns as MuJoCo's 10 does, and on the rough terrain lands as close to a converged step as on
        # flat ground (docs/performance.md, "Speed levers")
        iterations = 4
        ls_iterations = 8  # line-search iterations, cut along with iterations (MuJoCo's 20)
        # no joint damping: implicitfast's velocity derivatives are zero, Euler skips them (tests/test_sim.py)
        integrator = "euler"


class AnymalCFlatCfgPPO(LeggedRobotCfgPPO):
    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "flat_anymal_c"  # legged_gym's log folder of the task
        max_iterations = 300  # legged_gym's flat-task length (learning curves: docs/results.md)

    class actor(LeggedRobotCfgPPO.actor):
        hidden_dims = [128, 64, 32]  # legged_gym's flat-task networks

        class distribution_cfg(LeggedRobotCfgPPO.actor.distribution_cfg):
            # legged_gym's 1.0: nearly every step's reward clips to 0 (only_positive_rewards) and some runs never stand
            # (docs/results.md)
            init_std = 0.5

    class critic(LeggedRobotCfgPPO.critic):
        hidden_dims = [128, 64, 32]  # legged_gym's flat-task networks

    class algorithm(LeggedRobotCfgPPO.algorithm):
        entropy_coef = 0.01  # weight of the entropy bonus: legged_gym's value
        capture_update = True  # CUDA: a mini-batch step is one graph replay, not kernels launched one by one


register("anymal_flat", LeggedRobot, AnymalCFlatCfg, AnymalCFlatCfgPPO, aliases=("anymal_c_flat",))


class AnymalCRoughCfg(AnymalCFlatCfg):
    """legged_gym's AnymalCRoughCfg: curriculum terrain, height scan, base-config commands and rewards."""

    class terrain(AnymalCFlatCfg.terrain):
        mesh_type = "heightfield"  # legged_gym's rough task: the curriculum terrain
        curriculum = True  # start low, move by the distance walked: legged_gym's rough task

    class observations(AnymalCFlatCfg.observations):
        policy = AnymalCFlatCfg.observations.policy + ["height_scan"]  # plus the 187-point height scan: 48 + 187
        critic = AnymalCFlatCfg.observations.critic + ["height_scan"]  # plus the height scan

    # legged_gym's rough task keeps the base commands: a heading, resampled every 10 s
    class commands(LeggedRobotCfg.commands):
        heading_command = True  # the yaw-rate command steers to a sampled heading
        resampling_time = 10.0  # s: two commands per 20 s episode

    class domain_rand(AnymalCFlatCfg.domain_rand):
        friction_range = [0.5, 1.25]  # legged_gym's base range; averaged with the ground it acts as [0.75, 1.125]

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
            # at legged_gym's 1.0 nearly every reward of a fresh policy clips to 0 on this terrain too, as on flat
            # ground, where 1.0 learns late or not at all (benchmarks/reward_signal.py, docs/results.md)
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
