"""``sbg host-env FMU``: print the environment a non-Python FMI host needs to run SBGMesh.fmu
(:func:`harness.interop.host_env.host_environment`)."""
from __future__ import annotations

import argparse
import shlex
import sys

from harness.interop.host_env import HostEnvError, host_environment


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``host-env FMU [--python PY]`` on an ``sbg`` subparsers object (sets ``func=run``)."""
    parser = subparsers.add_parser(
        "host-env", help="print the environment a non-Python FMI host needs to run the FMU",
        description="Print NAME=value lines (shell-quoted) that a non-Python FMI host (OMSimulator, Dymola, a C"
                    " program) needs to run FMU: the shared libpython to preload and where the embedded"
                    " interpreter finds its standard library and the FMU's requirements. Export them before"
                    " starting the host: set -a; eval \"$(sbg host-env SBGMesh.fmu)\"; set +a")
    parser.add_argument("fmu", metavar="FMU", help="the FMU (.fmu file or extracted folder)")
    parser.add_argument("--python", default=sys.executable, metavar="PY",
                        help="Python interpreter whose libpython and packages the host uses (default: this one)")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Print the environment lines; 2 with the reason when it cannot be given."""
    try:
        env, warnings = host_environment(args.fmu, args.python)
    except HostEnvError as exc:
        print(f"sbg host-env: {exc}", file=sys.stderr)
        return 2
    for warning in warnings:
        print(f"sbg host-env: warning: {warning}", file=sys.stderr)
    for name, value in env.items():
        print(f"{name}={shlex.quote(value)}")
    return 0
