"""Stand a task's robot on the floor at its default pose and judge whether it stands.

The second test of a new robot, after the joint-by-joint test (dof_test.py): the task's env, built at rest
(``at_rest``: no noise, pushes or randomization, every world starting at ``init_state.pos`` and ``rot`` with
its joints at their default angles and no speed), runs zero actions, so that the task's drive (P: targets
at the default angles) holds the default pose under gravity. What it measures, per world, reads only the
env's public state:

- the weight share on the feet: the feet's vertical contact force over the last ``window_s``, divided by
  the robot's weight (total mass times gravity);
- contacts on other bodies (calves, thighs, the base) at any step;
- the base height at the end above the ground it started over, against ``init_state.pos`` z and, where the
  task sets it, ``rewards.base_height_target``;
- the largest drift of a joint from its default angle at the end;
- whether it fell: the base tilting more than ``FALL_TILT_DEG``, ending the run below ``FALL_HEIGHT_SHARE``
  of its start height, or its episode ending (a termination contact or unstable physics).

It stands when it did not fall, nothing but the feet touched the ground and the feet carry the weight within
``WEIGHT_TOLERANCE``. Otherwise the result names the likely fix: the stiffness of the joints that sag most
from their default angles, the default angles themselves, or the damping.
"""

from __future__ import annotations

import dataclasses
import math

import torch

from legged_lab.envs.base.legged_robot_config import LeggedRobotCfg
from legged_lab.utils.config import ConfigError
from legged_lab.utils.progress import Progress

WEIGHT_TOLERANCE = 0.03  # the feet carry the weight within this share of it
TOUCH_N = 1e-3  # N: a non-foot body with a larger contact force touches the ground
FALL_TILT_DEG = 30.0  # deg between the base's z axis and the vertical: fallen over
FALL_HEIGHT_SHARE = 0.6  # base below this share of its start height above the ground: collapsed
WINDOW_S = 0.5  # s at the end of the run over which the weight share is averaged
DEFAULT_SECONDS = 2.0  # s: the drop from the start height settles well within it

FALLS = {  # how a robot falls (StandResult.fell) -> what the report says
    "tilted": f"its base tilted over {FALL_TILT_DEG:.0f} deg",
    "sank": f"its base sank below {FALL_HEIGHT_SHARE:.0%} of its start height and stayed there",
    "terminated": "its episode ended (a contact on asset.terminate_after_contacts_on)",
    "unstable": "its episode ended (unstable physics)",
}


@dataclasses.dataclass
class StandResult:
    """One world's stand: what was measured, the verdict and the likely fix."""

    seconds: float  # s simulated (up to the end of its episode, when it ended)
    weight_share: float  # feet's vertical force / weight, averaged over the window
    touching: dict[str, float]  # non-foot body -> s of its first contact with the ground
    base_height: float  # m above the starting ground, at the end
    init_height: float  # m, init_state.pos z
    target_height: float | None  # m, rewards.base_height_target where the task sets it
    maxtilt_deg: float  # deg, the largest tilt of the base
    joint_drift: dict[str, float]  # joint -> |angle - default| at the end: rad (m for a prismatic joint)
    fell: str | None  # how it fell, a key of FALLS (None: it did not)
    fell_at: float | None  # s
    problems: list[str]  # the failed criteria, each one line
    fixes: list[str]  # the likely fix, one or two lines

    @property
    def drift_joint(self) -> str:
        """The joint furthest from its default angle at the end."""
        return max(self.joint_drift, key=self.joint_drift.get)

    @property
    def drift(self) -> float:
        return self.joint_drift[self.drift_joint]

    @property
    def stands(self) -> bool:
        return not self.problems

    @property
    def verdict(self) -> str:
        return "stands" if self.stands else "does not stand"


