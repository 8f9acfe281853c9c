"""A whole sweep point of each lane in one compiled call: the transient, then the recorded periods.

A sweep point of :func:`harness.sweep.run_point` is a list of ``Model.advance``
calls: the transient intervals, then one call per recorded mesh period.
:func:`sweep_step_lanes` makes them for every lane of a :class:`sbg_fmu.batch.Lanes`
in one call (the intervals as :func:`sbg_fmu.batch.advance_lanes`, the record
as :func:`sbg_fmu.batch.record_lanes`, bit for bit). With a settle tolerance it
ends the transient of a lane once its returns have settled on a periodic orbit
(:mod:`sbg_fmu.settle`) and records only one period of that orbit.

The per-lane state of that early end is named: :class:`Position` (where a
lane's transient stands) and :class:`Checkpoint` (the position, state,
statistics and returns of its first extrapolation jump, to go back to when the
jumps do not settle), both in :class:`SettleWork`.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import settle
from .batch import (AC_N_END, AC_SUM_END, AC_SUM_SQ_END, DIVERGED, OFF_GRID, OK, add_period, bounded, dry_call,
                    interval, lane_grid, lane_start, lane_workspace, poincare_sample, record_lane, record_period,
                    start_record)
from .equations import P_B, P_N_P
from .integrator import N_STATS, ST_MAX, ST_MIN, ST_SUM_SQ, ST_T_BACK, ST_T_SEP, reset_statistics
from .phase_grid import GridPlan, advance_grid_span


class Schedule(NamedTuple):
    """The ``Model.advance`` calls of a sweep point, per lane ``l``.

    ``chunk_steps`` (n_lanes, n_chunks) int64 and ``chunk_h`` (n_lanes, n_chunks): the transient
    intervals, ``chunk_steps[l, c]`` steps of ``chunk_h[l, c]`` [s] each; ``steps`` (n_lanes,) int64
    and ``h`` (n_lanes,): one recorded mesh period, ``steps[l]`` steps of ``h[l]`` [s]; ``periods``:
    the recorded mesh periods (int).
    """

    chunk_steps: np.ndarray
    chunk_h: np.ndarray
    steps: np.ndarray
    h: np.ndarray
    periods: int


class Settling(NamedTuple):
    """The early end of the transient: the error bound ``tol`` [b] of
    :func:`sbg_fmu.settle.settled_period` (``<= 0``: off, every transient is integrated whole)
    and the extrapolation jumps allowed per lane, ``max_jumps`` (:func:`sbg_fmu.settle.extrapolated_orbit`)."""

    tol: float
    max_jumps: int


class Position(NamedTuple):
    """Where each lane's settling transient stands; per lane (n_lanes,), int64 unless noted.

    ``chunk``: the transient interval being integrated; ``period``: its mesh periods integrated so
    far; ``slot0``, ``psi0`` (float [rad]): the interval's start slot and phase (its plan);
    ``count``: returns in the buffer ``SettleWork.z`` since the last jump; ``done``: mesh periods of
    the transient integrated.
    """

    chunk: np.ndarray
    period: np.ndarray
    slot0: np.ndarray
    psi0: np.ndarray
    count: np.ndarray
    done: np.ndarray


class Checkpoint(NamedTuple):
    """Per lane, where it made its first extrapolation jump, to be put back there when the jumps do
    not settle: ``at`` the :class:`Position` to resume at (the period after the jump), ``y``
    (n_lanes, 4) the state, ``stats`` (n_lanes, N_STATS) the interval's statistics so far and ``z``
    (n_lanes, settle.BUFFER, 2) the returns."""

    at: Position
    y: np.ndarray
    stats: np.ndarray
    z: np.ndarray


class SettleWork(NamedTuple):
    """Per-lane arrays of the early end of the transient (:mod:`sbg_fmu.settle`).

    ``z`` (n_lanes, settle.BUFFER, 2): the last returns ``(lambda, lambda_dot)`` [m, m/s];
    ``pstats`` (n_lanes, MAX_PERIOD, settle.N_PS) and ``pstate`` (n_lanes, MAX_PERIOD, 2): the
    statistics and end state of each recorded period of a settled lane. Written per lane:
    ``period`` (the settled period P, 0: not settled), ``transient`` (mesh periods of the transient
    integrated) and ``bound`` (the error bound of :func:`sbg_fmu.settle.settled_period` [b]).
    ``target`` (n_lanes, 2): the extrapolated orbit point of a jump [m, m/s]; ``at``: each lane's
    :class:`Position`; ``kept``: its :class:`Checkpoint`.
    """

    z: np.ndarray
    pstats: np.ndarray
    pstate: np.ndarray
    period: np.ndarray
    transient: np.ndarray
    bound: np.ndarray
    target: np.ndarray
    at: Position
    kept: Checkpoint


def _position(n_lanes: int) -> Position:
    def count() -> np.ndarray:
        return np.zeros(n_lanes, dtype=np.int64)
    return Position(chunk=count(), period=count(), slot0=count(), psi0=np.zeros(n_lanes), count=count(), done=count())


def settle_work(n_lanes: int) -> SettleWork:
    """Fresh :class:`SettleWork` for ``n_lanes`` lanes."""
    m = settle.MAX_PERIOD
    kept = Checkpoint(_position(n_lanes), np.zeros((n_lanes, 4)), np.zeros((n_lanes, N_STATS)),
                      np.zeros((n_lanes, settle.BUFFER, 2)))
    return SettleWork(np.zeros((n_lanes, settle.BUFFER, 2)), np.zeros((n_lanes, m, settle.N_PS)),
                      np.zeros((n_lanes, m, 2)), np.zeros(n_lanes, dtype=np.int64),
                      np.zeros(n_lanes, dtype=np.int64), np.full(n_lanes, np.inf), np.zeros((n_lanes, 2)),
                      _position(n_lanes), kept)


@njit(cache=True, error_model="numpy")
def _whole_transient(l, lanes, schedule, sw):
    """Lane ``l``'s transient intervals as whole calls (:func:`sbg_fmu.batch.interval`), stopping at
    the first that does not end :data:`OK`; ``sw.transient[l]`` counts the mesh periods of those
    that did (the lane has not settled: ``sw.period[l] = 0``). Returns the status."""
    sw.period[l] = 0
    sw.bound[l] = np.inf
    sw.transient[l] = 0
    for c in range(schedule.chunk_steps.shape[1]):
        s = interval(l, lanes, schedule.chunk_h[l, c], schedule.chunk_steps[l, c])
        if s != OK:
            return s
        sw.transient[l] += schedule.chunk_steps[l, c] // lanes.table.slots
    return OK


@njit(cache=True, error_model="numpy")
def _copy_position(src, dst, l):
    """``dst[l] = src[l]`` for every field of a :class:`Position`."""
    dst.chunk[l] = src.chunk[l]
    dst.period[l] = src.period[l]
    dst.slot0[l] = src.slot0[l]
    dst.psi0[l] = src.psi0[l]
    dst.count[l] = src.count[l]
    dst.done[l] = src.done[l]


@njit(cache=True, error_model="numpy")
def _keep(l, lanes, sw, last):
    """Checkpoint lane ``l`` at its first jump, to resume at the next period: the next interval's
    first one after an interval's ``last``."""
    kept = sw.kept
    kept.y[l, :] = lanes.y[l, :]
    kept.stats[l, :] = lanes.work.stats[l, :]
    kept.z[l, :, :] = sw.z[l, :, :]
    _copy_position(sw.at, kept.at, l)
    if last:
        kept.at.chunk[l] += 1
        kept.at.period[l] = 0


