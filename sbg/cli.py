"""The ``sbg`` command: one entry point, a subcommand per capability.

Each subcommand module provides ``add_parser(subparsers)`` and ``run(args) -> int``;
``add_parser`` sets ``func=run`` on the parsers it adds. The modules are imported
explicitly below, so the dependency of this top layer on the packages under it
is visible to any import scan (the packages themselves never import ``sbg``).

Every subcommand lives in a module of this package (``sbg.atlas`` for ``sbg atlas``,
say); adding one is its module, its name in the import line above ``SUBCOMMANDS`` and its
entry there, which also fixes its place in ``sbg --help``; nothing else changes.

Subcommand modules import their heavy dependencies (fmpy, h5py, dask,
matplotlib) inside ``run``, so ``sbg --help`` works with the core install; a
subcommand whose optional dependency is missing says which package to install.
"""
from __future__ import annotations

import argparse
import sys

from . import analyze, atlas, build, continuation, cosim, host_env, paper, run, sweep

SUBCOMMANDS = (run, build, host_env, continuation, cosim, sweep, paper, analyze, atlas)


def build_parser() -> argparse.ArgumentParser:
    """The ``sbg`` parser with every module of ``SUBCOMMANDS`` registered."""
    parser = argparse.ArgumentParser(
        prog="sbg", description="Spiral-bevel-gear mesh dynamics: model, FMU, sweeps, analysis.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``sbg``; bad input and a missing optional dependency give a message and status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ModuleNotFoundError as exc:
        print(f"sbg {args.command}: error: needs the optional package '{exc.name}', which is "
              "not installed (pip install 'sbg-fmu[all]' installs every extra).", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"sbg {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
