"""How far a physics step with fewer solver iterations lands from a converged one, on the states a task visits.

    python benchmarks/solver_accuracy.py --task anymal_flat anymal_rough --solver 2/4 4/8 10/20

The task runs --steps control steps with a converged solver (--reference) and a fresh policy's actions
(zero-mean Gaussian of --action_std around the default pose; pushes and resets as in training). On a
heightfield every world starts at a random point of a tile of a random level, not on the flat spawn platform.
Before every physics step the state (qpos, qvel, the actuator's torques, the per-world model fields) is copied
into a second simulator per --solver setting, which takes the same step from it, warm-started by its own
previous solution as in a training of its own. After the step it reports, each as median and 99th percentile
over every world and physics step:
- the velocity change's relative error (also its mean), |dqvel - dqvel_reference| / |dqvel_reference| over all dofs;
- the base's linear velocity error, m/s;
- and the share of steps that used every allowed Newton iteration.
The integrator is the task's own (--set sim.integrator=... sets both). The CPU and a GPU agree up to float32
rounding; what a setting costs in time is scripts/benchmark.py's.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

import torch

from legged_lab import task_registry
from legged_lab.sim.simulator import Simulator
from legged_lab.task_registry import TaskOptions
from legged_lab.utils.cli import ArgumentParser, non_negative_float, positive_int, run_or_exit


def parse_solver(text: str) -> tuple[int, int]:
    """'4/8' -> (4, 8): Newton iterations / line-search iterations."""
    try:
        iterations, ls_iterations = (int(part) for part in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"solver setting {text!r} is not ITERATIONS/LS_ITERATIONS, e.g. 4/8") from None
    if iterations < 1 or ls_iterations < 1:
        raise argparse.ArgumentTypeError(f"solver setting {text!r}: both counts must be >= 1")
    return iterations, ls_iterations


def _simulator_with(env, solver: tuple[int, int]) -> Simulator:
    """A simulator of the env's compiled model (its contacts, integrator, per-world fields) with another solver."""
    model = copy.deepcopy(env.mj_model)
    model.opt.iterations, model.opt.ls_iterations = solver
    sim = Simulator(model, env.num_envs, env.cfg.sim, str(env.device), per_world_fields=tuple(env.sim.model_fields))
    for name, values in env.sim.model_fields.items():
        sim.model_fields[name].copy_(values)
    sim.m.opt.warn_overflow = 0  # the reference simulator warns of the same states' overflows, once
    return sim


class _StepComparison:
    """Accumulates one solver setting's errors against the reference, physics step by physics step."""

    def __init__(self, env, solver: tuple[int, int]) -> None:
        self.solver = solver
        self.sim = _simulator_with(env, solver)
        self.relative, self.base_speed, self.at_cap = [], [], []

    def step_from(self, state: dict[str, torch.Tensor], reference_qvel: torch.Tensor, record: bool) -> None:
        sim = self.sim
        sim.qpos.copy_(state["qpos"])
        sim.qvel.copy_(state["qvel"])
        sim.ctrl.copy_(state["ctrl"])
        for name, values in state["fields"].items():
            sim.model_fields[name].copy_(values)
        sim.step(contact_forces=False)
        if not record:  # a step that only keeps the warm start current
            return
        reference_change = reference_qvel - state["qvel"]
        error = sim.qvel - reference_qvel
        self.relative.append(error.norm(dim=1) / reference_change.norm(dim=1).clamp(min=1e-6))
        self.base_speed.append(error[:, :3].norm(dim=1))
        self.at_cap.append(sim.solver_iterations >= self.solver[0])

    def summary(self) -> dict:
        relative, base_speed = torch.cat(self.relative), torch.cat(self.base_speed)
        q = torch.tensor([0.5, 0.99])
        rel_median, rel_p99 = torch.quantile(relative.double(), q.double()).tolist()
        speed_median, speed_p99 = torch.quantile(base_speed.double(), q.double()).tolist()
        return {"iterations": self.solver[0], "ls_iterations": self.solver[1],
                "relative_error_mean": float(relative.mean()), "relative_error_median": rel_median,
                "relative_error_p99": rel_p99,
                "base_speed_error_median": speed_median, "base_speed_error_p99": speed_p99,
                "share_at_iteration_cap": float(torch.cat(self.at_cap).float().mean()),
                "samples": int(relative.numel())}


def place_on_the_terrain(env, generator: torch.Generator) -> None:
    """Heightfield: reset every world onto a tile of a random level (all levels alike), at a random point of it
    instead of its flat spawn platform, the root above the highest ground within 0.5 m, so that the feet meet
    the slopes, steps and edges that training on the curriculum reaches."""
    n, dev, terrain = env.num_envs, env.device, env.cfg.terrain
    env.assign_tiles(torch.randint(env.max_terrain_level, (n,), generator=generator, device=dev))
    env.reset()
    half = torch.tensor([terrain.terrain_length, terrain.terrain_width], device=dev) / 2 - 0.5
    xy = env.env_origins[:, :2] + (2 * torch.rand(n, 2, generator=generator, device=dev) - 1) * half
    around = torch.linspace(-0.5, 0.5, 5, device=dev)
    footprint = torch.stack(torch.meshgrid(around, around, indexing="ij"), dim=-1).reshape(-1, 2)
    ground = env.height_scan.lookup(xy[:, None, :] + footprint).amax(dim=1)
    env.sim.qpos[:, 0:2] = xy
    env.sim.qpos[:, 2] = ground + env.init_root_pos[2]
    env.sim.forward()


