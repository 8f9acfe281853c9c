"""Tangent dynamics of the prescribed-speed model on the mesh-phase grid, and its Lyapunov exponents.

With the pinion speed prescribed (Eq. 13) the phase is a known function of
time, so the variational equations of ``(lambda, lambda_dot)`` decouple from
the phase direction (whose exponent is exactly 0): a tangent vector
``v = (dlambda, dlambda_dot)`` obeys the 2 x 2 linear system

    dv0/dt = v1,    dv1/dt = -(k(t) v0 + C v1) / m_eq,

the ``(lambda, lambda_dot)`` block of ``J`` in :mod:`sbg_fmu.variational`:
``k = dF_el/dlambda`` the tangent stiffness of the contacting flank's force
law (0 when separated), ``C`` the damping (``dv_d/dlambda_dot = 1`` for both
damping options). :func:`advance_grid_tangent` integrates the state exactly as
:func:`sbg_fmu.phase_grid.advance_grid` does (its :func:`grid_stages`, the
slot tables and force-law cell caches, the shared
:func:`sbg_fmu.integrator.split_step` for every step in which a gap changes
sign) and the two tangent columns with the same Runge-Kutta stages, the
Jacobian at each stage (internal differentiation, as
:func:`sbg_fmu.integrator.rk_step`). As there, the Jacobian of a (sub-)step
uses the contact state of its start; the stiffness is the slope of the slot's
cached force-law cubic (:func:`sbg_fmu.equations.cubic_slope`, the same form as
:func:`sbg_fmu.equations.force_law`). The field is continuous at a contact
transition, so the saltation matrix is the identity and nothing is applied
at events (:mod:`sbg_fmu.variational`); steps with a transition are the
general split step with the tangent columns carried, cut at the located event.

:func:`lyapunov_grid` is the Benettin/QR loop over mesh periods, compiled:
the two columns are re-orthonormalised once per mesh period by Gram-Schmidt
in the scaled coordinates ``(lambda / b, lambda_dot / (b omega_n))`` (as
:func:`harness.continuation.lyapunov.lyapunov_spectrum`, whose first two
exponents these are), and the running estimates are the time means of
``log |R_ii|``.

References
----------
G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Meccanica 15 (1980) 9-20,
doi:10.1007/BF02128236; E. Hairer, S. P. Norsett, G. Wanner, Solving Ordinary
Differential Equations I (1993), Sec. II.1.
"""
from __future__ import annotations

import math

import numpy as np

from . import integrator
from .equations import BACKSIDE, FORWARD, P_MODE, P_N_P, P_OMEGA, PRESCRIBED, cell_cubic, cell_of, cubic_slope
from .jit import kernel
from .phase_grid import GridArrays, GridPlan, cache_arrays, fill_grid, slot_force, slot_loop, stage_fractions

N_TANGENT = 2
"""Tangent columns carried (the ``(lambda, lambda_dot)`` plane)."""


@kernel(inline="always")
def slot_stiffness(d, law, grid, j, s, flank):
    """Tangent stiffness ``dF/dd`` [N/m] of a flank's force law at deflection ``d`` [m] and slot (j, s):
    the slope of the cell's cubic (:func:`sbg_fmu.equations.cubic_slope`), from the slot's cache
    (filled by :func:`sbg_fmu.phase_grid.slot_force` on a miss); ``c1`` on the linear tail."""
    n_cells = law.cells.shape[0] - 1
    kc = cell_of(d, law.width, n_cells)
    if kc == n_cells:  # the linear tail (as sbg_fmu.equations.force_law)
        return cell_cubic(law.cells, kc, grid.w[j, s])[1]
    if kc != grid.cell[j, s, flank]:
        slot_force(d, law, grid, j, s, flank)
    c = grid.cubic
    return cubic_slope(c[j, s, flank, 1], c[j, s, flank, 2], c[j, s, flank, 3], d - c[j, s, flank, 4])