def at_rest(env_class: type, env_cfg, seconds: float = DEFAULT_SECONDS) -> None:
    """Make ``env_cfg`` the stand check's: ``env_class``'s training aids off (noise, pushes and any of its own),
    no randomized friction or mass, every reset at ``init_state.pos`` and ``rot`` with the joints at their
    default angles and nothing moving, and an episode longer than ``seconds`` (no time-out during the check)."""
    env_class.report_class.without_training_aids(env_cfg)
    env_cfg.domain_rand.randomize_friction = False
    env_cfg.domain_rand.randomize_base_mass = False
    s = env_cfg.init_state
    s.random_orientation = False
    s.joint_pos_scale_range = [1.0, 1.0]
    s.joint_pos_noise = 0.0
    s.joint_vel_range = [0.0, 0.0]
    s.base_vel_range = [0.0, 0.0]
    env_cfg.env.episode_length_s = max(float(env_cfg.env.episode_length_s), seconds + 1.0)


def check_standable(env_cfg, seconds: float = DEFAULT_SECONDS) -> None:
    """A ConfigError, before anything is built, when a stand check of ``seconds`` means nothing for the task's
    robot or its episode ends sooner."""
    if env_cfg.asset.fix_base_link:
        raise ConfigError("asset.fix_base_link is True: a robot welded to the world cannot stand; "
                          "pass --set asset.fix_base_link=False")
    if not env_cfg.asset.foot_name:
        raise ConfigError("asset.foot_name is empty: the stand check weighs the feet; name the foot links' "
                          "substring with --set asset.foot_name=<substring>")
    if seconds >= env_cfg.env.episode_length_s:
        raise ConfigError(f"env.episode_length_s = {env_cfg.env.episode_length_s} ends the episode before the "
                          f"{seconds:g} s stand check: set it above {seconds:g} or lower --seconds")


def target_height(env_cfg) -> float | None:
    """rewards.base_height_target where the task sets it (its base_height term is on, or the value is not the
    base config's), else None."""
    r = env_cfg.rewards
    if getattr(r.scales, "base_height", 0.0) != 0 or r.base_height_target != LeggedRobotCfg.rewards.base_height_target:
        return float(r.base_height_target)
    return None


def tilt_deg(quat: torch.Tensor) -> torch.Tensor:
    """Angle between the base's z axis and the world's (quaternion w, x, y, z), in degrees."""
    x, y = quat[:, 1], quat[:, 2]
    cos = 1.0 - 2.0 * (x * x + y * y) / quat.square().sum(1)
    return torch.rad2deg(torch.acos(cos.clamp(-1.0, 1.0)))


