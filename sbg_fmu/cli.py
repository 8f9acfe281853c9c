"""The ``sbg`` command: one entry point, a subcommand per capability.

Each subcommand module provides ``add_parser(subparsers)`` and ``run(args) -> int``;
``add_parser`` sets ``func=run`` on the parsers it adds.
"""
from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMAND_MODULES = (
    "sbg_fmu.demo",
    "fmu_build.cli",
    "harness.continuation.cli",
    "harness.cosim.cli",
    "harness.cli",
    "harness.analysis.cli",
    "harness.atlas.cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sbg", description="Spiral-bevel-gear mesh dynamics: model, FMU, sweeps, analysis.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError) as exc:
        print(f"sbg {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
