"""rsl-rl's PPO without host reads inside the rollout step and the update loop.

Each read of a GPU value on the host stalls the CPU until the GPU has caught up, so the next
launches cannot overlap the running kernels; with small networks the update and the rollout are
launch-bound and these stalls are a large share of their time. rsl-rl has five of them:
- per mini-batch, the mean KL for the adaptive learning rate (a Python ``if`` on a tensor) and three
  losses (``.item()``);
- per sample of a Gaussian policy (every env step, and once per mini-batch where the sample is not
  even used): ``torch.normal(mean, std)`` checks ``std >= 0`` on the host.
Here the adaptive learning rate is a device tensor that a fused Adam reads directly, the loss sums
stay on the device and reach the host in one read at the end of the update, actions are sampled as
``mean + std * N(0, 1)`` (the same distribution), and the update refreshes the policy's distribution
without sampling. The arithmetic of the update is rsl-rl's (``tests/test_ppo.py`` runs both from one
state and compares).

Configurations this does not cover (recurrent models, RND, symmetry, multi-GPU, mixed precision)
run rsl-rl's own update unchanged.
"""

from __future__ import annotations

from itertools import chain

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.modules.distribution import GaussianDistribution
from rsl_rl.utils import compile_model


class SyncFreePPO(PPO):
    def __init__(self, actor, critic, storage, *args, optimizer: str = "adam", **kwargs) -> None:
        super().__init__(actor, critic, storage, *args, optimizer=optimizer, **kwargs)
        if optimizer == "adam":
            # One fused kernel per step instead of rsl-rl's foreach Adam, and it takes a tensor lr.
            self.optimizer = torch.optim.Adam(
                chain(self.actor.parameters(), self.critic.parameters()), lr=self.learning_rate, fused=True)
        self._lr = torch.tensor(float(self.learning_rate), device=self.device)

    def compile(self, mode: str | None = None) -> None:
        """Compile the MLPs in place (``nn.Module.compile``): act and update call the models' parts, and
        checkpoints keep rsl-rl's parameter names."""
        compile_model(self.actor, mode)  # rsl-rl's check of the mode (it rejects CUDA-graph modes)
        if mode is not None:
            self.actor.mlp.compile(mode=mode)
            self.critic.mlp.compile(mode=mode)

    def _sync_free(self) -> bool:
        return (isinstance(self.optimizer, torch.optim.Adam) and self.optimizer.defaults.get("fused")
                and self._gaussian_policy()
                and not (self.critic.is_recurrent or self.rnd or self.symmetry
                         or self.is_multi_gpu or self.use_mixed_precision))

    def _refresh_distribution(self, obs, masks=None, hidden_state=None) -> None:
        """The actor's forward up to its action distribution (MLPModel.forward without the sample)."""
        self.actor.distribution.update(self.actor.mlp(self.actor.get_latent(obs, masks, hidden_state)))

    def _gaussian_policy(self) -> bool:
        return isinstance(getattr(self.actor, "distribution", None), GaussianDistribution) and not self.actor.is_recurrent

    def act(self, obs):
        if not self._gaussian_policy():
            return super().act(obs)
        self.transition.hidden_states = (self.actor.get_hidden_state(), self.critic.get_hidden_state())
        self._refresh_distribution(obs)
        mean, std = self.actor.distribution.mean, self.actor.distribution.std
        self.transition.actions = (mean + std * torch.randn_like(mean)).detach()
        self.transition.values = self.critic(obs).detach()
        self.transition.actions_log_prob = self.actor.get_output_log_prob(self.transition.actions).detach()
        self.transition.distribution_params = tuple(p.detach() for p in self.actor.output_distribution_params)
        self.transition.observations = obs
        return self.transition.actions

    def update(self) -> dict[str, float]:
        if not self._sync_free():
            return super().update()
        adaptive = self.desired_kl is not None and self.schedule == "adaptive"
        self._lr.fill_(self.learning_rate)  # a checkpoint load or the user may have changed it
        for group in self.optimizer.param_groups:
            group["lr"] = self._lr
        sums = torch.zeros(3, device=self.device)  # value loss, surrogate loss, entropy

        for batch in self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs):
            if self.normalize_advantage_per_mini_batch:
                with torch.no_grad():
                    batch.advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
            self._refresh_distribution(batch.observations)
            actions_log_prob = self.actor.get_output_log_prob(batch.actions)
            values = self.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
            entropy = self.actor.output_entropy

            if adaptive:
                with torch.no_grad():
                    kl_mean = self.actor.get_kl_divergence(
                        batch.old_distribution_params, self.actor.output_distribution_params).mean()
                    lowered = (self._lr / 1.5).clamp(min=1e-5)
                    raised = (self._lr * 1.5).clamp(max=1e-2)
                    self._lr.copy_(torch.where(kl_mean > self.desired_kl * 2.0, lowered,
                                               torch.where((kl_mean < self.desired_kl / 2.0) & (kl_mean > 0.0),
                                                           raised, self._lr)))

            ratio = torch.exp(actions_log_prob - torch.squeeze(batch.old_actions_log_prob))
            advantages = torch.squeeze(batch.advantages)
            surrogate = -advantages * ratio
            surrogate_clipped = -advantages * torch.clamp(ratio, 1.0 - self.clip_param, 1.0 + self.clip_param)
            surrogate_loss = torch.max(surrogate, surrogate_clipped).mean()
            if self.use_clipped_value_loss:
                value_clipped = batch.values + (values - batch.values).clamp(-self.clip_param, self.clip_param)
                value_loss = torch.max((values - batch.returns).pow(2), (value_clipped - batch.returns).pow(2)).mean()
            else:
                value_loss = (batch.returns - values).pow(2).mean()
            entropy_mean = entropy.mean()
            loss = surrogate_loss + self.value_loss_coef * value_loss - self.entropy_coef * entropy_mean

            self.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
            torch.nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
            self.optimizer.step()
            sums += torch.stack([value_loss, surrogate_loss, entropy_mean]).detach()

        obs = self.storage.observations.flatten(0, 1)
        self.actor.update_normalization(obs)
        self.critic.update_normalization(obs)

        # The update's one host read: learning rate and mean losses together.
        num_updates = self.num_learning_epochs * self.num_mini_batches
        lr, value, surrogate, entropy_value = torch.cat([self._lr.view(1), sums / num_updates]).tolist()
        self.learning_rate = lr
        for group in self.optimizer.param_groups:
            group["lr"] = lr  # checkpoints keep a plain float, loadable by rsl-rl's own PPO
        self.storage.clear()
        return {"value": value, "surrogate": surrogate, "entropy": entropy_value}
