"""Benchmark: the sweep-point workload through SBGMesh.fmu vs the direct API, in one process.

Workload (physics issue): omega_m/omega_n = 2.34, T_m = 89.5 N m, adaptive MS,
1000 transient + 200 recorded mesh periods. FMU: one ``fmi2DoStep`` per mesh
period through fmpy's low-level ``FMU2Slave``, reading every Real output after
each step (what a master records). Direct: ``Model.advance`` per mesh period.
Model construction is outside the timings. Target: FMU within 1.3x of direct.

Run: ``python benchmarks/bench_fmu.py [--repeat N]``.
"""
from __future__ import annotations

import argparse
import tempfile
import time

from fmpy import extract

from fmu_build.build import build
from sbg_fmi.driver import Driver
from sbg_fmu import Model, ModelConfig
from sbg_fmi.variables import VARIABLES

RATIO, TORQUE, TRANSIENT, RECORD = 2.34, 89.5, 1000, 200
TARGET = 1.3


def inputs() -> dict:
    gear = Model(ModelConfig(stiffness_model="average")).gear
    return {"n_s": gear.omega_ratio_to_rpm(RATIO), "T_m": TORQUE, "T_l": TORQUE * gear.r_g / gear.r_p}


def direct(values: dict) -> float:
    model = Model(ModelConfig(stiffness_model="adaptive", reference_torque=TORQUE),
                  speed=values["n_s"], torque=TORQUE)
    model.set_inputs(**values)
    period = model.mesh_period()
    start = time.perf_counter()
    for _ in range(TRANSIENT + RECORD):
        model.advance(period)
    return time.perf_counter() - start


def through_fmu(unzipdir: str, values: dict) -> float:
    fmu = Driver(unzipdir, {"stiffness_model": "adaptive", "reference_torque": TORQUE, **values})
    period = 60.0 / (12 * values["n_s"])
    refs = [v.valueReference for v in fmu.variables.values() if v.causality == "output" and v.type == "Real"]
    step, get = fmu.fmu.doStep, fmu.fmu.getReal
    start = time.perf_counter()
    t = 0.0
    for k in range(TRANSIENT + RECORD):
        step(t, period)
        t += period  # the slave compares t with its own end time (current + step)
        get(refs)
    elapsed = time.perf_counter() - start
    fmu.free()
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each; the best is reported")
    args = parser.parse_args(argv)
    values = inputs()
    with tempfile.TemporaryDirectory(prefix="bench_fmu_") as tmp:
        unzipdir = extract(str(build(tmp)), tmp + "/unzipped")
        fmu_times, direct_times = [], []
        for _ in range(args.repeat):
            direct_times.append(direct(values))
            fmu_times.append(through_fmu(unzipdir, values))
    t_direct, t_fmu = min(direct_times), min(fmu_times)
    ratio = t_fmu / t_direct
    periods = TRANSIENT + RECORD
    print(f"sweep point omega_m/omega_n = {RATIO}, T_m = {TORQUE} N m, adaptive MS, {periods} mesh periods")
    print(f"direct API (Model.advance per mesh period): {t_direct:.3f} s ({t_direct / periods * 1e6:.1f} us/period)")
    print(f"FMU (fmi2DoStep + getReal of {sum(v.causality == 'output' and v.type == 'Real' for v in VARIABLES)}"
          f" outputs per mesh period): {t_fmu:.3f} s ({t_fmu / periods * 1e6:.1f} us/period)")
    print(f"ratio FMU / direct: {ratio:.2f} (target <= {TARGET})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
