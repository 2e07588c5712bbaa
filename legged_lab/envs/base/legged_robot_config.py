"""Base configs of LeggedRobot and its PPO training, in legged_gym's shape.

A robot subclasses both and overrides a few fields (see ``configs/anymal_c.py``). Quaternions are
(w, x, y, z), MuJoCo's order (legged_gym used Isaac Gym's x, y, z, w).
"""

from __future__ import annotations

from legged_lab.algorithms.train_keys import (
    RNN_TYPES,
    check_class_keys,
    check_known_keys,
    is_recurrent,
    move_legged_gym_keys,
)
from legged_lab.utils.config import TABLES_ALSO_AS_LISTS, BaseConfig, ConfigError, choice
from legged_lab.utils.validation import (
    NON_NEGATIVE,
    NON_NEGATIVE_INT,
    NON_NEGATIVE_RANGE,
    POSITIVE,
    POSITIVE_INT,
    POSITIVE_INTS,
    QUATERNION,
    RANGE,
    SEED,
    SHARE,
    SOLREF,
    VECTOR3,
    check_values,
    get_by_path,
    non_negative_shares,
    one_of,
    optional,
)

SYNC_FREE_PPO = "legged_lab.algorithms.ppo:SyncFreePPO"
# Values rsl-rl accepts, checked here so that a typo is one error line (rsl-rl would raise deep inside, or,
# for the schedule, silently train with a fixed learning rate). Its torch.compile modes that use CUDA graphs
# clash with the actor/critic call pattern.
TORCH_COMPILE_MODES = (None, "default", "max-autotune-no-cudagraphs")
LOGGERS = ("tensorboard", "wandb", "neptune")
SCHEDULES = ("adaptive", "fixed")
ACTIVATIONS = ("elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu", "swish", "mish",
               "identity")
STD_TYPES = ("scalar", "log")


