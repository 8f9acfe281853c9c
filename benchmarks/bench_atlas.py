"""Benchmark: the atlas (batch kernel, sbg_fmu.batch) against today's per-point path, same process.

Workload: data set ``paper_tables_gte``, adaptive MS, 1000 transient + 200 recorded
mesh periods per point, omega_m/omega_n over 1.5-3.0; a subset of ``--torques`` x
``--speeds`` points of the full 200 x 500 grid.

* **baseline**: ``sbg_fmu.simulate.run_at_speed`` point after point along each
  row (continuation, one direction) plus ``harness.classify.classify`` of its
  Poincaré samples -- the per-point path of ``sbg sweep --backend direct``;
* **atlas**: ``harness.atlas.run_atlas`` on the same subset, both continuation
  directions (so it does twice the point evaluations), one process: once with the
  default options (every point the whole transient, bit for bit as ``sbg sweep``) and
  once with ``settle_tol`` (``--settle-tol``, default 1e-10 b, and ``--settle-jumps``,
  default 4: transients end once the motion has settled on a periodic orbit, with
  extrapolation jumps to it, ``sbg_fmu.settle``).
* ``--lle``: the largest Lyapunov exponent from the same start points with the general
  variational stepper (``harness.continuation.lyapunov.lyapunov_spectrum``, the 4 x 3
  sensitivity system of ``sbg_fmu.integrator.advance``) and with the atlas's phase-grid
  tangent stepper (``harness.atlas.lle``, ``sbg_fmu.grid_variational``): CPU per mesh period
  and their ratio; then the atlas run with ``--lle`` and the extrapolated 10^4-point time.

Per point evaluation (one speed, one direction) the costs are printed, their
ratios, and the extrapolated wall time of the full 10^5-point grid on 2 cores:
``2 x 200 x 500`` point evaluations (both directions) times the measured CPU time
per evaluation, divided by 2 (rows split over 2 processes; not run at full size). ``--cost-model`` fits the per-period
cost of the stepper against its contact events, ``--dask`` the overhead of a two-worker LocalCluster on the subset.
The machine is shared: the load average is printed next to the figures.

``--full-grid`` runs the whole 200 x 500 grid with ``settle_tol`` on 2 worker processes and prints its wall
time (measured, not extrapolated).

Run: ``python benchmarks/bench_atlas.py [--torques 4 --speeds 12] [--lle] [--cost-model] [--dask] [--full-grid]``.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from harness.atlas import AtlasGrid, AtlasOptions, Axis, run_atlas
from harness.classify import classify
from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import run_at_speed

FULL = (200, 500)
"""Full grid of the issue: torques x speeds."""
X_RANGE, T_RANGE = (1.5, 3.0), (50.0, 250.0)
TARGET_S, TARGET_LLE_S = 180.0, 300.0


def baseline(torques, speeds, transient, record) -> tuple[float, float, int]:
    """Wall and CPU seconds and point evaluations of the per-point path (one direction per row)."""
    start, cpu = time.perf_counter(), time.process_time()
    for t in torques:
        model = Model(ModelConfig(reference_torque=float(t)), torque=float(t))
        for r in speeds:
            run = run_at_speed(model, float(r), transient=transient, record=record)
            classify(run.poincare)
    return time.perf_counter() - start, time.process_time() - cpu, len(torques) * len(speeds)


def lle_comparison(grid: AtlasGrid, periods: int) -> tuple[float, float, int]:
    """CPU seconds per mesh period of the general variational LLE and of the atlas's grid LLE, from
    the same start points (each point's state after 300 mesh periods from static equilibrium)."""
    from harness.atlas import lle
    from harness.continuation import PeriodMap
    from harness.continuation.lyapunov import lyapunov_spectrum
    general = on_grid = 0.0
    count = 0
    warm = PeriodMap(Model(ModelConfig()))  # load both steppers from numba's cache before timing
    lyapunov_spectrum(warm, np.zeros(2), 2.0, 2, transient=0)
    lle.largest_exponent(warm, np.zeros(2), 2.0, 2)
    for t in grid.y.values():
        pmap = PeriodMap(Model(ModelConfig(reference_torque=float(t)), torque=float(t)))
        for r in grid.x.values():
            z = pmap.iterate(np.array([pmap.model.static_dte(float(t)) / pmap.half_backlash, 0.0]), 300,
                             ratio=float(r))[-1]
            cpu = time.process_time()
            lyapunov_spectrum(pmap, z, float(r), periods, transient=0)
            general += time.process_time() - cpu
            cpu = time.process_time()
            lle.largest_exponent(pmap, z, float(r), periods)
            on_grid += time.process_time() - cpu
            count += periods
    return general / count, on_grid / count, periods


def cost_model(grid: AtlasGrid) -> tuple[float, float, float]:
    """Least-squares fit of the CPU time per mesh period of ``Model.advance`` over the subset,
    ``a + b x (contact events per mesh period)`` [s], after 300 transient periods per point (500
    periods timed); returns ``(a, b, share of the time in events)``."""
    cost, events = [], []
    for t in grid.y.values():
        model = Model(ModelConfig(reference_torque=float(t)), torque=float(t))
        for r in grid.x.values():
            model.set_inputs(n_s=model.gear.omega_ratio_to_rpm(float(r)))
            period = model.mesh_period()
            model.advance(300 * period)
            cpu = time.process_time()
            st = model.advance(500 * period)
            cost.append((time.process_time() - cpu) / 500)
            events.append(st.events / 500)
    cost, events = np.array(cost), np.array(events)
    (a, b), *_ = np.linalg.lstsq(np.column_stack([np.ones_like(events), events]), cost, rcond=None)
    return float(a), float(b), float(b * events.mean() / cost.mean())


def grid_of(n_t, n_x) -> AtlasGrid:
    torques = T_RANGE if n_t > 1 else (T_RANGE[0], T_RANGE[0])
    return AtlasGrid(Axis("omega_ratio", *X_RANGE, n_x), Axis("torque", *torques, n_t))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--torques", type=int, default=4)
    p.add_argument("--speeds", type=int, default=12)
    p.add_argument("--transient", type=int, default=1000)
    p.add_argument("--record", type=int, default=200)
    p.add_argument("--lle", action="store_true", help="also time the LLE: grid tangent vs general variational stepper")
    p.add_argument("--lle-periods", type=int, default=200, help="mesh periods of each LLE")
    p.add_argument("--cost-model", action="store_true",
                   help="also fit the per-period CPU cost of Model.advance against the contact events")
    p.add_argument("--dask", action="store_true", help="also time a 2-worker Dask LocalCluster")
    p.add_argument("--settle-tol", type=float, default=1e-10,
                   help="settle_tol of the second atlas run [b] (sbg_fmu.settle)")
    p.add_argument("--settle-jumps", type=int, default=4, help="settle_jumps of the second atlas run")
    p.add_argument("--full-grid", action="store_true",
                   help="also run the whole 200 x 500 grid with settle_tol on 2 worker processes (wall time)")
    args = p.parse_args(argv)
    grid = grid_of(args.torques, args.speeds)
    options = AtlasOptions(transient=args.transient, record=args.record, rows_per_chunk=args.torques)
    run_atlas(grid_of(1, 2), AtlasOptions(transient=1, record=3, keep_poincare=1))  # load the numba cache
    run_atlas(grid_of(1, 2), AtlasOptions(transient=1, record=3, keep_poincare=1, settle_tol=args.settle_tol))
    baseline([T_RANGE[0]], [X_RANGE[0]], 1, 3)  # and the per-point path
    base, base_cpu, n_base = baseline(grid.y.values(), grid.x.values(), args.transient, args.record)
    start, cpu = time.perf_counter(), time.process_time()
    run_atlas(grid, options)
    ours, ours_cpu = time.perf_counter() - start, time.process_time() - cpu
    n_ours = 2 * args.torques * args.speeds
    per_base, per_ours = base / n_base, ours / n_ours
    full_evals = 2 * FULL[0] * FULL[1]
    full = full_evals * ours_cpu / n_ours / 2.0  # CPU time per evaluation, 2 cores
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (shared machine: noisy)")
    print(f"subset {args.torques} torques x {args.speeds} speeds, {args.transient} + {args.record} mesh periods")
    print(f"  per-point path (run_at_speed + classify): {1e3 * per_base:7.2f} ms wall,"
          f" {1e3 * base_cpu / n_base:7.2f} ms CPU per point evaluation")
    print(f"  atlas batch kernel (both directions):     {1e3 * per_ours:7.2f} ms wall,"
          f" {1e3 * ours_cpu / n_ours:7.2f} ms CPU per point evaluation")
    print(f"  ratio per-point / atlas: {per_base / per_ours:.2f} wall, {base_cpu / n_base / (ours_cpu / n_ours):.2f} CPU")
    print(f"  full grid {FULL[0]} x {FULL[1]} (both directions = {full_evals} evaluations) on 2 cores,"
          f" EXTRAPOLATED from the CPU time: {full:.0f} s (target {TARGET_S:.0f} s: {'met' if full <= TARGET_S else 'NOT met'});"
          f" one direction: {full / 2:.0f} s")
    settled_options = AtlasOptions(**{**options.as_dict(), "ic_box": options.ic_box, "settle_tol": args.settle_tol,
                                       "settle_jumps": args.settle_jumps})
    start, cpu = time.perf_counter(), time.process_time()
    ds = run_atlas(grid, settled_options)
    fast, fast_cpu = time.perf_counter() - start, time.process_time() - cpu
    transient = ds.transient_periods.values
    full_fast = full_evals * fast_cpu / n_ours / 2.0
    print(f"  atlas with settle_tol {args.settle_tol:g} b, settle_jumps {args.settle_jumps} (both directions): {1e3 * fast / n_ours:7.2f} ms wall,"
          f" {1e3 * fast_cpu / n_ours:7.2f} ms CPU per point evaluation; {100 * np.mean(transient < args.transient):.0f} %"
          f" of the points settled, mean transient {transient.mean():.0f} of {args.transient} mesh periods")
    print(f"  ratio per-point / settled atlas: {per_base / (fast / n_ours):.2f} wall,"
          f" {base_cpu / n_base / (fast_cpu / n_ours):.2f} CPU; full-atlas / settled atlas {ours_cpu / fast_cpu:.2f} CPU")
    print(f"  full grid with settle_tol, both directions, 2 cores, EXTRAPOLATED from the CPU time: {full_fast:.0f} s"
          f" (target {TARGET_S:.0f} s: {'met' if full_fast <= TARGET_S else 'NOT met'}; {full_fast / TARGET_S:.2f} of it)")
    if args.full_grid:
        full_options = AtlasOptions(transient=args.transient, record=args.record, rows_per_chunk=4,
                                    settle_tol=args.settle_tol, settle_jumps=args.settle_jumps)
        start = time.perf_counter()
        ds = run_atlas(grid_of(*FULL), full_options, workers=2)
        wall = time.perf_counter() - start
        transient = ds.transient_periods.values
        print(f"  FULL grid {FULL[0]} x {FULL[1]}, both directions, settle_tol {args.settle_tol:g} b, settle_jumps"
              f" {args.settle_jumps}, 2 worker processes: {wall:.0f} s wall (target {TARGET_S:.0f} s:"
              f" {'met' if wall <= TARGET_S else 'NOT met'}); {100 * np.mean(transient < args.transient):.1f} % of the"
              f" point evaluations settled, mean transient {transient.mean():.0f} periods; the per-point path"
              f" would take {full_evals * base_cpu / n_base / 2.0:.0f} s on 2 cores (extrapolated from its CPU time),"
              f" ratio {full_evals * base_cpu / n_base / 2.0 / wall:.1f}")
    if args.lle:
        general, on_grid, periods = lle_comparison(grid, args.lle_periods)
        print(f"  LLE, {periods} mesh periods at {grid.x.count} speeds x {grid.y.count} torques"
              " (same start points):")
        print(f"    general variational stepper (harness.continuation.lyapunov): {1e6 * general:7.1f} us CPU"
              " per mesh period")
        print(f"    phase-grid tangent stepper (harness.atlas.lle):              {1e6 * on_grid:7.1f} us CPU"
              " per mesh period")
        print(f"    ratio general / grid: {general / on_grid:.1f}")
        start, cpu = time.perf_counter(), time.process_time()
        run_atlas(grid, AtlasOptions(**{**options.as_dict(), "ic_box": options.ic_box, "lle": True,
                                        "lle_periods": args.lle_periods}))
        lle_cpu = (time.process_time() - cpu - ours_cpu) / n_ours
        full_lle = 2 * 1e4 * (ours_cpu / n_ours + lle_cpu) / 2.0
        print(f"  atlas with --lle: the LLE adds {1e3 * lle_cpu:.1f} ms CPU per point evaluation;"
              f" 10^4 points with LLE, both directions, 2 cores, EXTRAPOLATED from the CPU time: {full_lle:.0f} s"
              f" (target {TARGET_LLE_S:.0f} s: {'met' if full_lle <= TARGET_LLE_S else 'NOT met'});"
              f" with the general stepper it would be {full_lle + 2 * 1e4 * periods * (general - on_grid) / 2.0:.0f} s")
    if args.cost_model:
        a, b, share = cost_model(grid)
        print(f"  Model.advance CPU per mesh period = {1e6 * a:.1f} us + {1e6 * b:.1f} us x (contact events per"
              f" mesh period), least squares over the subset; events take {100 * share:.0f} % of the time")
    if args.dask:
        from distributed import Client, LocalCluster
        one_row = AtlasOptions(**{**options.as_dict(), "ic_box": options.ic_box, "rows_per_chunk": 1})
        start = time.perf_counter()
        run_atlas(grid, one_row, workers=2)
        local = time.perf_counter() - start
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            client.run(lambda: run_atlas(grid_of(1, 2), AtlasOptions(transient=1, record=3, keep_poincare=1)))
            start = time.perf_counter()
            run_atlas(grid, one_row, scheduler=client)
            dask = time.perf_counter() - start
        print(f"  2 local processes: {local:.1f} s; 2-worker Dask LocalCluster: {dask:.1f} s"
              f" (overhead {dask - local:+.1f} s for {args.torques} one-row chunks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
