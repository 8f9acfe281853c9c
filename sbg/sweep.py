"""``sbg sweep`` and ``sbg trace``: sweeps with continuation and time histories continued from them.

``add_parser(subparsers)`` registers the two; each parser sets
``func=run_<name>``. Progress bars are tqdm (plain lines when stderr is not a terminal,
:func:`harness.parallel.progress_bar`); results go to files.
"""
from __future__ import annotations

import argparse
import functools
import os
import sys
import time
from pathlib import Path

FMU_ENV = "SBG_FMU"
"""Environment variable naming the FMU when ``--fmu`` is not given."""


def _add_model_options(p, torque_default=None):
    p.add_argument("--torque", type=float, default=torque_default, required=torque_default is None,
                   metavar="N·m", help="pinion torque T_m [N m] (average MS is evaluated at it)")
    p.add_argument("--stiffness", choices=("average", "adaptive"), default="adaptive",
                   help="mesh stiffness model: adaptive (Eq. 18) or average (Eq. 17)")
    p.add_argument("--half-backlash", type=float, default=None, metavar="M",
                   help="half backlash b [m] (default: the data set's)")
    p.add_argument("--damping-ratio", type=float, default=None, metavar="XI",
                   help="damping ratio xi [-] (default: the data set's)")
    p.add_argument("--data-set", default="paper_tables_gte", metavar="NAME",
                   help="gear-pair data set: a name under data/ (paper_tables_gte, paper_study_gte, kahraman_singh) or a folder")
    _add_omega_n_option(p)
    _add_backend_options(p)


def _add_omega_n_option(p):
    p.add_argument("--omega-n", type=float, default=None, metavar="RAD/S",
                   help="normalising frequency of the omega_m/omega_n axis [rad/s] (default: the paper's"
                        " omega_n(T_m) of Eq. 15, 19714 at 179.04 N m, 17987 at 89.5 N m; the model's damping"
                        " C = 2 xi m_eq omega_n(T_m) does not change with it)")


def _add_backend_options(p):
    p.add_argument("--backend", choices=("fmu", "direct"), default="fmu",
                   help="fmu: SBGMesh.fmu through fmpy (reference); direct: sbg_fmu.Model in-process")
    p.add_argument("--fmu", type=Path, default=None,
                   help=f"path of SBGMesh.fmu (default: ${FMU_ENV}, else the user cache's FMU of these"
                        " sources, built on first use: fmu_build.cache)")


def _add_parallel_options(p):
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask distributed scheduler address (tcp://host:8786); default: local processes")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes for independent sweeps (default: one per core; a single"
                        " sweep is sequential by nature - continuation - and uses one)")
    p.add_argument("--resume", action="store_true",
                   help="continue from the checkpoints in --out (default: start afresh)")


