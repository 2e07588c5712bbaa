"""Which worlds does a trained legged policy lose? Falls and velocity tracking by sampled friction.

    python benchmarks/falls_by_friction.py --task=anymal_flat --load_run <run> --device cpu
    python benchmarks/falls_by_friction.py ... --set domain_rand.friction_average_with_ground=False

Runs the deterministic policy in the training configuration (noise, pushes and domain randomization
as trained) for --steps control steps and prints, per bin of the contact's friction (averaged with the
ground's where the task does so), how many worlds terminated (not timed out), and the mean of the
tracking term exp(-|v_cmd - v|^2 / sigma) over all worlds and steps.
"""

from __future__ import annotations

import torch

from legged_lab.runs.trained import load_trained
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import TRAINING_FLAGS, build_parser, fail, parse_args, positive_int, run_or_exit

BINS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5)


def main() -> None:
    p = build_parser(__doc__.splitlines()[0], without=(*TRAINING_FLAGS, "--headless"))
    p.add_argument("--steps", type=positive_int, default=400, help="control steps to run")
    args = parse_args(p)
    options = TaskOptions.from_args(args)
    options = options.replace(num_envs=options.num_envs or 256)
    trained = run_or_exit(lambda: load_trained(args.task, options, keep_training_aids=True))
    env, policy = trained.env, trained.policy
    if not env.cfg.domain_rand.randomize_friction:
        fail(f"task {args.task} does not randomize friction (domain_rand.randomize_friction)")
    fell = torch.zeros(env.num_envs, dtype=torch.bool, device=env.device)
    tracking = 0.0
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(args.steps):
            obs, _, dones, extras = env.step(policy(obs))
            fell |= dones.bool() & ~extras["time_outs"].bool()
            tracking += float(env.reward_term("tracking_lin_vel").mean())
    friction = env.friction_coeffs[:, 0]
    print(f"{trained.checkpoint}: {env.num_envs} worlds, {args.steps} steps")
    print("friction      worlds  fell")
    for lo, hi in zip(BINS[:-1], BINS[1:], strict=True):
        in_bin = (friction >= lo) & (friction < hi)
        share = f"{float(fell[in_bin].float().mean()):.0%}" if in_bin.any() else "-"
        print(f"[{lo:.2f}, {hi:.2f})  {int(in_bin.sum()):6d}  {share:>4}")
    print(f"all worlds fell: {float(fell.float().mean()):.1%}; "
          f"tracking_lin_vel term per step: {tracking / args.steps:.3f}")


if __name__ == "__main__":
    main()
