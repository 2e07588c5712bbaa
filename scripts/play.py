"""Replay a trained policy: export it, record a video and plot its states.

    python scripts/play.py --task=anymal_flat                 # newest run, newest checkpoint
    python scripts/play.py --task=cubebot --load_run <run> --checkpoint 500
    python scripts/play.py --task=my_robot        # a task of your own file: the run recorded the file

"Newest" is by time: the run whose newest checkpoint was written last, and its highest iteration.

Writes into the run's folder: exported/policy.pt (TorchScript), exported/policy.onnx,
videos/play_<it>.mp4 (+ a PNG frame) and plots/play_<it>.png.
"""

from __future__ import annotations

from legged_lab.utils.render import select_gl_backend

select_gl_backend()  # before mujoco is imported

import torch  # noqa: E402

from legged_lab.tasks.inference import load_trained  # noqa: E402
from legged_lab.utils.cli import build_parser, parse_args, run_or_exit  # noqa: E402
from legged_lab.utils.config import ConfigError  # noqa: E402
from legged_lab.utils.plots import plot_traces  # noqa: E402
from legged_lab.utils.progress import Progress  # noqa: E402


def prepare_play_cfg(env_cfg, num_envs: int | None = None) -> None:
    """legged_gym's play settings: few envs (16 unless asked), no randomization (load_trained has already
    removed the training aids: noise, pushes)."""
    env_cfg.env.num_envs = num_envs or min(env_cfg.env.num_envs, 16)
    env_cfg.domain_rand.randomize_friction = False
    env_cfg.domain_rand.randomize_base_mass = False


def play(args) -> None:
    trained = load_trained(args, prepare_env_cfg=lambda cfg: prepare_play_cfg(cfg, args.num_envs))
    env, runner, policy = trained.env, trained.runner, trained.policy
    it = trained.checkpoint.stem.split("_")[1]
    out = trained.run_dir
    runner.export_policy_to_jit(str(out / "exported"), "policy.pt")
    onnx_note = ""
    try:
        runner.export_policy_to_onnx(str(out / "exported"), "policy.onnx")
    except Exception as exc:  # ONNX export depends on optional exporters; the TorchScript one is enough to deploy
        onnx_note = f" (ONNX export failed: {type(exc).__name__}: {exc})"
    print(f"exported policy to {out / 'exported'}{onnx_note}")

    recorder = None
    if not args.no_video:
        try:
            from legged_lab.utils.render import VideoRecorder

            v = env.cfg.viewer
            recorder = VideoRecorder(env.sim, v.width, v.height, v.camera)
        except ConfigError:
            raise
        except Exception as exc:  # no OpenGL context on this machine: play the policy without a video
            print(f"note: no video ({type(exc).__name__}: {exc}); set MUJOCO_GL=egl or osmesa")

    steps = args.steps or env.max_episode_length
    traces: dict[str, dict[str, list]] = {}
    obs = env.get_observations()
    shown = Progress(steps, f"playing {env.num_envs} worlds" + (" and recording" if recorder is not None else ""))
    with torch.inference_mode():
        for _ in range(steps):
            obs, _, _, _ = env.step(policy(obs))
            for panel, lines in env.play_traces().items():
                for label, value in lines.items():
                    traces.setdefault(panel, {}).setdefault(label, []).append(value.detach().clone())
            if recorder is not None:
                recorder.capture()
            shown.advance()
    series = {p: {k: torch.stack(v).float().cpu().numpy() for k, v in lines.items()} for p, lines in traces.items()}
    plot = plot_traces(series, env.dt, out / "plots" / f"play_{it}.png", title=f"{args.task}, checkpoint {it}")
    print(f"plot: {plot}")
    if recorder is not None:
        video = recorder.save(out / "videos" / f"play_{it}.mp4", fps=1.0 / env.dt)
        frame = recorder.save_frame(out / "videos" / f"play_{it}.png", index=len(recorder.frames) // 2)
        recorder.close()
        print(f"video: {video}  frame: {frame}")


def main(argv=None) -> None:
    parser = build_parser("Replay a trained policy.")
    parser.add_argument("--steps", type=int, help="control steps to replay (default: one episode)")
    parser.add_argument("--no_video", action="store_true", help="skip the video")
    args = parse_args(parser, argv)
    run_or_exit(lambda: play(args))


if __name__ == "__main__":
    main()