def stand_check(env, seconds: float = DEFAULT_SECONDS, window_s: float = WINDOW_S,
                progress: bool = False) -> list[StandResult]:
    """Reset ``env`` (built from a config ``at_rest`` made), run zero actions for ``seconds`` and judge each
    world's stand (one StandResult per world). A world whose episode ends is judged up to the step before.
    ``progress`` prints a line at every tenth of the run."""
    cfg = env.cfg
    check_standable(cfg, seconds)
    n, dt, model = env.num_envs, env.dt, env.mj_model
    steps = max(1, round(seconds / dt))
    window = max(1, min(steps, round(window_s / dt)))
    weight = float(model.body_mass.sum()) * float(torch.tensor(cfg.sim.gravity).norm())
    feet = env.feet_indices.tolist()
    others = [i for i in range(1, model.nbody) if i not in feet]  # body 0 is the world
    zeros = torch.zeros(n, env.num_actions, device=env.device)

    env.reset()
    init_height = float(cfg.init_state.pos[2])
    ground = env.root_pos[:, 2].cpu() - init_height  # under the start: a tile's platform on a heightfield
    running = torch.ones(n, dtype=torch.bool)  # its episode has not ended
    steps_run = torch.zeros(n, dtype=torch.long)
    first_touch = torch.full((n, len(others)), -1.0)  # s; -1: not yet
    fell: list[str | None] = [None] * n
    fell_at: list[float | None] = [None] * n
    max_tilt = torch.zeros(n)
    below_since = torch.full((n,), -1.0)  # s since when the base is below FALL_HEIGHT_SHARE of its start height
    history = {"share": [], "height": [], "drift": []}  # per step; NaN once a world's episode has ended
    ticker = Progress(steps, "stand check") if progress else None
    for step in range(steps):
        env.step(zeros)
        t = (step + 1) * dt
        ended = running & env.reset_buf.bool().cpu()  # reset to its start in this step: judged up to the step before
        running &= ~ended
        height = env.root_pos[:, 2].cpu() - ground
        drift = (env.dof_pos - env.default_dof_pos).abs().cpu()
        tilt = tilt_deg(env.root_quat.cpu())
        forces = env.contact_forces.cpu()
        touch = forces[:, others].norm(dim=-1) > TOUCH_N
        first_touch = torch.where(touch & running.unsqueeze(1) & (first_touch < 0), t, first_touch)
        max_tilt = torch.where(running, torch.maximum(max_tilt, tilt), max_tilt)
        low = height < FALL_HEIGHT_SHARE * init_height
        below_since = torch.where(running & ~low, -1.0, torch.where(running & low & (below_since < 0), t, below_since))
        for w in range(n):
            if fell[w] is not None:
                continue
            if ended[w]:
                fell[w] = "unstable" if bool(env.unstable[w]) else "terminated"
            elif running[w] and tilt[w] > FALL_TILT_DEG:
                fell[w] = "tilted"
            if fell[w] is not None:
                fell_at[w] = t
        steps_run += running.long()
        history["share"].append(torch.where(running, forces[:, feet, 2].sum(1) / weight, math.nan))
        history["height"].append(torch.where(running, height, math.nan))
        history["drift"].append(torch.where(running.unsqueeze(1), drift, math.nan))
        if ticker:
            ticker.advance()
        if not running.any():
            break

    stacked = {k: torch.stack(v) for k, v in history.items()}
    results = []
    for w in range(n):
        last = int(steps_run[w])
        rows = slice(max(0, last - window), max(last, 1))  # all NaN when it ended in its first step
        share = float(stacked["share"][rows, w].nanmean().nan_to_num(0.0))
        end = max(last - 1, 0)  # its last step (the first when it ended at once, which records NaN)
        base = float(stacked["height"][end, w].nan_to_num(init_height))
        drifts = stacked["drift"][end, w].nan_to_num(0.0).tolist()
        if fell[w] is None and below_since[w] >= 0:  # a dip while landing is no fall: it must stay down
            fell[w] = "sank"
            fell_at[w] = float(below_since[w])
        touching = {model.body(others[i]).name: float(first_touch[w, i])
                    for i in range(len(others)) if first_touch[w, i] >= 0}
        result = StandResult(
            seconds=(last + int(not running[w])) * dt, weight_share=share, touching=touching,
            base_height=base, init_height=init_height, target_height=target_height(cfg),
            maxtilt_deg=float(max_tilt[w]), joint_drift=dict(zip(env.dof_names, drifts, strict=True)),
            fell=fell[w], fell_at=fell_at[w], problems=[], fixes=[])
        _judge(result, env)
        results.append(result)
    return results


SAG_SHARE = 0.5  # joints drifting at least this share of the largest drift are the ones the fix names
NAMED_JOINTS = 4  # at most this many


def _sagging(r: StandResult) -> list[str]:
    """The joints furthest from their default angles, furthest first."""
    ranked = sorted(r.joint_drift, key=r.joint_drift.get, reverse=True)
    return [j for j in ranked if r.joint_drift[j] >= SAG_SHARE * r.drift][:NAMED_JOINTS]


def _gains(env, joints: list[str]) -> str:
    """The joints' stiffness as 'a' or 'a-b'."""
    kp = env.p_gains.reshape(-1, env.num_dof)[0].tolist()
    values = [kp[env.dof_names.index(j)] for j in joints]
    low, high = min(values), max(values)
    return f"{low:g}" if low == high else f"{low:g}-{high:g}"


