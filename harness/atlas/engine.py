"""Rows of the atlas computed as lanes of the batch kernel (:mod:`sbg_fmu.batch`).

Per row three kinds of lane run side by side: the forward continuation (speeds
ascending), the backward continuation (descending) and K lanes of seeded
initial conditions (one fresh start per point). Each continuation lane makes
exactly the ``Model.advance`` calls of :func:`harness.sweep.run_point` on the
direct backend -- the transient in chunks of :data:`harness.sweep.TRANSIENT_CHUNK`
mesh periods, then one call per recorded period, all made inside one compiled call
per sweep point (:func:`sbg_fmu.lane_sweep.sweep_step_lanes`) -- with the same unbounded
rule (:data:`harness.sweep.UNBOUNDED_DTE_BAR`, restart from the static
equilibrium at phase 0), so an atlas row is that sweep -- unless
``AtlasOptions.settle_tol`` ends settled transients early (:mod:`sbg_fmu.settle`). The lanes of all rows of
a chunk that share a step count per mesh period and a force table go through
one compiled call per sweep point.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness import classify as classify_mod
from harness.spec import mesh_period, model_config
from harness.sweep import TRANSIENT_CHUNK, UNBOUNDED_DTE_BAR
from sbg_fmu import batch, integrator, lane_sweep
from sbg_fmu.equations import P_OMEGA, MeshTables
from sbg_fmu.model import Model

from . import attractors, lle
from .grid import AtlasGrid, AtlasOptions

REGIMES = classify_mod.REGIMES
"""Regime codes stored in the dataset: the index in this tuple."""
UNBOUNDED = REGIMES.index("unbounded")
MAX_ATTRACTORS = 4
"""Attractors per point whose fractions are stored (the count itself is stored in full)."""
FORWARD, BACKWARD = 0, 1


@dataclass
class _Row:
    """Per-row constants: model, normalising frequency and, per speed column, the kernel inputs."""

    index: int
    model: Model
    omega_n: float
    half_backlash: float
    ratio: np.ndarray        # (nx,) omega_m / omega_n [-]
    rpm: np.ndarray          # (nx,) pinion speed [rpm]
    p: np.ndarray            # (nx, N_PARAMS) parameter vectors
    chunks: np.ndarray       # (nx, n_chunks, 2) transient calls (steps, h [s])
    period: np.ndarray       # (nx, 2) one recorded period (steps, h [s])
    slots: np.ndarray        # (nx,) steps per mesh period G
    restart: np.ndarray      # (4,) static equilibrium at phase 0
    tables: MeshTables
    method: integrator.Method
    table_key: int


def _row(grid: AtlasGrid, index: int, options: AtlasOptions) -> _Row:
    spec = grid.row_spec(index)
    model = Model(model_config(spec), torque=spec.torque)
    gear = model.gear
    xs = grid.x.values()
    if grid.x.kind == "omega_ratio":
        ratio, rpm = xs, np.array([gear.omega_ratio_to_rpm(r) for r in xs])
    else:
        rpm, ratio = xs, np.array([gear.rpm_to_omega_ratio(n) for n in xs])
    sizes = [min(TRANSIENT_CHUNK, options.transient - d) for d in range(0, options.transient, TRANSIENT_CHUNK)]
    p = np.empty((xs.size, model.kernel_arrays().p.size))
    chunks = np.empty((xs.size, len(sizes), 2))
    period = np.empty((xs.size, 2))
    slots = np.empty(xs.size, dtype=np.int64)
    for i in range(xs.size):
        model.set_inputs(n_s=float(rpm[i]))
        p[i] = model.kernel_arrays().p
        # the mesh period of harness.sweep.run_point (omega axis) or of the model (rpm axis)
        h_mesh = mesh_period(gear.omega_n, float(ratio[i])) if grid.x.kind == "omega_ratio" else model.mesh_period()
        for c, size in enumerate(sizes):
            n = model.step_count(size * h_mesh)
            chunks[i, c] = n, size * h_mesh / n
        n = model.step_count(h_mesh)
        period[i] = n, h_mesh / n
        slots[i] = batch.grid_slots(gear.teeth_pinion, p[i, P_OMEGA], h_mesh / n)
        if slots[i] == 0 or any(batch.grid_slots(gear.teeth_pinion, p[i, P_OMEGA], chunks[i, c, 1])
                                != slots[i] for c in range(len(sizes))):
            raise ValueError(f"row {index}, speed {xs[i]!r}: the step does not divide the mesh period")
    arrays = model.kernel_arrays()
    restart = np.array([model.static_dte(spec.torque), 0.0, 0.0, 0.0])
    return _Row(index, model, gear.omega_n, gear.half_backlash, ratio, rpm, p, chunks, period, slots, restart,
                arrays.tables, arrays.method, id(arrays.tables.fwd.cells))


class _Lanes:
    """Lane arrays of a chunk of rows: lane ``r * (2 + K) + j`` is row r's forward (j = 0),
    backward (1) or initial-condition lane ``j - 2``."""

    def __init__(self, rows: list[_Row], options: AtlasOptions):
        self.rows, self.k = rows, options.initial_conditions
        per_row = 2 + self.k
        n = len(rows) * per_row
        self.row_of = np.repeat(np.arange(len(rows)), per_row)
        self.kind = np.tile(np.arange(per_row), len(rows))
        self.y = np.zeros((n, 4))
        self.p = np.zeros((n, rows[0].p.shape[1]))
        self.h = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        n_chunks = rows[0].chunks.shape[1]
        self.chunk_steps = np.zeros((n, n_chunks), dtype=np.int64)
        self.chunk_h = np.zeros((n, n_chunks))
        self.omega_n = np.array([rows[r].omega_n for r in self.row_of])
        self.status = np.zeros(n, dtype=np.int64)
        self.poincare = np.full((n, options.record, 2), np.nan)
        self.acc = np.zeros((n, batch.N_ACC))
        self.settle = lane_sweep.settle_work(n)
        self.settling = lane_sweep.Settling(float(options.settle_tol), int(options.settle_jumps))
        self._work: dict = {}
        self._slot_tables: dict = {}
        for l in range(n):
            self.y[l] = rows[self.row_of[l]].restart

    def work(self, slots: int) -> batch.LaneWork:
        """The lanes' caches and scratch for a grid of ``slots`` steps per mesh period."""
        if slots not in self._work:
            tables, method = self.rows[0].tables, self.rows[0].model.method
            n_harm = (tables.gte.shape[1] - 1) // 2
            self._work[slots] = batch.lane_work(self.y.shape[0], slots, method, n_harm)
            self._slot_tables[slots] = batch.slot_table(tables.gte, tables.gte_rate, method.a, slots)
        return self._work[slots]

    def slot_table(self, slots: int) -> batch.SlotTable:
        """The shared slot tables of a grid of ``slots`` steps per mesh period."""
        self.work(slots)
        return self._slot_tables[slots]

    def groups(self, lanes: np.ndarray, slots: np.ndarray):
        """``(slots, tables, method, lane indices)`` of the lanes that one compiled call can take together."""
        keys: dict = {}
        for l, g in zip(lanes.tolist(), slots.tolist()):
            keys.setdefault((g, self.rows[self.row_of[l]].table_key), []).append(l)
        for (g, _), members in keys.items():
            row = self.rows[self.row_of[members[0]]]
            yield g, row.tables, row.method, np.array(members, dtype=np.int64)


