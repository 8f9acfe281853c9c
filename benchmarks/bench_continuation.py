"""Cost of the continuation tools on the paper's gear pair (adaptive MS, 179.04 N m).

Run: ``python benchmarks/bench_continuation.py``; prints one JSON object (seconds, wall clock,
numba compilation excluded by a warm-up call).
"""
from __future__ import annotations

import json
import time

import numpy as np

from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import run_at_speed

from harness.continuation import ContinuationOptions, PeriodMap, continue_branch, lyapunov_spectrum, shoot


def _timed(fn, repeat=1):
    t0 = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    return out, (time.perf_counter() - t0) / repeat


def main() -> dict:
    model = Model(ModelConfig(stiffness_model="adaptive", reference_torque=179.04), torque=179.04)
    pmap = PeriodMap(model)
    z0 = run_at_speed(model, 2.5, transient=2000, record=1).poincare[-1]
    pmap(z0, 1, ratio=2.5)  # compile
    _, t_map = _timed(lambda: pmap(z0, 1, ratio=2.5), repeat=200)
    _, t_base = _timed(lambda: pmap.iterate(z0, 1, ratio=2.5), repeat=200)
    orbit, t_shoot = _timed(lambda: shoot(pmap, z0 + 0.01, 1, ratio=2.5))
    branch, t_branch = _timed(lambda: continue_branch(pmap, orbit, (2.5, 2.3), ContinuationOptions(), direction=-1))
    spec, t_lyap = _timed(lambda: lyapunov_spectrum(pmap, orbit.z, 2.5, periods=1000, transient=0))
    result = {
        "map_period_with_variational_s": t_map, "map_period_base_integrator_s": t_base,
        "shooting_s": t_shoot, "shooting_iterations": orbit.iterations,
        "branch_s": t_branch, "branch_points": int(branch.ratio.size),
        "bifurcations": [(b.kind, round(b.ratio, 9)) for b in branch.bifurcations],
        "lyapunov_1000_periods_s": t_lyap, "lyapunov_per_second": np.round(spec.per_second, 3).tolist(),
    }
    print(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
