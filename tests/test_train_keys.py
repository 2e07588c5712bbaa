"""legged_gym's train config keys onto rsl-rl's, rsl-rl's keys checked, and a recurrent actor with an asymmetric
critic trained and resumed on the CPU."""

from __future__ import annotations

import json

import pytest
import torch

from legged_lab import task_registry
from legged_lab.envs.base.legged_robot_config import LeggedRobotCfgPPO, train_cfg_to_rsl_rl
from legged_lab.runs.runner import make_runner
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.config import ConfigError


class LeggedGymStyleCfgPPO(LeggedRobotCfgPPO):
    """A legged_gym fork's recurrent train config, written as legged_gym has it (only the import differs)."""

    class policy:
        init_noise_std = 0.8
        actor_hidden_dims = [32]
        critic_hidden_dims = [32]
        activation = "elu"
        rnn_type = "lstm"
        rnn_hidden_size = 64
        rnn_num_layers = 1

    class algorithm(LeggedRobotCfgPPO.algorithm):
        entropy_coef = 0.01

    class runner(LeggedRobotCfgPPO.runner):
        policy_class_name = "ActorCriticRecurrent"
        max_iterations = 10000
        run_name = ""
        experiment_name = "g1"


def test_legged_gym_policy_keys_become_the_actor_and_critic():
    cfg = train_cfg_to_rsl_rl(LeggedGymStyleCfgPPO())
    rnn = {"class_name": "RNNModel", "rnn_type": "lstm", "rnn_hidden_dim": 64, "rnn_num_layers": 1,
           "hidden_dims": [32], "activation": "elu"}
    assert {k: cfg["actor"][k] for k in rnn} == rnn
    assert {k: cfg["critic"][k] for k in rnn} == rnn  # legged_gym's ActorCriticRecurrent: both recurrent
    assert cfg["actor"]["distribution_cfg"]["init_std"] == 0.8
    assert cfg["algorithm"]["entropy_coef"] == 0.01 and cfg["experiment_name"] == "g1"

    mlp = LeggedRobotCfgPPO()
    mlp.runner.policy_class_name = "ActorCritic"
    mlp.policy.actor_hidden_dims, mlp.policy.activation = [64, 32], "tanh"
    cfg = train_cfg_to_rsl_rl(mlp)
    assert (cfg["actor"]["class_name"], cfg["actor"]["hidden_dims"], cfg["actor"]["activation"]) == (
        "MLPModel", [64, 32], "tanh")
    assert cfg["critic"]["hidden_dims"] == [512, 256, 128] and cfg["critic"]["activation"] == "tanh"


def test_a_legged_gym_key_and_the_rsl_rl_key_it_sets_must_agree():
    agreeing = LeggedGymStyleCfgPPO()
    agreeing.actor.hidden_dims = [32]
    agreeing.critic.rnn_hidden_dim = 64
    train_cfg_to_rsl_rl(agreeing)
    for path, value, message in [
        ("actor.hidden_dims", [64], r"policy.actor_hidden_dims=\[32\] \(legged_gym's name of actor.hidden_dims\) "
                                    r"and actor.hidden_dims=\[64\] disagree"),
        ("critic.rnn_hidden_dim", 128, "policy.rnn_hidden_size=64 .* and critic.rnn_hidden_dim=128 disagree"),
        ("actor.distribution_cfg.init_std", 0.5, "policy.init_noise_std=0.8 .* disagree"),
        ("actor.class_name", "MLPModel", None),  # the default: not set by the user, so the policy class wins
    ]:
        cfg = LeggedGymStyleCfgPPO()
        *section, last = path.split(".")
        node = cfg
        for part in section:
            node = getattr(node, part)
        setattr(node, last, value)
        if message is None:
            assert train_cfg_to_rsl_rl(cfg)["actor"]["class_name"] == "RNNModel"
        else:
            with pytest.raises(ConfigError, match=message):
                train_cfg_to_rsl_rl(cfg)
    cfg = LeggedGymStyleCfgPPO()
    cfg.actor.class_name = "CNNModel"
    with pytest.raises(ConfigError, match="runner.policy_class_name='ActorCriticRecurrent' .* and "
                                          "actor.class_name='CNNModel' disagree"):
        train_cfg_to_rsl_rl(cfg)