def solver_accuracy(task: str, solvers: list[tuple[int, int]], steps: int, num_envs: int, device: str,
                    overrides: list[str], reference: tuple[int, int] = (100, 50), action_std: float = 0.5,
                    skip_steps: int = 10, seed: int = 0) -> dict:
    """Run ``task`` with the ``reference`` solver for ``skip_steps + steps`` control steps; return each of
    ``solvers``' errors against it over the last ``steps`` (module docstring)."""
    # Eager steps: the comparison runs between the physics steps, which a captured env step would not allow.
    solver_set = [f"sim.iterations={reference[0]}", f"sim.ls_iterations={reference[1]}", "sim.capture_env_step=False"]
    env, _ = task_registry.make_env(task, TaskOptions(device=device, seed=seed, num_envs=num_envs,
                                                      overrides=list(overrides) + solver_set))
    comparisons = [_StepComparison(env, solver) for solver in solvers]
    sim = env.sim
    physics_step = sim.step
    recording = False
    reference_at_cap = []

    def compared_step(contact_forces: bool = True) -> None:
        state = {"qpos": sim.qpos.clone(), "qvel": sim.qvel.clone(), "ctrl": sim.ctrl.clone(),
                 "fields": {name: values.clone() for name, values in sim.model_fields.items()}}
        physics_step(contact_forces)
        if recording:
            reference_at_cap.append(sim.solver_iterations >= reference[0])
        for comparison in comparisons:
            comparison.step_from(state, sim.qvel, recording)

    sim.step = compared_step
    generator = torch.Generator(device=env.device).manual_seed(seed)
    with torch.inference_mode():
        if env.heightfield:
            place_on_the_terrain(env, generator)
        for k in range(skip_steps + steps):
            recording = k >= skip_steps
            actions = torch.randn(env.num_envs, env.num_actions, generator=generator, device=env.device) * action_std
            env.step(actions)
    return {"task": task, "num_envs": num_envs, "control_steps": steps, "action_std": action_std,
            "integrator": env.cfg.sim.integrator, "reference": list(reference),
            "reference_share_at_iteration_cap": float(torch.cat(reference_at_cap).float().mean()),
            "settings": [comparison.summary() for comparison in comparisons]}


def main() -> None:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", nargs="+", default=["anymal_flat", "anymal_rough"])
    p.add_argument("--solver", nargs="+", type=parse_solver, default=[(2, 4), (4, 8), (10, 20)],
                   metavar="ITERATIONS/LS_ITERATIONS", help="settings to compare with the reference")
    p.add_argument("--reference", type=parse_solver, default=(100, 50), metavar="ITERATIONS/LS_ITERATIONS",
                   help="the converged solver the states are visited with")
    p.add_argument("--steps", type=positive_int, default=50,
                   help="compared control steps per task (after 10 to settle)")
    p.add_argument("--num_envs", type=positive_int, default=64)
    p.add_argument("--action_std", type=non_negative_float, default=0.5, help="std of the Gaussian actions")
    p.add_argument("--device", default="cpu")
    p.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                   help="config overrides for every task")
    p.add_argument("--out", default=None, help="also write the results as JSON to this file")
    args = p.parse_args()
    results = run_or_exit(lambda: [solver_accuracy(task, args.solver, args.steps, args.num_envs, args.device,
                                                   args.set, args.reference, args.action_std)
                                   for task in args.task])
    print(f"{args.num_envs} worlds x {args.steps} control steps of N(0, {args.action_std}) actions, "
          f"states from a {args.reference[0]}/{args.reference[1]} solver"
          + (f"; overrides: {' '.join(args.set)}" if args.set else ""))
    print(f"{'task':<24}{'solver':>8}{'dv error mean':>15}{'median':>8}{'p99':>8}{'base m/s median':>17}"
          f"{'p99':>9}{'at cap':>8}")
    for r in results:
        name = f"{r['task']} ({r['integrator']})"
        for s in r["settings"]:
            print(f"{name:<24}{s['iterations']:>5}/{s['ls_iterations']:<2}{s['relative_error_mean']:>15.1%}"
                  f"{s['relative_error_median']:>8.1%}{s['relative_error_p99']:>8.1%}"
                  f"{s['base_speed_error_median']:>17.2e}{s['base_speed_error_p99']:>9.1e}"
                  f"{s['share_at_iteration_cap']:>8.0%}")
        print(f"{'':<24}(reference: all iterations used in {r['reference_share_at_iteration_cap']:.1%} of steps)")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"command": " ".join(sys.argv), "results": results}, indent=1) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
