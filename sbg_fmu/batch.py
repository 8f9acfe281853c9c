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
phase is planned as :meth:`sbg_fmu.phase_grid.PhaseGrid.plan` does: the phase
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
from .equations import N_PARAMS, P_B, P_N_P, P_OMEGA
from .integrator import N_STATS, ST_MAX, ST_MIN, ST_SUM_SQ, ST_T_BACK, ST_T_SEP, Workspace, reset_statistics
from .phase_grid import GridArrays, GridPlan, advance_grid, fill_grid, grid_divisor, plan_phase, stage_fractions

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
    return LaneWork(np.full((n_lanes, slots, stages, 2), -1, dtype=np.int64),
                    np.zeros((n_lanes, slots, stages, 2, 5)), np.zeros((n_lanes, stages, stages)),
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
    scratch = GridArrays(w, e, np.empty((slots, c.size, 2), dtype=np.int64), np.zeros((slots, c.size, 2, 5)),
                         np.zeros((c.size, c.size)), np.zeros(c.size))
    fill_grid(origin, _TWO_PI / slots, c, gte, gte_rate, scratch)
    return SlotTable(slots, origin, w, e)


def grid_slots(teeth: int, omega: float, h: float) -> int:
    """Steps per mesh period ``G`` of a step ``h`` [s] at pinion speed ``omega`` [rad/s], or 0 when
    the step does not divide the mesh period (:func:`sbg_fmu.phase_grid.grid_divisor`, the rule of
    :meth:`PhaseGrid.plan`)."""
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
    return advance_grid(yl, h, n_steps, GridPlan(slot0, psi0, spacing), p[l], tables, method, grid, work,
                        lw.stats[l])


@njit(cache=True, error_model="numpy")
def _interval(l, y, h, n_steps, p, table_w, table_e, origin, spacing, tables, method, lw, bound):
    """One interval of lane ``l`` (fresh statistics, then :func:`_lane_call`) and its status."""
    reset_statistics(lw.stats[l])
    s = _lane_call(l, y, h, n_steps, p, table_w, table_e, origin, spacing, tables, method, lw)
    if s == OK and not max(-lw.stats[l, ST_MIN], lw.stats[l, ST_MAX]) <= bound * p[l, P_B]:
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
def _record_lane(l, y, h, steps, periods, p, table_w, table_e, origin, spacing, tables, method, lw, bound,
                 omega_n, poincare, acc):
    """Lane ``l``'s recorded periods (:func:`record_lanes`); returns its status."""
    acc[l, :] = 0.0
    acc[l, AC_MIN] = np.inf
    acc[l, AC_MAX] = -np.inf
    half_b = p[l, P_B]
    yl = y[l]
    ref = yl[0]
    acc[l, AC_REF] = ref
    for k in range(periods):
        reset_statistics(lw.stats[l])
        slot0, psi0 = _lane_start(l, yl, h, p, origin, table_w.shape[0])
        if slot0 < 0:
            return OFF_GRID
        grid = _lane_grid(l, table_w, table_e, lw)
        work = _lane_workspace(l, lw)
        j = slot0
        for n in range(steps):
            # psi0 + n spacing is the phase advance_grid itself uses at step n of one call
            if advance_grid(yl, h, 1, GridPlan(j, psi0 + n * spacing, spacing), p[l], tables, method,
                            grid, work, lw.stats[l]) != 0:
                yl[2] = (psi0 + steps * spacing) / p[l, P_N_P]
                return DIVERGED
            j = j + 1 if j + 1 < table_w.shape[0] else 0
            acc[l, AC_SUM_END] += yl[0] - ref
            acc[l, AC_SUM_SQ_END] += (yl[0] - ref) * (yl[0] - ref)
            acc[l, AC_N_END] += 1.0
        # the plan of a whole-period call ends at psi0 + steps spacing, as advance_grid sets it
        yl[2] = (psi0 + steps * spacing) / p[l, P_N_P]
        st = lw.stats[l]
        if not max(-st[ST_MIN], st[ST_MAX]) <= bound * half_b:
            return DIVERGED
        acc[l, AC_SUM_SQ] += st[ST_SUM_SQ]
        acc[l, AC_MIN] = min(acc[l, AC_MIN], st[ST_MIN])
        acc[l, AC_MAX] = max(acc[l, AC_MAX], st[ST_MAX])
        acc[l, AC_T_SEP] += st[ST_T_SEP]
        acc[l, AC_T_BACK] += st[ST_T_BACK]
        acc[l, AC_TIME] += steps * h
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


@njit(cache=True, error_model="numpy")
def sweep_step_lanes(lanes, y, chunk_steps, chunk_h, steps, h, periods, p, table_w, table_e, origin, spacing,
                     tables, method, lw, bound, omega_n, poincare, acc, status):
    """A whole sweep point of each lane in one call: the transient intervals, then the recorded periods.

    Lane ``l`` makes the intervals ``chunk_steps[l, c]`` steps of ``chunk_h[l, c]`` [s] for
    ``c = 0, 1, ...`` (as :func:`advance_lanes`, one call each), stopping at the first that does
    not end :data:`OK`; then, if all did, ``periods`` recorded mesh periods of ``steps[l]`` steps
    of ``h[l]`` (as :func:`record_lanes`). The same arithmetic as those calls made one after the
    other (tested bit for bit), with one compiled call per sweep point instead of one per interval.
    """
    for i in range(lanes.shape[0]):
        l = lanes[i]
        s = OK
        for c in range(chunk_steps.shape[1]):
            s = _interval(l, y, chunk_h[l, c], chunk_steps[l, c], p, table_w, table_e, origin, spacing, tables,
                          method, lw, bound)
            if s != OK:
                break
        if s == OK:
            s = _record_lane(l, y, h[l], steps[l], periods, p, table_w, table_e, origin, spacing, tables, method,
                             lw, bound, omega_n, poincare, acc)
        status[l] = s


def check_parameters(p: np.ndarray) -> None:
    """``p`` must be a C-contiguous (n_lanes, N_PARAMS) float array."""
    if p.ndim != 2 or p.shape[1] != N_PARAMS or not p.flags.c_contiguous:
        raise ValueError(f"`p` must be a C-contiguous (n_lanes, {N_PARAMS}) array, got shape {p.shape}")
