"""Replay a trained policy: export its bundle, then steer it in MuJoCo's viewer or (--headless) record it.

    python scripts/play.py --task=anymal_flat                  # newest run, newest checkpoint, in the viewer
    python scripts/play.py --task=cubebot --load_run <run> --checkpoint 500 --headless
    python scripts/play.py --task=my_robot        # a task of your own file: the run recorded the file

"Newest" is by time: the run whose newest checkpoint was written last, and its highest iteration.

Writes into the run's folder: exported/ (policy.onnx, policy.json and robot.xml: the deployable bundle,
docs/deploy.md; policy.pt, TorchScript) and plots/play_<it>.png; with --headless also videos/play_<it>.mp4,
a PNG frame and a contact sheet of frames, videos/play_<it>_sheet.png. --headless replays one episode on a
GPU; on the CPU, where software rendering sets the pace, 250 steps at 25 video frames a second (a minute or
so). Without --headless the viewer runs until its window closes (or --steps): arrows and , . set the velocity
command, Space pauses, Backspace resets, Enter pushes, Page Down / Up switch the followed robot, H shows the
height scan, F contact forces.
"""

from __future__ import annotations

from legged_lab.utils.render import select_gl_backend

select_gl_backend()  # before mujoco is imported

import torch  # noqa: E402

from legged_lab import task_registry  # noqa: E402
from legged_lab.deploy.bundle import export_bundle  # noqa: E402
from legged_lab.runs.folders import checkpoint_iteration  # noqa: E402
from legged_lab.runs.trained import load_trained  # noqa: E402
from legged_lab.task_registry import TaskOptions  # noqa: E402
from legged_lab.utils.cli import TRAINING_FLAGS, build_parser, parse_args, positive_int, run_or_exit  # noqa: E402
from legged_lab.utils.config import ConfigError, overridden_keys, set_by_path  # noqa: E402
from legged_lab.utils.plots import plot_traces  # noqa: E402
from legged_lab.utils.progress import Progress  # noqa: E402
from legged_lab.viewer.interactive import FIX as VIEWER_FIX  # noqa: E402
from legged_lab.viewer.interactive import play_interactive  # noqa: E402
from legged_lab.viewer.window import require_display  # noqa: E402

CPU_STEPS = 250  # --headless on the CPU without --steps: 5 s of a 50 Hz policy instead of a whole episode
CPU_VIDEO_FPS = 25  # on the CPU the video keeps every frame up to this rate: software GL's frames are the cost
PLAY_SETTINGS = {  # legged_gym's play settings, as {dotted path: value}; the terrain's on a heightfield only
    "env.num_envs": lambda cfg: min(cfg.env.num_envs, 16),
    "domain_rand.randomize_friction": lambda cfg: False,
    "domain_rand.randomize_base_mass": lambda cfg: False,
}
PLAY_TERRAIN = {  # at most 5 x 5 tiles (rows are difficulty levels), every robot on a random level
    "terrain.num_rows": lambda cfg: min(cfg.terrain.num_rows, 5),
    "terrain.num_cols": lambda cfg: min(cfg.terrain.num_cols, 5),
    "terrain.curriculum": lambda cfg: False,
}


def prepare_play_cfg(env_cfg, num_envs: int | None = None, overridden: set[str] = frozenset()) -> None:
    """legged_gym's play settings: few envs (16 unless asked), no friction or mass randomization (load_trained has
    already removed the training aids: noise, pushes) and, on a heightfield, a 5 x 5 grid of tiles with every
    robot on a random level (no curriculum). The small grid also makes a video on the CPU affordable: software GL
    draws every cell of the height grid in every frame. Fields given with --set (``overridden``, their dotted
    paths) and --num_envs keep the given values."""
    settings = dict(PLAY_SETTINGS)
    if env_cfg.terrain.mesh_type == "heightfield":
        settings.update(PLAY_TERRAIN)
    for key, value in settings.items():
        if key not in overridden:
            set_by_path(env_cfg, key, value(env_cfg))
    if num_envs:
        env_cfg.env.num_envs = num_envs


class TraceRecorder:
    """The env's report.play_traces() of every step, for the plot."""

    def __init__(self, env) -> None:
        self.env = env
        self.traces: dict[str, dict[str, list]] = {}

    def __call__(self) -> None:
        for panel, lines in self.env.report.play_traces().items():
            for label, value in lines.items():
                self.traces.setdefault(panel, {}).setdefault(label, []).append(value.detach().clone())

    def plot(self, path, title: str):
        series = {p: {k: torch.stack(v).float().cpu().numpy() for k, v in lines.items()}
                  for p, lines in self.traces.items()}
        return plot_traces(series, self.env.dt, path, title=title)


