"""Wall time of the drivetrain co-simulation per engine (0.02 s simulated, H = 2e-5 s: 1000 steps, 5 FMUs).

Run: python benchmarks/bench_cosim.py [OUT_DIR]. Prints seconds per engine and per communication step.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import sbg_fmu  # noqa: F401 - imported first: the FMUs reuse this process's compiled kernels
from fmu_build.build import build as build_gear
from fmu_build.companions import build_all
from harness.cosim import engines, master, ssp, system

STOP = 0.02


def main(out: Path) -> None:
    fmus = {**build_all(out), system.GEAR_FMU: build_gear(out)}
    sysd = system.build(system.DrivetrainParameters(stop_time=STOP))
    package = ssp.write(sysd, fmus, out / "drivetrain.ssp")
    dirs = master.extract_all(fmus, out / "x")
    record = master.default_record(sysd)
    runs = {"fmpy-jacobi": lambda: master.run(sysd, dirs, "jacobi", record=record),
            "fmpy-gauss-seidel": lambda: master.run(sysd, dirs, "gauss-seidel", record=record),
            "ecospy": lambda: engines.run_ecospy(package, sysd, record),
            "libcosim": lambda: engines.run_libcosim(package, sysd, record)}
    n = round(STOP / sysd.step)
    for name, run in runs.items():
        run()  # warm-up (numba cache load, FMU loading)
        t0 = time.perf_counter()
        run()
        dt = time.perf_counter() - t0
        print(f"{name:18s} {dt:7.3f} s  {dt / n * 1e6:8.1f} us/step")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            main(Path(tmp))
