"""Base configs of LeggedRobot and its PPO training, in legged_gym's shape.

A robot subclasses both and overrides a few fields (see ``configs/anymal_c.py``). Quaternions are
(w, x, y, z), MuJoCo's order (legged_gym used Isaac Gym's x, y, z, w).
"""

from __future__ import annotations

from legged_lab.utils.config import BaseConfig, ConfigError, choice

SYNC_FREE_PPO = "legged_lab.algorithms.ppo:SyncFreePPO"
# torch.compile modes rsl-rl accepts (its CUDA-graph modes clash with the actor/critic call pattern).
TORCH_COMPILE_MODES = {None: None, "default": "default", "max-autotune-no-cudagraphs": "max-autotune-no-cudagraphs"}


class LeggedRobotCfg(BaseConfig):
    class env:
        num_envs = 4096
        num_envs_cpu = 64  # used instead of num_envs when running on the CPU and --num_envs is not given
        episode_length_s = 20.0  # episode length in seconds

    class observations:
        # Names of _obs_<name> terms, concatenated in this order. The policy sees noisy values; the
        # critic sees the same terms without noise, plus privileged ones such as "friction", "added_mass".
        policy = ["base_lin_vel", "base_ang_vel", "projected_gravity", "commands", "dof_pos", "dof_vel", "actions"]
        critic = ["base_lin_vel", "base_ang_vel", "projected_gravity", "commands", "dof_pos", "dof_vel", "actions"]

    class terrain:
        mesh_type = "plane"  # "plane" or "heightfield" (legged_lab.terrains: legged_gym's curriculum terrain)
        static_friction = 1.0
        # heightfield only:
        horizontal_scale = 0.1  # m between grid vertices
        border_size = 25.0  # m of flat ground around the tiles
        base_depth = 1.0  # m of solid below the lowest point (MuJoCo hfield size[3])
        seed = 0  # terrain generator seed
        curriculum = True  # start at low levels and move up or down by the distance walked
        max_init_terrain_level = 5  # starting curriculum level (0..this)
        terrain_length = 8.0  # m, one tile along x (a difficulty level)
        terrain_width = 8.0  # m, one tile along y (a terrain type)
        num_rows = 10  # difficulty levels
        num_cols = 20  # terrain types
        # smooth slope, rough slope, stairs up, stairs down, discrete obstacles
        terrain_proportions = [0.1, 0.1, 0.35, 0.25, 0.2]
        platform_size = 3.0  # m, flat square at every tile centre where robots spawn
        spawn_xy_range = 1.0  # resets put the root at the tile origin + U(-range, range) in x and y
        # Height scan points (base frame, rotated by yaw only): legged_gym's 17 x 11 grid.
        measured_points_x = [-0.8, -0.7, -0.6, -0.5, -0.4, -0.3, -0.2, -0.1, 0.0,
                             0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
        measured_points_y = [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]

    class commands:
        num_commands = 4  # lin_vel_x, lin_vel_y, ang_vel_yaw, heading (heading mode turns it into yaw rate)
        resampling_time = 10.0  # seconds between command changes
        heading_command = True  # compute the yaw-rate command from a heading error
        heading_stiffness = 0.5  # yaw rate = stiffness * heading error
        small_command_threshold = 0.2  # xy commands below this norm are set to zero (stand still)

        class ranges:
            lin_vel_x = [-1.0, 1.0]  # m/s
            lin_vel_y = [-1.0, 1.0]  # m/s
            ang_vel_yaw = [-1.0, 1.0]  # rad/s
            heading = [-3.14159, 3.14159]

    class init_state:
        pos = [0.0, 0.0, 1.0]  # x, y, z (m)
        rot = [1.0, 0.0, 0.0, 0.0]  # w, x, y, z
        lin_vel = [0.0, 0.0, 0.0]
        ang_vel = [0.0, 0.0, 0.0]
        default_joint_angles = {}  # joint-name substring -> angle (rad); unmatched joints get 0
        random_orientation = False  # reset to a uniformly random orientation (non-legged robots)
        joint_pos_scale_range = [0.5, 1.5]  # reset joint positions = default * U(range)
        joint_pos_noise = 0.0  # plus U(-noise, noise) (rad), for joints whose default is 0
        joint_vel_range = [0.0, 0.0]  # reset joint velocities U(range)
        base_vel_range = [-0.5, 0.5]  # reset base linear and angular velocities U(range)

    class control:
        control_type = "P"  # P: position targets, V: velocity targets, T: torques
        stiffness = {}  # joint-name substring -> Kp (N m/rad, or N m s/rad for V)
        damping = {}  # joint-name substring -> Kd
        action_scale = 0.5  # target = action_scale * action (+ default angle for P)
        decimation = 4  # physics steps per policy step

    class asset:
        file = ""  # .urdf or .urdf.xacro; {LEGGED_LAB_ROBOTS} expands to resources/robots
        name = ""
        xacro_args = {}
        foot_name = "None"  # substring of the foot body names (contact, air time)
        penalize_contacts_on = []
        terminate_after_contacts_on = []
        self_collisions = False
        fix_base_link = False
        armature = 0.0  # reflected rotor inertia added to every joint (kg m^2)
        joint_damping = 0.0
        joint_friction = 0.0

    class domain_rand:
        randomize_friction = True
        friction_range = [0.5, 1.25]
        # False: the sampled value is the contact friction (MuJoCo). True: average it with the ground's
        # friction as PhysX did in legged_gym (an ANYmal range [0, 1.5] then acts as [0.5, 1.25]).
        friction_average_with_ground = False
        randomize_base_mass = False
        added_mass_range = [-1.0, 1.0]  # kg
        push_robots = True
        push_interval_s = 15.0
        max_push_vel_xy = 1.0  # m/s

    class rewards:
        class scales:
            termination = -0.0
            tracking_lin_vel = 1.0
            tracking_ang_vel = 0.5
            lin_vel_z = -2.0
            ang_vel_xy = -0.05
            orientation = -0.0
            torques = -0.00001
            dof_vel = -0.0
            dof_acc = -2.5e-7
            base_height = -0.0
            feet_air_time = 1.0
            collision = -1.0
            stumble = -0.0
            action_rate = -0.01
            stand_still = -0.0

        only_positive_rewards = True  # clip the summed reward at zero (avoids early termination seeking)
        tracking_sigma = 0.25  # tracking reward = exp(-error^2 / sigma)
        soft_dof_pos_limit = 1.0  # fraction of the URDF range beyond which dof_pos_limits penalizes
        soft_dof_vel_limit = 1.0
        soft_torque_limit = 1.0
        base_height_target = 1.0
        max_contact_force = 100.0  # N; feet_contact_forces penalizes the excess

    class normalization:
        class obs_scales:
            lin_vel = 2.0
            ang_vel = 0.25
            dof_pos = 1.0
            dof_vel = 0.05
            height_measurements = 5.0

        clip_observations = 100.0
        clip_actions = 100.0

    class noise:
        add_noise = True
        noise_level = 1.0  # multiplies every scale below

        class noise_scales:
            dof_pos = 0.01
            dof_vel = 1.5
            lin_vel = 0.1
            ang_vel = 0.2
            gravity = 0.05
            height_measurements = 0.1

    class viewer:
        camera = "track"
        camera_distance = 1.0  # scales the tracking camera's offset (1.0 suits a 0.5 m tall robot)
        width = 640
        height = 360

    class sim:
        dt = 0.005
        gravity = [0.0, 0.0, -9.81]
        iterations = 10  # Newton solver iterations
        ls_iterations = 20
        # Newton stops when the cost improves by less than this (relative). MuJoCo's 1e-8 is below what
        # float32 (the GPU solver) resolves, so a few worlds always ran all iterations.
        tolerance = 1e-8
        ls_tolerance = 0.01
        # Elliptic cones with impratio 10 keep standing feet from creeping (MuJoCo's soft contacts
        # let pyramidal/impratio-1 friction slip slowly: a standing ANYmal splayed 0.35 rad in 4 s).
        cone = "elliptic"  # or "pyramidal"
        impratio = 10.0
        # "implicitfast" (MuJoCo's recommendation) or "euler". Without joint damping or velocity-dependent
        # actuators (plain motors, as here) their velocity updates agree, but implicitfast still computes the
        # velocity derivatives and factors the mass matrix again, and treats a free body's gyroscopic term
        # implicitly (MuJoCo Warp); euler skips that work: 2-3 % faster physics (anymal_flat and cubebot use it;
        # docs/performance.md, session 8).
        integrator = "implicitfast"
        nconmax = 0  # contacts per world; 0 = sized from the model
        njmax = 0  # constraint rows per world; 0 = sized from the model
        use_cuda_graph = True
        # Capture the whole env step (physics and the torch work around it) as one CUDA graph instead of
        # only the physics (CUDA only). Matches the eager step (tests/test_graph_step.py); session 4's
        # full trainings used it (ANYmal 300 its, CubeBot 610 its on an H100: docs/results.md).
        capture_env_step = True
        overflow_check_interval = 500  # steps between host-side checks of contact buffer overflow


class LeggedRobotCfgPPO(BaseConfig):
    seed = 1

    class runner:
        num_steps_per_env = 24
        max_iterations = 1500
        save_interval = 50
        experiment_name = "test"
        run_name = ""
        resume = False
        load_run = "-1"  # -1: newest run
        checkpoint = -1  # -1: newest checkpoint
        logger = "tensorboard"
        # rsl-rl's NaN check after every step costs four host round trips per step; the env checks its
        # rewards and observations every sim.overflow_check_interval steps instead (ValueError).
        check_for_nan = False
        # torch.compile mode for the actor's and critic's MLPs ("default", "max-autotune-no-cudagraphs"),
        # None: eager. Fewer kernel launches in the launch-bound PPO update; compiling takes a while.
        torch_compile_mode = None

    class obs_groups:
        actor = ["policy"]
        critic = ["critic"]

    class actor:
        class_name = "MLPModel"
        hidden_dims = [512, 256, 128]
        activation = "elu"
        obs_normalization = False

        class distribution_cfg:
            class_name = "GaussianDistribution"
            init_std = 1.0
            std_type = "scalar"

    class critic:
        class_name = "MLPModel"
        hidden_dims = [512, 256, 128]
        activation = "elu"
        obs_normalization = False

    class algorithm:
        # rsl-rl's PPO without its host reads per env step and per mini-batch (same update arithmetic;
        # "PPO" selects rsl-rl's own).
        class_name = SYNC_FREE_PPO
        # SyncFreePPO on CUDA: run each mini-batch step as one CUDA graph replay. Matches the eager
        # update on a GPU (tests/test_graph_step.py); anymal_flat and cubebot train with it (docs/results.md);
        # off here for tasks not yet trained with it.
        capture_update = False
        value_loss_coef = 1.0
        use_clipped_value_loss = True
        clip_param = 0.2
        entropy_coef = 0.01
        num_learning_epochs = 5
        num_mini_batches = 4
        learning_rate = 1.0e-3
        schedule = "adaptive"
        gamma = 0.99
        lam = 0.95
        desired_kl = 0.01
        max_grad_norm = 1.0


def train_cfg_to_rsl_rl(train_cfg: LeggedRobotCfgPPO) -> dict:
    """The flat dict rsl-rl's OnPolicyRunner expects."""
    d = train_cfg.to_dict()
    runner = d.pop("runner")
    algorithm = dict(d["algorithm"])
    if not algorithm.get("capture_update"):
        algorithm.pop("capture_update", None)  # only SyncFreePPO takes it; rsl-rl's PPO rejects unknown keys
    elif not str(algorithm["class_name"]).endswith("SyncFreePPO"):
        raise ConfigError(f"algorithm.capture_update=True needs algorithm.class_name={SYNC_FREE_PPO} "
                          f"(the default), not {algorithm['class_name']!r}: add --set algorithm.capture_update=False "
                          "to train with it")
    out = {
        "num_steps_per_env": runner["num_steps_per_env"],
        "save_interval": runner["save_interval"],
        "experiment_name": runner["experiment_name"],
        "run_name": runner["run_name"],
        "logger": runner["logger"],
        "check_for_nan": runner["check_for_nan"],
        "torch_compile_mode": choice("runner.torch_compile_mode", runner["torch_compile_mode"], TORCH_COMPILE_MODES),
        "seed": d["seed"],
        "obs_groups": d["obs_groups"],
        "actor": d["actor"],
        "critic": d["critic"],
        "algorithm": algorithm,
    }
    return out
