"""Write a top view of a task's curriculum terrain as a PNG: heights in colour, each tile labelled by its
type and difficulty level.

    python scripts/terrain_image.py --task=anymal_rough
    python scripts/terrain_image.py --task=anymal_rough --set terrain.terrain_proportions='{"gaps": 1, "pits": 1}'
"""

from __future__ import annotations

from legged_lab import task_registry
from legged_lab.task_registry import TaskOptions
from legged_lab.terrains import generate_terrain
from legged_lab.utils.cli import (
    FIGURE_SUFFIXES,
    LOADING_FLAGS,
    TRAINING_FLAGS,
    build_parser,
    output_file,
    parse_args,
    run_or_exit,
)
from legged_lab.utils.config import ConfigError
from legged_lab.utils.plots import plot_terrain


def write_image(args) -> None:
    env_cfg, _ = task_registry.get_cfgs(args.task, TaskOptions.from_args(args))
    t = env_cfg.terrain
    if t.mesh_type != "heightfield":
        raise ConfigError(f"task {args.task} has terrain.mesh_type={t.mesh_type!r}, no terrain to draw: pick a task "
                          "with a heightfield (anymal_rough), or add --set terrain.mesh_type=heightfield")
    terrain = generate_terrain(t)
    title = (f"{task_registry.resolve_name(args.task)}: {t.num_rows} levels x {t.num_cols} columns of "
             f"{t.terrain_length:g} x {t.terrain_width:g} m tiles")
    path = plot_terrain(terrain, args.output or f"terrain_{task_registry.resolve_name(args.task)}.png", title)
    print(f"wrote {path}")


def main(argv=None) -> None:
    parser = build_parser("Draw a task's curriculum terrain (top view, coloured by height).", "anymal_rough",
                          without=(*TRAINING_FLAGS, *LOADING_FLAGS, "--num_envs", "--headless"))
    parser.add_argument("-o", "--output", type=output_file(*FIGURE_SUFFIXES),
                        help="PNG (or PDF, SVG) file to write (default: terrain_<task>.png)")
    args = parse_args(parser, argv)
    run_or_exit(lambda: write_image(args))


if __name__ == "__main__":
    main()
