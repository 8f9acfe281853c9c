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
compiled call per communication interval instead of one Python call per lane
(a whole sweep point in one call: :mod:`sbg_fmu.lane_sweep`). The kernels take
the lanes as one :class:`Lanes` (states, parameters, status, the shared
:class:`SlotTable`, mesh tables and method, the per-lane :class:`LaneWork`).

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

from . import integrator
from .equations import P_B, P_N_P, P_OMEGA, MeshTables
from .integrator import N_STATS, ST_MAX, ST_MIN, ST_SUM_SQ, ST_T_BACK, ST_T_SEP, Method, Workspace, reset_statistics
from .phase_grid import (GridArrays, GridPlan, advance_grid, cache_arrays, fill_grid, grid_divisor, plan_phase,
                         stage_fractions)

OK, DIVERGED, OFF_GRID = 0, 1, 2
"""Lane status codes: integrated; state turned non-finite (or exceeded the bound); not on the grid."""
_TWO_PI = 2.0 * math.pi

# Record accumulator layout (``Record.acc``), per lane.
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
    """Shared slot tables of a grid of ``slots`` steps per mesh period ``G`` with origin ``origin`` [rad]
    and slot spacing ``spacing = 2 pi / G`` [rad]: harmonic weights ``w`` (G, S, 2s+1) and ``e``
    (G, S, 3): GTE of both flanks [m] and the drive flank's GTE slope [m/rad]
    (:func:`sbg_fmu.phase_grid.fill_grid`)."""

    slots: int
    origin: float
    spacing: float
    w: np.ndarray
    e: np.ndarray


def slot_table(gte: np.ndarray, gte_rate: np.ndarray, a: np.ndarray, slots: int, origin: float = 0.0) -> SlotTable:
    """Tabulate the weights and GTE of a grid (the same arithmetic as the single-point grid)."""
    c = stage_fractions(a)
    w = np.empty((slots, c.size, gte.shape[1]))
    e = np.empty((slots, c.size, 3))
    spacing = _TWO_PI / slots
    scratch = GridArrays(w, e, *cache_arrays(slots, c.size), np.zeros((c.size, c.size)), np.zeros(c.size))
    fill_grid(origin, spacing, c, gte, gte_rate, scratch)
    return SlotTable(slots, origin, spacing, w, e)


class Lanes(NamedTuple):
    """The lanes of a compiled call and what they share.

    Attributes
    ----------
    y : numpy.ndarray, shape (n_lanes, 4)
        States ``[lambda, lambda_dot, phi_p, omega_p]`` [m, m/s, rad, rad/s], updated in place.
    p : numpy.ndarray, shape (n_lanes, N_PARAMS)
        Parameter vectors (``sbg_fmu.equations`` layout).
    status : numpy.ndarray of int64, shape (n_lanes,)
        Written for the lanes advanced: :data:`OK`, :data:`DIVERGED`, :data:`OFF_GRID`.
    table : SlotTable
        The shared slot tables (:func:`slot_table`).
    tables, method : sbg_fmu.equations.MeshTables, sbg_fmu.integrator.Method
        ``tables`` and ``method`` of :meth:`sbg_fmu.Model.kernel_arrays`.
    work : LaneWork
        Per-lane caches and scratch; ``work.stats[l]`` holds lane ``l``'s last interval's statistics
        (:mod:`sbg_fmu.integrator` layout, SI units).
    bound : float
        ``|lambda / b|`` above which a lane is stopped as diverged [-].
    """

    y: np.ndarray
    p: np.ndarray
    status: np.ndarray
    table: SlotTable
    tables: MeshTables
    method: Method
    work: LaneWork
    bound: float


class Record(NamedTuple):
    """What the recorded mesh periods of the lanes write (:func:`record_lanes`).

    ``omega_n`` (n_lanes,): the normalising frequency of each lane [rad/s] (Eq. 10 units);
    ``poincare`` (n_lanes, periods, 2): ``(lambda / b, lambda_dot / (b omega_n))`` at the end of
    each recorded period; ``acc`` (n_lanes, :data:`N_ACC`): the accumulators (``AC_*`` columns).
    """

    omega_n: np.ndarray
    poincare: np.ndarray
    acc: np.ndarray


def grid_slots(teeth: int, omega: float, h: float) -> int:
    """Steps per mesh period ``G`` of a step ``h`` [s] at pinion speed ``omega`` [rad/s], or 0 when
    the step does not divide the mesh period (:func:`sbg_fmu.phase_grid.grid_divisor`, the rule of
    :func:`sbg_fmu.phase_grid.plan_phase`)."""
    return int(grid_divisor(teeth * omega * h))


