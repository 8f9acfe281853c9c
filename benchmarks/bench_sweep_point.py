"""Benchmark: one sweep point through the direct API vs scipy's solve_ivp.

Workload (physics issue): omega_m/omega_n = 2.34, T_m = 89.5 N m, adaptive MS,
1000 transient + 200 recorded mesh periods, default accuracy, one core.

Baseline, run in the same process: ``scipy.integrate.solve_ivp(method="DOP853",
rtol=1e-9)`` on the same equations (the right-hand side is the model's own
compiled ``derivatives`` called from a Python function, so both solve exactly
the same model; solve_ivp has no contact-event location). Accuracy of each is
measured against a converged reference (our integrator at 8x the default
resolution) on the 200 recorded Poincaré points, in units of b.

Run: ``python benchmarks/bench_sweep_point.py [--repeat N]``.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from sbg_fmu import Model, ModelConfig
from sbg_fmu.equations import OMEGA_IN, derivatives
from sbg_fmu.simulate import run_at_speed, set_omega_ratio

RATIO, TORQUE, TRANSIENT, RECORD = 2.34, 89.5, 1000, 200


def config(scale: int = 1) -> ModelConfig:
    base = ModelConfig(stiffness_model="adaptive", reference_torque=TORQUE)
    return base.with_(steps_per_mesh_period=scale * base.steps_per_mesh_period,
                      steps_per_contact_period=scale * base.steps_per_contact_period)


def ours(scale: int = 1) -> tuple[float, np.ndarray]:
    model = Model(config(scale), torque=TORQUE)
    start = time.perf_counter()
    run = run_at_speed(model, RATIO, transient=TRANSIENT, record=RECORD)
    return time.perf_counter() - start, run.poincare[:, 0]


def scipy_dop853() -> tuple[float, np.ndarray]:
    model = Model(config(), torque=TORQUE)
    set_omega_ratio(model, RATIO)
    k = model.kernel_arrays()
    work = np.zeros(10), np.zeros(10)
    dy = np.zeros(4)

    def rhs(_t, y):
        derivatives(y, k.p, k.gte, k.fwd, k.rev, work[0], work[1], dy)
        return dy.copy()

    period = model.mesh_period()
    times = (TRANSIENT + np.arange(1, RECORD + 1)) * period
    y0 = model.y.copy()
    y0[3] = k.p[OMEGA_IN]  # the prescribed pinion speed (Model.advance holds it at the input)
    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, times[-1]), y0, method="DOP853", rtol=1e-9, atol=1e-12 * model.gear.half_backlash,
                    t_eval=times)
    elapsed = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(sol.message)
    return elapsed, sol.y[0] / model.gear.half_backlash


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="repetitions of our run (best is reported)")
    args = parser.parse_args()
    ours(1)  # compile and warm the caches
    t_ours = min(ours(1)[0] for _ in range(args.repeat))
    _, p_ours = ours(1)
    _, p_ref = ours(8)
    t_scipy, p_scipy = scipy_dop853()
    err_ours = np.abs(p_ours - p_ref).max()
    err_scipy = np.abs(p_scipy - p_ref).max()
    print(f"sweep point: omega_m/omega_n = {RATIO}, T_m = {TORQUE} N m, adaptive MS, "
          f"{TRANSIENT} + {RECORD} mesh periods")
    print(f"  sbg_fmu (DOP853 fixed step + events, default resolution): {1e3 * t_ours:9.1f} ms"
          f"   max |error| = {err_ours:.2e} b")
    print(f"  scipy solve_ivp DOP853 rtol 1e-9 (same equations):      {1e3 * t_scipy:9.1f} ms"
          f"   max |error| = {err_scipy:.2e} b")
    print(f"  ratio scipy / sbg_fmu = {t_scipy / t_ours:.0f}x   (target >= 1000x; target time <= 10 ms)")


if __name__ == "__main__":
    main()
