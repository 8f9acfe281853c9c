"""Prescribed-speed stepping on a mesh-phase grid: the fast path of ``Model.advance``.

With the pinion speed prescribed (Eq. 13) the mesh phase is not a state but a
known function of time, ``psi = psi_a + N_p omega (t - t_a)``. When the step
``h`` of a call divides the mesh period, ``G h N_p omega = 2 pi``, stage ``s``
of step ``n`` falls on the phase ``psi_0 + 2 pi (n + c_s) / G`` of a grid that
repeats every mesh period. Per grid slot ``(n mod G, s)`` this module keeps

* the GTE of both flanks, ``e^F, e^R`` [m] (Eq. 6), the drive flank's GTE
  slope ``de^F/dpsi`` [m/rad] (for damping on ``lambda_dot - e_dot``, Eq. 8:
  ``e_dot = de^F/dpsi N_p omega`` with the call's constant speed), and the harmonic weights
  ``[1, cos j psi, sin j psi]`` of the force law;
* per flank a one-cell cache of the force law at that phase: the deflection
  cell last used there and the cubic ``F(d) = c0 + c1 u + c2 u^2 + c3 u^3`` [N]
  of the law in it (``u`` [m] from the cell start), i.e. the harmonic sum of
  Eq. 17/18 done once per (slot, cell) instead of once per evaluation.

In a periodic or slowly varying motion the deflection at a given phase stays
in the same cell from one mesh period to the next, so most right-hand-side
evaluations are a lookup and one cubic. A cached cubic is bit-identical to a
fresh one (same arithmetic), so results never depend on the cache's history:
a resumed run equals an uninterrupted one.

The grid path differs from :func:`sbg_fmu.integrator.advance` (which carries
the pinion angle as an integrated state) by rounding only (tested: < 1e-10 b per
mesh period). A call's start phase is snapped to the grid when it lies within
64 ulp of a grid phase (the rounding of re-reading the phase from the pinion
angle); at the ~5e6 rad a full 681-point sweep accumulates that is 6e-8 rad, or
about 1e-7 b through the GTE slope (~1e-4 m/rad): below the 1e-6 b accuracy
standard (the phase itself is only represented to 1 ulp, 9e-10 rad, there).
Steps in which a gap changes sign are redone by the general
:func:`sbg_fmu.integrator.split_step`, so contact transitions are located as
there, from the slot's own phase in ``[0, 2 pi)`` (:func:`slot_angle`), not
the call's absolute one: at a phase of 4e6 rad its ulp, 5e-10 rad, is 1e-11 to
1e-10 b through the GTE at every located transition, a noise floor that kept
2T orbits with contact loss from ever settling to 1e-10 b (``sbg_fmu.settle``).

Building blocks for other grid kernels (a lockstep batch of parameter lanes,
a grid variational stepper): :class:`GridArrays` (the slot tables),
:func:`fill_grid`, :func:`slot_force` / :func:`slot_elastic_force` (the force
law at a slot through ``sbg_fmu.equations.cell_cubic``), :func:`grid_stages`
(the Runge-Kutta stages of Eq. 13 on one slot row, with :func:`stage_constants`),
:func:`slot_gaps`, and :func:`slot_loop`, the one slot loop (stages, transition
test, split step, statistics) of :func:`advance_grid` and of the tangent stepper
``sbg_fmu.grid_variational.advance_grid_tangent``, which plugs its tangent step in.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .equations import (P_A, P_B, P_DAMPING, P_M_EQ, P_N_P, P_OMEGA, P_R_P, P_RELATIVE, P_T_M, RELATIVE_RATE,
                        cell_cubic, cell_of, contact_state, cubic_value, gaps, prescribed_acceleration)
from .fourier import harmonics, series
from .integrator import _accumulate, copy_matrix, split_step
from .jit import kernel

MAX_SLOTS_PER_PERIOD = 4096
"""Largest grid (steps per mesh period) tabulated; finer calls use the general stepper."""
ALIGNMENT_TOL = 1e-13
"""Relative tolerance on ``G h N_p omega = 2 pi`` for a call to use the grid (the phase
then advances by exactly ``2 pi / G`` per step: a speed error below this)."""


class GridArrays(NamedTuple):
    """The slot tables of a phase grid of ``G`` steps per mesh period (``n_st`` stages, ``s`` harmonics).

    Attributes
    ----------
    w : numpy.ndarray, shape (G, n_st, 2 s + 1)
        Harmonic weights ``[1, cos j psi, sin j psi]`` at each slot's phase.
    e : numpy.ndarray, shape (G, n_st, 3)
        ``(e^F, e^R, de^F/dpsi)`` at each slot [m, m, m/rad].
    cell : numpy.ndarray of int64, shape (G, n_st, 2)
        Per flank the deflection cell whose cubic is cached (-1: none).
    cubic : numpy.ndarray, shape (G, n_st, 2, 5)
        Per flank the cached cubic ``(c0, c1, c2, c3, k width)`` [N, N/m, N/m^2, N/m^3, m].
    ha, hb : numpy.ndarray, shapes (n_st, n_st) and (n_st,)
        Scratch for ``h a`` and ``h b`` of the current step.
    """

    w: np.ndarray
    e: np.ndarray
    cell: np.ndarray
    cubic: np.ndarray
    ha: np.ndarray
    hb: np.ndarray


class GridPlan(NamedTuple):
    """Where a call starts on the grid: slot index ``slot0`` of the start phase ``psi0`` [rad],
    the slot spacing ``2 pi / G`` [rad] and the grid's ``origin`` [rad], the phase of slot 0 in
    ``[0, spacing)``: slot ``j`` lies at ``origin + j spacing`` modulo ``2 pi``."""

    slot0: int
    psi0: float
    spacing: float
    origin: float


@kernel
def fill_grid(origin, spacing, c_stage, gte, gte_rate, grid):
    """Tabulate weights, GTE and drive-flank GTE slope at ``psi = origin + spacing (j + c_s)``
    into the :class:`GridArrays` ``grid``; empty the cell caches."""
    n_harm = (gte.shape[1] - 1) // 2
    w, e, cell = grid.w, grid.e, grid.cell
    for j in range(w.shape[0]):
        for s in range(w.shape[1]):
            harmonics(origin + spacing * (j + c_stage[s]), n_harm, w[j, s])
            e[j, s, 0] = series(gte[0], w[j, s])
            e[j, s, 1] = series(gte[1], w[j, s])
            e[j, s, 2] = series(gte_rate[0], w[j, s])
            cell[j, s, 0] = -1
            cell[j, s, 1] = -1


def cache_arrays(slots: int, stages: int, lanes: tuple = ()) -> tuple[np.ndarray, np.ndarray]:
    """Empty force-law caches ``(cell, cubic)`` of :class:`GridArrays` for ``slots`` x ``stages``
    (with a leading lane axis ``lanes = (n_lanes,)`` for a batch of lanes)."""
    shape = lanes + (slots, stages, 2)
    return np.full(shape, -1, dtype=np.int64), np.zeros(shape + (5,))


@kernel(inline="always")
def slot_force(d, law, grid, j, s, flank):
    """Force [N] of a flank's :class:`sbg_fmu.equations.ForceLaw` at deflection ``d >= 0`` [m] at slot (j, s).

    Cell ``k`` from :func:`sbg_fmu.equations.cell_of`; its cubic, summed over the harmonics with the slot's weights
    (:func:`sbg_fmu.equations.cell_cubic`), is kept in ``grid.cubic[j, s, flank]``
    and reused while the deflection stays in that cell.
    """
    cache, cubic = grid.cell, grid.cubic
    n_cells = law.cells.shape[0] - 1
    kc = cell_of(d, law.width, n_cells)
    if kc != cache[j, s, flank]:
        c0, c1, c2, c3 = cell_cubic(law.cells, kc, grid.w[j, s])
        if kc == n_cells:  # the linear tail (as sbg_fmu.equations.force_law); not cached
            return c0 + c1 * (d - kc * law.width)
        cubic[j, s, flank, 0] = c0
        cubic[j, s, flank, 1] = c1
        cubic[j, s, flank, 2] = c2
        cubic[j, s, flank, 3] = c3
        cubic[j, s, flank, 4] = kc * law.width
        cache[j, s, flank] = kc
    return cubic_value(cubic[j, s, flank, 0], cubic[j, s, flank, 1], cubic[j, s, flank, 2],
                       cubic[j, s, flank, 3], d - cubic[j, s, flank, 4])


@kernel(inline="always")
def slot_elastic_force(lam, half_b, tables, grid, j, s):
    """Elastic mesh force [N] at DTE ``lam`` [m] and slot (j, s) (Eq. 8, 14)."""
    e = grid.e
    g = lam - (e[j, s, 0] + half_b)
    if g > 0.0:
        return slot_force(g, tables.fwd, grid, j, s, 0)
    g = lam - (e[j, s, 1] - half_b)
    if g < 0.0:
        return -slot_force(-g, tables.rev, grid, j, s, 1)
    return 0.0


@kernel(inline="always")
def slot_gaps(lam, half_b, grid, j):
    """Gaps ``(g_F, g_R)`` [m] at DTE ``lam`` and the step-start phase (stage 0) of slot ``j``."""
    return lam - (grid.e[j, 0, 0] + half_b), lam - (grid.e[j, 0, 1] - half_b)


class StageConstants(NamedTuple):
    """Loop invariants of Eq. 13 for a call at constant inputs (:func:`stage_constants`)."""

    half_b: float
    load: float
    damping: float
    inv_m: float
    relative: bool
    rate_scale: float


@kernel(inline="always")
def stage_constants(p):
    """:class:`StageConstants` of a parameter vector: ``b`` [m], ``T_m / (r_p a)`` [N], ``C`` [N s/m],
    ``1 / m_eq`` [1/kg], whether damping acts on the relative rate, and ``N_p omega`` [rad/s]
    (``e_dot = N_p omega de/dpsi``)."""
    return StageConstants(p[P_B], p[P_T_M] / (p[P_R_P] * p[P_A]), p[P_DAMPING], 1.0 / p[P_M_EQ],
                          p[P_RELATIVE] == RELATIVE_RATE, p[P_N_P] * p[P_OMEGA])


@kernel(inline="always")
def grid_stages(y, j, const, tables, grid, k):
    """Stage derivatives ``k``, shape (n_st, 4) (columns 0-1 used), of one step from ``y`` at slot row ``j``.

    The stages integrate ``(lambda, lambda_dot)`` of Eq. 13,
    ``lambda_ddot = prescribed_acceleration(T_m / (r_p a), C, v_d, F_el, 1 / m_eq)``,
    with the phase of each stage the slot's, ``v_d`` the damped rate of
    :func:`sbg_fmu.equations.damped_rate` (``lambda_dot``, or
    ``lambda_dot - N_p omega de^F/dpsi`` from the slot's slope), ``const`` the
    :class:`StageConstants` and the step's ``h a`` in ``grid.ha``.
    """
    ha, e = grid.ha, grid.e
    for s in range(ha.shape[0]):
        lam = y[0]
        rate = y[1]
        for q in range(s):
            lam += ha[s, q] * k[q, 0]
            rate += ha[s, q] * k[q, 1]
        f_el = slot_elastic_force(lam, const.half_b, tables, grid, j, s)
        k[s, 0] = rate
        if const.relative:
            rate -= const.rate_scale * e[j, s, 2]
        k[s, 1] = prescribed_acceleration(const.load, const.damping, rate, f_el, const.inv_m)


@kernel(inline="always")
def scale_tableau(h, a, b, ha, hb):
    """``ha = h a`` and ``hb = h b``: the Runge-Kutta tableau scaled by the step ``h`` [s]."""
    for s in range(b.shape[0]):
        hb[s] = h * b[s]
        for q in range(b.shape[0]):
            ha[s, q] = h * a[s, q]


@kernel(inline="always")
def step_end(y, hb, k, y_end):
    """``y_end[0:2] = y[0:2] + sum_s hb[s] k[s]``: the end of a grid step from its stage rates."""
    acc0 = 0.0
    acc1 = 0.0
    for s in range(hb.shape[0]):
        acc0 += hb[s] * k[s, 0]
        acc1 += hb[s] * k[s, 1]
    y_end[0] = y[0] + acc0
    y_end[1] = y[1] + acc1


@kernel(inline="always")
def slot_angle(origin, j, spacing, teeth):
    """Pinion angle [rad] of slot ``j``'s phase ``origin + j spacing`` (in ``[0, 2 pi)``, not the
    call's absolute phase): the start of a step that the general stepper redoes. The absolute phase
    grows by 2 pi per mesh period (4e6 rad over a 500-point sweep, where its rounding is 5e-10
    rad, 1e-11-1e-10 b through the GTE); the slot's own phase is the one its tables were filled
    at, to 1e-15 rad. The GTE and force laws have the period 2 pi in the phase, so the physics
    is the same."""
    return (origin + j * spacing) / teeth


@kernel(inline="always")
def crosses(g_f0, g_r0, g_f1, g_r1):
    """True when a flank gap changes sign over a step (a contact transition: the step is split)."""
    return ((g_f0 > 0.0) != (g_f1 > 0.0)) or ((g_r0 < 0.0) != (g_r1 < 0.0))


@kernel
def advance_grid(y, h, n_steps, plan, p, tables, method, grid, work, stats):
    """Integrate ``y`` in place over ``n_steps`` steps of ``h`` [s] on the phase grid (prescribed speed).

    Parameters
    ----------
    y : numpy.ndarray, shape (4,)
        State; ``y[2], y[3]`` are rewritten (phase as below, speed ``p[P_OMEGA]``).
    h : float
        Step [s], ``G h N_p omega = 2 pi``; ``n_steps`` : int.
    plan : GridPlan
        Start slot, its phase [rad] and the slot spacing [rad] (:func:`plan_phase`).
    p, tables, method : parameter vector, :class:`sbg_fmu.equations.MeshTables`,
        :class:`sbg_fmu.integrator.Method` (explicit Runge-Kutta, Hairer et al. 1993).
    grid : GridArrays
        The slot tables of ``plan`` (``sbg_fmu.stepper.slot_tables``).
    work, stats
        :class:`sbg_fmu.integrator.Workspace` (no sensitivity columns) and the
        statistics vector, as for :func:`sbg_fmu.integrator.advance`.

    Returns
    -------
    int
        0 on success, 1 if the state became non-finite. On return ``y[2]`` is the
        pinion angle of the last phase reached [rad] and ``y[3]`` the prescribed speed [rad/s].
    """
    return advance_grid_span(y, h, 0, n_steps, plan, p, tables, method, grid, work, stats)


@kernel
def advance_grid_span(y, h, first, count, plan, p, tables, method, grid, work, stats):
    """Steps ``first .. first + count - 1`` of the call :func:`advance_grid` planned by ``plan``.

    Step ``n`` starts at slot ``(slot0 + n) mod G`` and phase ``psi0 + n spacing`` [rad], exactly
    as in one call, so consecutive spans reproduce one :func:`advance_grid` call of ``first + count``
    steps bit for bit (the atlas's per-period transient, ``sbg_fmu.lane_sweep``). Arguments and return
    value as :func:`advance_grid`; on return ``y[2]`` is the pinion angle at the span's end [rad].
    """
    return slot_loop(y, work.v_none, h, first, count, plan, p, tables, method, grid, work, stats, no_tangent)


@kernel(inline="always")
def no_tangent(y, v, j, state, const, tables, grid, work):
    """The tangent step of a state-only :func:`slot_loop`: none (``v`` has no columns)."""
    return None


@kernel(inline="always")
def slot_loop(y, v, h, first, count, plan, p, tables, method, grid, work, stats, tangent):
    """The slot loop of every grid stepper: steps ``first .. first + count - 1`` of a planned call.

    Each step integrates ``(lambda, lambda_dot)`` with :func:`grid_stages` on its slot row; a step
    in which a gap changes sign (:func:`crosses`) is redone by the general
    :func:`sbg_fmu.integrator.split_step` from the slot's own phase (:func:`slot_angle`), with the
    sensitivity columns ``v`` (shape (4, n_columns); ``work.v_none`` for none) carried; any other
    step calls ``tangent(y, v, j, state, const, tables, grid, work)``, which leaves the step end of
    ``v`` in ``work.v_end`` from the stages in ``work.k`` (:func:`no_tangent` for none; the tangent
    twin's is :func:`sbg_fmu.grid_variational.tangent_step`), and adds the step to ``stats``. Other
    arguments and the return value as :func:`advance_grid_span`.
    """
    a, b = method
    slot0, psi0, spacing, origin = plan
    ha, hb = grid.ha, grid.hb
    k, y_end = work.k, work.y_end
    n_grid = grid.w.shape[0]
    const = stage_constants(p)
    half_b = const.half_b
    teeth = p[P_N_P]
    y[3] = p[P_OMEGA]
    scale_tableau(h, a, b, ha, hb)
    j = (slot0 + first) % n_grid
    g_f1, g_r1 = slot_gaps(y[0], half_b, grid, j)
    for n in range(first, first + count):
        jn = j + 1 if j + 1 < n_grid else 0
        g_f0, g_r0 = g_f1, g_r1
        state = contact_state(g_f0, g_r0)
        grid_stages(y, j, const, tables, grid, k)
        step_end(y, hb, k, y_end)
        g_f1, g_r1 = slot_gaps(y_end[0], half_b, grid, jn)
        if crosses(g_f0, g_r0, g_f1, g_r1):
            # a contact transition: redo the step with the general split step from the slot's phase
            y[2] = slot_angle(origin, j, spacing, teeth)
            g_f0, g_r0 = gaps(y, p, tables.gte, work.w)
            split_step(y, v, h, g_f0, g_r0, p, tables, method, work, stats)
            g_f1, g_r1 = slot_gaps(y_end[0], half_b, grid, jn)
        else:
            tangent(y, v, j, state, const, tables, grid, work)
            _accumulate(stats, y, y_end, h, state)
        if not (np.isfinite(y_end[0]) and np.isfinite(y_end[1])):
            y[2] = (psi0 + n * spacing) / teeth
            y[3] = p[P_OMEGA]
            return 1
        y[0] = y_end[0]
        y[1] = y_end[1]
        if v.shape[1] > 0:
            copy_matrix(v, work.v_end)
        j = jn
    y[2] = (psi0 + (first + count) * spacing) / teeth
    y[3] = p[P_OMEGA]
    return 0


SNAP_ULPS = 64.0
"""A call's start phase within this many ulps (of the phase and of 2 pi) of a grid phase is on the grid."""
_TWO_PI = 2.0 * math.pi
_ULP_2PI = math.ulp(_TWO_PI)
_ALIGNMENT = ALIGNMENT_TOL * 2 * math.pi


@kernel(inline="always")
def grid_divisor(delta):
    """Steps per mesh period ``G = round(2 pi / delta)`` of a phase step ``delta = N_p omega h`` [rad],
    or 0 when ``G delta`` misses ``2 pi`` by more than :data:`ALIGNMENT_TOL` (relative) or ``G`` is
    outside ``1..MAX_SLOTS_PER_PERIOD`` (rounding half to even, as Python's ``round``)."""
    if not delta > 0.0:
        return 0
    g = np.rint(_TWO_PI / delta)
    if not 1.0 <= g <= MAX_SLOTS_PER_PERIOD or abs(g * delta - _TWO_PI) > _ALIGNMENT:
        return 0
    return int(g)


@kernel(inline="always")
def plan_phase(psi, delta, slots, origin):
    """Where a call starting at mesh phase ``psi`` [rad] with phase step ``delta`` [rad] runs on the grid
    of reference ``(slots, origin)``: the one implementation of the plan (:func:`sbg_fmu.stepper.run_intervals`, the
    multi-interval driver :func:`advance_intervals`, the lanes of ``sbg_fmu.batch``).

    Returns ``(slots', origin', slot0, psi0, spacing)``: the reference the call uses (the given one
    while the step has ``slots`` steps per period and ``psi`` lies within :data:`SNAP_ULPS` ulps of
    its grid, else re-anchored at ``psi``), the start slot, its phase [rad] and ``2 pi / G`` [rad];
    ``slots' = 0`` (and ``slot0 = -1``) when the step does not divide the mesh period or ``psi`` is
    not finite.
    """
    g = grid_divisor(delta)
    if g == 0 or not np.isfinite(psi):
        return 0, origin, -1, np.nan, np.nan
    spacing = _TWO_PI / g
    offset = psi - np.floor(psi / spacing) * spacing
    # the phase is only known to its rounding: stay on the grid within a few ulps of it
    tol = SNAP_ULPS * (np.spacing(abs(psi)) + _ULP_2PI)
    shift = (offset - origin) % spacing
    if g != slots or min(shift, spacing - shift) > tol:
        slots, origin = g, offset
    index = np.rint((psi - origin) / spacing)
    return slots, origin, int(index) % slots, origin + index * spacing, spacing


def stage_fractions(a: np.ndarray) -> np.ndarray:
    """Stage time fractions ``c_s = sum_q a_sq`` of an explicit Runge-Kutta tableau."""
    return np.ascontiguousarray(a.sum(axis=1))