def _columns(step: int, nx: int, kind: np.ndarray) -> np.ndarray:
    """Speed column of each lane at sweep step ``step``: backward lanes run the axis reversed."""
    return np.where(kind == BACKWARD, nx - 1 - step, step)


def _initial_conditions(options: AtlasOptions, row: _Row, column: int) -> np.ndarray:
    """K seeded starts ``(lambda, lambda_dot)`` [m, m/s] on the section: a uniform box of half widths
    ``ic_box`` around ``(lambda_bar_s, 0)``, from ``SeedSequence([seed, row, column])``."""
    rng = np.random.default_rng(np.random.SeedSequence([options.seed, row.index, column]))
    u = rng.uniform(-1.0, 1.0, size=(options.initial_conditions, 2)) * np.asarray(options.ic_box)
    b = row.half_backlash
    return np.column_stack([row.restart[0] + u[:, 0] * b, u[:, 1] * b * row.omega_n])


def _sweep_step(lanes: _Lanes, active: np.ndarray, cols: np.ndarray, periods: int) -> None:
    """One sweep point of the active lanes: the transient calls (chunks of
    :data:`harness.sweep.TRANSIENT_CHUNK` mesh periods) and the ``periods`` recorded periods, one compiled
    call per group of lanes sharing a grid; diverged lanes are deactivated."""
    idx = np.nonzero(active)[0]
    slots = np.array([lanes.rows[lanes.row_of[l]].slots[cols[l]] for l in idx], dtype=np.int64)
    for l in idx:
        row = lanes.rows[lanes.row_of[l]]
        lanes.chunk_steps[l] = row.chunks[cols[l], :, 0]
        lanes.chunk_h[l] = row.chunks[cols[l], :, 1]
        n, h = row.period[cols[l]]
        lanes.steps[l], lanes.h[l] = int(n), h
    schedule = lane_sweep.Schedule(lanes.chunk_steps, lanes.chunk_h, lanes.steps, lanes.h, periods)
    record = batch.Record(lanes.omega_n, lanes.poincare, lanes.acc)
    for g, tables, method, members in lanes.groups(idx, slots):
        group = batch.Lanes(lanes.y, lanes.p, lanes.status, lanes.slot_table(g), tables, method, lanes.work(g),
                            UNBOUNDED_DTE_BAR)
        lane_sweep.sweep_step_lanes(members, group, schedule, record, lanes.settling, lanes.settle)
    for l in idx:
        if lanes.status[l] == batch.OFF_GRID:
            raise RuntimeError(f"lane {l}: the start phase left the phase grid (a kernel invariant broke)")
        if lanes.status[l] == batch.DIVERGED:
            active[l] = False


