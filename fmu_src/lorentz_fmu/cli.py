"""The `lorentz-fmu` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _cmd_build(args: argparse.Namespace) -> int:
    from .build import build_all

    for path in build_all(args.out):
        print(path)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `lorentz-fmu` console script; returns the exit code."""
    parser = argparse.ArgumentParser(prog="lorentz-fmu", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p_build = sub.add_parser("build", help="build every FMU (default into ./build)")
    p_build.add_argument("--out", default="build", help="output folder (default: build)")
    p_build.set_defaults(func=_cmd_build)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:
        print(f"lorentz-fmu {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