@njit(cache=True, error_model="numpy")
def _plan(psi, delta, table):
    """``(slot0, psi0)`` of a start phase ``psi`` [rad] with phase step ``delta`` [rad] on the grid
    of a :class:`SlotTable` (:func:`sbg_fmu.phase_grid.plan_phase`), or ``(-1, nan)`` when the call
    is not on that grid."""
    new_slots, new_origin, slot0, psi0, _ = plan_phase(psi, delta, table.slots, table.origin)
    if new_slots != table.slots or new_origin != table.origin:
        return -1, np.nan
    return slot0, psi0


@njit(cache=True, error_model="numpy")
def lane_grid(l, lanes):
    """Lane ``l``'s :class:`GridArrays`: the shared slot tables with its own caches and scratch."""
    lw = lanes.work
    return GridArrays(lanes.table.w, lanes.table.e, lw.cell[l], lw.cubic[l], lw.ha[l], lw.hb[l])


@njit(cache=True, error_model="numpy")
def lane_workspace(l, lanes):
    """Lane ``l``'s :class:`sbg_fmu.integrator.Workspace` (slices of ``lanes.work.work``)."""
    ws = lanes.work.work
    return Workspace(ws.k[l], ws.y_stage[l], ws.y_try[l], ws.y_end[l], ws.y_cross[l], ws.y_keep[l], ws.w[l],
                     ws.dw[l], ws.kv[l], ws.v_stage[l], ws.v_end[l], ws.grad[l], ws.v_none[l])


@njit(cache=True, error_model="numpy")
def lane_start(l, lanes, h):
    """Lane ``l`` at its prescribed speed and where its call of step ``h`` [s] starts on the grid:
    ``(slot0, psi0)`` of :func:`_plan` (``slot0 < 0``: not on the grid)."""
    yl, pl = lanes.y[l], lanes.p[l]
    yl[3] = pl[P_OMEGA]
    return _plan(pl[P_N_P] * yl[2], pl[P_N_P] * pl[P_OMEGA] * h, lanes.table)


@njit(cache=True, error_model="numpy")
def _lane_call(l, lanes, h, n_steps):
    """One ``Model.advance`` of lane ``l``: plan the start phase, then ``advance_grid``; status."""
    slot0, psi0 = lane_start(l, lanes, h)
    if slot0 < 0:
        return OFF_GRID
    plan = GridPlan(slot0, psi0, lanes.table.spacing, lanes.table.origin)
    return advance_grid(lanes.y[l], h, n_steps, plan, lanes.p[l], lanes.tables, lanes.method, lane_grid(l, lanes),
                        lane_workspace(l, lanes), lanes.work.stats[l])


@njit(cache=True, error_model="numpy")
def bounded(l, lanes):
    """Whether lane ``l``'s last interval's extremes of ``lambda`` stay within ``lanes.bound`` half
    backlashes (NaN: no)."""
    st = lanes.work.stats[l]
    return max(-st[ST_MIN], st[ST_MAX]) <= lanes.bound * lanes.p[l, P_B]


@njit(cache=True, error_model="numpy")
def interval(l, lanes, h, n_steps):
    """One interval of lane ``l`` (fresh statistics, then :func:`_lane_call`) and its status."""
    reset_statistics(lanes.work.stats[l])
    s = _lane_call(l, lanes, h, n_steps)
    if s == OK and not bounded(l, lanes):
        s = DIVERGED
    return s


@njit(cache=True, error_model="numpy")
def advance_lanes(members, lanes, h, n_steps):
    """Advance each lane ``l`` in ``members`` (int64 array of lane indices) by one interval of
    ``n_steps[l]`` steps of ``h[l]`` [s] (one ``Model.advance`` each) and write ``lanes.status[l]``.

    ``lanes`` is a :class:`Lanes`; ``lanes.work.stats[l]`` holds the interval's statistics.
    """
    for i in range(members.shape[0]):
        l = members[i]
        lanes.status[l] = interval(l, lanes, h[l], n_steps[l])


@njit(cache=True, error_model="numpy")
def dry_call(l, lanes, h, n_steps):
    """The phase bookkeeping of one ``Model.advance`` call of ``n_steps`` steps of ``h`` [s] without
    the integration: ``y[2]`` becomes what the call would leave there. False when not on the grid."""
    slot0, psi0 = lane_start(l, lanes, h)
    if slot0 < 0:
        return False
    lanes.y[l, 2] = (psi0 + n_steps * lanes.table.spacing) / lanes.p[l, P_N_P]
    return True