def _judge(r: StandResult, env) -> None:
    """Fill ``r.problems`` (the failed criteria) and ``r.fixes`` (the likely fix)."""
    share = f"the feet carry {r.weight_share:.2f} of the weight"
    if r.fell is not None:
        r.problems.append(f"fell at {r.fell_at:.2f} s: {FALLS[r.fell]}")
    if r.touching:
        r.problems.append(f"{', '.join(r.touching)} touch the ground")
    if abs(r.weight_share - 1.0) > WEIGHT_TOLERANCE:
        r.problems.append(f"{share}, not 1 +- {WEIGHT_TOLERANCE:g}")
    if not r.problems:
        return
    if env.cfg.control.control_type == "T":
        r.fixes.append("control.control_type is T: zero actions are zero torques and nothing holds the pose; "
                       "a stand check needs P (or V) control")
        return
    sagging = _sagging(r)
    joints = f"{', '.join(sagging)} ({', '.join(f'{r.joint_drift[j]:.2f}' for j in sagging)} off the default)"
    unit = "N m s/rad" if env.cfg.control.control_type == "V" else "N m/rad"
    gains = f"raise control.stiffness for {', '.join(sagging)} (now {_gains(env, sagging)} {unit})"
    low = FALL_HEIGHT_SHARE * r.init_height
    terminating = [env.mj_model.body(i).name for i in env.termination_contact_indices.tolist()]
    if r.fell == "tilted":
        r.fixes.append(f"the base tilts over {FALL_TILT_DEG:.0f} deg within {r.fell_at:.2f} s: the default pose is "
                       "not balanced (init_state.default_joint_angles) or the gains are too low (control.stiffness, "
                       f"now {_gains(env, env.dof_names)} {unit}); a biped on PD alone may not balance")
    elif r.fell == "unstable":
        r.fixes.append("the physics went unstable: lower sim.dt or the gains (control.stiffness, control.damping)")
    elif r.touching or r.fell == "sank" or (r.fell == "terminated" and r.base_height < low):
        where = [f"{', '.join(r.touching)} touch the ground"] if r.touching else []
        if r.fell == "terminated":
            where.append(f"a termination contact ({', '.join(terminating)}) ended the episode")
        r.fixes.append(f"{' and '.join([share, *where])}; the joints that sag most: {joints}")
        r.fixes.append(f"{gains} or check init_state.default_joint_angles")
    elif r.fell == "terminated":
        r.fixes.append(f"a termination contact ({', '.join(terminating)}) ended the episode with the base up at "
                       f"{r.base_height:.3f} m: check asset.terminate_after_contacts_on and "
                       "init_state.default_joint_angles")
    else:
        r.fixes.append(f"{share} after {r.seconds:.1f} s with nothing else touching: the robot has not settled; "
                       "raise control.damping or run longer (--seconds)")


def format_report(result: StandResult, name: str) -> str:
    """The stand of one world as a few lines: measurements, verdict, likely fix."""
    lines = [f"{name}: {result.seconds:.2f} s at the default pose"]
    lines.append(f"  weight share on the feet  {result.weight_share:.3f} (stands: 1 +- {WEIGHT_TOLERANCE:g})")
    touching = ", ".join(f"{body} (from {t:.2f} s)" for body, t in result.touching.items()) or "none"
    lines.append(f"  non-foot contacts         {touching}")
    height = f"  base height               {result.base_height:.3f} m (start {result.init_height:.3f} m"
    if result.target_height is not None:
        height += f", rewards.base_height_target {result.target_height:.3f} m"
    lines.append(height + ")")
    lines.append(f"  max joint drift           {result.drift:.3f} rad ({result.drift_joint})")
    lines.append(f"  max base tilt             {result.maxtilt_deg:.1f} deg")
    fell = f"at {result.fell_at:.2f} s: {FALLS[result.fell]}" if result.fell else "no"
    lines.append(f"  fell                      {fell}")
    lines.append(f"verdict: {result.verdict}")
    for problem in result.problems:
        lines.append(f"  {problem}")
    for fix in result.fixes:
        lines.append(f"likely fix: {fix}")
    return "\n".join(lines)