class LeggedRobotCfg(BaseConfig):
    class env:
        num_envs = 4096  # parallel worlds (one robot each)
        num_envs_cpu = 64  # worlds on the CPU when --num_envs is not given
        episode_length_s = 20.0  # s; an episode ends (time-out, not a termination) after this long

    class observations:
        # terms of the actor's observation (legged_lab.terms.observations), concatenated in this order, with noise
        policy = ["base_lin_vel", "base_ang_vel", "projected_gravity", "commands", "dof_pos", "dof_vel", "actions"]
        # terms of the critic's observation, without noise; may add privileged ones ("friction", "added_mass")
        critic = ["base_lin_vel", "base_ang_vel", "projected_gravity", "commands", "dof_pos", "dof_vel", "actions"]

    class terrain:
        mesh_type = "plane"  # "plane" or "heightfield" (legged_gym's curriculum terrain, legged_lab.terrains)
        static_friction = 1.0  # friction coefficient of the ground (domain_rand.randomize_friction draws one per world)
        horizontal_scale = 0.1  # heightfield: m between grid vertices
        border_size = 25.0  # heightfield: m of flat ground around the tiles
        base_depth = 1.0  # heightfield: m of solid below the lowest point (MuJoCo hfield size[3])
        # heightfield: (time constant s, damping ratio) of every contact with the ground (MuJoCo's solref; the
        # ground's solmix outweighs the robot's, so the contact takes it). Stiffer than MuJoCo's (0.02, 1): a foot
        # whose centre sinks below a heightfield's surface gets contacts MuJoCo Warp reports far too deep
        solref = (0.01, 1.0)
        seed = 0  # heightfield: seed of the terrain generator
        curriculum = True  # heightfield: start low, move a level up or down by the distance walked per episode
        max_init_terrain_level = 5  # heightfield with curriculum: starting levels are 0..this
        terrain_length = 8.0  # heightfield: m, one tile along x (tile rows are difficulty levels)
        terrain_width = 8.0  # heightfield: m, one tile along y (tile columns are terrain types)
        num_rows = 10  # heightfield: difficulty levels
        num_cols = 20  # heightfield: terrain columns
        # heightfield: terrain type -> share of the tile columns, the columns in this order. Types: pit_slope,
        # smooth_slope, rough_slope, stairs_up, stairs_down, discrete_obstacles, stepping_stones, gaps, pits and any
        # registered with legged_lab.terrains.terrain_type. legged_gym's positional list works too: [smooth slope
        # (half of it pit_slope), rough slope, stairs up, stairs down, discrete obstacles, stepping stones, gaps, pits],
        # the share left up to 1 going to pits
        terrain_proportions = {"pit_slope": 0.05, "smooth_slope": 0.05, "rough_slope": 0.1, "stairs_up": 0.35,
                               "stairs_down": 0.25, "discrete_obstacles": 0.2}
        # heightfield: m, side of the flat square at every tile centre where robots spawn; as in legged_gym,
        # stepping_stones and pits keep 1 m more, and gaps surround a central square of the tile's side less this
        platform_size = 3.0
        # heightfield: m; resets put the root at the tile origin + U(-range, range) in x and y, which must stay on
        # every tile's flat platform (checked when the terrain is built)
        spawn_xy_range = 1.0
        # m, x of the height-scan points (base frame, rotated by yaw only; legged_gym's 17 x 11 grid)
        measured_points_x = [-0.8, -0.7, -0.6, -0.5, -0.4, -0.3, -0.2, -0.1, 0.0,
                             0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
        measured_points_y = [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]  # m, y of the scan points

    class commands:
        num_commands = 4  # command columns: lin_vel_x, lin_vel_y, ang_vel_yaw, heading (3: no heading column)
        resampling_time = 10.0  # s between command resamplings
        heading_command = True  # sample a heading and turn the heading error into the yaw-rate command
        heading_stiffness = 0.5  # 1/s; yaw-rate command = stiffness * heading error, clipped to ranges.ang_vel_yaw
        small_command_threshold = 0.2  # m/s; xy commands of a smaller norm are set to zero (stand still)

        class ranges:
            lin_vel_x = [-1.0, 1.0]  # m/s, [min, max] of the forward velocity command (base frame)
            lin_vel_y = [-1.0, 1.0]  # m/s, [min, max] of the sideways velocity command
            ang_vel_yaw = [-1.0, 1.0]  # rad/s, [min, max] of the yaw-rate command
            heading = [-3.14159, 3.14159]  # rad, [min, max] of the heading command (heading_command only)

    class init_state:
        pos = [0.0, 0.0, 1.0]  # m, root position x, y, z at reset (on a heightfield: from the tile origin)
        rot = [1.0, 0.0, 0.0, 0.0]  # root orientation at reset, quaternion w, x, y, z
        lin_vel = [0.0, 0.0, 0.0]  # m/s, root linear velocity at reset (world frame), plus base_vel_range
        ang_vel = [0.0, 0.0, 0.0]  # rad/s, root angular velocity at reset (base frame), plus base_vel_range
        default_joint_angles = {}  # rad, joint-name substring -> default angle; unmatched joints get 0
        random_orientation = False  # reset to a uniformly random orientation instead of rot (non-legged robots)
        joint_pos_scale_range = [0.5, 1.5]  # reset joint positions = default angle * U(range)
        joint_pos_noise = 0.0  # rad; plus U(-noise, noise) on every joint (for joints whose default is 0)
        joint_vel_range = [0.0, 0.0]  # rad/s; reset joint velocities U(range)
        base_vel_range = [-0.5, 0.5]  # m/s and rad/s; U(range) added to each root velocity component at reset

    class control:
        actuator = "pd"  # turns targets into torques; a name registered in legged_lab.actuators ("pd": legged_gym's PD)
        control_type = "P"  # "P": joint position targets, "V": joint velocity targets, "T": joint torques
        stiffness = {}  # joint-name substring -> Kp: N m/rad (P) or N m s/rad (V)
        damping = {}  # joint-name substring -> Kd: N m s/rad (P) or N m s^2/rad (V, on the velocity change)
        action_scale = 0.5  # target = action_scale * action (+ default angle for P): rad, rad/s or N m
        decimation = 4  # physics steps per policy step (policy dt = decimation * sim.dt)
        # "mlp" and "lstm" actuators: their TorchScript network (scripts/train_actuator_net.py); {LEGGED_LAB_ROOT}
        # expands to the folder of resources/, a relative path is relative to the config file that sets it
        actuator_network = ""
        actuator_history = 3  # "mlp": physics steps of position error and velocity the network reads (2x inputs)

        # "motor_model": a simulated drive (position PD with stiffness/damping, then these effects), standing in for
        # a real robot's actuators when recording logs (scripts/record_actuator_log.py); ANYdrive-like defaults
        class motor_model:
            latency = 1  # physics steps between a target and the drive acting on it
            bandwidth = 40.0  # Hz, cut-off of the first-order lag between the PD torque and the output torque
            # rad/s at which the drive's torque in the direction of motion falls (linearly) from the joint's effort
            # limit to 0 (braking torque stays available)
            no_load_speed = 15.0
            coulomb_friction = 0.5  # N m of dry friction against the joint's motion
            viscous_friction = 0.1  # N m s/rad of friction per joint speed

    class asset:
        # robot .urdf or .urdf.xacro; {LEGGED_LAB_ROBOTS} expands to resources/robots; a relative path is relative to
        # the Python file of the config class that sets it (to the working directory when set with --set)
        file = ""
        name = ""  # MuJoCo model name; empty: the URDF's robot name
        xacro_args = {}  # xacro argument name -> value, for a .xacro file
        # substring of the foot body names (feet_air_time, stumble, feet_contact_forces); "" or None: no feet
        foot_name = ""
        penalize_contacts_on = []  # body-name substrings whose contacts (> 0.1 N) the collision term counts
        terminate_after_contacts_on = []  # body-name substrings whose contact (> 1 N) ends the episode
        self_collisions = False  # robot geoms collide with each other too, not only with the ground
        fix_base_link = False  # weld the root body to the world (no free joint)
        armature = 0.0  # kg m^2, reflected rotor inertia added to every joint
        joint_damping = 0.0  # N m s/rad, passive damping of every joint
        joint_friction = 0.0  # N m, dry friction (MuJoCo frictionloss) of every joint
        # a URDF joint without a range (revolute, prismatic), effort or velocity limit: "warn" and load it, or "error"
        unlimited_joints = "warn"
        # package name -> folder of the package://name/... mesh paths (relative: to the config's Python file); a
        # package not listed is looked for, as ROS does, at and above the robot file's folder
        package_dirs = {}
        # collision meshes: "convex_hull" (each collides as its convex hull) or "primitives" (each replaced by the
        # box of its bounds, which collides faster); visual meshes never collide
        collision_meshes = "convex_hull"

    class domain_rand:
        randomize_friction = True  # draw one friction coefficient per world at start-up
        friction_range = [0.5, 1.25]  # [min, max] of the drawn friction coefficient
        # average the drawn value with the ground's static_friction, as PhysX did in legged_gym (False: use it as is)
        friction_average_with_ground = False
        randomize_base_mass = False  # add a random mass to each world's root body at start-up
        added_mass_range = [-1.0, 1.0]  # kg, [min, max] of the added mass
        push_robots = True  # set a random xy base velocity every push_interval_s
        push_interval_s = 15.0  # s between pushes
        max_push_vel_xy = 1.0  # m/s; a push sets the base's x and y velocity to U(-max, max)

    class rewards:
        # weight of each reward term per second (legged_lab.terms.rewards; multiplied by the policy dt); 0: off
        class scales:
            termination = -0.0  # 1 on a termination that is not a time-out (added after only_positive_rewards)
            tracking_lin_vel = 1.0  # exp(-|xy velocity command - base xy velocity|^2 / tracking_sigma)
            tracking_ang_vel = 0.5  # exp(-(yaw-rate command - base yaw rate)^2 / tracking_sigma)
            lin_vel_z = -2.0  # (m/s)^2, base vertical velocity squared
            ang_vel_xy = -0.05  # (rad/s)^2, base roll and pitch rates squared
            orientation = -0.0  # squared x, y of the projected gravity (base tilt)
            torques = -0.00001  # (N m)^2, sum of squared joint torques
            dof_vel = -0.0  # (rad/s)^2, sum of squared joint velocities
            dof_acc = -2.5e-7  # (rad/s^2)^2, sum of squared joint accelerations
            base_height = -0.0  # m^2, (base height - base_height_target)^2
            feet_air_time = 1.0  # s, sum of (air time - 0.5 s) paid at each touch-down, under a moving command
            collision = -1.0  # number of penalize_contacts_on bodies in contact
            stumble = -0.0  # 1 when a foot's horizontal contact force exceeds 5 times its vertical one
            action_rate = -0.01  # sum of squared action changes between policy steps
            stand_still = -0.0  # rad, sum of joint deviations from the defaults under a zero command

        only_positive_rewards = True  # clip each step's summed reward at zero (avoids early termination seeking)
        tracking_sigma = 0.25  # (m/s)^2 and (rad/s)^2; tracking reward = exp(-error^2 / sigma)
        soft_dof_pos_limit = 1.0  # share of each joint's URDF range (about its middle) beyond which dof_pos_limits pays
        soft_dof_vel_limit = 1.0  # share of each joint's URDF velocity limit beyond which dof_vel_limits pays
        soft_torque_limit = 1.0  # share of each joint's URDF effort limit beyond which torque_limits pays
        base_height_target = 1.0  # m, base_height's target (on a heightfield: above the scanned ground)
        max_contact_force = 100.0  # N; feet_contact_forces pays each foot's force beyond this

    class normalization:
        class obs_scales:
            lin_vel = 2.0  # multiplies the base linear velocity (m/s) and the xy velocity commands
            ang_vel = 0.25  # multiplies the base angular velocity (rad/s) and the yaw-rate command
            dof_pos = 1.0  # multiplies the joint positions minus the default angles (rad)
            dof_vel = 0.05  # multiplies the joint velocities (rad/s)
            height_measurements = 5.0  # multiplies the height scan (base height - 0.5 m - ground height, m)

        clip_observations = 100.0  # observations are clipped to +-this, after scaling and noise
        clip_actions = 100.0  # actions are clipped to +-this before action_scale

    class noise:
        add_noise = True  # add uniform noise to the actor's observations (the critic's stay clean)
        noise_level = 1.0  # multiplies every scale below

        # amplitude of the uniform noise on each observation term, before its obs_scales factor
        class noise_scales:
            dof_pos = 0.01  # rad
            dof_vel = 1.5  # rad/s
            lin_vel = 0.1  # m/s
            ang_vel = 0.2  # rad/s
            gravity = 0.05  # projected gravity (a unit vector)
            height_measurements = 0.1  # m

    class viewer:
        camera_distance = 1.0  # scales the offset of the camera that follows the robot (1.0 suits a 0.5 m tall robot)
        width = 640  # px, video width
        height = 360  # px, video height

    class sim:
        dt = 0.005  # s, physics time step
        gravity = [0.0, 0.0, -9.81]  # m/s^2
        iterations = 10  # maximum Newton solver iterations per physics step
        ls_iterations = 20  # maximum line-search iterations per Newton iteration
        # Newton stops when the cost improves by less than this (relative); MuJoCo's value, finer than float32 (GPU)
        tolerance = 1e-8
        ls_tolerance = 0.01  # relative tolerance of the line search
        cone = "elliptic"  # friction cone, or "pyramidal"; elliptic with impratio 10 keeps standing feet from creeping
        impratio = 10.0  # frictional-to-normal impedance ratio (MuJoCo); above 1 makes friction stiffer
        # "implicitfast" (MuJoCo's recommendation) or "euler": alike without joint damping, where Euler skips the
        # velocity derivatives (zero) and the second factorization of the mass matrix
        integrator = "implicitfast"
        nconmax = 0  # contacts per world; 0: sized from the model
        njmax = 0  # constraint rows per world; 0: sized from the model
        capture_env_step = True  # CUDA: run the env step and the env reset each as one CUDA graph (False: eagerly)
        overflow_check_interval = 500  # env steps between host checks of contact overflow and non-finite values
        # A world beyond these bounds (or with a non-finite state) is unstable: reset in the same step, its
        # rewards zeroed, counted in Episode/unstable_resets. Real robots stay far below both.
        unstable_speed = 1000.0  # m/s or rad/s: largest joint or base speed of a stable world
        unstable_penetration = 0.25  # m: deepest contact penetration of a stable world


class LeggedRobotCfgPPO(BaseConfig):
    seed = 1  # seed of Python's, numpy's and torch's generators when the env is made (--seed)

    class runner:
        num_steps_per_env = 24  # env steps per world per iteration (rollout length)
        max_iterations = 1500  # PPO iterations of scripts/train.py
        save_interval = 50  # iterations between checkpoints (model_<iteration>.pt)
        experiment_name = "test"  # folder under the log root (logs/) holding this task's runs
        run_name = ""  # suffix of the run folder (<date>_<time>_<run_name>)
        resume = False  # load a checkpoint (load_run, checkpoint) before training
        load_run = "-1"  # run folder to load: its name or path; -1: the newest with a checkpoint
        checkpoint = -1  # iteration of the model_<iteration>.pt to load; -1: the newest
        logger = "tensorboard"  # log writer: "tensorboard", "wandb" or "neptune" (these also write tensorboard files)
        log_project = ""  # W&B or Neptune project the run is logged into ("": experiment_name); tensorboard ignores it
        # rsl-rl's NaN check of every step (four host round trips); the env checks every sim.overflow_check_interval
        check_for_nan = False
        # torch.compile mode of the actor's and critic's MLPs: None (eager), "default", "max-autotune-no-cudagraphs"
        torch_compile_mode = None
        # legged_gym's network name: "ActorCritic" (actor and critic MLPModel) or "ActorCriticRecurrent" (both
        # RNNModel); None: actor.class_name and critic.class_name decide
        policy_class_name = None

    # legged_gym's names of the actor's and critic's settings, written into the actor and critic sections (a
    # value there that differs from its default and from the one given here is an error); None: not given
    class policy:
        init_noise_std = None  # actor.distribution_cfg.init_std
        actor_hidden_dims = None  # actor.hidden_dims
        critic_hidden_dims = None  # critic.hidden_dims
        activation = None  # actor.activation and critic.activation
        rnn_type = None  # "lstm" or "gru": rnn_type of the recurrent ones of actor and critic
        rnn_hidden_size = None  # rnn_hidden_dim of the recurrent ones of actor and critic
        rnn_num_layers = None  # rnn_num_layers of the recurrent ones of actor and critic

    class obs_groups:
        actor = ["policy"]  # observation groups (keys of the env's observation dict) the actor sees
        critic = ["critic"]  # observation groups the critic sees

    class actor:
        # rsl-rl model class of the policy: "MLPModel", or "RNNModel", which also takes rnn_type ("lstm", "gru"),
        # rnn_hidden_dim and rnn_num_layers (docs/migrating_from_legged_gym.md)
        class_name = "MLPModel"
        hidden_dims = [512, 256, 128]  # units of each hidden layer
        activation = "elu"  # activation of the hidden layers (rsl-rl's names)
        obs_normalization = False  # normalize observations by running mean and std (rsl-rl EmpiricalNormalization)

        class distribution_cfg:
            class_name = "GaussianDistribution"  # rsl-rl distribution of the actions
            init_std = 1.0  # initial action standard deviation (action units)
            std_type = "scalar"  # "scalar": learn the std itself; "log": learn its logarithm

    class critic:
        class_name = "MLPModel"  # rsl-rl model class of the value function (MLPModel, or RNNModel as the actor's)
        hidden_dims = [512, 256, 128]  # units of each hidden layer
        activation = "elu"  # activation of the hidden layers
        obs_normalization = False  # normalize observations by running mean and std

    class algorithm:
        # SyncFreePPO: rsl-rl's PPO update without host reads per env step and mini-batch; "PPO": rsl-rl's own
        class_name = SYNC_FREE_PPO
        capture_update = False  # SyncFreePPO on CUDA: run each mini-batch step as one CUDA graph replay
        value_loss_coef = 1.0  # weight of the value loss
        use_clipped_value_loss = True  # clip the value prediction to +-clip_param around the rollout's value
        clip_param = 0.2  # PPO's clip of the probability ratio to 1 +- this
        entropy_coef = 0.01  # weight of the entropy bonus
        num_learning_epochs = 5  # passes over the rollout per update
        num_mini_batches = 4  # mini-batches per pass
        learning_rate = 1.0e-3  # Adam's initial learning rate
        schedule = "adaptive"  # "adaptive": divide or multiply the learning rate by 1.5 to hold desired_kl; "fixed"
        gamma = 0.99  # discount factor per policy step
        lam = 0.95  # GAE lambda
        desired_kl = 0.01  # target KL divergence per mini-batch of the adaptive schedule
        max_grad_norm = 1.0  # clip of the gradient norm (actor and critic each)


# What each value may be (legged_lab.utils.validation), checked when an env is built (LeggedRobot.config_rules)
# and when the train config is handed to rsl-rl: out of range, a value fails later as a shape error or a warp
# traceback, or trains something else without a word (a low > high range, a zero quaternion).
ENV_RULES = (
    ("env.num_envs", POSITIVE_INT),
    ("env.num_envs_cpu", POSITIVE_INT),
    ("env.episode_length_s", POSITIVE),
    ("terrain.static_friction", NON_NEGATIVE),
    ("terrain.horizontal_scale", POSITIVE),
    ("terrain.border_size", NON_NEGATIVE),
    ("terrain.base_depth", POSITIVE),
    ("terrain.solref", SOLREF),
    ("terrain.max_init_terrain_level", NON_NEGATIVE_INT),
    ("terrain.terrain_length", POSITIVE),
    ("terrain.terrain_width", POSITIVE),
    ("terrain.num_rows", POSITIVE_INT),
    ("terrain.num_cols", POSITIVE_INT),
    ("terrain.terrain_proportions", non_negative_shares(8)),  # a dict, or legged_gym's list of its 8 types
    ("terrain.platform_size", NON_NEGATIVE),
    ("terrain.spawn_xy_range", NON_NEGATIVE),
    ("commands.num_commands", one_of(3, 4)),  # observation, rewards and metrics read 3 columns; the heading is the 4th
    ("commands.resampling_time", POSITIVE),
    ("commands.heading_stiffness", NON_NEGATIVE),
    ("commands.small_command_threshold", NON_NEGATIVE),
    ("commands.ranges.lin_vel_x", RANGE),
    ("commands.ranges.lin_vel_y", RANGE),
    ("commands.ranges.ang_vel_yaw", RANGE),
    ("commands.ranges.heading", RANGE),
    ("init_state.pos", VECTOR3),
    ("init_state.rot", QUATERNION),
    ("init_state.lin_vel", VECTOR3),
    ("init_state.ang_vel", VECTOR3),
    ("init_state.joint_pos_scale_range", RANGE),
    ("init_state.joint_pos_noise", NON_NEGATIVE),
    ("init_state.joint_vel_range", RANGE),
    ("init_state.base_vel_range", RANGE),
    ("control.decimation", POSITIVE_INT),
    ("control.actuator_history", POSITIVE_INT),
    ("control.motor_model.latency", NON_NEGATIVE_INT),
    ("control.motor_model.bandwidth", POSITIVE),
    ("control.motor_model.no_load_speed", POSITIVE),
    ("control.motor_model.coulomb_friction", NON_NEGATIVE),
    ("control.motor_model.viscous_friction", NON_NEGATIVE),
    ("asset.armature", NON_NEGATIVE),
    ("asset.joint_damping", NON_NEGATIVE),
    ("asset.joint_friction", NON_NEGATIVE),
    ("domain_rand.friction_range", NON_NEGATIVE_RANGE),
    ("domain_rand.added_mass_range", RANGE),
    ("domain_rand.push_interval_s", POSITIVE),
    ("domain_rand.max_push_vel_xy", NON_NEGATIVE),
    ("rewards.tracking_sigma", POSITIVE),
    ("rewards.soft_dof_pos_limit", SHARE),
    ("rewards.soft_dof_vel_limit", SHARE),
    ("rewards.soft_torque_limit", SHARE),
    ("rewards.max_contact_force", NON_NEGATIVE),
    ("normalization.clip_observations", POSITIVE),
    ("normalization.clip_actions", POSITIVE),
    ("noise.noise_level", NON_NEGATIVE),
    ("viewer.camera_distance", POSITIVE),
    ("viewer.width", POSITIVE_INT),
    ("viewer.height", POSITIVE_INT),
    ("sim.dt", POSITIVE),
    ("sim.gravity", VECTOR3),
    ("sim.iterations", POSITIVE_INT),
    ("sim.ls_iterations", POSITIVE_INT),
    ("sim.tolerance", NON_NEGATIVE),
    ("sim.ls_tolerance", NON_NEGATIVE),
    ("sim.impratio", POSITIVE),
    ("sim.nconmax", NON_NEGATIVE_INT),
    ("sim.njmax", NON_NEGATIVE_INT),
    ("sim.overflow_check_interval", POSITIVE_INT),
    ("sim.unstable_speed", POSITIVE),
    ("sim.unstable_penetration", POSITIVE),
)
TABLES_ALSO_AS_LISTS.add("terrain.terrain_proportions")  # --set may give legged_gym's list, as a config file may

TRAIN_RULES = (
    ("seed", SEED),
    ("runner.num_steps_per_env", POSITIVE_INT),
    ("runner.max_iterations", POSITIVE_INT),
    ("runner.save_interval", POSITIVE_INT),
    ("policy.init_noise_std", optional(POSITIVE)),
    ("policy.actor_hidden_dims", optional(POSITIVE_INTS)),
    ("policy.critic_hidden_dims", optional(POSITIVE_INTS)),
    ("policy.rnn_hidden_size", optional(POSITIVE_INT)),
    ("policy.rnn_num_layers", optional(POSITIVE_INT)),
    ("actor.hidden_dims", POSITIVE_INTS),
    ("actor.distribution_cfg.init_std", POSITIVE),
    ("actor.rnn_hidden_dim", POSITIVE_INT),
    ("actor.rnn_num_layers", POSITIVE_INT),
    ("critic.hidden_dims", POSITIVE_INTS),
    ("critic.rnn_hidden_dim", POSITIVE_INT),
    ("critic.rnn_num_layers", POSITIVE_INT),
    ("algorithm.value_loss_coef", NON_NEGATIVE),
    ("algorithm.clip_param", POSITIVE),
    ("algorithm.entropy_coef", NON_NEGATIVE),
    ("algorithm.num_learning_epochs", POSITIVE_INT),
    ("algorithm.num_mini_batches", POSITIVE_INT),
    ("algorithm.learning_rate", POSITIVE),
    ("algorithm.gamma", SHARE),
    ("algorithm.lam", SHARE),
    ("algorithm.desired_kl", optional(POSITIVE)),  # None: no adaptive learning rate
    ("algorithm.max_grad_norm", POSITIVE),
)


def _check_class(field: str, name) -> None:
    """``name`` resolves to a class the way rsl-rl resolves it (a name in rsl_rl, or 'module.path:Class'): a
    ConfigError naming the field, not rsl-rl's traceback once the env is built."""
    from rsl_rl.utils.utils import resolve_callable

    try:
        resolve_callable(name)
    except (ImportError, AttributeError, ValueError, TypeError) as exc:
        raise ConfigError(f"{field}={name!r} is not a class rsl-rl can find ({type(exc).__name__}): name one of "
                          "rsl_rl's (e.g. MLPModel, PPO) or give 'package.module:Class'") from exc


def _log_writer(logger: str, project: str) -> str | dict:
    """rsl-rl's ``logger`` entry: tensorboard by name; W&B and Neptune as the writer class with its project (their
    plain names are deprecated in rsl-rl and read the project from keys this config does not have)."""
    if logger == "tensorboard":
        return logger
    return {"class_name": {"wandb": "WandbLogWriter", "neptune": "NeptuneLogWriter"}[logger], "project_name": project}


def train_cfg_to_rsl_rl(train_cfg: LeggedRobotCfgPPO) -> dict:
    """The flat dict rsl-rl's OnPolicyRunner expects. legged_gym's ``policy`` keys and ``runner.policy_class_name``
    are first written into ``train_cfg``'s actor and critic sections (legged_lab.algorithms.train_keys), so that
    the run's train_cfg.json records the networks that train."""
    check_values(train_cfg, TRAIN_RULES)
    base = LeggedRobotCfgPPO()
    check_known_keys(train_cfg, base)
    choice("policy.rnn_type", get_by_path(train_cfg, "policy.rnn_type", None), (None, *RNN_TYPES))
    move_legged_gym_keys(train_cfg, base)
    d = train_cfg.to_dict()
    runner = d.pop("runner")
    algorithm = dict(d["algorithm"])
    choice("algorithm.schedule", algorithm.get("schedule"), SCHEDULES)
    _check_class("algorithm.class_name", algorithm.get("class_name"))
    for model in ("actor", "critic"):
        _check_class(f"{model}.class_name", d[model].get("class_name"))
        choice(f"{model}.activation", d[model].get("activation"), ACTIVATIONS)
        if "rnn_type" in d[model]:
            choice(f"{model}.rnn_type", d[model]["rnn_type"], RNN_TYPES)
        if "distribution_cfg" in d[model]:
            _check_class(f"{model}.distribution_cfg.class_name", d[model]["distribution_cfg"].get("class_name"))
            choice(f"{model}.distribution_cfg.std_type", d[model]["distribution_cfg"].get("std_type"), STD_TYPES)
    if not algorithm.get("capture_update"):
        algorithm.pop("capture_update", None)  # only SyncFreePPO takes it; rsl-rl's PPO rejects unknown keys
    elif not str(algorithm["class_name"]).endswith("SyncFreePPO"):
        raise ConfigError(f"algorithm.capture_update=True needs algorithm.class_name={SYNC_FREE_PPO} "
                          f"(the default), not {algorithm['class_name']!r}: add --set algorithm.capture_update=False "
                          "to train with it")
    else:
        recurrent = [f"{m}.class_name={d[m]['class_name']!r}" for m in ("actor", "critic")
                     if is_recurrent(d[m]["class_name"])]
        if recurrent:
            # rsl-rl splits a recurrent rollout into padded trajectories, as many as the episodes in it: no static
            # shapes to record a graph with
            raise ConfigError(f"algorithm.capture_update=True cannot record the update of a recurrent model "
                              f"({', '.join(recurrent)}): add --set algorithm.capture_update=False")
    check_class_keys("algorithm", algorithm)
    check_class_keys("actor", d["actor"])
    check_class_keys("critic", d["critic"])
    out = {
        "num_steps_per_env": runner["num_steps_per_env"],
        "save_interval": runner["save_interval"],
        "experiment_name": runner["experiment_name"],
        "run_name": runner["run_name"],
        "logger": _log_writer(choice("runner.logger", runner["logger"], LOGGERS),
                              runner["log_project"] or runner["experiment_name"]),
        "check_for_nan": runner["check_for_nan"],
        "torch_compile_mode": choice("runner.torch_compile_mode", runner["torch_compile_mode"], TORCH_COMPILE_MODES),
        "seed": d["seed"],
        "obs_groups": d["obs_groups"],
        "actor": d["actor"],
        "critic": d["critic"],
        "algorithm": algorithm,
    }
    return out