@kernel(inline="always")
def slot_elastic_stiffness(lam, state, half_b, tables, grid, j, s):
    """``dF_el/dlambda`` [N/m] at DTE ``lam`` [m], slot (j, s), for contact state ``state`` (that of the
    step's start, as :func:`sbg_fmu.variational.force_gradient`)."""
    e = grid.e
    if state == FORWARD:
        return slot_stiffness(lam - (e[j, s, 0] + half_b), tables.fwd, grid, j, s, 0)
    if state == BACKSIDE:
        return slot_stiffness(-(lam - (e[j, s, 1] - half_b)), tables.rev, grid, j, s, 1)
    return 0.0


@kernel(inline="always")
def tangent_stages(y, v, j, state, const, tables, grid, k, kv):
    """Stage derivatives ``kv[s, 0:2, c]`` of the tangent columns ``v[0:2, c]`` for the state stages
    ``k`` of :func:`sbg_fmu.phase_grid.grid_stages` (same step, same ``grid.ha``)."""
    ha = grid.ha
    for s in range(ha.shape[0]):
        lam = y[0]
        for q in range(s):
            lam += ha[s, q] * k[q, 0]
        stiff = slot_elastic_stiffness(lam, state, const.half_b, tables, grid, j, s)
        for c in range(N_TANGENT):
            v0 = v[0, c]
            v1 = v[1, c]
            for q in range(s):
                v0 += ha[s, q] * kv[q, 0, c]
                v1 += ha[s, q] * kv[q, 1, c]
            kv[s, 0, c] = v1
            kv[s, 1, c] = -const.inv_m * (stiff * v0 + const.damping * v1)


@kernel(inline="always")
def tangent_step(y, v, j, state, const, tables, grid, work):
    """The tangent columns' end of a grid step without a transition, into ``work.v_end``: the
    stages of :func:`tangent_stages` from the state stages in ``work.k`` (the ``tangent`` of
    :func:`sbg_fmu.phase_grid.slot_loop`)."""
    hb, kv, v_end = grid.hb, work.kv, work.v_end
    tangent_stages(y, v, j, state, const, tables, grid, work.k, kv)
    for c in range(N_TANGENT):
        d0 = 0.0
        d1 = 0.0
        for s in range(hb.shape[0]):
            d0 += hb[s] * kv[s, 0, c]
            d1 += hb[s] * kv[s, 1, c]
        v_end[0, c] = v[0, c] + d0
        v_end[1, c] = v[1, c] + d1
        v_end[2, c] = 0.0
        v_end[3, c] = 0.0


@kernel
def advance_grid_tangent(y, v, h, n_steps, plan, p, tables, method, grid, work, stats):
    """:func:`sbg_fmu.phase_grid.advance_grid` with the tangent columns ``v`` carried.

    ``v`` : shape (4, 2), the tangent columns (rows 2-3 zero: the phase is prescribed);
    ``work`` : a :class:`sbg_fmu.integrator.Workspace` with 2 sensitivity columns. Other
    arguments and the return value as :func:`sbg_fmu.phase_grid.advance_grid`; the state
    sequence is that of ``advance_grid``: the same slot loop
    (:func:`sbg_fmu.phase_grid.slot_loop`) with :func:`tangent_step`.
    """
    return slot_loop(y, v, h, 0, n_steps, plan, p, tables, method, grid, work, stats, tangent_step)