@njit(cache=True, error_model="numpy")
def _go_back(l, lanes, sw):
    """Put lane ``l`` back where it made its first jump (:func:`_keep`)."""
    kept = sw.kept
    lanes.y[l, :] = kept.y[l, :]
    lanes.work.stats[l, :] = kept.stats[l, :]
    sw.z[l, :, :] = kept.z[l, :, :]
    _copy_position(kept.at, sw.at, l)


@njit(cache=True, error_model="numpy")
def _transient_period(l, lanes, schedule, sw):
    """Integrate the next mesh period of lane ``l``'s transient (planning its interval at the
    interval's first period) and store the return in ``sw.z``; the status."""
    at, yl, slots = sw.at, lanes.y[l], lanes.table.slots
    c = at.chunk[l]
    h_c = schedule.chunk_h[l, c]
    if at.period[l] == 0:
        reset_statistics(lanes.work.stats[l])
        slot0, psi0 = lane_start(l, lanes, h_c)
        if slot0 < 0:
            return OFF_GRID
        at.slot0[l], at.psi0[l] = slot0, psi0
    plan = GridPlan(at.slot0[l], at.psi0[l], lanes.table.spacing, lanes.table.origin)
    if advance_grid_span(yl, h_c, at.period[l] * slots, slots, plan, lanes.p[l], lanes.tables, lanes.method,
                         lane_grid(l, lanes), lane_workspace(l, lanes), lanes.work.stats[l]) != 0:
        return DIVERGED
    at.done[l] += 1
    z, count = sw.z[l], at.count[l]
    z[count % z.shape[0], 0] = yl[0]
    z[count % z.shape[0], 1] = yl[1]
    at.count[l] = count + 1
    return OK


