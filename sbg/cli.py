"""The ``sbg`` command: one entry point, a subcommand per capability.

Each subcommand module provides ``add_parser(subparsers)`` and ``run(args) -> int``;
``add_parser`` sets ``func=run`` on the parsers it adds. ``COMMANDS`` maps every
subcommand name to its module, in the order of ``sbg --help``.

``sbg NAME ...`` imports the module of NAME alone (:func:`subcommand_module`):
``sbg analyze`` never loads the model, FMI or atlas stacks, which would add
about 65 MB to its peak memory. Help, or a name that is not a subcommand,
registers every module. The imports are written out in
:func:`subcommand_module`, so an import scan sees this top layer's dependencies
on the packages under it (the packages themselves never import ``sbg``).

Adding a subcommand is its module, a ``case`` in :func:`subcommand_module` and
its names in ``COMMANDS``; nothing else changes.

Subcommand modules import their heavy dependencies (fmpy, h5py, dask,
matplotlib) inside ``run``, so ``sbg --help`` works with the core install; a
subcommand whose optional dependency is missing says which package to install.
"""
from __future__ import annotations

import argparse
import sys

COMMANDS = {"run": "run", "build": "build", "host-env": "host_env", "continue": "continuation",
            "cosim": "cosim", "sweep": "sweep", "trace": "sweep", "paper": "paper",
            "calibrate": "paper", "analyze": "analyze", "atlas": "atlas"}
"""Subcommand name -> module of this package that registers it, in help order."""


def subcommand_module(name: str):
    """Import and return the module called ``name`` (a value of ``COMMANDS``)."""
    match name:
        case "run":
            from . import run as module
        case "build":
            from . import build as module
        case "host_env":
            from . import host_env as module
        case "continuation":
            from . import continuation as module
        case "cosim":
            from . import cosim as module
        case "sweep":
            from . import sweep as module
        case "paper":
            from . import paper as module
        case "analyze":
            from . import analyze as module
        case "atlas":
            from . import atlas as module
        case _:
            raise KeyError(f"no subcommand module {name!r}")
    return module


def chosen_command(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (its first word, the only positional of ``sbg``
    itself), or None for help, no word or an unknown one."""
    first = next((word for word in argv if not word.startswith("-")), None)
    if first not in COMMANDS or {"-h", "--help"} & set(argv[:argv.index(first)]):
        return None
    return first


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``sbg`` parser with the module of ``command`` registered, or every module
    of ``COMMANDS`` when ``command`` is None."""
    parser = argparse.ArgumentParser(
        prog="sbg", description="Spiral-bevel-gear mesh dynamics: model, FMU, sweeps, analysis.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = [COMMANDS[command]] if command else list(dict.fromkeys(COMMANDS.values()))
    for name in names:
        subcommand_module(name).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``sbg``; bad input and a missing optional dependency give a message and status 2."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(chosen_command(argv))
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
