"""The whole of ``Model.advance`` compiled: step count, grid re-plan and bookkeeping.

:func:`run_intervals` is what ``Model.advance`` and ``Model.advance_intervals`` call, and what the
native FMUs (``fmu_build.native``) call from C: per interval it takes the internal step count from
the resolution settings (:func:`step_count`), runs the multi-interval driver
:func:`sbg_fmu.intervals.advance_intervals`, and when that asks for other slot tables it plans the
grid (:func:`sbg_fmu.phase_grid.plan_phase`), fills the tables (:func:`sbg_fmu.phase_grid.fill_grid`)
into a preallocated slot buffer and goes on; it counts time and steps and restores the grid reference
of an interval that diverges. It allocates nothing: the slot buffer has a capacity of slots, and a
grid larger than that stops the run with :data:`GROW` (``Model`` enlarges its buffer and calls again;
the native FMUs allocate :data:`sbg_fmu.phase_grid.MAX_SLOTS_PER_PERIOD`, the largest grid there is).

The run record ``run`` (float vector, ``R_*`` indices) holds the model time [s], the internal
steps taken, the grid reference ``(slots, origin)``, the reference the slot tables were filled
for, the number of fills, and the two resolution constants (minimum steps per mesh period, the
contact step [s]); :func:`run_record` makes one.
"""
from __future__ import annotations

import math

import numpy as np

from .equations import P_MODE, P_N_P, P_OMEGA, PRESCRIBED
from .intervals import DIVERGED, OK, REPLAN, advance_intervals
from .jit import kernel
from .phase_grid import MAX_SLOTS_PER_PERIOD, GridArrays, cache_arrays, fill_grid, plan_phase

(R_TIME, R_STEPS, R_SLOTS, R_ORIGIN, R_BUILT_SLOTS, R_BUILT_ORIGIN, R_BUILDS, R_MIN_STEPS,
 R_H_CONTACT) = range(9)
N_RUN = 9
"""Layout of the run record."""
TOO_MANY_STEPS, GROW = 3, 4
"""Further statuses of :func:`run_intervals` (besides ``OK``, ``DIVERGED`` of ``sbg_fmu.intervals``):
an interval needs more internal steps than allowed (nothing of it integrated); the grid needs more
slots than the buffer has (nothing of that interval integrated, the reference unchanged)."""
STEP_ROUNDING = 1e-9
"""Slack of the step-count rounding (a ratio within it of an integer is that integer)."""
MAX_STEP_COUNT = 2 ** 62
"""Step counts are clamped here (a count past any budget, without integer overflow)."""


def run_record(steps_per_mesh_period: int, h_contact: float) -> np.ndarray:
    """A fresh run record: time 0, no steps, no grid, the resolution constants."""
    run = np.zeros(N_RUN)
    run[R_MIN_STEPS], run[R_H_CONTACT] = steps_per_mesh_period, h_contact
    return run


def slot_buffer(capacity: int, stages: int, n_coef: int) -> GridArrays:
    """Slot tables for grids of up to ``capacity`` slots (``stages`` Runge-Kutta stages, ``n_coef``
    harmonic coefficients): the buffer :func:`run_intervals` fills."""
    return GridArrays(np.empty((capacity, stages, n_coef)), np.empty((capacity, stages, 3)),
                      *cache_arrays(capacity, stages), np.zeros((stages, stages)), np.zeros(stages))


@kernel(inline="always")
def contact_step(omega_contact, steps_per_contact_period):
    """The contact step ``2 pi / omega_contact / steps_per_contact_period`` [s]."""
    return 2.0 * np.pi / omega_contact / steps_per_contact_period


@kernel(inline="always")
def _clamped_ceil(x):
    c = np.ceil(x)
    return MAX_STEP_COUNT if not c < MAX_STEP_COUNT else int(c)


@kernel
def step_count(interval, omega, teeth, min_steps, h_contact):
    """Internal steps for an interval [s] at pinion speed ``omega`` [rad/s]: ``min_steps`` per mesh
    period or more (the contact step ``h_contact`` [s]), rounded up to a whole number ``M`` of steps
    per mesh period, so that an interval of whole mesh periods (or of multiples of ``T/M``) steps on
    a fixed mesh-phase grid; at zero speed, steps of ``h_contact``."""
    period = np.inf if omega == 0.0 else 2.0 * np.pi / (teeth * abs(omega))
    if not np.isfinite(period):
        return max(1, _clamped_ceil(interval / h_contact - STEP_ROUNDING))
    per_period = max(int(min_steps), _clamped_ceil(period / h_contact - STEP_ROUNDING))
    return max(1, _clamped_ceil(interval * per_period / period - STEP_ROUNDING))


@kernel(inline="always")
def slot_tables(buffer, slots):
    """The first ``slots`` slots of a slot buffer, as the :class:`GridArrays` of that grid."""
    return GridArrays(buffer.w[:slots], buffer.e[:slots], buffer.cell[:slots], buffer.cubic[:slots],
                      buffer.ha, buffer.hb)


@kernel
def _replan(y, h, p, tables, c_stage, buffer, run):
    """Plan the interval's start on the grid and fill the slot tables if they hold another reference
    (the grid re-plan); False when the buffer is too small (nothing changed)."""
    teeth = p[P_N_P]
    slots, origin, _, _, spacing = plan_phase(teeth * y[2], teeth * p[P_OMEGA] * h, int(run[R_SLOTS]),
                                              run[R_ORIGIN])
    if slots > buffer.w.shape[0]:
        return False
    run[R_SLOTS], run[R_ORIGIN] = slots, origin
    if run[R_BUILT_SLOTS] != slots or run[R_BUILT_ORIGIN] != origin:
        fill_grid(origin, spacing, c_stage, tables.gte, tables.gte_rate, slot_tables(buffer, slots))
        run[R_BUILT_SLOTS], run[R_BUILT_ORIGIN] = slots, origin
        run[R_BUILDS] += 1.0
    return True


