"""``sbg build --out DIR``: build SBGMesh.fmu (:mod:`fmu_build.build`) and validate it; with ``--native``
SBGMeshNative.fmu and SBGMeshNative3.fmu (:mod:`fmu_build.native.build`)."""
from __future__ import annotations

import argparse


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="folder to write SBGMesh.fmu into")
    parser.add_argument("--no-validate", action="store_true",
                        help="skip fmpy.validate_fmu and fmutool -check (not recommended)")
    native = parser.add_argument_group("native FMUs", "SBGMeshNative.fmu (FMI 2.0) and SBGMeshNative3.fmu (FMI"
                                       " 3.0): no Python at run time; these parameters are constants of the build")
    native.add_argument("--native", action="store_true",
                        help="build DIR/SBGMeshNative.fmu and DIR/SBGMeshNative3.fmu instead of SBGMesh.fmu")
    native.add_argument("--data-set", default="paper_tables_gte", metavar="NAME",
                        help="data set the native FMUs are built for (default: %(default)s)")
    native.add_argument("--pressure-angle", type=float, default=None, metavar="DEG",
                        help="normal pressure angle [deg] (default: the data set's)")
    native.add_argument("--reference-torque", type=float, default=None, metavar="NM",
                        help="pinion torque [N m] of average MS and omega_n (default: the data set's nominal torque)")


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

    if getattr(args, "native", False):
        return _run_native(args)
    fmu = build(args.out)
    print(f"wrote {fmu}")
    if args.no_validate:
        return 0
    report = validate(fmu)
    print(report.summary())
    return 0 if report.ok else 1


def _run_native(args: argparse.Namespace) -> int:
    from fmu_build.native.build import NativeConfig, build_native
    from fmu_build.native.validate import validate_native

    written = build_native(args.out, NativeConfig(args.data_set, args.pressure_angle, args.reference_torque))
    ok = True
    for fmu in written.values():
        print(f"wrote {fmu}")
        if not args.no_validate:
            report = validate_native(fmu)
            print(report.summary())
            ok = ok and report.ok
    return 0 if ok else 1

