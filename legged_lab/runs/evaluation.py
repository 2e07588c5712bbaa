"""Evaluation of a policy over many episodes: per-term reward sums and task metrics."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from pathlib import Path

import torch

from legged_lab.runs.trained import load_trained
from legged_lab.utils.progress import Progress

MAX_ENVS = 1000  # worlds an evaluation runs side by side (more episodes take several rounds)


def load_for_evaluation(task: str, options, episodes: int, num_envs: int | None = None):
    """The trained policy that ``options`` name, in the task's judged configuration (training aids off) with
    ``num_envs`` worlds (default: one per episode, at most MAX_ENVS)."""
    worlds = num_envs or min(episodes, MAX_ENVS)
    return load_trained(task, options, prepare_env_cfg=lambda cfg: setattr(cfg.env, "num_envs", worlds))


def evaluate_policy(env, policy, episodes: int, progress: Callable[[str], None] | None = None
                    ) -> dict[str, torch.Tensor]:
    """Run ``policy`` for ``episodes`` episodes spread over the env's worlds.

    Every round resets all worlds and runs one full episode length; a world's first episode of the
    round is counted (a world that terminates early contributes its shorter episode). Returns, per
    episode: ``reward/total`` (the reward the policy was trained on, ``reward_total_rule`` says how it is made),
    ``reward/sum_of_terms`` (the sum of the terms, unclipped), ``reward/<term>`` (sum of the scaled term),
    ``<metric>/sum`` and ``<metric>/second_half_mean`` for each of the env's task metrics, and the env's summary.
    ``progress`` (e.g. print) gets a line, with the time left, at every tenth of the steps.
    """
    rounds = math.ceil(episodes / env.num_envs)
    per_episode: dict[str, list[torch.Tensor]] = {}
    steps = env.max_episode_length
    shown = Progress(rounds * steps, f"evaluating ({rounds} x {env.num_envs} episodes)", emit=progress) \
        if progress is not None else None
    with torch.inference_mode():
        for _ in range(rounds):
            obs, _ = env.reset()
            env.episode_length_buf.zero_()
            active = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
            sums: dict[str, torch.Tensor] = {}
            half_counts = torch.zeros(env.num_envs, device=env.device)
            for t in range(steps):
                obs, rewards, dones, _ = env.step(policy(obs))
                w = active.float()
                _add(sums, "reward/total", rewards * w)
                _add(sums, "reward/sum_of_terms", sum(env.step_rewards.values(), torch.zeros_like(rewards)) * w)
                for name, rew in env.step_rewards.items():
                    _add(sums, f"reward/{name}", rew * w)
                second_half = w * float(t >= steps // 2)
                half_counts += second_half
                for name, value in env.step_metrics.items():
                    _add(sums, f"{name}/sum", value * w)
                    _add(sums, f"{name}/second_half_mean", value * second_half)
                active &= ~dones.bool()
                if shown is not None:
                    shown.advance()
            for key, value in sums.items():
                if key.endswith("/second_half_mean"):
                    value = value / half_counts.clamp(min=1.0)
                per_episode.setdefault(key, []).append(value)
    out = {k: torch.cat(v)[:episodes] for k, v in per_episode.items()}
    out.update({k: v[:episodes] for k, v in env.report.episode_summary(out).items()})
    return out


def episode_quantities(env) -> list[str]:
    """The names of evaluate_policy's per-episode results for ``env``, in its order (the task report's list)."""
    return env.report.episode_quantities()


def reward_total_rule(env) -> str:
    """How evaluate_policy's ``reward/total`` is made from the terms of ``env``'s rewards, in words."""
    if not env.cfg.rewards.only_positive_rewards:
        return "reward/total: each step's reward is the sum of its terms (reward/total = reward/sum_of_terms)"
    clipped = ("max(0, the sum of the terms other than termination) + termination" if "termination" in env.reward_scales
               else "max(0, the sum of its terms)")
    return (f"reward/total: each step's reward is {clipped} (rewards.only_positive_rewards), the reward the policy "
            "was trained on, so it is not reward/sum_of_terms")


def _add(sums: dict, key: str, value: torch.Tensor) -> None:
    if key in sums:
        sums[key] += value
    else:
        sums[key] = value.clone().float()


def summarize(per_episode: dict[str, torch.Tensor]) -> list[dict]:
    rows = []
    for key, values in per_episode.items():
        v = values.double()
        rows.append({"quantity": key, "mean": float(v.mean()), "std": float(v.std(unbiased=False)),
                     "episodes": int(v.numel())})
    return rows


def format_table(rows: list[dict]) -> str:
    width = max(len(r["quantity"]) for r in rows) + 2
    lines = [f"{'quantity':<{width}}{'mean':>12}{'std':>12}{'episodes':>10}"]
    lines += [f"{r['quantity']:<{width}}{r['mean']:>12.4f}{r['std']:>12.4f}{r['episodes']:>10d}" for r in rows]
    return "\n".join(lines)


def write_results(rows: list[dict], path_stem: Path, meta: dict) -> tuple[Path, Path]:
    path_stem.parent.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = path_stem.with_suffix(".csv"), path_stem.with_suffix(".json")
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["quantity", "mean", "std", "episodes"])
        writer.writeheader()
        writer.writerows(rows)
    json_path.write_text(json.dumps({**meta, "results": rows}, indent=2))
    return csv_path, json_path
