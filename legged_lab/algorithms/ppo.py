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
state and compares); what differs between rsl-rl versions comes from ``rsl_rl_compat``.

With ``capture_update`` (CUDA only) each mini-batch step (forward, backward, gradient
clipping, Adam step, learning-rate adaptation) is recorded once as a CUDA graph (legged_lab.utils.cuda_graph)
and replayed per mini-batch on static buffers, which removes the launch cost of its few hundred kernels. Mini-batches of
unequal sizes (rsl-rl 6, where num_mini_batches does not divide the rollout) run eagerly.

Configurations this does not cover (recurrent models, RND, symmetry, multi-GPU, mixed precision)
run rsl-rl's own update unchanged.
"""

from __future__ import annotations

from itertools import chain

import torch
from tensordict import TensorDict

from legged_lab.algorithms.rsl_rl_compat import (
    PPO,
    GaussianDistribution,
    RolloutStorage,
    compile_model,
    mini_batch_permutation,
    update_result,
)
from legged_lab.utils import cuda_graph

CAPTURE_DEVICES = ("cuda",)


class SyncFreePPO(PPO):
    def __init__(self, actor, critic, storage, *args, optimizer: str = "adam", capture_update: bool = False,
                 **kwargs) -> None:
        super().__init__(actor, critic, storage, *args, optimizer=optimizer, **kwargs)
        if optimizer == "adam":
            # One fused kernel per step instead of rsl-rl's foreach Adam, and it takes a tensor lr.
            self.optimizer = torch.optim.Adam(
                chain(self.actor.parameters(), self.critic.parameters()), lr=self.learning_rate, fused=True)
        self._lr = torch.tensor(float(self.learning_rate), device=self.device)
        self._sums = torch.zeros(3, device=self.device)  # value loss, surrogate loss, entropy of an update
        # CUDA: replay each mini-batch step as one CUDA graph (docs/performance.md).
        self.capture_update = capture_update
        self._update_graph: torch.cuda.CUDAGraph | None = None
        self._graph_state: list[int] = []
        self._static: dict[str, torch.Tensor] = {}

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
        distribution = getattr(self.actor, "distribution", None)
        return isinstance(distribution, GaussianDistribution) and not self.actor.is_recurrent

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

    def update(self):
        if not self._sync_free():
            return super().update()
        self._lr.fill_(self.learning_rate)  # a checkpoint load or the user may have changed it
        for group in self.optimizer.param_groups:
            group["lr"] = self._lr
        self._sums.zero_()
        indices = None
        if self.capture_update and torch.device(self.device).type in CAPTURE_DEVICES:
            st = self.storage
            indices = mini_batch_permutation(st.num_envs * st.num_transitions_per_env, self.num_mini_batches,
                                             self.device)
        if indices is not None:
            self._captured_update(indices)
        else:
            for batch in self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs):
                self.optimizer.zero_grad()
                self._mini_batch_step(batch)

        self._update_normalization_in_place(self.storage.observations.flatten(0, 1))

        # The update's one host read: learning rate, mean losses and mean policy std together.
        num_updates = self.num_learning_epochs * self.num_mini_batches
        lr, value, surrogate, entropy, mean_std = torch.cat(
            [self._lr.view(1), self._sums / num_updates, self.actor.output_std.detach().mean().view(1)]).tolist()
        self.learning_rate = lr
        for group in self.optimizer.param_groups:
            # Checkpoints keep rsl-rl's plain settings (a float lr, not capturable: loadable anywhere);
            # a recorded graph does not read them.
            group["lr"] = lr
            group["capturable"] = False
        self.storage.clear()
        return update_result(value, surrogate, entropy, lr, mean_std)

    def _update_normalization_in_place(self, obs) -> None:
        """rsl-rl's normalizer update, but every buffer stays the same tensor: EmpiricalNormalization
        assigns a new ``_std``, and a captured update would go on reading the old one."""

        def update() -> None:
            self.actor.update_normalization(obs)
            self.critic.update_normalization(obs)

        cuda_graph.keeping_buffers(chain(self.actor.modules(), self.critic.modules()), update)

    def _mini_batch_step(self, batch) -> None:
        """rsl-rl's PPO step on one mini-batch (gradients must be zero or None), adding the losses to
        self._sums. Only tensor work: it is also what the captured update records."""
        advantages = batch.advantages  # not written back: a captured batch must keep its static buffers
        if self.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        self._refresh_distribution(batch.observations)
        actions_log_prob = self.actor.get_output_log_prob(batch.actions)
        values = self.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
        entropy = self.actor.output_entropy.mean()

        if self.desired_kl is not None and self.schedule == "adaptive":
            with torch.no_grad():
                kl_mean = self.actor.get_kl_divergence(
                    batch.old_distribution_params, self.actor.output_distribution_params).mean()
                lowered = (self._lr / 1.5).clamp(min=1e-5)
                raised = (self._lr * 1.5).clamp(max=1e-2)
                self._lr.copy_(torch.where(kl_mean > self.desired_kl * 2.0, lowered,
                                           torch.where((kl_mean < self.desired_kl / 2.0) & (kl_mean > 0.0),
                                                       raised, self._lr)))

        ratio = torch.exp(actions_log_prob - torch.squeeze(batch.old_actions_log_prob))
        advantages = torch.squeeze(advantages)
        surrogate = -advantages * ratio
        surrogate_clipped = -advantages * torch.clamp(ratio, 1.0 - self.clip_param, 1.0 + self.clip_param)
        surrogate_loss = torch.max(surrogate, surrogate_clipped).mean()
        if self.use_clipped_value_loss:
            value_clipped = batch.values + (values - batch.values).clamp(-self.clip_param, self.clip_param)
            value_loss = torch.max((values - batch.returns).pow(2), (value_clipped - batch.returns).pow(2)).mean()
        else:
            value_loss = (batch.returns - values).pow(2).mean()
        loss = surrogate_loss + self.value_loss_coef * value_loss - self.entropy_coef * entropy

        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
        torch.nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
        self.optimizer.step()
        self._sums += torch.stack([value_loss, surrogate_loss, entropy]).detach()

    # ---------------------------------------------------------------------------------------------
    # captured update (capture_update=True, CUDA only)
    def _captured_update(self, indices: torch.Tensor) -> None:
        """The eager loop's mini-batches, each gathered into static buffers and run as one CUDA graph
        replay of _mini_batch_step; ``indices`` is rsl-rl's generator's permutation (same RNG draw)."""
        mini_batch_size = indices.numel() // self.num_mini_batches
        sources = self._flat_rollout()
        if self._update_graph is None or self._graph_state != self._optimizer_state_ids():
            self._capture_update(sources, indices[:mini_batch_size])
        for _ in range(self.num_learning_epochs):
            for i in range(self.num_mini_batches):
                self._gather(sources, indices[i * mini_batch_size:(i + 1) * mini_batch_size])
                self._update_graph.replay()

    def _flat_rollout(self) -> dict[str, torch.Tensor]:
        """The rollout's fields as (steps * envs, ...) views, named as in the static mini-batch."""
        st = self.storage
        fields = {f"obs/{k}": v for k, v in st.observations.items()}
        fields.update(actions=st.actions, values=st.values, returns=st.returns, advantages=st.advantages,
                      old_actions_log_prob=st.actions_log_prob)
        fields.update({f"old_param/{i}": p for i, p in enumerate(st.distribution_params)})
        return {k: v.flatten(0, 1) for k, v in fields.items()}

    def _gather(self, sources: dict, idx: torch.Tensor) -> None:
        for key, src in sources.items():
            torch.index_select(src, 0, idx, out=self._static[key])

    def _static_batch(self) -> RolloutStorage.Batch:
        s = self._static
        n = s["actions"].shape[0]
        obs = TensorDict({k[4:]: v for k, v in s.items() if k.startswith("obs/")}, batch_size=[n])
        params = tuple(s[k] for k in sorted(k for k in s if k.startswith("old_param/")))
        return RolloutStorage.Batch(observations=obs, actions=s["actions"], values=s["values"],
                                    advantages=s["advantages"], returns=s["returns"],
                                    old_actions_log_prob=s["old_actions_log_prob"], old_distribution_params=params)

    def _optimizer_state_ids(self) -> list[int]:
        """Identity of the tensors the graph reads and writes: a checkpoint load replaces them."""
        state = [t for st in self.optimizer.state.values() for t in st.values() if torch.is_tensor(t)]
        return [id(t) for t in [*self.actor.parameters(), *self.critic.parameters(), *state]]

    def _capture_update(self, sources: dict, first_idx: torch.Tensor) -> None:
        """Record _mini_batch_step as a CUDA graph. Capturing needs warm-up steps (on a side stream), which
        move the weights, the optimizer's moments and the learning rate: all are restored after."""
        for group in self.optimizer.param_groups:
            group["capturable"] = True  # for the capture itself; the replays do not read it
        self._static = {k: torch.empty((first_idx.numel(), *v.shape[1:]), dtype=v.dtype, device=v.device)
                        for k, v in sources.items()}
        self._gather(sources, first_idx)
        batch = self._static_batch()
        params = [*self.actor.parameters(), *self.critic.parameters()]
        saved_params = [p.detach().clone() for p in params]
        had_state = bool(self.optimizer.state)
        saved_state = {p: {k: v.clone() for k, v in st.items()} for p, st in self.optimizer.state.items()}
        saved_lr, saved_sums = self._lr.clone(), self._sums.clone()

        self._update_graph = cuda_graph.capture_training_step(
            lambda: self._mini_batch_step(batch), lambda: self.optimizer.zero_grad(set_to_none=True),
            "the PPO update", "algorithm.capture_update", self.device)

        with torch.no_grad():
            for p, saved in zip(params, saved_params, strict=True):
                p.copy_(saved)
            for p, st in self.optimizer.state.items():
                for k, v in st.items():
                    if not had_state:
                        v.zero_()  # a fresh Adam: zero moments, step 0
                    else:
                        v.copy_(saved_state[p][k])
            self._lr.copy_(saved_lr)
            self._sums.copy_(saved_sums)
        self._graph_state = self._optimizer_state_ids()