def _empty_row(nx: int, options: AtlasOptions) -> dict:
    k, keep = options.initial_conditions, options.keep_poincare
    nan2 = np.full((2, nx), np.nan)
    return {"regime": np.full((2, nx), UNBOUNDED, dtype=np.int8), "period": np.zeros((2, nx), dtype=np.int16),
            **{name: nan2.copy() for name in ("rms_dte_bar", "mean_dte_bar", "std_dte_bar", "p2p_dte_bar",
                                               "separation_fraction", "backside_fraction", "lle_per_period",
                                               "lle_per_second", "lle_error")},
            "poincare": np.full((2, nx, keep, 2), np.nan),
            "n_attractors": np.zeros(nx, dtype=np.int16),
            "attractor_fraction": np.full((nx, MAX_ATTRACTORS), np.nan),
            "continuation_attractor": np.zeros((2, nx), dtype=np.int16),
            "transient_periods": np.zeros((2, nx), dtype=np.int32),
            "ic_attractor": np.zeros((nx, k), dtype=np.int16),
            "ic_regime": np.full((nx, k), UNBOUNDED, dtype=np.int8),
            "ic_period": np.zeros((nx, k), dtype=np.int16)}


def _lane_run(lanes: _Lanes, l: int, ok: bool) -> tuple[attractors.Run, dict]:
    """Classification and statistics of lane ``l``'s finished point."""
    if not ok:
        return attractors.Run(0, "unbounded", np.full((1, 2), np.nan)), {}
    row = lanes.rows[lanes.row_of[l]]
    b, a = row.half_backlash, lanes.acc[l]
    pts = lanes.poincare[l]
    period, regime = classify_mod.classify(pts)
    n_end = a[batch.AC_N_END]
    mean_shift = a[batch.AC_SUM_END] / n_end
    stats = {"rms_dte_bar": math.sqrt(a[batch.AC_SUM_SQ] / a[batch.AC_TIME]) / b,
             "mean_dte_bar": (a[batch.AC_REF] + mean_shift) / b,
             "std_dte_bar": math.sqrt(max(a[batch.AC_SUM_SQ_END] / n_end - mean_shift ** 2, 0.0)) / b,
             "p2p_dte_bar": (a[batch.AC_MAX] - a[batch.AC_MIN]) / b,
             "separation_fraction": a[batch.AC_T_SEP] / a[batch.AC_TIME],
             "backside_fraction": a[batch.AC_T_BACK] / a[batch.AC_TIME]}
    return attractors.Run(period, regime, pts.copy()), stats


