"""CubeBot: a reaction-wheel cube that learns to stand on a corner (the CubeBot_IsaacGym write-up).

``cubebot`` is tuned to hold the corner: penalty multiplier 0.1 and a quarter of the resets on the corner
pose (docs/results.md: the write-up's 0.5 and uniform resets alone reach an edge, not the corner).
Also the presets of the write-up's penalty-multiplier study, the write-up's task exactly (uniform resets):
tasks ``cubebot_penalty_<m>`` for m in 0, 0.1, 0.5, 1.0. See README, "CubeBot penalty study".
"""

from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.envs.cubebot.cubebot import CubeBot
from legged_lab.task_registry import register

PENALTY_MULTIPLIERS = (0.0, 0.1, 0.5, 1.0)


class CubeBotCfg(LeggedRobotCfg):
    class env(LeggedRobotCfg.env):
        num_envs = 8192  # a cube's world is cheap: 8192 worlds x 16 steps per iteration, 80 M steps in 610
        episode_length_s = 500 / 60  # s: 500 control steps at 60 Hz, as in the write-up

    class observations(LeggedRobotCfg.observations):
        # the write-up's observation: root position, orientation and velocities, wheel speeds
        policy = ["root_pos", "root_quat", "root_lin_vel", "root_ang_vel", "wheel_vel"]
        critic = ["root_pos", "root_quat", "root_lin_vel", "root_ang_vel", "wheel_vel"]  # the same terms

    class commands(LeggedRobotCfg.commands):
        num_commands = 0  # no commands: the task is to stand on a corner
        heading_command = False  # no commands, no heading

    class init_state(LeggedRobotCfg.init_state):
        random_orientation = True  # the write-up's resets: uniformly random orientations
        drop_height = 0.002  # gap between the lowest bumper and the floor at reset (m)
        joint_pos_scale_range = [1.0, 1.0]  # the wheels' defaults are 0: joint_pos_noise sets their angles
        joint_pos_noise = 3.14159  # rad: wheel angles are irrelevant, spread them
        joint_vel_range = [-5.0, 5.0]  # rad/s: small random wheel speeds
        base_vel_range = [0.0, 0.0]  # the cube starts at rest
        # share of resets on corner 0, a training aid (off in play and evaluation): without it the corner is not held
        corner_start_fraction = 0.25
        corner_start_tilt = 0.1  # rad, std of the tilt of those corner starts (about x and y)

    class control(LeggedRobotCfg.control):
        control_type = "V"  # the write-up's velocity-controlled wheels
        stiffness = {"wheel": 0.05}  # N m per rad/s of speed error; 40 rad/s of error saturates 2 N m
        damping = {"wheel": 0.0}  # a pure proportional velocity loop
        action_scale = 200.0  # action 1 = 200 rad/s, the wheels' limit
        decimation = 2  # 120 Hz physics, 60 Hz control, as in the write-up

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/cubebot/cubebot.urdf.xacro"  # the cube, six wheels, eight corner bumpers
        name = "cubebot"  # MuJoCo model name
        reward_corner = "corner_0"  # body whose height the corner_height term rewards
        terminate_after_contacts_on = []  # the cube may touch the floor anywhere
        penalize_contacts_on = []  # no collision penalty: every face and bumper may touch

    class domain_rand(LeggedRobotCfg.domain_rand):
        randomize_friction = False  # the write-up randomizes no friction
        push_robots = False  # the write-up pushes nothing

    class rewards(LeggedRobotCfg.rewards):
        only_positive_rewards = False  # the write-up's reward is not clipped: the wheel penalty counts in every step

        # the write-up's two terms replace the base's legged-robot terms
        class scales:
            corner_height = 1.0  # per m of corner 0's height: the task's objective
            wheel_speed = -0.1  # penalty multiplier that holds the corner; the write-up's 0.5 stays on an edge

    class normalization(LeggedRobotCfg.normalization):
        clip_actions = 1.0  # actions are wheel speeds in [-1, 1] x 200 rad/s, as in the write-up

        class obs_scales(LeggedRobotCfg.normalization.obs_scales):
            root_pos = 1.0  # multiplies the root position (m)
            lin_vel = 0.5  # multiplies the root's world-frame linear velocity (m/s)
            ang_vel = 0.25  # multiplies the root's world-frame angular velocity (rad/s)
            wheel_vel = 0.005  # multiplies the wheel speeds (rad/s): 1 / control.action_scale maps the limit to 1

    class noise(LeggedRobotCfg.noise):
        add_noise = False  # the write-up adds no observation noise

    class viewer(LeggedRobotCfg.viewer):
        camera_distance = 0.6  # closer, for a 0.3 m cube

    class sim(LeggedRobotCfg.sim):
        dt = 1.0 / 120.0  # s: 120 Hz physics, as in the write-up
        iterations = 4  # the cap sets a batched solve's cost; holds the corner as 10 does (docs/performance.md)
        ls_iterations = 8  # line-search iterations, cut along with iterations (MuJoCo's 20)
        # undamped wheels: implicitfast's velocity derivatives are zero, Euler skips them (tests/test_cubebot.py)
        integrator = "euler"


class CubeBotCfgPPO(LeggedRobotCfgPPO):
    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "cubebot"  # log folder of the task
        num_steps_per_env = 16  # the write-up's PPO horizon
        max_iterations = 610  # 8192 envs x 16 steps x 610 = 80 M env steps
        save_interval = 100  # fewer checkpoints for a short training

    class actor(LeggedRobotCfgPPO.actor):
        hidden_dims = [128, 128]  # the write-up's network
        obs_normalization = True  # the write-up normalizes its inputs

    class critic(LeggedRobotCfgPPO.critic):
        hidden_dims = [128, 128]  # the write-up's network
        obs_normalization = True  # the write-up normalizes its inputs

    class algorithm(LeggedRobotCfgPPO.algorithm):
        learning_rate = 3.0e-4  # the write-up's PPO
        desired_kl = 0.008  # the write-up's KL threshold
        num_learning_epochs = 8  # the write-up's value
        num_mini_batches = 4  # mini-batches per pass, 32768 samples each
        entropy_coef = 0.0  # the write-up's: no entropy bonus
        capture_update = True  # CUDA: its 32 small mini-batch steps are launch-bound; each one graph replay


register("cubebot", CubeBot, CubeBotCfg, CubeBotCfgPPO)


def _penalty_preset(multiplier: float):
    cfg, train = CubeBotCfg(), CubeBotCfgPPO()
    cfg.rewards.scales.wheel_speed = -multiplier  # the multiplier under study
    cfg.init_state.corner_start_fraction = 0.0  # the write-up's resets: uniformly random orientations
    train.runner.experiment_name = f"cubebot_penalty_{multiplier:g}"  # a log folder per preset
    return cfg, train


for _m in PENALTY_MULTIPLIERS:
    register(f"cubebot_penalty_{_m:g}", CubeBot, *_penalty_preset(_m))