@pytest.mark.parametrize("edit, message", [
    (lambda c: setattr(c.actor, "rnn_hidden_size", 64),
     r"actor.rnn_hidden_size is not a parameter of RNNModel \(rsl-rl-lib .*\): legged_gym's policy.rnn_hidden_size "
     r"is actor.rnn_hidden_dim; it takes .*rnn_hidden_dim, rnn_num_layers, rnn_type"),
    (lambda c: setattr(c.critic, "rnn_layers", 2), "critic.rnn_layers is not a parameter of RNNModel .*did you mean "
                                                   "critic.rnn_num_layers"),
    (lambda c: setattr(c.actor.distribution_cfg, "init_noise_std", 1.0),
     "actor.distribution_cfg.init_noise_std is not a parameter of GaussianDistribution .*it takes .*init_std"),
    (lambda c: setattr(c.algorithm, "learning_rate_schedule", "adaptive"),
     "algorithm.learning_rate_schedule is not a parameter of SyncFreePPO .*it takes .*schedule"),
    (lambda c: setattr(c.policy, "rnn_hidden_dim", 64),
     "unknown key policy.rnn_hidden_dim: did you mean policy.rnn_hidden_size\\? legged_gym's policy section takes"),
    (lambda c: setattr(c.policy, "rnn_type", "rnn"), r"unknown policy.rnn_type 'rnn'; use one of \[None, 'lstm'"),
    (lambda c: setattr(c.runner, "policy_class_name", "ActorCriticTransformer"),
     r"runner.policy_class_name='ActorCriticTransformer' is not one of legged_gym's \['ActorCritic', "
     r"'ActorCriticRecurrent'\]: for another network set actor.class_name"),
    (lambda c: setattr(c.runner, "policy_class_name", "ActorCritic"),
     "policy.rnn_type='lstm' configures a recurrent policy, and neither actor nor critic is one"),
    (lambda c: setattr(c.runner, "algorithm_class_name", "MyPPO"),
     "runner.algorithm_class_name='MyPPO' is legged_gym's key, .* only as 'PPO': set algorithm.class_name instead"),
    (lambda c: setattr(c.runner, "resume_path", "logs/g1/run/model_10.pt"),
     "runner.resume_path=.* only as None: .*runner.load_run .* and runner.checkpoint"),
    (lambda c: setattr(c, "runner_class_name", "MyRunner"),
     "runner_class_name='MyRunner' .* only as 'OnPolicyRunner'"),
    (lambda c: setattr(c.runner, "empirical_normalization", True),
     "runner.empirical_normalization is not a key .*: set actor.obs_normalization and critic.obs_normalization"),
    (lambda c: setattr(c.runner, "save_intervall", 10),
     "unknown train config key runner.save_intervall: did you mean runner.save_interval\\?"),
    (lambda c: setattr(c.algorithm, "capture_update", True),
     r"algorithm.capture_update=True cannot record the update of a recurrent model \(actor.class_name='RNNModel', "
     r"critic.class_name='RNNModel'\): add --set algorithm.capture_update=False"),
])
def test_a_key_rsl_rl_or_legged_lab_does_not_take_is_one_config_error(edit, message):
    cfg = LeggedGymStyleCfgPPO()
    edit(cfg)
    with pytest.raises(ConfigError, match=message):
        train_cfg_to_rsl_rl(cfg)


def test_legged_gym_keys_at_the_values_that_mean_what_legged_lab_does_are_accepted():
    cfg = LeggedGymStyleCfgPPO()
    cfg.runner_class_name, cfg.runner.algorithm_class_name, cfg.runner.resume_path = "OnPolicyRunner", "PPO", None
    cfg.runner.load_run = -1  # legged_gym's int
    assert train_cfg_to_rsl_rl(cfg)["algorithm"]["class_name"] == "legged_lab.algorithms.ppo:SyncFreePPO"


