"""``sbg atlas``: the regime atlas over speed x torque (or half backlash, or damping ratio).

Writes ``OUT/atlas.nc`` (NetCDF, xarray) and one file per finished row in
``OUT/rows`` (the checkpoint that ``--resume`` continues from); ``--figures``
adds the regime, LLE and coexistence maps (``OUT/atlas_*.png``).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from harness.atlas.grid import X_KINDS, Y_KINDS, AtlasGrid, AtlasOptions, Axis


def _pair(text: str) -> tuple[float, float, int]:
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected START:STOP:COUNT, got {text!r}")
    return float(parts[0]), float(parts[1]), int(parts[2])


def _existing(path: Path) -> Path:
    if not path.is_file():
        raise ValueError(f"--fmu {path} does not exist")
    return path.resolve()


def add_parser(subparsers) -> None:
    """Register ``atlas`` on an argparse subparsers object."""
    p = subparsers.add_parser(
        "atlas", formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="regime atlas over speed x torque (or backlash, damping): NetCDF + maps",
        description="Per grid point: regime (nT up to 64, quasi-periodic, chaotic, unbounded), std and"
                    " peak-to-peak of lambda/b, contact fractions, optionally the largest Lyapunov exponent;"
                    " rows swept by continuation in both directions plus K seeded initial conditions per"
                    " point (coexisting attractors). Writes OUT/atlas.nc; rows are checkpointed in OUT/rows.")
    p.add_argument("--x", choices=X_KINDS, default="omega_ratio", help="speed axis")
    p.add_argument("--x-range", type=_pair, default=(1.5, 3.0, 31), metavar="START:STOP:COUNT",
                   help="speed axis values (omega_m/omega_n on the row's omega_n, or rpm)")
    p.add_argument("--y", choices=Y_KINDS, default="torque", help="second axis")
    p.add_argument("--y-range", type=_pair, default=(89.5, 179.04, 5), metavar="START:STOP:COUNT",
                   help="second-axis values [N m, m or -]")
    p.add_argument("--torque", type=float, default=179.04, help="pinion torque when --y is not torque [N m]")
    p.add_argument("--stiffness", choices=("average", "adaptive"), default="adaptive")
    p.add_argument("--data-set", default="paper_tables_gte", help="paper_tables_gte, paper_study_gte, kahraman_singh or a folder")
    p.add_argument("--damping-ratio", type=float, default=None, help="xi [-] (default: the data set's)")
    p.add_argument("--half-backlash", type=float, default=None, help="b [m] (default: the data set's)")
    p.add_argument("--transient", type=int, default=1000, help="mesh periods before recording")
    p.add_argument("--record", type=int, default=200, help="recorded mesh periods per point")
    p.add_argument("--initial-conditions", type=int, default=0, metavar="K",
                   help="extra seeded initial conditions per point (coexisting attractors)")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial conditions")
    p.add_argument("--lle", action="store_true", help="largest Lyapunov exponent per continuation point")
    p.add_argument("--lle-periods", type=int, default=200, help="mesh periods averaged for the LLE")
    p.add_argument("--keep-poincare", type=int, default=32, help="Poincaré samples stored per point")
    p.add_argument("--rows-per-chunk", type=int, default=16, help="rows per batch (one task)")
    p.add_argument("--settle-tol", type=float, default=0.0, metavar="TOL",
                   help="end a point's transient once its motion has settled on a periodic orbit (period <= 64)"
                        " to within this error bound [units of b], e.g. 1e-10 (with the default jumps 99.4 %% of the"
                        " 200 x 500 benchmark grid settles, in about a tenth of the CPU time; docs/atlas.md); 0: always"
                        " the whole transient, bit for bit as sbg sweep")
    p.add_argument("--settle-jumps", type=int, default=4, metavar="N",
                   help="with --settle-tol: extrapolation jumps to the fixed point of the periodic orbit being"
                        " approached, at most N per point (0: none)")
    p.add_argument("--workers", type=int, default=1, help="local worker processes (without --scheduler)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask distributed scheduler (tcp://host:8786): chunks of rows run on its workers")
    p.add_argument("--resume", action="store_true", help="continue from the row files in --out")
    p.add_argument("--figures", action="store_true", help="write the regime, LLE and coexistence maps")
    p.add_argument("--strip", type=float, action="append", default=[], metavar="VALUE",
                   help="also draw the bifurcation strip of the row nearest VALUE (repeatable)")
    p.add_argument("--fmu", type=Path, default=None, metavar="PATH",
                   help="run the continuation sweeps through this FMU (SBGMeshNative.fmu or SBGMesh.fmu, fmpy)"
                        " instead of the batch kernel; needs --initial-conditions 0, no --lle, --settle-tol 0")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    grid = AtlasGrid(Axis(args.x, *args.x_range), Axis(args.y, *args.y_range), data_set=args.data_set,
                     stiffness=args.stiffness, torque=args.torque, damping_ratio=args.damping_ratio,
                     half_backlash=args.half_backlash)
    options = AtlasOptions(transient=args.transient, record=args.record,
                           initial_conditions=args.initial_conditions, seed=args.seed, lle=args.lle,
                           lle_periods=args.lle_periods, keep_poincare=args.keep_poincare,
                           rows_per_chunk=args.rows_per_chunk, settle_tol=args.settle_tol,
                           settle_jumps=args.settle_jumps,
                           fmu=None if args.fmu is None else str(_existing(args.fmu)))
    from harness.atlas.run import run_atlas
    ds = run_atlas(grid, options, out=args.out, resume=args.resume, scheduler=args.scheduler,
                   workers=args.workers, progress=True)
    print(f"atlas: {args.out / 'atlas.nc'} ({grid.y.count} x {grid.x.count} points)")
    if args.figures or args.strip:
        from harness.atlas import plots
        written = plots.write_figures(ds, args.out, strips=args.strip, maps=args.figures)
        for path in written:
            print(f"figure: {path}")
    return 0
