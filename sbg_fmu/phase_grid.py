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
:func:`sbg_fmu.integrator.split_step` from the slot's phase, so contact
transitions are located exactly as there.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .equations import (A, B, DAMPING, M_EQ, N_P, OMEGA_IN, R_P, RELATIVE, RELATIVE_RATE, T_M, cell_of,
                        contact_state, gaps)
from .fourier import harmonics, series
from .integrator import _accumulate, split_step
from .jit import kernel

MAX_SLOTS_PER_PERIOD = 4096
"""Largest grid (steps per mesh period) tabulated; finer calls use the general stepper."""
ALIGNMENT_TOL = 1e-13
"""Relative tolerance on ``G h N_p omega = 2 pi`` for a call to use the grid (the phase
then advances by exactly ``2 pi / G`` per step: a speed error below this)."""


@njit(cache=True, error_model="numpy")
def fill_grid(origin, spacing, c_stage, gte, gte_rate, w, e, cell_cache):
    """Tabulate weights, GTE and drive-flank GTE slope at ``psi = origin + spacing (j + c_s)``;
    empty the cell caches. ``e[j, s] = (e^F, e^R, de^F/dpsi)``."""
    n_harm = (gte.shape[1] - 1) // 2
    cos_j = np.zeros(max(n_harm, 1))
    sin_j = np.zeros(max(n_harm, 1))
    for j in range(w.shape[0]):
        for s in range(w.shape[1]):
            harmonics(origin + spacing * (j + c_stage[s]), n_harm, cos_j, sin_j)
            w[j, s, 0] = 1.0
            for q in range(n_harm):
                w[j, s, 1 + q] = cos_j[q]
                w[j, s, 1 + n_harm + q] = sin_j[q]
            e[j, s, 0] = series(gte[0], cos_j, sin_j)
            e[j, s, 1] = series(gte[1], cos_j, sin_j)
            e[j, s, 2] = series(gte_rate[0], cos_j, sin_j)
            cell_cache[j, s, 0] = -1
            cell_cache[j, s, 1] = -1


@kernel(inline="always")
def slot_force(d, law, w, cell_cache, cubic, j, s, flank):
    """Force [N] of a flank law ``(cells, width, end)`` at deflection ``d >= 0`` [m] at slot (j, s).

    Cell ``k = int(d / width)``; the law's cubic on it, summed over the harmonics
    with the slot's weights, is kept in ``cubic[j, s, flank] = (c0, c1, c2, c3, k width)``
    and reused while the deflection stays in that cell.
    """
    cells, width, end = law
    n_cells = cells.shape[0]
    kc = cell_of(d, width, n_cells)
    if kc != cell_cache[j, s, flank]:
        if kc >= n_cells:  # linear tail beyond the table (Eq. 17/18 extended); not cached
            u = d - n_cells * width
            f = 0.0
            for q in range(w.shape[2]):
                f += w[j, s, q] * (end[q, 0] + end[q, 1] * u)
            return f
        c0 = c1 = c2 = c3 = 0.0
        for q in range(w.shape[2]):
            wq = w[j, s, q]
            c0 += wq * cells[kc, q, 0]
            c1 += wq * cells[kc, q, 1]
            c2 += wq * cells[kc, q, 2]
            c3 += wq * cells[kc, q, 3]
        cubic[j, s, flank, 0] = c0
        cubic[j, s, flank, 1] = c1
        cubic[j, s, flank, 2] = c2
        cubic[j, s, flank, 3] = c3
        cubic[j, s, flank, 4] = kc * width
        cell_cache[j, s, flank] = kc
    u = d - cubic[j, s, flank, 4]
    return (cubic[j, s, flank, 0] + cubic[j, s, flank, 1] * u) \
        + (u * u) * (cubic[j, s, flank, 2] + cubic[j, s, flank, 3] * u)


@kernel(inline="always")
def slot_elastic_force(lam, b, fwd, rev, w, e, cell_cache, cubic, j, s):
    """Elastic mesh force [N] at DTE ``lam`` [m] and slot (j, s) (Eq. 8, 14)."""
    g = lam - (e[j, s, 0] + b)
    if g > 0.0:
        return slot_force(g, fwd, w, cell_cache, cubic, j, s, 0)
    g = lam - (e[j, s, 1] - b)
    if g < 0.0:
        return -slot_force(-g, rev, w, cell_cache, cubic, j, s, 1)
    return 0.0