def _env(num_envs: int = 2):
    """anymal_flat with a critic that also sees each world's friction and added mass."""
    env_cfg, _ = task_registry.get_cfgs("anymal_flat")
    env_cfg.env.num_envs = num_envs
    env_cfg.observations.critic = [*env_cfg.observations.policy, "friction", "added_mass"]
    env_cfg.domain_rand.randomize_base_mass = True
    env, _ = task_registry.make_env("anymal_flat", TaskOptions(device="cpu", seed=1), env_cfg=env_cfg)
    return env


def _short(train_cfg: LeggedRobotCfgPPO) -> LeggedRobotCfgPPO:
    train_cfg.runner.num_steps_per_env = 4
    train_cfg.runner.save_interval = 1
    train_cfg.algorithm.num_learning_epochs = 1
    train_cfg.algorithm.num_mini_batches = 1
    return train_cfg


def test_a_recurrent_actor_and_a_privileged_critic_train_and_resume(tmp_path):
    env = _env()
    options = TaskOptions(device="cpu", log_root=tmp_path)
    runner, train_cfg, log_dir = make_runner(env, "anymal_flat", options, train_cfg=_short(LeggedGymStyleCfgPPO()))
    actor, critic = runner.alg.actor, runner.alg.critic
    policy_dim = env.get_observations()["policy"].shape[1]
    assert type(actor).__name__ == "RNNModel" and type(critic).__name__ == "RNNModel"
    assert isinstance(actor.rnn.rnn, torch.nn.LSTM)
    assert (actor.rnn.rnn.input_size, actor.rnn.rnn.hidden_size, actor.rnn.rnn.num_layers) == (policy_dim, 64, 1)
    assert critic.rnn.rnn.input_size == policy_dim + 2  # friction and added mass
    linears = [m for m in actor.mlp if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(64, 32), (32, env.num_actions)]
    torch.testing.assert_close(actor.distribution.std_param.detach(), torch.full((env.num_actions,), 0.8))

    # Hidden states of the worlds whose episode ended start again from zero, the others' go on.
    obs = env.get_observations()
    runner.alg.act(obs)
    dones = torch.tensor([1.0, 0.0])
    runner.alg.process_env_step(obs, torch.zeros(2), dones, {"time_outs": torch.zeros(2)})
    for state in (*actor.rnn.hidden_state, *critic.rnn.hidden_state):
        assert torch.all(state[:, 0] == 0) and torch.any(state[:, 1] != 0)
    runner.alg.storage.clear()
    actor.reset(), critic.reset()

    initial = {k: v.clone() for k, v in actor.state_dict().items()}
    runner.learn(2)
    saved = json.loads((log_dir / "train_cfg.json").read_text())  # records what trained
    assert (saved["actor"]["class_name"], saved["actor"]["rnn_hidden_dim"], saved["actor"]["hidden_dims"],
            saved["actor"]["distribution_cfg"]["init_std"]) == ("RNNModel", 64, [32], 0.8)
    assert saved["critic"]["class_name"] == "RNNModel"
    trained = {k: v.clone() for k, v in actor.state_dict().items()}
    assert not torch.equal(trained["rnn.rnn.weight_hh_l0"], initial["rnn.rnn.weight_hh_l0"])

    resumed_cfg = _short(LeggedGymStyleCfgPPO())
    resumed_cfg.runner.resume, resumed_cfg.runner.load_run = True, log_dir.name
    resumed, _, resumed_dir = make_runner(env, "anymal_flat", options, train_cfg=resumed_cfg)
    assert resumed.next_iteration == 2
    assert all(torch.equal(resumed.alg.actor.state_dict()[k], v) for k, v in trained.items())
    resumed.learn(1)
    assert (resumed_dir / "model_2.pt").is_file()
