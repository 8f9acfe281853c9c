"""Consecutive intervals of ``Model.advance`` in one compiled call: the stepper's driver.

:func:`advance_intervals` integrates ``count`` consecutive intervals of
``n_steps`` steps of ``h`` [s], each exactly as one ``Model.advance`` call:
at prescribed speed it plans the interval's start on the mesh-phase grid with
:func:`sbg_fmu.phase_grid.plan_phase` (the arithmetic of
:func:`sbg_fmu.stepper.run_intervals`) and steps it with
:func:`sbg_fmu.phase_grid.advance_grid`; when the step does not divide the mesh
period (or in free rotation) it uses the general
:func:`sbg_fmu.integrator.advance`. Per interval it records the end state and
the interval's statistics, so a sweep point's recorded mesh periods cost one
call instead of one Python call each (the results are bit-identical: tested).

A kernel allocates nothing: when an interval's plan needs a grid other than
the one tabulated, the driver stops before that interval with :data:`REPLAN`;
:func:`sbg_fmu.stepper.run_intervals` (what ``Model.advance`` runs) fills the
slot tables for the new plan and calls it again.
"""
from __future__ import annotations

from .equations import P_N_P, P_OMEGA
from .integrator import advance, copy_state, reset_statistics
from .jit import kernel
from .phase_grid import GridPlan, advance_grid, plan_phase

OK, DIVERGED, REPLAN = 0, 1, 2
"""Status of :func:`advance_intervals`: all done; the state turned non-finite in interval ``done``
(restored to its start); interval ``done`` needs other slot tables."""


@kernel
def advance_intervals(y, h, n_steps, start, count, prescribed, slots, origin, built_slots, built_origin,
                      p, tables, method, grid, work, ends, stats):
    """Integrate intervals ``start .. count - 1`` of ``n_steps`` steps of ``h`` [s] each, in place.

    Parameters
    ----------
    y : numpy.ndarray, shape (4,)
        State (``sbg_fmu.equations``); at prescribed speed ``y[3]`` is set to the input
        ``p[P_OMEGA]`` at the start of every interval, as ``Model.advance`` does.
    h, n_steps : float, int
        Step [s] and steps per interval.
    start, count : int
        First interval to integrate and the number of intervals of the whole run.
    prescribed : bool
        Prescribed speed (plan each interval on the phase grid) or free rotation.
    slots, origin : int, float
        Phase-grid reference ``(G, origin)`` [-, rad] at the start (``Model._grid.reference``).
    built_slots, built_origin : int, float
        The reference the slot tables ``grid`` were filled for (``slots = 0``: none).
    p, tables, method, grid, work
        Parameter vector, :class:`sbg_fmu.equations.MeshTables`, :class:`sbg_fmu.integrator.Method`,
        :class:`sbg_fmu.phase_grid.GridArrays`, :class:`sbg_fmu.integrator.Workspace`.
    ends : numpy.ndarray, shape (count + 1, 4)
        ``ends[k]``: the state at the start of interval ``k`` (after ``y[3]`` is set),
        ``ends[k + 1]`` at its end.
    stats : numpy.ndarray, shape (count, N_STATS)
        Row ``k``: the statistics of interval ``k`` (``sbg_fmu.integrator`` layout).

    Returns
    -------
    (status, done, on_grid) : (int, int, bool)
        :data:`OK`, :data:`DIVERGED` or :data:`REPLAN`; the first interval not completed
        (``count`` when all were); whether the completed intervals ran on the grid (then the
        reference after them is ``(built_slots, built_origin)``).
    """
    teeth = p[P_N_P]
    delta = teeth * p[P_OMEGA] * h
    on_grid = False
    for k in range(start, count):
        if prescribed:
            y[3] = p[P_OMEGA]
        copy_state(ends[k], y)
        st = stats[k]
        reset_statistics(st)
        new_slots, new_origin, slot0, psi0, spacing = 0, origin, -1, 0.0, 0.0
        if prescribed:
            new_slots, new_origin, slot0, psi0, spacing = plan_phase(teeth * y[2], delta, slots, origin)
        if new_slots == 0:
            status = advance(y, work.v_none, h, n_steps, p, tables, method, work, st)
        else:
            if new_slots != built_slots or new_origin != built_origin:
                return REPLAN, k, on_grid
            slots, origin = new_slots, new_origin
            on_grid = True
            status = advance_grid(y, h, n_steps, GridPlan(slot0, psi0, spacing, origin), p, tables, method, grid, work,
                                  st)
        if status != 0:
            copy_state(y, ends[k])
            return DIVERGED, k, on_grid
        copy_state(ends[k + 1], y)
    return OK, count, on_grid
