"""Benchmark: the native FMU against SBGMesh.fmu and the direct backend, in one run.

Workloads:

- *paper set* (:data:`PAPER_SET`): the four sweeps of the paper's nominal-torque study
  (average/adaptive MS x forward/backward, T_m = 179.04 N m) on :data:`POINTS` speeds each over
  omega_m/omega_n 0.1-3.5, 1000 transient + 200 recorded mesh periods per point, serial in this
  process through :func:`harness.sweep.run_sweep` with each backend: the direct backend
  (:class:`sbg_fmu.Model`, the baseline), the FMU backend on ``SBGMeshNative.fmu`` and on
  ``SBGMesh.fmu`` (fmpy, one ``fmi2DoStep`` per mesh period). Printed: the wall time of each, the
  ratio to the direct backend, and the largest difference of the points' RMS of DTE_bar from the
  direct backend's.
- *cold start*: a new Python process running ``fmpy.simulate_fmu(FMU)`` (its default experiment;
  fmpy extracts to a new folder each time) for ``SBGMeshNative.fmu``, ``SBGMeshNative3.fmu`` and
  ``SBGMesh.fmu``: CPU and wall time of the child (:func:`bench_fmu_start.start`), and its peak
  resident set.

Run: ``python benchmarks/bench_native.py [--native DIR] [--fmu SBGMesh.fmu] [--repeat N]``
(default: build both kinds into a temporary folder first).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_fmu_start import start  # noqa: E402 - the cold-start measurement of the pythonfmu benchmark

POINTS = 12
"""Speeds per sweep of the paper set, spread evenly over 0.1-3.5."""
PAPER_SET = tuple((stiffness, direction) for stiffness in ("average", "adaptive")
                  for direction in ("forward", "backward"))
"""The paper set: the four nominal-torque sweeps of the study (docs/paper_study.md)."""
TORQUE, TRANSIENT, RECORD = 179.04, 1000, 200


def paper_set(backend: str, fmu: Path | None):
    from harness.spec import ModelSpec
    from harness.sweep import SweepSpec
    step = round(3.4 / (POINTS - 1), 12)
    return [SweepSpec(ModelSpec(torque=TORQUE, stiffness=stiffness, backend=backend,
                                fmu_path=None if fmu is None else str(fmu)), direction, 0.1, 3.5, step,
                      TRANSIENT, RECORD) for stiffness, direction in PAPER_SET]


def time_paper_set(backend: str, fmu: Path | None) -> tuple[float, np.ndarray]:
    """(wall time [s], RMS of DTE_bar of every point) of the paper set through ``backend``."""
    from harness.sweep import run_sweep
    specs = paper_set(backend, fmu)
    for spec in specs:  # compile / load every kernel and the library the timed sweeps use
        run_sweep(replace(spec, omega_min=1.0, omega_max=1.0, transient=1, record=3))
    t0 = time.perf_counter()
    results = [run_sweep(spec) for spec in specs]
    wall = time.perf_counter() - t0
    return wall, np.array([p.rms_dte_bar for r in results for p in r.points])


def peak_rss_mib(fmu: Path) -> float:
    """Peak resident set [MiB] of a new process running ``simulate_fmu(fmu)``: its own ``VmHWM`` (the
    children's ``ru_maxrss`` would start from this process's size at the fork)."""
    child = ("import sys; from fmpy import simulate_fmu; simulate_fmu(sys.argv[1]);"
             " print([l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1])")
    out = subprocess.run([sys.executable, "-c", child, str(fmu)], check=True, capture_output=True, text=True,
                         cwd=tempfile.gettempdir())
    return int(out.stdout.split()[-1]) / 1024


def build(tmp: Path, native: Path | None, fmu: Path | None) -> dict:
    sbg = [sys.executable, "-m", "sbg"]
    if native is None:
        subprocess.run([*sbg, "build", "--native", "--out", str(tmp)], check=True, capture_output=True)
        native = tmp
    if fmu is None:
        subprocess.run([*sbg, "build", "--out", str(tmp)], check=True, capture_output=True)
        fmu = tmp / "SBGMesh.fmu"
    return {"SBGMeshNative.fmu": Path(native) / "SBGMeshNative.fmu",
            "SBGMeshNative3.fmu": Path(native) / "SBGMeshNative3.fmu", "SBGMesh.fmu": Path(fmu)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--native", type=Path, help="folder holding SBGMeshNative.fmu and SBGMeshNative3.fmu")
    parser.add_argument("--fmu", type=Path, help="SBGMesh.fmu")
    parser.add_argument("--repeat", type=int, default=2, help="cold starts per FMU (the fastest is reported)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_native_") as tmp:
        fmus = build(Path(tmp), args.native, args.fmu)
        print(f"paper set: {len(PAPER_SET)} sweeps (average/adaptive x forward/backward, T_m = {TORQUE} N m) x "
              f"{POINTS} points x {TRANSIENT + RECORD} mesh periods, serial, one process")
        t_direct, rms_direct = time_paper_set("direct", None)
        print(f"  direct backend (baseline): {t_direct:7.2f} s")
        for name in ("SBGMeshNative.fmu", "SBGMesh.fmu"):
            wall, rms = time_paper_set("fmu", fmus[name])
            print(f"  {name:18s} (fmpy):     {wall:7.2f} s  ratio to direct {wall / t_direct:5.2f}  "
                  f"max |RMS DTE_bar - direct| {np.max(np.abs(rms - rms_direct)):.1e}")
        print("cold start: a new process running fmpy.simulate_fmu(FMU) (default experiment, fresh extraction)")
        for name, fmu in fmus.items():
            runs = [start(str(fmu)) for _ in range(args.repeat)]
            cpu, wall = min(runs)
            print(f"  {name:18s}: CPU {cpu:5.2f} s, wall {wall:5.2f} s, peak RSS {peak_rss_mib(fmu):6.1f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
