"""Write the configuration reference: every config field, its default and meaning, and each task's overrides.

    python scripts/config_docs.py           # (re)write docs/configuration.md of this checkout
    python scripts/config_docs.py --check   # exit 1 if the committed page is not what the configs say
    python scripts/config_docs.py --config_file my_robot.py -o my_robot_configuration.md   # with your tasks

The page is built from the config classes and their source comments (legged_lab/utils/config_docs.py); a
config file of your own adds a section for each task it registers.
"""

from __future__ import annotations

import sys

from legged_lab import task_registry
from legged_lab.utils.cli import ArgumentParser, fail, output_file, run_or_exit
from legged_lab.utils.config_docs import DOC_PATH, check, generate


def main(argv=None) -> None:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if the page differs from the generated text")
    p.add_argument("-o", "--output", type=output_file(".md"),
                   help="the page to write or check (default: docs/configuration.md of this checkout)")
    p.add_argument("--config_file", action="append", default=[],
                   help="a Python file of your own that registers tasks (repeatable): each task gets a section")
    args = p.parse_args(argv)
    path = args.output or DOC_PATH
    if not path.parent.is_dir():
        fail(f"{path.parent} not found: pass -o/--output (an installed legged_lab has no docs/ folder)")
    run_or_exit(lambda: [task_registry.load_config_file(f) for f in args.config_file])
    if args.check:
        if not path.is_file():
            fail(f"{path} not found: write it first (without --check)")
        if not check(path):
            shown = path.relative_to(DOC_PATH.parents[1]) if path == DOC_PATH else path
            again = "python scripts/config_docs.py" + (f" -o {path}" if args.output else "")
            print(f"{shown} is out of date: run {again}", file=sys.stderr)
            sys.exit(1)
        return
    path.write_text(generate())
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
