"""Write docs/configuration.md: every config field, its default and meaning, and each task's overrides.

    python scripts/config_docs.py           # (re)write the page
    python scripts/config_docs.py --check   # exit 1 if the committed page is not what the configs say

The page is built from the config classes and their source comments (legged_lab/utils/config_docs.py).
"""

from __future__ import annotations

import argparse
import sys

from legged_lab.utils.config_docs import DOC_PATH, check, generate


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if the page differs from the generated text")
    args = p.parse_args(argv)
    if not DOC_PATH.parent.is_dir():
        sys.exit(f"error: {DOC_PATH.parent} not found: config_docs writes the docs of a source checkout")
    if args.check:
        if not check(DOC_PATH):
            print(f"{DOC_PATH.relative_to(DOC_PATH.parents[1])} is out of date: run python scripts/config_docs.py",
                  file=sys.stderr)
            sys.exit(1)
        return
    DOC_PATH.write_text(generate())
    print(f"wrote {DOC_PATH}")


if __name__ == "__main__":
    main()