@njit(cache=True, error_model="numpy")
def _settle_on(l, lanes, schedule, sw, period, err):
    """Lane ``l`` has settled on a ``period``-periodic orbit (bound ``err`` [b]) after ``sw.at.done[l]``
    of the transient's ``T`` mesh periods: its state becomes the stored return of the orbit point it
    would reach after ``T`` periods (``z_{k - P + ((T - k) mod P)}``, or ``z_k``), its phase that of
    the remaining calls (:func:`sbg_fmu.batch.dry_call`). The status."""
    if not bounded(l, lanes):
        return DIVERGED
    at, yl, z = sw.at, lanes.y[l], sw.z[l]
    c, done, count = at.chunk[l], at.done[l], at.count[l]
    total = sw.transient[l]
    sw.period[l], sw.transient[l], sw.bound[l] = period, done, err
    # the phase the whole calls would leave: this interval's end, then the others'
    yl[2] = (at.psi0[l] + schedule.chunk_steps[l, c] * lanes.table.spacing) / lanes.p[l, P_N_P]
    for c2 in range(c + 1, schedule.chunk_steps.shape[1]):
        if not dry_call(l, lanes, schedule.chunk_h[l, c2], schedule.chunk_steps[l, c2]):
            return OFF_GRID
    shift = (total - done) % period
    n = count if shift == 0 else count + shift - period
    nb = z.shape[0]
    yl[0] = z[(n - 1) % nb, 0]
    yl[1] = z[(n - 1) % nb, 1]
    return OK


@njit(cache=True, error_model="numpy")
def _whole_periods(l, lanes, schedule):
    """The transient's mesh periods of lane ``l``, or -1 when an interval is not whole mesh periods."""
    total = 0
    for c in range(schedule.chunk_steps.shape[1]):
        if schedule.chunk_steps[l, c] % lanes.table.slots != 0:
            return -1
        total += schedule.chunk_steps[l, c] // lanes.table.slots
    return total


