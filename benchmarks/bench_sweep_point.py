"""Benchmark: one sweep point through the direct API vs scipy's solve_ivp.

Workload: omega_m/omega_n = 2.34, T_m = 89.5 N m, adaptive MS,
1000 transient + 200 recorded mesh periods, default accuracy, one core.

Baselines, run in the same process, both ``scipy.integrate.solve_ivp(method=
"DOP853", rtol=1e-9)`` on the model's own equations (``sbg_fmu.equations``,
nothing re-derived; solve_ivp has no contact-event location):

* **Python right-hand side** (the named baseline): ``derivatives`` and
  everything it calls imported a second time with numba's JIT disabled, i.e.
  the same source run by the Python interpreter;
* **compiled right-hand side**: the numba-compiled ``derivatives`` called from a
  Python function (what is left is solve_ivp's own per-step cost).

Accuracy of each is measured against a converged reference (our integrator at
8x the default resolution) on the 200 recorded Poincaré points, in units of b.

Also in the same process, interleaved with ours: the **per-period loop** that
``run_at_speed`` was before the multi-interval driver (one ``Model.advance`` for
the transient, then one ``Model.advance`` call per recorded mesh period), with
the check that both give the same Poincaré points bit for bit.

Run: ``python benchmarks/bench_sweep_point.py [--repeat N]``.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from sbg_fmu import Model, ModelConfig
from sbg_fmu.equations import P_OMEGA, derivatives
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


def per_period_loop() -> tuple[float, np.ndarray]:
    """The sweep point as one ``Model.advance`` per recorded mesh period (the former ``run_at_speed``)."""
    model = Model(config(), torque=TORQUE)
    start = time.perf_counter()
    set_omega_ratio(model, RATIO)
    period = model.mesh_period()
    model.advance(TRANSIENT * period)
    points = np.empty(RECORD)
    for k in range(RECORD):
        model.advance(period)
        points[k] = model.y[0] / model.gear.half_backlash
    return time.perf_counter() - start, points


def python_derivatives():
    """``sbg_fmu.equations.derivatives`` imported afresh with numba's JIT off (pure Python)."""
    import importlib
    import sys

    import numba
    saved = {name: mod for name, mod in sys.modules.items() if name == "sbg_fmu" or name.startswith("sbg_fmu.")}
    for name in saved:
        del sys.modules[name]
    numba.config.DISABLE_JIT = True
    try:
        return importlib.import_module("sbg_fmu.equations").derivatives
    finally:
        numba.config.DISABLE_JIT = False
        for name in [n for n in sys.modules if n == "sbg_fmu" or n.startswith("sbg_fmu.")]:
            del sys.modules[name]
        sys.modules.update(saved)


def scipy_dop853(rhs_function) -> tuple[float, np.ndarray, int]:
    model = Model(config(), torque=TORQUE)
    set_omega_ratio(model, RATIO)
    k = model.kernel_arrays()
    w = np.zeros(k.tables.gte.shape[1])
    dy = np.zeros(4)

    def rhs(_t, y):
        rhs_function(y, k.p, k.tables, w, dy)
        return dy.copy()

    period = model.mesh_period()
    times = (TRANSIENT + np.arange(1, RECORD + 1)) * period
    y0 = model.y.copy()
    y0[3] = k.p[P_OMEGA]  # the prescribed pinion speed (Model.advance holds it at the input)
    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, times[-1]), y0, method="DOP853", rtol=1e-9, atol=1e-12 * model.gear.half_backlash,
                    t_eval=times)
    elapsed = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(sol.message)
    return elapsed, sol.y[0] / model.gear.half_backlash, sol.nfev


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10, help="repetitions of our run and of the per-period loop"
                                                                " (best is reported)")
    args = parser.parse_args()
    ours(1)  # compile and warm the caches
    per_period_loop()
    t_ours = t_loop = np.inf
    for _ in range(args.repeat):  # interleaved, so that load changes hit both alike
        t_ours = min(t_ours, ours(1)[0])
        t_loop = min(t_loop, per_period_loop()[0])
    _, p_ours = ours(1)
    same = np.array_equal(p_ours, per_period_loop()[1])
    _, p_ref = ours(8)
    t_py, p_py, nfev_py = scipy_dop853(python_derivatives())
    t_c, p_c, nfev_c = scipy_dop853(derivatives)
    err_ours = np.abs(p_ours - p_ref).max()
    print(f"sweep point: omega_m/omega_n = {RATIO}, T_m = {TORQUE} N m, adaptive MS, "
          f"{TRANSIENT} + {RECORD} mesh periods")
    print(f"  sbg_fmu (DOP853 fixed step + events, default resolution): {1e3 * t_ours:10.1f} ms"
          f"   max |error| = {err_ours:.2e} b")
    for label, t, p, nfev in (("Python", t_py, p_py, nfev_py), ("compiled", t_c, p_c, nfev_c)):
        print(f"  scipy solve_ivp DOP853 rtol 1e-9, {label + ' RHS:':13s}        {1e3 * t:10.1f} ms"
              f"   max |error| = {np.abs(p - p_ref).max():.2e} b   ({nfev} evaluations)")
    print(f"  per-period loop (one Model.advance per recorded period):   {1e3 * t_loop:10.1f} ms"
          f"   ratio loop / sbg_fmu = {t_loop / t_ours:.2f}x   (Poincaré points bit-identical: {'yes' if same else 'NO'})")
    print(f"  ratio solve_ivp (Python RHS) / sbg_fmu = {t_py / t_ours:.0f}x   (target >= 1000x)")
    print(f"  ratio solve_ivp (compiled RHS) / sbg_fmu = {t_c / t_ours:.0f}x")
    print(f"  sbg_fmu time {1e3 * t_ours:.1f} ms   (target <= 10 ms)")


if __name__ == "__main__":
    main()