def add_parser(subparsers) -> None:
    """Register ``sweep`` and ``trace`` on an argparse subparsers object."""
    fmt = argparse.ArgumentDefaultsHelpFormatter
    p = subparsers.add_parser(
        "sweep", formatter_class=fmt, help="speed sweep with continuation; HDF5 + summary.csv",
        description="Sweep omega_m/omega_n forward or backward with continuation (the state carries over"
                    " from point to point); per point: transient, then recorded mesh periods with Poincaré"
                    " samples, RMS/min/max of lambda/b, contact fractions and the period classification."
                    " Writes OUT/sweep.h5 and OUT/summary.csv, checkpointing every point in OUT/checkpoint.")
    _add_model_options(p)
    p.add_argument("--direction", choices=("forward", "backward"), default="backward",
                   help="forward: increasing speed; backward: decreasing")
    p.add_argument("--omega-min", type=float, default=0.1, metavar="X", help="lowest omega_m/omega_n")
    p.add_argument("--omega-max", type=float, default=3.5, metavar="Y", help="highest omega_m/omega_n")
    p.add_argument("--step", type=float, default=0.005, metavar="S", help="grid step of omega_m/omega_n")
    p.add_argument("--transient", type=int, default=1000, metavar="N", help="transient mesh periods per point")
    p.add_argument("--record", type=int, default=200, metavar="M", help="recorded mesh periods per point")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    _add_parallel_options(p)
    p.set_defaults(func=run_sweep)

    p = subparsers.add_parser(
        "trace", formatter_class=fmt, help="time history continued from a sweep's saved state",
        description="Continue a sweep (same branch) at a chosen speed from the state saved after its nearest"
                    " point, and record N samples per mesh period: HDF5 with dte_bar, dte_bar_rate, dmt,"
                    " contact, mesh_phase, t and attributes dt [s], samples_per_mesh_period (the analysis"
                    " package's input format).")
    p.add_argument("--sweep", type=Path, required=True, metavar="DIR", help="folder of a finished sweep")
    p.add_argument("--omega", type=float, required=True, metavar="R", help="omega_m/omega_n of the trace")
    p.add_argument("--periods", type=int, default=1000, help="recorded mesh periods")
    p.add_argument("--samples", type=int, default=32, help="samples per mesh period")
    p.add_argument("--transient", type=int, default=1000,
                   help="mesh periods run first when --omega is not a sweep point")
    p.add_argument("--fmu", type=Path, default=None, help="FMU path, if it moved since the sweep")
    p.add_argument("--omega-n", type=float, default=None, metavar="RAD/S",
                   help="normalising frequency of --omega [rad/s] (default: the sweep's)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="output HDF5 file")
    p.set_defaults(func=run_trace)



def resolve_fmu(path: Path | None) -> Path:
    """The FMU to use: ``path``, ``$SBG_FMU``, or the user cache's FMU of these sources
    (:func:`fmu_build.cache.cached_fmu`, built once per source version)."""
    if path is None and os.environ.get(FMU_ENV):
        path = Path(os.environ[FMU_ENV])
    if path is not None:
        if not path.is_file():
            raise ValueError(f"--fmu {path} does not exist")
        return path
    from fmu_build.cache import cached_fmu
    return cached_fmu()


def _fmu_refusals_as_one_line(run):
    """``sbg`` exit 2 with the FMU's own refusal on one line instead of a traceback."""
    @functools.wraps(run)
    def wrapped(args) -> int:
        from sbg_fmi.errors import FmuError
        try:
            return run(args)
        except FmuError as exc:
            print(f"sbg {args.command}: error: {exc}", file=sys.stderr)
            return 2
    return wrapped


def _model(args):
    from harness.spec import ModelSpec
    fmu = str(resolve_fmu(args.fmu).resolve()) if args.backend == "fmu" else None
    return ModelSpec(torque=args.torque, stiffness=args.stiffness, damping_ratio=args.damping_ratio,
                     half_backlash=args.half_backlash, data_set=args.data_set, backend=args.backend, fmu_path=fmu,
                     omega_n=args.omega_n)


@_fmu_refusals_as_one_line
def run_sweep(args) -> int:
    """``sbg sweep``: one sweep with a point progress bar."""
    from harness.checkpoint import Checkpoint
    from harness.parallel import progress_bar, run_sweeps
    from harness.store import write_sweep
    from harness.sweep import SweepSpec, run_sweep as sweep

    spec = SweepSpec(_model(args), args.direction, args.omega_min, args.omega_max, args.step,
                     args.transient, args.record)
    t0 = time.perf_counter()
    if args.scheduler:
        (result,) = run_sweeps([(spec, args.out)], scheduler=args.scheduler, resume=args.resume)
    else:
        ckpt = Checkpoint(args.out / "checkpoint")
        if not args.resume and ckpt.folder.exists():
            for f in ckpt.folder.iterdir():
                f.unlink()
        n = len(spec.ratios())
        with progress_bar(total=n, desc=f"{args.direction} sweep", unit="pt") as bar:
            bar.update(len(ckpt.load(spec)))
            result = sweep(spec, checkpoint=ckpt, progress=lambda done, total, p: (
                bar.update(1), bar.set_postfix(ratio=f"{p.omega_ratio:.4f}", period=p.period)))
        write_sweep(result, args.out)
    print(f"{len(result.points)} points in {time.perf_counter() - t0:.1f} s -> {args.out}/sweep.h5,"
          f" {args.out}/summary.csv (omega_n = {result.omega_n:.1f} rad/s, {args.out}/axis.json)")
    return 0


@_fmu_refusals_as_one_line
def run_trace(args) -> int:
    """``sbg trace``: a time history continued from a sweep."""
    from harness.parallel import progress_bar
    from harness.trace import TraceSpec, trace_from_sweep
    spec = TraceSpec(args.omega, args.periods, args.samples, args.transient)
    with progress_bar(total=args.periods, desc="trace", unit="period") as bar:
        tr = trace_from_sweep(args.sweep, spec, args.out, fmu_path=args.fmu, omega_n=args.omega_n,
                              progress=lambda done, total: bar.update(done - bar.n))
    a = tr["attrs"]
    print(f"{tr['dte_bar'].size} samples (dt = {a['dt']:.4g} s, {a['samples_per_mesh_period']} per mesh period),"
          f" continued from the {a['direction']} sweep point {a['continued_from_omega_ratio']:.4f}"
          f" (omega_n = {a['omega_n']:.1f} rad/s) -> {args.out}")
    return 0