def video_stride(env, device: str) -> int:
    """Control steps per video frame: every step on a GPU, at most CPU_VIDEO_FPS frames a second on the CPU."""
    return 1 if device != "cpu" else max(1, round(1.0 / (env.dt * CPU_VIDEO_FPS)))


def record_headless(env, policy, steps: int, record_video: bool, traces: TraceRecorder, stride: int = 1):
    """Run ``steps`` control steps, recording a video frame after every ``stride``-th; returns the
    VideoRecorder (None without a video)."""
    recorder = None
    if record_video:
        try:
            from legged_lab.utils.render import VideoRecorder

            v = env.cfg.viewer
            recorder = VideoRecorder(env.sim, v.width, v.height)
        except ConfigError:
            raise
        except Exception as exc:  # no OpenGL context on this machine: play the policy without a video
            print(f"note: no video ({type(exc).__name__}: {exc}); set MUJOCO_GL=egl or osmesa")
    obs = env.get_observations()
    shown = Progress(steps, f"playing {env.num_envs} worlds" + (" and recording" if recorder is not None else ""))
    with torch.inference_mode():
        for step in range(steps):
            obs, _, _, _ = env.step(policy(obs))
            traces()
            if recorder is not None and step % stride == stride - 1:
                recorder.capture()
            shown.advance()
    return recorder


def play(args) -> None:
    if not args.headless:
        require_display(VIEWER_FIX)  # before anything is built
    trained = load_trained(args.task, TaskOptions.from_args(args),
                           prepare_env_cfg=lambda cfg: prepare_play_cfg(cfg, args.num_envs, overridden_keys(args.set)))
    env, runner, policy = trained.env, trained.runner, trained.policy
    it = checkpoint_iteration(trained.checkpoint)
    out = trained.run_dir
    runner.export_policy_to_jit(str(out / "exported"), "policy.pt")
    export_bundle(env, policy, out / "exported", task_registry.resolve_name(args.task), trained.checkpoint)
    print(f"exported the policy bundle to {out / 'exported'} (policy.onnx, policy.json, robot.xml; policy.pt)")

    traces = TraceRecorder(env)
    title = f"{args.task}, checkpoint {it}"
    if not args.headless:
        steps = play_interactive(env, policy, args.steps, on_step=traces)
        print(f"viewer closed after {steps} steps")
        if steps:
            print(f"plot: {traces.plot(out / 'plots' / f'play_{it}.png', title)}")
        return
    on_cpu = env.device.type == "cpu"  # software rendering: a shorter replay and fewer frames by default
    steps = args.steps or (min(CPU_STEPS, env.max_episode_length) if on_cpu else env.max_episode_length)
    stride = video_stride(env, env.device.type)
    recorder = record_headless(env, policy, steps, not args.no_video, traces, stride)
    print(f"plot: {traces.plot(out / 'plots' / f'play_{it}.png', title)}")
    if recorder is None:
        return
    if recorder.frames:
        video = recorder.save(out / "videos" / f"play_{it}.mp4", fps=1.0 / (env.dt * stride))
        frame = recorder.save_frame(out / "videos" / f"play_{it}.png", index=len(recorder.frames) // 2)
        sheet = recorder.save_contact_sheet(out / "videos" / f"play_{it}_sheet.png", env.dt * stride, title=title)
        print(f"video: {video}  frame: {frame}  contact sheet: {sheet}")
    else:
        print(f"note: no video: {steps} step(s) are fewer than the {stride} of one video frame")
    recorder.close()


def main(argv=None) -> None:
    parser = build_parser("Replay a trained policy.", without=TRAINING_FLAGS)
    parser.add_argument("--steps", type=positive_int,
                        help=f"control steps to replay (default with --headless: one episode on a GPU, {CPU_STEPS} "
                             f"on the CPU, where the video keeps at most {CPU_VIDEO_FPS} frames a second; in the "
                             "viewer: until it closes)")
    parser.add_argument("--no_video", action="store_true", help="--headless: skip the video")
    args = parse_args(parser, argv)
    run_or_exit(lambda: play(args))


if __name__ == "__main__":
    main()