@kernel
def run_intervals(y, interval, start, count, max_steps, p, tables, method, c_stage, buffer, work, ends, stats, run):
    """Intervals ``start .. count - 1`` of ``interval`` [s] each, as consecutive ``Model.advance`` calls.

    Parameters
    ----------
    y : numpy.ndarray, shape (4,)
        State (``sbg_fmu.equations``), integrated in place.
    interval : float
        Interval [s], finite and > 0 (the caller checks).
    start, count : int
        First interval and the number of intervals of the run.
    max_steps : int
        Most internal steps per interval (< 0: no limit).
    p, tables, method, work
        As for :func:`sbg_fmu.intervals.advance_intervals`.
    c_stage : numpy.ndarray, shape (n_stages,)
        Stage fractions of the method (``sbg_fmu.phase_grid.stage_fractions``).
    buffer : GridArrays
        Slot buffer (:func:`slot_buffer`).
    ends, stats : numpy.ndarray
        Shapes (count + 1, 4) and (count, N_STATS), as for ``advance_intervals``.
    run : numpy.ndarray, shape (N_RUN,)
        Run record, updated.

    Returns
    -------
    (status, done, steps) : (int, int, int)
        ``OK``, ``DIVERGED`` (interval ``done`` restored to its start, and the grid reference to
        the one before its re-plan), ``TOO_MANY_STEPS`` or ``GROW`` (interval ``done`` not begun);
        the intervals completed; the step count of the last interval attempted (for ``GROW``: the
        slots the grid needs).
    """
    prescribed = p[P_MODE] == PRESCRIBED
    teeth = p[P_N_P]
    done = start
    n = 0
    while done < count:
        if prescribed:
            y[3] = p[P_OMEGA]
        omega = p[P_OMEGA] if prescribed else abs(y[3])
        n = step_count(interval, omega, teeth, run[R_MIN_STEPS], run[R_H_CONTACT])
        if max_steps >= 0 and n > max_steps:
            return TOO_MANY_STEPS, done, n
        h = interval / n
        stop = count if prescribed else done + 1  # free rotation: the step count follows the speed
        replanned, saved_slots, saved_origin = -1, 0.0, 0.0
        while True:
            built_slots = int(run[R_BUILT_SLOTS])
            built_origin = run[R_BUILT_ORIGIN]
            status, reached, on_grid = advance_intervals(
                y, h, n, done, stop, prescribed, int(run[R_SLOTS]), run[R_ORIGIN], built_slots, built_origin,
                p, tables, method, slot_tables(buffer, built_slots), work, ends, stats)
            if reached > done:
                if on_grid:
                    run[R_SLOTS], run[R_ORIGIN] = built_slots, built_origin
                for _ in range(reached - done):
                    run[R_TIME] += interval
                run[R_STEPS] += n * (reached - done)
                done = reached
            if status != REPLAN:
                break
            replanned, saved_slots, saved_origin = done, run[R_SLOTS], run[R_ORIGIN]
            if not _replan(y, h, p, tables, c_stage, buffer, run):
                return GROW, done, plan_phase(teeth * y[2], teeth * p[P_OMEGA] * h, int(run[R_SLOTS]),
                                              run[R_ORIGIN])[0]
        if status == DIVERGED:
            if replanned == done:
                run[R_SLOTS], run[R_ORIGIN] = saved_slots, saved_origin
            return DIVERGED, done, n
    return OK, done, n


class GridReference:
    """The phase reference of one model, a view of its run record.

    The reference ``(slots, origin)`` -- steps per mesh period ``G`` and the phase
    ``origin`` [rad] of slot 0, in ``[0, 2 pi / G)`` -- is part of the model state
    (``Model.get_state``): a call reuses it while its step has the same ``G`` and
    its start phase lies on the grid to within the phase's own rounding, otherwise
    the grid is re-anchored at the start phase (:func:`plan_phase`). The slot tables
    are a cache of the reference (refilled by :func:`run_intervals`
    whenever it changes), so a restored state continues exactly as the original run did.

    Parameters
    ----------
    run : numpy.ndarray
        The model's run record (:func:`run_record`), shared.
    """

    def __init__(self, run: np.ndarray):
        self._run = run

    @property
    def reference(self) -> tuple[int, float]:
        """``(slots, origin)``; ``slots = 0`` before the first grid call."""
        return int(self._run[R_SLOTS]), float(self._run[R_ORIGIN])

    @reference.setter
    def reference(self, value) -> None:
        slots, origin = int(value[0]), float(value[1])
        if not (0 <= slots <= MAX_SLOTS_PER_PERIOD and math.isfinite(origin)):
            raise ValueError(f"bad phase-grid reference {value!r}")
        self._run[R_SLOTS], self._run[R_ORIGIN] = slots, origin

    @property
    def built(self) -> tuple[int, float]:
        """The reference ``(slots, origin)`` the slot tables hold (``(0, 0.0)``: none yet)."""
        return int(self._run[R_BUILT_SLOTS]), float(self._run[R_BUILT_ORIGIN])

    @property
    def builds(self) -> int:
        """How many times the slot tables were filled."""
        return int(self._run[R_BUILDS])