def run_rows(grid: AtlasGrid, options: AtlasOptions, rows, progress=None) -> list[dict]:
    """Compute rows ``rows`` of the atlas; one dict of arrays per row (see :mod:`harness.atlas.store`).

    ``progress(points)`` is called after each sweep step with the number of points finished.
    """
    ctx = [_row(grid, r, options) for r in rows]
    nx = grid.x.count
    lanes = _Lanes(ctx, options)
    out = [_empty_row(nx, options) for _ in ctx]
    for res, r in zip(out, ctx):
        res.update(omega_n=r.omega_n, omega_ratio=r.ratio, speed_rpm=r.rpm, row=r.index)
    pmaps = [lle.period_map(r.model) for r in ctx] if options.lle else None
    pending = [{} for _ in ctx]  # per row: column -> runs waiting for the other continuation direction
    for step in range(nx):
        cols = _columns(step, nx, lanes.kind)
        for l in range(lanes.y.shape[0]):
            row = ctx[lanes.row_of[l]]
            lanes.p[l] = row.p[cols[l]]
            if lanes.kind[l] == 2:  # the row's initial conditions at this column, one per IC lane
                starts = _initial_conditions(options, row, int(cols[l]))
            if lanes.kind[l] >= 2:
                lanes.y[l] = (*starts[lanes.kind[l] - 2], 0.0, 0.0)
        active = np.ones(lanes.y.shape[0], dtype=bool)
        _sweep_step(lanes, active, cols, options.record)
        _collect(lanes, active, cols, options, out, pmaps, pending)
        if progress is not None:
            progress(len(ctx))
    return out


def _collect(lanes: _Lanes, active: np.ndarray, cols: np.ndarray, options: AtlasOptions, out: list, pmaps,
             pending: list) -> None:
    """Classify the finished points, restart diverged continuation lanes, group attractors."""
    per_row = 2 + lanes.k
    keep = options.keep_poincare
    for r in range(len(lanes.rows)):
        res = out[r]
        ic_runs = []
        for j in range(per_row):
            l = r * per_row + j
            run, stats = _lane_run(lanes, l, bool(active[l]))
            c = int(cols[l])
            if j >= 2:
                res["ic_regime"][c, j - 2] = REGIMES.index(run.regime)
                res["ic_period"][c, j - 2] = run.period
                ic_runs.append(run)
                continue
            res["regime"][j, c] = REGIMES.index(run.regime)
            res["transient_periods"][j, c] = lanes.settle.transient[l]
            res["period"][j, c] = run.period
            for name, value in stats.items():
                res[name][j, c] = value
            if active[l]:
                res["poincare"][j, c] = run.poincare[-keep:]
                if pmaps is not None:
                    est = lle.largest_exponent(pmaps[r], run.poincare[-1], float(lanes.rows[r].ratio[c]),
                                               options.lle_periods)
                    res["lle_per_period"][j, c], res["lle_per_second"][j, c], res["lle_error"][j, c] = est
            else:
                lanes.y[l] = lanes.rows[r].restart  # the sweep restarts from static equilibrium
            pending[r].setdefault(c, {})[j] = run
        if ic_runs:
            c = int(cols[r * per_row + 2])
            labels = attractors.group(ic_runs)
            reps = [ic_runs[int(np.argmax(labels == k))] for k in range(int(labels.max()) + 1)]
            pending[r].setdefault(c, {})["ic"] = (labels, reps)
        for c in [c for c, v in pending[r].items() if FORWARD in v and BACKWARD in v and ("ic" in v or not lanes.k)]:
            _attractors(pending[r].pop(c), res, c)


def _attractors(point: dict, res: dict, c: int) -> None:
    """Distinct attractors of column ``c`` among the IC runs and the two continuation runs; the fractions
    count the seeded initial conditions only."""
    ic_labels, reps = point.get("ic", (np.zeros(0, dtype=np.int64), []))
    labels = attractors.group(reps + [point[FORWARD], point[BACKWARD]])
    n = int(labels.max()) + 1
    res["n_attractors"][c] = n
    res["continuation_attractor"][:, c] = labels[len(reps):]
    if ic_labels.size:
        final = labels[ic_labels]
        res["ic_attractor"][c] = final
        frac = attractors.fractions(final, 0, n)
        m = min(n, MAX_ATTRACTORS)
        res["attractor_fraction"][c, :m] = frac[:m]