@njit(cache=True, error_model="numpy")
def _settling_transient(l, lanes, schedule, omega_n, settling, sw):
    """Lane ``l``'s transient intervals, ended early once it has settled on a periodic orbit.

    Each interval (one ``Model.advance`` plan) is integrated one mesh period at a time with
    :func:`sbg_fmu.phase_grid.advance_grid_span` (:func:`_transient_period`), so that, until it
    settles, the lane's states are those of the whole-interval calls bit for bit. After every
    period the return enters :func:`sbg_fmu.settle.settled_period`; when it reports a period the
    lane takes the orbit point and phase of the transient's end (:func:`_settle_on`). Until then, up
    to ``settling.max_jumps`` times, a run whose returns approach a periodic orbit in the linear
    regime jumps to the orbit's extrapolated fixed point (:func:`sbg_fmu.settle.extrapolated_orbit`)
    and integrates on from there, with the test on fresh returns only. A run that has not settled
    :data:`sbg_fmu.settle.VERIFY_PERIODS` periods after its first jump (or by the end of the
    transient) is put back to where it made that jump (:func:`_go_back`) and continues without
    jumps: a point that does not settle is then bit for bit the whole-interval calls' point.
    ``omega_n`` [rad/s] scales the returns (Eq. 10). Writes ``sw.period[l]``, ``sw.transient[l]``
    and ``sw.bound[l]``; returns the status.
    """
    total = _whole_periods(l, lanes, schedule)
    if total < 0:  # not whole mesh periods: the intervals as whole calls
        return _whole_transient(l, lanes, schedule, sw)
    sw.period[l], sw.bound[l], sw.transient[l] = 0, np.inf, total
    yl, z, at, target = lanes.y[l], sw.z[l], sw.at, sw.target[l]
    half_b = lanes.p[l, P_B]
    s0, s1 = 1.0 / half_b, 1.0 / (half_b * omega_n)
    max_period = min(settle.MAX_PERIOD, schedule.periods)
    n_chunks = schedule.chunk_steps.shape[1]
    at.chunk[l], at.period[l], at.count[l], at.done[l] = 0, 0, 0, 0
    jumps, jump_period, jump_rho, first_jump = 0, 0, 0.0, -1
    while at.chunk[l] < n_chunks:
        s = _transient_period(l, lanes, schedule, sw)
        if s != OK:
            return s
        period, err = settle.settled_period(z, at.count[l], max_period, settling.tol, s0, s1, jump_period, jump_rho)
        if period > 0:
            return _settle_on(l, lanes, schedule, sw, period, err)
        at.period[l] += 1
        last = at.period[l] == schedule.chunk_steps[l, at.chunk[l]] // lanes.table.slots
        if jumps > 0 and first_jump >= 0 and (at.done[l] - first_jump >= settle.VERIFY_PERIODS
                                               or (last and at.chunk[l] == n_chunks - 1)):
            # no settlement after the jumps: back to the first jump, on without jumps
            _go_back(l, lanes, sw)
            jumps, jump_period, jump_rho, first_jump = settling.max_jumps, 0, 0.0, -1
            continue
        if jumps < settling.max_jumps:
            jp, jr = settle.extrapolated_orbit(z, at.count[l], max_period, s0, s1, target)
            if jp > 0:
                if jumps == 0:
                    _keep(l, lanes, sw, last)
                    first_jump = at.done[l]
                yl[0] = target[0]
                yl[1] = target[1]
                jump_period, jump_rho = jp, jr
                at.count[l] = 0  # the returns before the jump are not this trajectory's
                jumps += 1
        if last:
            if not bounded(l, lanes):
                return DIVERGED
            at.chunk[l] += 1
            at.period[l] = 0
    return OK


@njit(cache=True, error_model="numpy")
def _orbit_period(l, lanes, schedule, ref, m, sw):
    """Record period ``m`` of lane ``l``'s settled orbit (as :func:`sbg_fmu.batch.record_lane` does one):
    its statistics into ``sw.pstats[l, m]``, its end state into ``sw.pstate[l, m]``. The status."""
    ps = sw.pstats[l, m]
    ps[settle.PS_SUM_END] = 0.0
    ps[settle.PS_SUM_SQ_END] = 0.0
    ps[settle.PS_N_END] = 0.0
    s = record_period(l, lanes, schedule.h[l], schedule.steps[l], ref, ps[settle.PS_SUM_END:settle.PS_N_END + 1])
    if s != OK:
        return s
    if not bounded(l, lanes):
        return DIVERGED
    st = lanes.work.stats[l]
    ps[settle.PS_SUM_SQ] = st[ST_SUM_SQ]
    ps[settle.PS_MIN] = st[ST_MIN]
    ps[settle.PS_MAX] = st[ST_MAX]
    ps[settle.PS_T_SEP] = st[ST_T_SEP]
    ps[settle.PS_T_BACK] = st[ST_T_BACK]
    sw.pstate[l, m, 0] = lanes.y[l, 0]
    sw.pstate[l, m, 1] = lanes.y[l, 1]
    return OK


