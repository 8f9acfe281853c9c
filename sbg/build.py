"""``sbg build --out DIR``: build SBGMesh.fmu (:mod:`fmu_build.build`) and validate it."""
from __future__ import annotations

import argparse


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="folder to write SBGMesh.fmu into")
    parser.add_argument("--no-validate", action="store_true",
                        help="skip fmpy.validate_fmu and fmutool -check (not recommended)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``build --out DIR`` on an ``sbg`` subparsers object (sets ``func=run``)."""
    parser = subparsers.add_parser("build", help="build and validate the SBGMesh.fmu co-simulation FMU",
                                   description="Build DIR/SBGMesh.fmu (FMI 2.0 co-simulation) and validate it.")
    _add_arguments(parser)
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Build (and validate) the FMU; print its path and the validation report; 0 on success."""
    from fmu_build.build import build
    from fmu_build.validate import validate

    fmu = build(args.out)
    print(f"wrote {fmu}")
    if args.no_validate:
        return 0
    report = validate(fmu)
    print(report.summary())
    return 0 if report.ok else 1

