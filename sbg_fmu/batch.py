"""Many prescribed-speed points advanced in lockstep on one mesh-phase grid (the atlas kernel).

A *lane* is one independent run of the prescribed-speed model (Eq. 13): its
own state ``y = [lambda, lambda_dot, phi_p, omega_p]``, parameter vector ``p``
(load ``T_m / (r_p a)``, damping, speed), step ``h`` and force-law cell caches.
Lanes whose calls take the same number ``G`` of steps per mesh period share
the slot tables of :mod:`sbg_fmu.phase_grid` -- the GTE ``e^F, e^R`` and the
harmonic weights at every stage phase -- because those depend on ``G`` only,
not on the speed or the torque. One call of :func:`advance_lanes` or
:func:`record_lanes` advances every lane of a list by the same number of mesh
periods, so a row of torques (or a set of initial conditions) costs one
compiled call per communication interval instead of one Python call per lane.

Every lane step is :func:`sbg_fmu.phase_grid.advance_grid`, the single-point
stepper of :meth:`sbg_fmu.Model.advance` (the force-law cell evaluation
``slot_force`` and, for steps in which a gap changes sign, the shared split
step :func:`sbg_fmu.integrator.split_step`): a lane reproduces the sequence of
``Model.advance`` calls it mirrors bit for bit (tested). The call's start
phase is planned as :func:`sbg_fmu.stepper.run_intervals` does: the phase
``N_p phi_p`` is snapped to the grid ``origin + k 2 pi / G``; a lane whose
phase lies farther from the grid than the snap tolerance, or whose step does
not divide the mesh period, is reported (status :data:`OFF_GRID`) instead of
being integrated on a grid it is not on.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from . import integrator, settle
from .equations import N_PARAMS, P_B, P_N_P, P_OMEGA
from .integrator import N_STATS, ST_MAX, ST_MIN, ST_SUM_SQ, ST_T_BACK, ST_T_SEP, Workspace, reset_statistics
from .phase_grid import (GridArrays, GridPlan, advance_grid, advance_grid_span, cache_arrays, fill_grid, grid_divisor,
                         plan_phase, stage_fractions)

OK, DIVERGED, OFF_GRID = 0, 1, 2
"""Lane status codes: integrated; state turned non-finite (or exceeded the bound); not on the grid."""
_TWO_PI = 2.0 * math.pi

# Record accumulator layout (``acc`` of :func:`record_lanes`), per lane.
AC_SUM_SQ, AC_MIN, AC_MAX, AC_T_SEP, AC_T_BACK, AC_REF, AC_SUM_END, AC_SUM_SQ_END, AC_N_END, AC_TIME = range(10)
N_ACC = 10


class LaneWork(NamedTuple):
    """Per-lane scratch and caches of ``n_lanes`` lanes on a grid of ``G`` slots, ``S`` stages.

    ``cell`` (n_lanes, G, S, 2) int64 and ``cubic`` (n_lanes, G, S, 2, 5): each lane's
    force-law cell caches (the ``cell``, ``cubic`` of :class:`sbg_fmu.phase_grid.GridArrays`);
    ``ha`` (n_lanes, S, S), ``hb`` (n_lanes, S): the ``h a``/``h b`` scratch; ``work``: a
    :class:`sbg_fmu.integrator.Workspace` whose every array has a leading lane axis (lane ``l``'s
    workspace is the ``[l]`` slices of :func:`sbg_fmu.integrator.workspace`'s arrays);
    ``stats`` (n_lanes, N_STATS).
    """

    cell: np.ndarray
    cubic: np.ndarray
    ha: np.ndarray
    hb: np.ndarray
    work: Workspace
    stats: np.ndarray


def lane_work(n_lanes: int, slots: int, method: integrator.Tableau, n_harm: int) -> LaneWork:
    """Fresh :class:`LaneWork` (empty cell caches) for a method (:class:`sbg_fmu.integrator.Tableau`)
    and ``n_harm`` harmonics; the workspace is ``n_lanes`` copies of :func:`sbg_fmu.integrator.workspace`."""
    stages = method.stages
    one = integrator.workspace(method, n_harm)
    work = Workspace(*(np.ascontiguousarray(np.repeat(a[np.newaxis], n_lanes, axis=0)) for a in one))
    return LaneWork(*cache_arrays(slots, stages, (n_lanes,)), np.zeros((n_lanes, stages, stages)),
                    np.zeros((n_lanes, stages)), work, np.zeros((n_lanes, N_STATS)))


class SlotTable(NamedTuple):
    """Shared slot tables of a grid of ``slots`` steps per mesh period with origin ``origin`` [rad]:
    harmonic weights ``w`` (G, S, 2s+1) and ``e`` (G, S, 3): GTE of both flanks [m] and the drive
    flank's GTE slope [m/rad] (:func:`sbg_fmu.phase_grid.fill_grid`)."""

    slots: int
    origin: float
    w: np.ndarray
    e: np.ndarray


def slot_table(gte: np.ndarray, gte_rate: np.ndarray, a: np.ndarray, slots: int, origin: float = 0.0) -> SlotTable:
    """Tabulate the weights and GTE of a grid (the same arithmetic as the single-point grid)."""
    c = stage_fractions(a)
    w = np.empty((slots, c.size, gte.shape[1]))
    e = np.empty((slots, c.size, 3))
    scratch = GridArrays(w, e, *cache_arrays(slots, c.size), np.zeros((c.size, c.size)), np.zeros(c.size))
    fill_grid(origin, _TWO_PI / slots, c, gte, gte_rate, scratch)
    return SlotTable(slots, origin, w, e)


def grid_slots(teeth: int, omega: float, h: float) -> int:
    """Steps per mesh period ``G`` of a step ``h`` [s] at pinion speed ``omega`` [rad/s], or 0 when
    the step does not divide the mesh period (:func:`sbg_fmu.phase_grid.grid_divisor`, the rule of
    :func:`sbg_fmu.phase_grid.plan_phase`)."""
    return int(grid_divisor(teeth * omega * h))


@njit(cache=True, error_model="numpy")
def _plan(psi, delta, origin, slots):
    """``(slot0, psi0)`` of a start phase ``psi`` [rad] with phase step ``delta`` [rad] on the grid
    ``(slots, origin)`` (:func:`sbg_fmu.phase_grid.plan_phase`), or ``(-1, nan)`` when the call is
    not on that grid."""
    new_slots, new_origin, slot0, psi0, _ = plan_phase(psi, delta, slots, origin)
    if new_slots != slots or new_origin != origin:
        return -1, np.nan
    return slot0, psi0


@njit(cache=True, error_model="numpy")
def _lane_grid(l, table_w, table_e, lw):
    """Lane ``l``'s :class:`GridArrays`: the shared slot tables with its own caches and scratch."""
    return GridArrays(table_w, table_e, lw.cell[l], lw.cubic[l], lw.ha[l], lw.hb[l])


@njit(cache=True, error_model="numpy")
def _lane_workspace(l, lw):
    """Lane ``l``'s :class:`sbg_fmu.integrator.Workspace` (slices of ``lw.work``)."""
    ws = lw.work
    return Workspace(ws.k[l], ws.y_stage[l], ws.y_try[l], ws.y_end[l], ws.y_cross[l], ws.y_keep[l], ws.w[l],
                     ws.dw[l], ws.kv[l], ws.v_stage[l], ws.v_end[l], ws.grad[l], ws.v_none[l])


@njit(cache=True, error_model="numpy")
def _lane_start(l, yl, h, p, origin, slots):
    """Lane ``l`` at its prescribed speed (``yl[3]``) and where its call of step ``h`` [s] starts on
    the grid: ``(slot0, psi0)`` of :func:`_plan` (``slot0 < 0``: not on the grid)."""
    yl[3] = p[l, P_OMEGA]
    return _plan(p[l, P_N_P] * yl[2], p[l, P_N_P] * p[l, P_OMEGA] * h, origin, slots)


@njit(cache=True, error_model="numpy")
def _lane_call(l, y, h, n_steps, p, table_w, table_e, origin, spacing, tables, method, lw):
    """One ``Model.advance`` of lane ``l``: plan the start phase, then ``advance_grid``; status."""
    yl = y[l]
    slot0, psi0 = _lane_start(l, yl, h, p, origin, table_w.shape[0])
    if slot0 < 0:
        return OFF_GRID
    grid = _lane_grid(l, table_w, table_e, lw)
    work = _lane_workspace(l, lw)
    return advance_grid(yl, h, n_steps, GridPlan(slot0, psi0, spacing, origin), p[l], tables, method, grid, work,
                        lw.stats[l])


@njit(cache=True, error_model="numpy")
def _interval(l, y, h, n_steps, p, table_w, table_e, origin, spacing, tables, method, lw, bound):
    """One interval of lane ``l`` (fresh statistics, then :func:`_lane_call`) and its status."""
    reset_statistics(lw.stats[l])
    s = _lane_call(l, y, h, n_steps, p, table_w, table_e, origin, spacing, tables, method, lw)
    if s == OK and not _bounded(lw.stats[l], bound, p[l, P_B]):
        s = DIVERGED
    return s


@njit(cache=True, error_model="numpy")
def advance_lanes(lanes, y, h, n_steps, p, table_w, table_e, origin, spacing, tables, method, lw, bound, status):
    """Advance each lane ``l`` in ``lanes`` by one interval of ``n_steps[l]`` steps of ``h[l]`` [s].

    Parameters
    ----------
    lanes : int64 array
        Lane indices to advance (rows of ``y``, ``p``, ``h``, ``n_steps`` and ``lw``).
    y : (n_lanes, 4) float array
        States ``[lambda, lambda_dot, phi_p, omega_p]`` [m, m/s, rad, rad/s], updated in place.
    p : (n_lanes, N_PARAMS) float array
        Parameter vectors (``sbg_fmu.equations`` layout).
    table_w, table_e, origin, spacing
        The shared :class:`SlotTable` (``spacing = 2 pi / G``).
    tables, method : sbg_fmu.equations.MeshTables, sbg_fmu.integrator.Method
        ``tables`` and ``method`` of :meth:`sbg_fmu.Model.kernel_arrays`.
    lw : LaneWork
    bound : float
        ``|lambda / b|`` above which a lane is stopped as diverged [-].
    status : (n_lanes,) int64 array
        Written for the lanes advanced: :data:`OK`, :data:`DIVERGED`, :data:`OFF_GRID`.

    ``lw.stats[l]`` holds the interval's statistics (:mod:`sbg_fmu.integrator` layout, SI units).
    """
    for i in range(lanes.shape[0]):
        l = lanes[i]
        status[l] = _interval(l, y, h[l], n_steps[l], p, table_w, table_e, origin, spacing, tables, method, lw,
                              bound)


@njit(cache=True, error_model="numpy")
def _record_period(l, yl, h, steps, p, table_w, table_e, origin, spacing, tables, method, lw, ref, ends):
    """One recorded mesh period of lane ``l`` (one ``Model.advance`` plan, integrated step by step):
    ``lw.stats[l]`` holds its statistics; ``lambda - ref`` at every step end, its square and the
    count are added to ``ends[0:3]`` [m, m^2, -]. Returns the status."""
    reset_statistics(lw.stats[l])
    slot0, psi0 = _lane_start(l, yl, h, p, origin, table_w.shape[0])
    if slot0 < 0:
        return OFF_GRID
    grid = _lane_grid(l, table_w, table_e, lw)
    work = _lane_workspace(l, lw)
    j = slot0
    for n in range(steps):
        # psi0 + n spacing is the phase advance_grid itself uses at step n of one call
        if advance_grid(yl, h, 1, GridPlan(j, psi0 + n * spacing, spacing, origin), p[l], tables, method,
                        grid, work, lw.stats[l]) != 0:
            yl[2] = (psi0 + steps * spacing) / p[l, P_N_P]
            return DIVERGED
        j = j + 1 if j + 1 < table_w.shape[0] else 0
        ends[0] += yl[0] - ref
        ends[1] += (yl[0] - ref) * (yl[0] - ref)
        ends[2] += 1.0
    # the plan of a whole-period call ends at psi0 + steps spacing, as advance_grid sets it
    yl[2] = (psi0 + steps * spacing) / p[l, P_N_P]
    return OK


@njit(cache=True, error_model="numpy")
def _start_record(l, y, p, acc):
    """Empty lane ``l``'s record accumulators; its reference ``lambda_ref`` is the start value [m]."""
    acc[l, :] = 0.0
    acc[l, AC_MIN] = np.inf
    acc[l, AC_MAX] = -np.inf
    acc[l, AC_REF] = y[l, 0]
    return y[l, 0]


@njit(cache=True, error_model="numpy")
def _add_period(a, sum_sq, lo, hi, t_sep, t_back, time):
    """Add one recorded period's statistics to a lane's accumulators ``a`` (:data:`N_ACC`)."""
    a[AC_SUM_SQ] += sum_sq
    a[AC_MIN] = min(a[AC_MIN], lo)
    a[AC_MAX] = max(a[AC_MAX], hi)
    a[AC_T_SEP] += t_sep
    a[AC_T_BACK] += t_back
    a[AC_TIME] += time


@njit(cache=True, error_model="numpy")
def _bounded(st, bound, half_b):
    """Whether an interval's extremes of ``lambda`` stay within ``bound`` half backlashes (NaN: no)."""
    return max(-st[ST_MIN], st[ST_MAX]) <= bound * half_b


@njit(cache=True, error_model="numpy")
def _record_lane(l, y, h, steps, periods, p, table_w, table_e, origin, spacing, tables, method, lw, bound,
                 omega_n, poincare, acc):
    """Lane ``l``'s recorded periods (:func:`record_lanes`); returns its status."""
    half_b = p[l, P_B]
    yl = y[l]
    ref = _start_record(l, y, p, acc)
    for k in range(periods):
        s = _record_period(l, yl, h, steps, p, table_w, table_e, origin, spacing, tables, method, lw, ref,
                           acc[l, AC_SUM_END:AC_N_END + 1])
        if s != OK:
            return s
        st = lw.stats[l]
        if not _bounded(st, bound, half_b):
            return DIVERGED
        _add_period(acc[l], st[ST_SUM_SQ], st[ST_MIN], st[ST_MAX], st[ST_T_SEP], st[ST_T_BACK], steps * h)
        poincare[l, k, 0] = yl[0] / half_b
        poincare[l, k, 1] = yl[1] / (half_b * omega_n[l])
    return OK


@njit(cache=True, error_model="numpy")
def record_lanes(lanes, y, h, steps, periods, p, table_w, table_e, origin, spacing, tables, method, lw, bound,
                 omega_n, poincare, acc, status):
    """Advance each lane by ``periods`` mesh periods of ``steps[l]`` steps of ``h[l]``, sampling.

    Each mesh period is one ``Model.advance`` (one plan), integrated step by
    step so that ``lambda`` at every step end enters the sample statistics.
    Per lane ``poincare[l, k] = (lambda / b, lambda_dot / (b omega_n[l]))`` at the
    end of period ``k`` (Eq. 10 units); ``acc[l]`` (:data:`N_ACC`) accumulates
    ``int lambda^2 dt`` [m^2 s], min and max of ``lambda`` [m], separated and
    backside time [s], the reference ``lambda_ref`` (the start value) [m], the
    sums of ``lambda - lambda_ref`` and its square over step ends [m, m^2]
    (shifted, so that the variance does not cancel), their count and the
    recorded time [s]. A lane whose ``|lambda/b|``
    exceeds ``bound`` in a period stops there with :data:`DIVERGED`.
    """
    for i in range(lanes.shape[0]):
        l = lanes[i]
        status[l] = _record_lane(l, y, h[l], steps[l], periods, p, table_w, table_e, origin, spacing, tables,
                                 method, lw, bound, omega_n, poincare, acc)


class SettleWork(NamedTuple):
    """Per-lane arrays of the early end of the transient (:mod:`sbg_fmu.settle`).

    ``z`` (n_lanes, settle.BUFFER, 2): the last returns ``(lambda, lambda_dot)`` [m, m/s];
    ``pstats`` (n_lanes, MAX_PERIOD, settle.N_PS) and ``pstate`` (n_lanes, MAX_PERIOD, 2): the
    statistics and end state of each recorded period of a settled lane. Written per lane:
    ``period`` (the settled period P, 0: not settled), ``transient`` (mesh periods of the transient
    integrated) and ``bound`` (the error bound of :func:`sbg_fmu.settle.settled_period` [b]).
    """

    z: np.ndarray
    pstats: np.ndarray
    pstate: np.ndarray
    period: np.ndarray
    transient: np.ndarray
    bound: np.ndarray
    keep_z: np.ndarray
    keep: np.ndarray


def settle_work(n_lanes: int) -> SettleWork:
    """Fresh :class:`SettleWork` for ``n_lanes`` lanes (``keep_z``, ``keep``: where a lane made its
    first extrapolation jump -- returns, state, statistics, position in the transient)."""
    m = settle.MAX_PERIOD
    return SettleWork(np.zeros((n_lanes, settle.BUFFER, 2)), np.zeros((n_lanes, m, settle.N_PS)),
                      np.zeros((n_lanes, m, 2)), np.zeros(n_lanes, dtype=np.int64),
                      np.zeros(n_lanes, dtype=np.int64), np.full(n_lanes, np.inf),
                      np.zeros((n_lanes, settle.BUFFER, 2)), np.zeros((n_lanes, 9 + N_STATS)))


@njit(cache=True, error_model="numpy")
def _dry_call(l, yl, h, n_steps, p, origin, slots, spacing):
    """The phase bookkeeping of one ``Model.advance`` call of ``n_steps`` steps of ``h`` [s] without
    the integration: ``y[2]`` becomes what the call would leave there. False when not on the grid."""
    slot0, psi0 = _lane_start(l, yl, h, p, origin, slots)
    if slot0 < 0:
        return False
    yl[2] = (psi0 + n_steps * spacing) / p[l, P_N_P]
    return True


@njit(cache=True, error_model="numpy")
def _whole_transient(l, y, chunk_steps, chunk_h, p, table_w, table_e, origin, spacing, tables, method, lw, bound,
                     sw):
    """Lane ``l``'s transient intervals as whole calls (:func:`_interval`), stopping at the first that
    does not end :data:`OK`; ``sw.transient[l]`` counts the mesh periods of those that did (the lane
    has not settled: ``sw.period[l] = 0``). Returns the status."""
    sw.period[l] = 0
    sw.bound[l] = np.inf
    sw.transient[l] = 0
    for c in range(chunk_steps.shape[1]):
        s = _interval(l, y, chunk_h[l, c], chunk_steps[l, c], p, table_w, table_e, origin, spacing, tables,
                      method, lw, bound)
        if s != OK:
            return s
        sw.transient[l] += chunk_steps[l, c] // table_w.shape[0]
    return OK


@njit(cache=True, error_model="numpy")
def _settling_transient(l, y, chunk_steps, chunk_h, p, table_w, table_e, origin, spacing, tables, method, lw,
                        bound, omega_n, tol, max_period, max_jumps, sw):
    """Lane ``l``'s transient intervals, ended early once it has settled on a periodic orbit.

    Each interval (one ``Model.advance`` plan) is integrated one mesh period at a time with
    :func:`sbg_fmu.phase_grid.advance_grid_span`, so that, until it settles, the lane's states are
    those of the whole-interval calls bit for bit. After every period the return enters
    :func:`sbg_fmu.settle.settled_period`; when it reports a period P after ``k`` of the
    transient's ``T`` periods, the state becomes the stored return of the orbit point the lane
    would reach after ``T`` periods (``z_{k - P + ((T - k) mod P)}``, or ``z_k``), and the phase
    that of the remaining calls (:func:`_dry_call`). Until then, up to ``max_jumps`` times, a run
    whose returns approach a periodic orbit in the linear regime jumps to the orbit's extrapolated
    fixed point (:func:`sbg_fmu.settle.extrapolated_orbit`) and integrates on from there, with the
    test on fresh returns only. A run that has not settled :data:`sbg_fmu.settle.VERIFY_PERIODS`
    periods after its first jump (or by the end of the transient) is put back to where it made that
    jump and continues without jumps: a point that does not settle is then bit for bit the
    whole-interval calls' point. Writes ``sw.period[l]``, ``sw.transient[l]`` and ``sw.bound[l]``;
    returns the status.
    """
    yl = y[l]
    slots = table_w.shape[0]
    half_b = p[l, P_B]
    s0, s1 = 1.0 / half_b, 1.0 / (half_b * omega_n[l])
    z, keep_z, keep = sw.z[l], sw.keep_z[l], sw.keep[l]
    nb = z.shape[0]
    n_chunks = chunk_steps.shape[1]
    total = 0
    for c in range(n_chunks):
        total += chunk_steps[l, c] // slots
    sw.period[l] = 0
    sw.bound[l] = np.inf
    sw.transient[l] = total
    for c in range(n_chunks):
        if chunk_steps[l, c] % slots != 0:  # not whole mesh periods: the intervals as whole calls
            return _whole_transient(l, y, chunk_steps, chunk_h, p, table_w, table_e, origin, spacing, tables,
                                    method, lw, bound, sw)
    count, done = 0, 0
    jumps, jump_period, jump_rho, first_jump = 0, 0, 0.0, -1
    c, q = 0, 0
    slot0, psi0 = 0, 0.0
    while c < n_chunks:
        n_c, h_c = chunk_steps[l, c], chunk_h[l, c]
        if q == 0:
            reset_statistics(lw.stats[l])
            slot0, psi0 = _lane_start(l, yl, h_c, p, origin, slots)
            if slot0 < 0:
                return OFF_GRID
        grid = _lane_grid(l, table_w, table_e, lw)
        work = _lane_workspace(l, lw)
        plan = GridPlan(slot0, psi0, spacing, origin)
        if advance_grid_span(yl, h_c, q * slots, slots, plan, p[l], tables, method, grid, work, lw.stats[l]) != 0:
            return DIVERGED
        done += 1
        z[count % nb, 0] = yl[0]
        z[count % nb, 1] = yl[1]
        count += 1
        period, err = settle.settled_period(z, count, max_period, tol, s0, s1, jump_period, jump_rho)
        if period > 0:
            if not _bounded(lw.stats[l], bound, half_b):
                return DIVERGED
            sw.period[l], sw.transient[l], sw.bound[l] = period, done, err
            # the phase the whole calls would leave: this interval's end, then the others'
            yl[2] = (psi0 + n_c * spacing) / p[l, P_N_P]
            for c2 in range(c + 1, n_chunks):
                if not _dry_call(l, yl, chunk_h[l, c2], chunk_steps[l, c2], p, origin, slots, spacing):
                    return OFF_GRID
            shift = (total - done) % period
            n = count if shift == 0 else count + shift - period
            yl[0] = z[(n - 1) % nb, 0]
            yl[1] = z[(n - 1) % nb, 1]
            return OK
        q += 1
        last = q == n_c // slots
        if jumps > 0 and first_jump >= 0 and (done - first_jump >= settle.VERIFY_PERIODS
                                               or (last and c == n_chunks - 1)):
            # no settlement after the jumps: back to the first jump, on without jumps
            for i in range(4):
                yl[i] = keep[i]
            for i in range(N_STATS):
                lw.stats[l, i] = keep[4 + i]
            for i in range(nb):
                z[i, 0] = keep_z[i, 0]
                z[i, 1] = keep_z[i, 1]
            count, done = int(keep[4 + N_STATS]), first_jump
            c, q = int(keep[5 + N_STATS]), int(keep[6 + N_STATS])
            slot0, psi0 = int(keep[7 + N_STATS]), keep[8 + N_STATS]
            jumps, jump_period, jump_rho, first_jump = max_jumps, 0, 0.0, -1
            continue
        if jumps < max_jumps:
            target = sw.pstate[l, 0]  # scratch until the record
            jp, jr = settle.extrapolated_orbit(z, count, max_period, s0, s1, target)
            if jp > 0:
                if jumps == 0:  # keep where the first jump was made
                    for i in range(4):
                        keep[i] = yl[i]
                    for i in range(N_STATS):
                        keep[4 + i] = lw.stats[l, i]
                    for i in range(nb):
                        keep_z[i, 0] = z[i, 0]
                        keep_z[i, 1] = z[i, 1]
                    # resume at the next period: the next interval's first one after an interval's last
                    keep[4 + N_STATS], keep[5 + N_STATS], keep[6 + N_STATS] = count, c + 1 if last else c, \
                        0 if last else q
                    keep[7 + N_STATS], keep[8 + N_STATS] = slot0, psi0
                    first_jump = done
                yl[0] = target[0]
                yl[1] = target[1]
                jump_period, jump_rho = jp, jr
                count = 0  # the returns before the jump are not this trajectory's
                jumps += 1
        if last:
            if not _bounded(lw.stats[l], bound, half_b):
                return DIVERGED
            c += 1
            q = 0
    return OK


@njit(cache=True, error_model="numpy")
def _settled_record(l, y, h, steps, periods, p, table_w, table_e, origin, spacing, tables, method, lw, bound,
                    omega_n, poincare, acc, sw):
    """The record of a lane settled on a ``P = sw.period[l]``-periodic orbit: ``P`` periods integrated
    as :func:`_record_lane` does, the other ``periods - P`` their repetition (period ``m`` of the
    record is period ``m mod P``: statistics, Poincaré sample and end state), with the phase of the
    calls they stand for. Returns the status."""
    half_b = p[l, P_B]
    yl = y[l]
    period = sw.period[l]
    ref = _start_record(l, y, p, acc)
    for m in range(period):
        ps = sw.pstats[l, m]
        ps[settle.PS_SUM_END] = 0.0
        ps[settle.PS_SUM_SQ_END] = 0.0
        ps[settle.PS_N_END] = 0.0
        s = _record_period(l, yl, h, steps, p, table_w, table_e, origin, spacing, tables, method, lw, ref,
                           ps[settle.PS_SUM_END:settle.PS_N_END + 1])
        if s != OK:
            return s
        st = lw.stats[l]
        if not _bounded(st, bound, half_b):
            return DIVERGED
        ps[settle.PS_SUM_SQ] = st[ST_SUM_SQ]
        ps[settle.PS_MIN] = st[ST_MIN]
        ps[settle.PS_MAX] = st[ST_MAX]
        ps[settle.PS_T_SEP] = st[ST_T_SEP]
        ps[settle.PS_T_BACK] = st[ST_T_BACK]
        sw.pstate[l, m, 0] = yl[0]
        sw.pstate[l, m, 1] = yl[1]
    slots = table_w.shape[0]
    for m in range(periods):
        q = m % period
        ps = sw.pstats[l, q]
        _add_period(acc[l], ps[settle.PS_SUM_SQ], ps[settle.PS_MIN], ps[settle.PS_MAX], ps[settle.PS_T_SEP],
                    ps[settle.PS_T_BACK], steps * h)
        acc[l, AC_SUM_END] += ps[settle.PS_SUM_END]
        acc[l, AC_SUM_SQ_END] += ps[settle.PS_SUM_SQ_END]
        acc[l, AC_N_END] += ps[settle.PS_N_END]
        poincare[l, m, 0] = sw.pstate[l, q, 0] / half_b
        poincare[l, m, 1] = sw.pstate[l, q, 1] / (half_b * omega_n[l])
        if m >= period and not _dry_call(l, yl, h, steps, p, origin, slots, spacing):
            return OFF_GRID
    last = (periods - 1) % period
    yl[0] = sw.pstate[l, last, 0]
    yl[1] = sw.pstate[l, last, 1]
    return OK


@njit(cache=True, error_model="numpy")
def sweep_step_lanes(lanes, y, chunk_steps, chunk_h, steps, h, periods, p, table_w, table_e, origin, spacing,
                     tables, method, lw, bound, omega_n, poincare, acc, status, settle_tol, max_jumps, sw):
    """A whole sweep point of each lane in one call: the transient intervals, then the recorded periods.

    Lane ``l`` makes the intervals ``chunk_steps[l, c]`` steps of ``chunk_h[l, c]`` [s] for
    ``c = 0, 1, ...`` (as :func:`advance_lanes`, one call each), stopping at the first that does
    not end :data:`OK`; then, if all did, ``periods`` recorded mesh periods of ``steps[l]`` steps
    of ``h[l]`` (as :func:`record_lanes`). With ``settle_tol <= 0`` this is the same arithmetic as
    those calls made one after the other (tested bit for bit), with one compiled call per sweep
    point instead of one per interval. With ``settle_tol > 0`` a lane that settles on a P-periodic
    orbit (:mod:`sbg_fmu.settle`, periods up to ``min(64, periods)``, error bound ``settle_tol``
    [b]) ends its transient there and integrates P recorded periods only
    (:func:`_settling_transient`, :func:`_settled_record`); a lane that does not settle gives
    the same results as with ``settle_tol <= 0``, bit for bit, unless it made one of its up to
    ``max_jumps`` extrapolation jumps (:func:`_settling_transient`). ``sw`` (:class:`SettleWork`)
    receives per lane the settled period, the transient periods integrated and the bound.
    """
    max_period = min(settle.MAX_PERIOD, periods)
    for i in range(lanes.shape[0]):
        l = lanes[i]
        s = OK
        if settle_tol > 0.0:
            s = _settling_transient(l, y, chunk_steps, chunk_h, p, table_w, table_e, origin, spacing, tables,
                                    method, lw, bound, omega_n, settle_tol, max_period, max_jumps, sw)
        else:
            s = _whole_transient(l, y, chunk_steps, chunk_h, p, table_w, table_e, origin, spacing, tables, method,
                                 lw, bound, sw)
        if s == OK:
            if sw.period[l] > 0:
                s = _settled_record(l, y, h[l], steps[l], periods, p, table_w, table_e, origin, spacing, tables,
                                    method, lw, bound, omega_n, poincare, acc, sw)
            else:
                s = _record_lane(l, y, h[l], steps[l], periods, p, table_w, table_e, origin, spacing, tables,
                                 method, lw, bound, omega_n, poincare, acc)
        status[l] = s


def check_parameters(p: np.ndarray) -> None:
    """``p`` must be a C-contiguous (n_lanes, N_PARAMS) float array."""
    if p.ndim != 2 or p.shape[1] != N_PARAMS or not p.flags.c_contiguous:
        raise ValueError(f"`p` must be a C-contiguous (n_lanes, {N_PARAMS}) array, got shape {p.shape}")
