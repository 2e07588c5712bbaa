"""Evaluate a trained policy over many episodes (deterministic actions).

    python scripts/evaluate.py --task=cubebot --load_run <run> --episodes 1000

Prints per-term episode reward sums and the task's metrics (mean, std) and writes them as
evaluation_<checkpoint>.csv / .json into the run's folder. reward/total is the reward the policy was
trained on: with rewards.only_positive_rewards each step's sum of terms is clipped at zero, so it differs
from reward/sum_of_terms (the JSON's "reward_total" and the last printed line say which rule applied). A
task registered by a file of your own needs no --config_file: the run recorded that file.
"""

from __future__ import annotations

from legged_lab.runs.evaluation import (
    evaluate_policy,
    format_table,
    load_for_evaluation,
    reward_total_rule,
    summarize,
    write_results,
)
from legged_lab.runs.folders import checkpoint_iteration
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import TRAINING_FLAGS, build_parser, parse_args, positive_int, run_or_exit


def evaluate(args) -> list[dict]:
    trained = load_for_evaluation(args.task, TaskOptions.from_args(args), args.episodes, args.num_envs)
    per_episode = evaluate_policy(trained.env, trained.policy, args.episodes,
                                  progress=lambda line: print(line, flush=True))
    rows = summarize(per_episode)
    it = checkpoint_iteration(trained.checkpoint)
    rule = reward_total_rule(trained.env)
    meta = {"task": args.task, "checkpoint": str(trained.checkpoint), "episodes": args.episodes,
            "num_envs": trained.env.num_envs, "reward_total": rule}
    csv_path, json_path = write_results(rows, trained.run_dir / f"evaluation_{it}", meta)
    print(format_table(rows))
    print(rule)
    print(f"wrote {csv_path} and {json_path}")
    return rows


def main(argv=None) -> None:
    parser = build_parser("Evaluate a trained policy.", without=(*TRAINING_FLAGS, "--headless"))
    parser.add_argument("--episodes", type=positive_int, default=1000, help="episodes to run (spread over the envs)")
    args = parse_args(parser, argv)
    run_or_exit(lambda: evaluate(args))


if __name__ == "__main__":
    main()