@njit(cache=True, error_model="numpy")
def record_period(l, lanes, h, steps, ref, ends):
    """One recorded mesh period of lane ``l`` (one ``Model.advance`` plan, integrated step by step):
    ``lanes.work.stats[l]`` holds its statistics; ``lambda - ref`` at every step end, its square and
    the count are added to ``ends[0:3]`` [m, m^2, -]. Returns the status."""
    reset_statistics(lanes.work.stats[l])
    slot0, psi0 = lane_start(l, lanes, h)
    if slot0 < 0:
        return OFF_GRID
    yl, pl, stats = lanes.y[l], lanes.p[l], lanes.work.stats[l]
    spacing, origin, slots = lanes.table.spacing, lanes.table.origin, lanes.table.slots
    grid = lane_grid(l, lanes)
    work = lane_workspace(l, lanes)
    j = slot0
    for n in range(steps):
        # psi0 + n spacing is the phase advance_grid itself uses at step n of one call
        if advance_grid(yl, h, 1, GridPlan(j, psi0 + n * spacing, spacing, origin), pl, lanes.tables, lanes.method,
                        grid, work, stats) != 0:
            yl[2] = (psi0 + steps * spacing) / pl[P_N_P]
            return DIVERGED
        j = j + 1 if j + 1 < slots else 0
        ends[0] += yl[0] - ref
        ends[1] += (yl[0] - ref) * (yl[0] - ref)
        ends[2] += 1.0
    # the plan of a whole-period call ends at psi0 + steps spacing, as advance_grid sets it
    yl[2] = (psi0 + steps * spacing) / pl[P_N_P]
    return OK


@njit(cache=True, error_model="numpy")
def start_record(l, lanes, acc):
    """Empty lane ``l``'s record accumulators; its reference ``lambda_ref`` is the start value [m]."""
    acc[l, :] = 0.0
    acc[l, AC_MIN] = np.inf
    acc[l, AC_MAX] = -np.inf
    acc[l, AC_REF] = lanes.y[l, 0]
    return lanes.y[l, 0]


@njit(cache=True, error_model="numpy")
def add_period(a, sum_sq, lo, hi, t_sep, t_back, time):
    """Add one recorded period's statistics to a lane's accumulators ``a`` (:data:`N_ACC`)."""
    a[AC_SUM_SQ] += sum_sq
    a[AC_MIN] = min(a[AC_MIN], lo)
    a[AC_MAX] = max(a[AC_MAX], hi)
    a[AC_T_SEP] += t_sep
    a[AC_T_BACK] += t_back
    a[AC_TIME] += time


@njit(cache=True, error_model="numpy")
def poincare_sample(l, lanes, record, k, lam, rate):
    """``record.poincare[l, k] = (lambda / b, lambda_dot / (b omega_n))`` (Eq. 10 units) of an
    end state ``(lam, rate)`` [m, m/s]."""
    half_b = lanes.p[l, P_B]
    record.poincare[l, k, 0] = lam / half_b
    record.poincare[l, k, 1] = rate / (half_b * record.omega_n[l])


@njit(cache=True, error_model="numpy")
def record_lane(l, lanes, h, steps, periods, record):
    """Lane ``l``'s recorded periods (:func:`record_lanes`); returns its status."""
    yl = lanes.y[l]
    acc = record.acc
    ref = start_record(l, lanes, acc)
    for k in range(periods):
        s = record_period(l, lanes, h, steps, ref, acc[l, AC_SUM_END:AC_N_END + 1])
        if s != OK:
            return s
        if not bounded(l, lanes):
            return DIVERGED
        st = lanes.work.stats[l]
        add_period(acc[l], st[ST_SUM_SQ], st[ST_MIN], st[ST_MAX], st[ST_T_SEP], st[ST_T_BACK], steps * h)
        poincare_sample(l, lanes, record, k, yl[0], yl[1])
    return OK


@njit(cache=True, error_model="numpy")
def record_lanes(members, lanes, h, steps, periods, record):
    """Advance each lane ``l`` in ``members`` by ``periods`` mesh periods of ``steps[l]`` steps of
    ``h[l]`` [s], sampling into the :class:`Record` ``record``; writes ``lanes.status[l]``.

    Each mesh period is one ``Model.advance`` (one plan), integrated step by
    step so that ``lambda`` at every step end enters the sample statistics.
    Per lane ``record.poincare[l, k]`` is the Poincaré sample at the end of
    period ``k``; ``record.acc[l]`` (:data:`N_ACC`) accumulates
    ``int lambda^2 dt`` [m^2 s], min and max of ``lambda`` [m], separated and
    backside time [s], the reference ``lambda_ref`` (the start value) [m], the
    sums of ``lambda - lambda_ref`` and its square over step ends [m, m^2]
    (shifted, so that the variance does not cancel), their count and the
    recorded time [s]. A lane whose ``|lambda/b|``
    exceeds ``lanes.bound`` in a period stops there with :data:`DIVERGED`.
    """
    for i in range(members.shape[0]):
        l = members[i]
        lanes.status[l] = record_lane(l, lanes, h[l], steps[l], periods, record)
