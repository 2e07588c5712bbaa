"""CubeBot: a reaction-wheel cube that learns to stand on a corner (the CubeBot_IsaacGym write-up).

``cubebot`` is tuned to hold the corner: penalty multiplier 0.1 and a quarter of the resets on the corner
pose (docs/results.md, session 5: the write-up's 0.5 and uniform resets alone reach an edge, not the corner).
Also the presets of the write-up's penalty-multiplier study, the write-up's task exactly (uniform resets):
tasks ``cubebot_penalty_<m>`` for m in 0, 0.1, 0.5, 1.0. See README, "CubeBot penalty study".
"""

from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO
from legged_lab.envs.cubebot.cubebot import CubeBot
from legged_lab.tasks.registry import register

PENALTY_MULTIPLIERS = (0.0, 0.1, 0.5, 1.0)


class CubeBotCfg(LeggedRobotCfg):
    class env(LeggedRobotCfg.env):
        num_envs = 8192
        episode_length_s = 500 / 60  # 500 control steps at 60 Hz, as in the write-up

    class observations(LeggedRobotCfg.observations):
        policy = ["root_pos", "root_quat", "root_lin_vel", "root_ang_vel", "wheel_vel"]
        critic = ["root_pos", "root_quat", "root_lin_vel", "root_ang_vel", "wheel_vel"]

    class commands(LeggedRobotCfg.commands):
        num_commands = 0
        heading_command = False

    class init_state(LeggedRobotCfg.init_state):
        random_orientation = True
        drop_height = 0.002  # gap between the lowest bumper and the floor at reset (m)
        joint_pos_scale_range = [1.0, 1.0]
        joint_pos_noise = 3.14159  # wheel angles are irrelevant: spread them
        joint_vel_range = [-5.0, 5.0]  # small random wheel speeds (rad/s)
        base_vel_range = [0.0, 0.0]
        # Share of resets placed on corner 0 instead (tilted by N(0, corner_start_tilt) rad): reference-state
        # initialization, a training aid (off in the write-up's task; play and evaluation turn it off). Without
        # it the policy reaches the corner but never learns to hold it.
        corner_start_fraction = 0.25
        corner_start_tilt = 0.1

    class control(LeggedRobotCfg.control):
        control_type = "V"
        stiffness = {"wheel": 0.05}  # N m per rad/s of speed error; 40 rad/s of error saturates 2 N m
        damping = {"wheel": 0.0}
        action_scale = 200.0  # action 1 = 200 rad/s, the wheels' limit
        decimation = 2

    class asset(LeggedRobotCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/cubebot/cubebot.urdf.xacro"
        name = "cubebot"
        reward_corner = "corner_0"
        terminate_after_contacts_on = []
        penalize_contacts_on = []

    class domain_rand(LeggedRobotCfg.domain_rand):
        randomize_friction = False
        push_robots = False

    class rewards(LeggedRobotCfg.rewards):
        only_positive_rewards = False

        class scales:
            corner_height = 1.0
            wheel_speed = -0.1  # the write-up's penalty multiplier; at 0.5 (its choice) the cube stays on an edge

    class normalization(LeggedRobotCfg.normalization):
        clip_actions = 1.0  # actions are wheel speeds in [-1, 1] x 200 rad/s, as in the write-up

        class obs_scales(LeggedRobotCfg.normalization.obs_scales):
            root_pos = 1.0
            lin_vel = 0.5
            ang_vel = 0.25

    class noise(LeggedRobotCfg.noise):
        add_noise = False

    class viewer(LeggedRobotCfg.viewer):
        camera_distance = 0.6

    class sim(LeggedRobotCfg.sim):
        dt = 1.0 / 120.0
        # Worlds converge in 1.7 Newton iterations on average (benchmarks/profile_physics.py); the cap only
        # bounds the slowest, whom the whole batch waits for. 4/8: training 0.90 -> 1.05 M env steps/s at
        # 4096 worlds and the corner held (0.516, 0.520 m over two seeds vs 0.500 m at 10/20; H200, docs/results.md).
        iterations = 4
        ls_iterations = 8
        # Same motion as implicitfast with the wheels spinning (tests/test_cubebot.py), less work: training
        # 1.03 -> 1.05 M env steps/s at 4096 worlds, the corner held as well over three seeds (H100, docs/results.md).
        integrator = "euler"


class CubeBotCfgPPO(LeggedRobotCfgPPO):
    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "cubebot"
        num_steps_per_env = 16
        max_iterations = 610  # 8192 envs x 16 steps x 610 = 80 M env steps
        save_interval = 100

    class actor(LeggedRobotCfgPPO.actor):
        hidden_dims = [128, 128]
        obs_normalization = True

    class critic(LeggedRobotCfgPPO.critic):
        hidden_dims = [128, 128]
        obs_normalization = True

    class algorithm(LeggedRobotCfgPPO.algorithm):
        learning_rate = 3.0e-4
        desired_kl = 0.008
        num_learning_epochs = 8
        num_mini_batches = 4
        entropy_coef = 0.0
        capture_update = True  # CUDA: 32 small mini-batch steps per update are launch-bound (0.33 -> 0.07 s)


register("cubebot", CubeBot, CubeBotCfg, CubeBotCfgPPO)


def _penalty_preset(multiplier: float):
    cfg, train = CubeBotCfg(), CubeBotCfgPPO()
    cfg.rewards.scales.wheel_speed = -multiplier
    cfg.init_state.corner_start_fraction = 0.0  # the write-up's resets: uniformly random orientations
    train.runner.experiment_name = f"cubebot_penalty_{multiplier:g}"
    return cfg, train


for _m in PENALTY_MULTIPLIERS:
    register(f"cubebot_penalty_{_m:g}", CubeBot, *_penalty_preset(_m))