@kernel
def advance_grid(y, h, n_steps, slot0, psi0, spacing, p, gte, gte_rate, fwd, rev, a, b, grid, work, stats):
    """Integrate ``y`` in place over ``n_steps`` steps of ``h`` [s] on the phase grid.

    The stages integrate ``(lambda, lambda_dot)`` of Eq. 13,
    ``m_eq lambda_ddot = T_m / (r_p a) - C v_d - F_el(lambda, psi)``, with
    ``psi`` the slot's phase and ``v_d`` the damped rate of
    :func:`sbg_fmu.equations.damped_rate` (``lambda_dot``, or
    ``lambda_dot - de^F/dpsi N_p omega`` from the slot's slope). ``slot0``: grid index of the start phase ``psi0``
    [rad]; ``spacing = 2 pi / G`` [rad]; ``grid``: :attr:`PhaseGrid.arrays`
    ``(w, e, cell_cache, cubic, ha, hb)`` (the last two are scratch for ``h a``
    and ``h b``). Same statistics and return value as
    :func:`sbg_fmu.integrator.advance`; on return ``y[2]`` is the pinion angle of
    the last phase reached [rad] and ``y[3]`` the prescribed speed [rad/s].
    """
    w, e, cell_cache, cubic, ha, hb = grid
    k, y_end = work[0], work[3]
    n_grid = w.shape[0]
    n_st = b.shape[0]
    half_b = p[B]
    inv_m = 1.0 / p[M_EQ]
    load = p[T_M] / (p[R_P] * p[A])
    damping = p[DAMPING]
    teeth = p[N_P]
    relative = p[RELATIVE] == RELATIVE_RATE
    rate_scale = teeth * p[OMEGA_IN]  # e_dot = de/dpsi * N_p omega
    y[3] = p[OMEGA_IN]
    for s in range(n_st):
        hb[s] = h * b[s]
        for q in range(n_st):
            ha[s, q] = h * a[s, q]
    j = slot0
    g_f1 = y[0] - (e[j, 0, 0] + half_b)
    g_r1 = y[0] - (e[j, 0, 1] - half_b)
    for n in range(n_steps):
        jn = j + 1 if j + 1 < n_grid else 0
        g_f0, g_r0 = g_f1, g_r1
        for s in range(n_st):  # Runge-Kutta stages of (lambda, lambda_dot); the phase is the slot's
            lam = y[0]
            rate = y[1]
            for q in range(s):
                lam += ha[s, q] * k[q, 0]
                rate += ha[s, q] * k[q, 1]
            f_el = slot_elastic_force(lam, half_b, fwd, rev, w, e, cell_cache, cubic, j, s)
            k[s, 0] = rate
            if relative:
                rate -= rate_scale * e[j, s, 2]
            k[s, 1] = (load - damping * rate - f_el) * inv_m
        acc0 = 0.0
        acc1 = 0.0
        for s in range(n_st):
            acc0 += hb[s] * k[s, 0]
            acc1 += hb[s] * k[s, 1]
        y_end[0] = y[0] + acc0
        y_end[1] = y[1] + acc1
        g_f1 = y_end[0] - (e[jn, 0, 0] + half_b)
        g_r1 = y_end[0] - (e[jn, 0, 1] - half_b)
        if ((g_f0 > 0.0) != (g_f1 > 0.0)) or ((g_r0 < 0.0) != (g_r1 < 0.0)):
            # a contact transition: redo the step with the general split step from the slot's phase
            y[2] = (psi0 + n * spacing) / teeth
            g_f0, g_r0 = gaps(y, p, gte, work[5], work[6])
            split_step(y, h, g_f0, g_r0, p, gte, gte_rate, fwd, rev, a, b, work, stats)
            g_f1 = y_end[0] - (e[jn, 0, 0] + half_b)
            g_r1 = y_end[0] - (e[jn, 0, 1] - half_b)
        else:
            _accumulate(stats, y, y_end, h, contact_state(g_f0, g_r0))
        if not (np.isfinite(y_end[0]) and np.isfinite(y_end[1])):
            y[2] = (psi0 + n * spacing) / teeth
            y[3] = p[OMEGA_IN]
            return 1
        y[0] = y_end[0]
        y[1] = y_end[1]
        j = jn
    y[2] = (psi0 + n_steps * spacing) / teeth
    y[3] = p[OMEGA_IN]
    return 0