@njit(cache=True, error_model="numpy")
def _settled_record(l, lanes, schedule, record, sw):
    """The record of a lane settled on a ``P = sw.period[l]``-periodic orbit: ``P`` periods integrated
    as :func:`sbg_fmu.batch.record_lane` does (:func:`_orbit_period`), the other ``periods - P`` their
    repetition (period ``m`` of the record is period ``m mod P``: statistics, Poincaré sample and end
    state), with the phase of the calls they stand for. Returns the status."""
    yl, acc = lanes.y[l], record.acc
    period = sw.period[l]
    h, steps = schedule.h[l], schedule.steps[l]
    ref = start_record(l, lanes, acc)
    for m in range(period):
        s = _orbit_period(l, lanes, schedule, ref, m, sw)
        if s != OK:
            return s
    for m in range(schedule.periods):
        q = m % period
        ps = sw.pstats[l, q]
        add_period(acc[l], ps[settle.PS_SUM_SQ], ps[settle.PS_MIN], ps[settle.PS_MAX], ps[settle.PS_T_SEP],
                   ps[settle.PS_T_BACK], steps * h)
        acc[l, AC_SUM_END] += ps[settle.PS_SUM_END]
        acc[l, AC_SUM_SQ_END] += ps[settle.PS_SUM_SQ_END]
        acc[l, AC_N_END] += ps[settle.PS_N_END]
        poincare_sample(l, lanes, record, m, sw.pstate[l, q, 0], sw.pstate[l, q, 1])
        if m >= period and not dry_call(l, lanes, h, steps):
            return OFF_GRID
    last = (schedule.periods - 1) % period
    yl[0] = sw.pstate[l, last, 0]
    yl[1] = sw.pstate[l, last, 1]
    return OK


@njit(cache=True, error_model="numpy")
def sweep_step_lanes(members, lanes, schedule, record, settling, sw):
    """A whole sweep point of each lane ``l`` in ``members``: the transient intervals, then the recorded periods.

    Lane ``l`` (of the :class:`sbg_fmu.batch.Lanes` ``lanes``) makes the intervals of the
    :class:`Schedule` (as :func:`sbg_fmu.batch.advance_lanes`, one call each), stopping at the
    first that does not end :data:`OK`; then, if all did, ``schedule.periods`` recorded mesh
    periods into the :class:`sbg_fmu.batch.Record` ``record`` (as
    :func:`sbg_fmu.batch.record_lanes`); ``lanes.status[l]`` gets the status. With
    ``settling.tol <= 0`` this is the same arithmetic as those calls made one after the other
    (tested bit for bit), with one compiled call per sweep point instead of one per interval. With
    ``settling.tol > 0`` a lane that settles on a P-periodic orbit (:mod:`sbg_fmu.settle`, periods
    up to ``min(64, periods)``, error bound ``settling.tol`` [b]) ends its transient there and
    integrates P recorded periods only (:func:`_settling_transient`, :func:`_settled_record`); a
    lane that does not settle gives the same results as with ``settling.tol <= 0``, bit for bit,
    unless it made one of its up to ``settling.max_jumps`` extrapolation jumps. ``sw``
    (:class:`SettleWork`) receives per lane the settled period, the transient periods integrated
    and the bound.
    """
    for i in range(members.shape[0]):
        l = members[i]
        s = OK
        if settling.tol > 0.0:
            s = _settling_transient(l, lanes, schedule, record.omega_n[l], settling, sw)
        else:
            s = _whole_transient(l, lanes, schedule, sw)
        if s == OK:
            if sw.period[l] > 0:
                s = _settled_record(l, lanes, schedule, record, sw)
            else:
                s = record_lane(l, lanes, schedule.h[l], schedule.steps[l], schedule.periods, record)
        lanes.status[l] = s