@kernel
def lyapunov_grid(y, v, h, steps, plan, p, tables, method, grid, work, stats, scale, conv):
    """Benettin/QR over ``conv.shape[0]`` mesh periods of ``steps`` steps of ``h`` [s] each.

    After each period the columns ``v[0:2]`` are re-orthonormalised (Gram-Schmidt, positive
    ``R`` diagonal) in the coordinates ``scale * (lambda, lambda_dot)``; ``conv[k]`` are the
    running estimates of the two exponents [1/s] after ``k + 1`` periods. Returns 0, or 1
    if the state turned non-finite (rows of ``conv`` from that period on are NaN).
    """
    slot0, psi0, spacing, origin = plan
    period = steps * h
    log0 = 0.0
    log1 = 0.0
    s0 = scale[0]
    s1 = scale[1]
    for k in range(conv.shape[0]):
        plan_k = GridPlan(slot0, psi0 + (k * steps) * spacing, spacing, origin)
        if advance_grid_tangent(y, v, h, steps, plan_k, p, tables, method, grid, work, stats) != 0:
            for i in range(k, conv.shape[0]):
                conv[i, 0] = np.nan
                conv[i, 1] = np.nan
            return 1
        a00 = s0 * v[0, 0]
        a10 = s1 * v[1, 0]
        a01 = s0 * v[0, 1]
        a11 = s1 * v[1, 1]
        r11 = math.hypot(a00, a10)
        q0 = a00 / r11
        q1 = a10 / r11
        r12 = q0 * a01 + q1 * a11
        b0 = a01 - r12 * q0
        b1 = a11 - r12 * q1
        r22 = math.hypot(b0, b1)
        log0 += math.log(r11)
        log1 += math.log(r22)
        v[0, 0] = q0 / s0
        v[1, 0] = q1 / s1
        v[0, 1] = (b0 / r22) / s0
        v[1, 1] = (b1 / r22) / s1
        conv[k, 0] = log0 / ((k + 1) * period)
        conv[k, 1] = log1 / ((k + 1) * period)
    return 0


def section_grid(tables, method: integrator.Tableau, slots: int) -> GridArrays:
    """Slot tables of a grid of ``slots`` steps per mesh period with slot 0 on the section
    ``psi = 0`` (empty caches)."""
    c = stage_fractions(method.a)
    n_st, n_coef = c.size, tables.gte.shape[1]
    grid = GridArrays(np.empty((slots, n_st, n_coef)), np.empty((slots, n_st, 3)), *cache_arrays(slots, n_st),
                      np.zeros((n_st, n_st)), np.zeros(n_st))
    fill_grid(0.0, 2.0 * math.pi / slots, c, tables.gte, tables.gte_rate, grid)
    return grid


def lyapunov_exponents(p: np.ndarray, tables, method: integrator.Tableau, y0, steps: int, periods: int,
                       scale) -> np.ndarray:
    """Running estimates [1/s], shape ``(periods, 2)``, of the two exponents of the ``(lambda, lambda_dot)``
    tangent map from the state ``y0`` on the section (phase 0), prescribed speed ``p[P_OMEGA]``.

    ``steps`` steps per mesh period ``T = 2 pi / (N_p omega_p)``; ``scale`` (2,): the coordinates
    of the QR, ``(1 / b, 1 / (b omega_n))``. Rows after a non-finite state are NaN.
    """
    if p[P_MODE] != PRESCRIBED:
        raise ValueError("the grid tangent stepper needs prescribed speed (mode='prescribed')")
    if not (isinstance(steps, (int, np.integer)) and steps >= 1 and isinstance(periods, (int, np.integer))
            and periods >= 1):
        raise ValueError(f"`steps` and `periods` must be integers >= 1, got {steps!r}, {periods!r}")
    omega = float(p[P_OMEGA])
    if not (math.isfinite(omega) and omega > 0.0):
        raise ValueError(f"the prescribed speed must be finite and > 0, got {omega!r}")
    period = 2.0 * math.pi / (p[P_N_P] * omega)
    grid = section_grid(tables, method, int(steps))
    y = np.array([float(y0[0]), float(y0[1]), 0.0, omega])
    scale = np.ascontiguousarray(scale, dtype=float)
    v = np.zeros((4, N_TANGENT))
    v[0, 0], v[1, 1] = 1.0 / scale[0], 1.0 / scale[1]
    n_harm = (tables.gte.shape[1] - 1) // 2
    work = integrator.workspace(method, n_harm, N_TANGENT)
    stats = np.zeros(integrator.N_STATS)
    stats[integrator.ST_MIN], stats[integrator.ST_MAX] = np.inf, -np.inf
    conv = np.empty((int(periods), 2))
    lyapunov_grid(y, v, period / steps, int(steps), GridPlan(0, 0.0, 2.0 * math.pi / steps, 0.0), p, tables,
                  method.arrays, grid, work, stats, scale, conv)
    return conv