def stage_fractions(a: np.ndarray) -> np.ndarray:
    """Stage time fractions ``c_s = sum_q a_sq`` of an explicit Runge-Kutta tableau."""
    return np.ascontiguousarray(a.sum(axis=1))


_ULP_2PI = math.ulp(2.0 * math.pi)


class PhaseGrid:
    """The phase reference and slot tables of one model.

    The reference ``(slots, origin)`` -- steps per mesh period ``G`` and the phase
    ``origin`` [rad] of slot 0, in ``[0, 2 pi / G)`` -- is part of the model state
    (``Model.get_state``): a call reuses it while its step has the same ``G`` and
    its start phase lies on the grid to within the phase's own rounding, otherwise
    the grid is re-anchored at the start phase. The tables are a cache of the
    reference (rebuilt whenever it changes), so a restored state continues
    exactly as the original run did.

    Parameters
    ----------
    gte : numpy.ndarray, shape (2, 2 s + 1)
        GTE series of the forward and backside flank [m] (``sbg_fmu.fourier`` layout).
    gte_rate : numpy.ndarray, shape (2, 2 s + 1)
        Their phase derivatives [m/rad].
    a : numpy.ndarray
        Runge-Kutta matrix of the method (its row sums are the stage fractions).
    """

    def __init__(self, gte: np.ndarray, gte_rate: np.ndarray, a: np.ndarray):
        self._gte = gte
        self._gte_rate = gte_rate
        self._c = stage_fractions(a)
        self.slots = 0
        self.origin = 0.0
        self.builds = 0
        self.arrays = None
        self._built = None

    @property
    def reference(self) -> tuple[int, float]:
        """``(slots, origin)``; ``slots = 0`` before the first grid call."""
        return self.slots, self.origin

    @reference.setter
    def reference(self, value) -> None:
        slots, origin = int(value[0]), float(value[1])
        if not (0 <= slots <= MAX_SLOTS_PER_PERIOD and math.isfinite(origin)):
            raise ValueError(f"bad phase-grid reference {value!r}")
        self.slots, self.origin = slots, origin

    def plan(self, psi: float, delta: float):
        """``(slot0, psi0, spacing)`` for a call starting at mesh phase ``psi`` [rad] with phase
        step ``delta = N_p omega h`` [rad], or None when the step does not divide the mesh period."""
        psi, delta = float(psi), float(delta)
        if not (math.isfinite(psi) and delta > 0.0):
            return None
        slots = round(2.0 * math.pi / delta)
        if not 1 <= slots <= MAX_SLOTS_PER_PERIOD or abs(slots * delta - 2.0 * math.pi) > ALIGNMENT_TOL * 2 * math.pi:
            return None
        spacing = 2.0 * math.pi / slots
        offset = psi - math.floor(psi / spacing) * spacing
        # the phase is only known to its rounding: stay on the grid within a few ulps of it
        tol = 64.0 * (math.ulp(psi) + _ULP_2PI)
        shift = (offset - self.origin) % spacing
        if slots != self.slots or min(shift, spacing - shift) > tol:
            self.slots, self.origin = slots, offset
        if self._built != (self.slots, self.origin):
            self._build(spacing)
        index = round((psi - self.origin) / spacing)
        return int(index % slots), self.origin + index * spacing, spacing

    def _build(self, spacing: float) -> None:
        n_st, n_coef = self._c.size, self._gte.shape[1]
        w = np.empty((self.slots, n_st, n_coef))
        e = np.empty((self.slots, n_st, 3))
        cell_cache = np.empty((self.slots, n_st, 2), dtype=np.int64)
        cubic = np.zeros((self.slots, n_st, 2, 5))
        fill_grid(self.origin, spacing, self._c, self._gte, self._gte_rate, w, e, cell_cache)
        self.arrays = (w, e, cell_cache, cubic, np.zeros((n_st, n_st)), np.zeros(n_st))
        self._built = (self.slots, self.origin)
        self.builds += 1
