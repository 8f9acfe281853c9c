"""Benchmark: the paper's sweep set through SBGMesh.fmu (fmpy), 2 worker processes.

Full set: 4 sweeps (average/adaptive MS x forward/backward, T_m = 179.04 N m)
x 681 points (omega_m/omega_n 0.1-3.5, step 0.005) x 1200 mesh periods
(1000 transient + 200 recorded). ``--points N`` runs N points per sweep
spread evenly over the same range (the per-point cost depends on the speed,
so an even spread keeps the average representative) and extrapolates to 681,
labelled as such.

Prints: measured wall time with the workers, the serial figure (sum of each
sweep's own wall time, i.e. one core), the per-point cost, and the full-set
figures (measured or extrapolated). Usage::

    python benchmarks/bench_sweeps.py [--points 60] [--workers 2] [--fmu PATH] [--backend fmu|direct]
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

FULL_POINTS = 681
TARGET_WALL = 30.0
"""Target: the paper set <= 30 s on 2 workers."""


def timed_sweep(spec):
    from harness.sweep import run_sweep
    t0 = time.perf_counter()
    result = run_sweep(spec)
    return time.perf_counter() - t0, len(result.points)


def specs(points: int, backend: str, fmu: str | None, transient: int, record: int):
    from harness.spec import ModelSpec
    from harness.sweep import SweepSpec
    step = round(3.4 / (points - 1), 12)
    return [SweepSpec(ModelSpec(torque=179.04, stiffness=m, backend=backend, fmu_path=fmu), d, 0.1, 3.5, step,
                      transient, record)
            for m in ("average", "adaptive") for d in ("forward", "backward")]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--points", type=int, default=FULL_POINTS, help="points per sweep (681 = the full set)")
    p.add_argument("--workers", type=int, default=2, help="worker processes")
    p.add_argument("--backend", choices=("fmu", "direct"), default="fmu")
    p.add_argument("--fmu", type=Path, default=None, help="SBGMesh.fmu (default: build into a temp folder)")
    p.add_argument("--transient", type=int, default=1000)
    p.add_argument("--record", type=int, default=200)
    args = p.parse_args(argv)
    if args.points < 2:
        p.error("--points must be >= 2")
    with tempfile.TemporaryDirectory() as tmp:
        fmu = None
        if args.backend == "fmu":
            fmu = args.fmu
            if fmu is None:
                subprocess.run([sys.executable, "-m", "sbg", "build", "--out", tmp], check=True, capture_output=True)
                fmu = Path(tmp) / "SBGMesh.fmu"
            fmu = str(Path(fmu).resolve())
        jobs = specs(args.points, args.backend, fmu, args.transient, args.record)
        timed_sweep(specs(2, args.backend, fmu, 1, 3)[0])  # load the compiled kernels once (numba cache)
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            out = list(pool.map(timed_sweep, jobs))
        wall = time.perf_counter() - t0
    serial = sum(t for t, _ in out)
    n_points = sum(n for _, n in out)
    per_point = serial / n_points
    scale = FULL_POINTS / args.points
    label = "measured" if args.points == FULL_POINTS else f"EXTRAPOLATED x{scale:.2f} from {args.points} points/sweep"
    print(f"backend {args.backend}, {len(jobs)} sweeps x {args.points} points x "
          f"{args.transient + args.record} mesh periods, {args.workers} workers")
    print(f"  measured wall ({args.workers} workers): {wall:8.1f} s")
    print(f"  serial (sum of sweep walls, 1 core):  {serial:8.1f} s")
    print(f"  per point: {1e3 * per_point:.1f} ms  ({1e6 * per_point / (args.transient + args.record):.1f} us"
          " per mesh period)")
    print(f"  full set (4 x {FULL_POINTS} points), {label}: wall {wall * scale:.0f} s with {args.workers} workers,"
          f" serial {serial * scale:.0f} s; target <= {TARGET_WALL:.0f} s wall: "
          f"{'met' if wall * scale <= TARGET_WALL else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
