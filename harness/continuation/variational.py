"""Variational equations of the gear-pair model, compiled (numba).

The state ``y = [lambda, lambda_dot, phi_p, omega_p]`` is integrated together
with a sensitivity matrix ``V`` of shape ``(4, N_COLUMNS)``:

* columns 0-3: the tangent map ``dy(t)/dy(0)`` (``V(0) = I``);
* column ``COL_PERIOD``: ``dy/dT`` at fixed mesh phase, for the prescribed-speed
  map over one mesh period ``T = 2 pi / (N_p omega_p)``. With ``s = t / T`` the
  flow is ``dX/ds = T f(X, psi0 + 2 pi s)`` (the prescribed-speed field does not
  depend on ``omega_p`` except through the phase), so ``W = dX/dT`` obeys
  ``dW/dt = J W + f_{lambda, lambda_dot} / T`` with ``W(0) = 0``;
* column ``COL_TORQUE``: ``dy/dT_m`` (forcing ``df/dT_m``).

With damping on the relative rate (``damping_on="relative_rate"``, Eq. 8) the
field also depends on ``omega_p`` through ``e_dot = de^F/dpsi N_p omega_p``,
so the period column gains the forcing ``(df/domega_p)(domega_p/dT)`` with
``domega_p/dT = -omega_p / T``.

The Jacobian ``J = df/dy`` uses the mesh-force derivatives
``dF_n/dlambda = dF_el/dd`` (tangent stiffness of :func:`sbg_fmu.equations.force_law`),
``dF_n/dlambda_dot = C`` and ``dF_n/dphi_p = N_p dF_el/dpsi`` with
``dF_el/dpsi = P_psi(d, psi) - P_d(d, psi) e'(psi)`` (forward flank) and
``-(P_psi + P_d e'^R)`` (backside), ``P_psi`` from :func:`force_law_phase`.
Damping on the relative rate leaves ``dF_n/dlambda`` and ``dF_n/dlambda_dot``
unchanged and adds the phase and speed dependence of ``-C e_dot``:
``dF_n/dphi_p += -C N_p^2 omega_p e''^F(psi)`` and
``dF_n/domega_p = -C N_p e'^F(psi)`` (drive flank in every contact state).
Within a sub-step the Jacobian uses the contact state of the sub-step's start.

Step splitting is that of :func:`sbg_fmu.integrator.advance`: each step that
changes a gap sign is cut at the transition located by
:func:`sbg_fmu.integrator.earliest_crossing`, so the state sequence is the base
integrator's (bit for bit) and every sub-step sees one contact state, where
the field is smooth. The field is continuous across a transition
(``F_el = 0`` on both sides of ``g = 0``), so the jump of the flow derivative,
the saltation matrix ``I + (f^+ - f^-) n^T / (n^T f^-)``, is the identity: no
correction is applied at events. The sensitivities are the Runge-Kutta method
applied to the variational system with the Jacobian at each stage
(internal differentiation), i.e. the exact derivative of the discrete step
for fixed sub-step lengths.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from sbg_fmu.equations import (A, BACKSIDE, DAMPING, FORWARD, I_P, M_EQ, MODE, N_P,
                               PRESCRIBED, R_P, RELATIVE, RELATIVE_RATE, contact_state, derivatives, gaps)
from sbg_fmu.equations import cell_of, force_law
from sbg_fmu.fourier import series, series_slope
from sbg_fmu.integrator import MAX_SUBSTEPS, earliest_crossing
from sbg_fmu.jit import kernel

N_COLUMNS = 6
"""Columns of the sensitivity matrix: 4 tangent, period, torque."""
COL_PERIOD, COL_TORQUE = 4, 5


@kernel(inline="always")
def force_law_phase(cells, width, end, d, cos_j, sin_j):
    """Phase derivative ``dP/dpsi`` [N/rad] of a force table at deflection ``d`` [m].

    Same table layout as :func:`sbg_fmu.equations.force_law`:
    ``P = A_0(d) + sum_j A_j(d) cos(j psi) + B_j(d) sin(j psi)``, so
    ``dP/dpsi = sum_j j (B_j(d) cos(j psi) - A_j(d) sin(j psi))``.
    """
    n_harm = (cells.shape[1] - 1) // 2
    n_cells = cells.shape[0]
    k = cell_of(d, width, n_cells)
    out = 0.0
    if k >= n_cells:
        u = d - n_cells * width
        for j in range(n_harm):
            vc = end[1 + j, 0] + end[1 + j, 1] * u
            vs = end[1 + n_harm + j, 0] + end[1 + n_harm + j, 1] * u
            out += (j + 1) * (vs * cos_j[j] - vc * sin_j[j])
        return out
    u = d - k * width
    q = cells[k]
    for j in range(n_harm):
        c = 1 + j
        s = 1 + n_harm + j
        vc = ((q[c, 3] * u + q[c, 2]) * u + q[c, 1]) * u + q[c, 0]
        vs = ((q[s, 3] * u + q[s, 2]) * u + q[s, 1]) * u + q[s, 0]
        out += (j + 1) * (vs * cos_j[j] - vc * sin_j[j])
    return out


@kernel
def force_gradient(y, p, gte, gte_rate, fwd, rev, state, cos_j, sin_j, grad):
    """Fill ``grad = dF_n/dy`` [N/m, N s/m, N/rad, 0] at ``y`` for contact state ``state``.

    The state is that of the sub-step (its start), not of the stage point:
    the Jacobian jumps at a transition and the stages of a sub-step that ends
    at a located event reach just past it.
    """
    g_f, g_r = gaps(y, p, gte, cos_j, sin_j)  # also sets the harmonics of psi = N_p phi_p
    grad[0] = 0.0
    grad[1] = p[DAMPING]
    grad[2] = 0.0
    grad[3] = 0.0
    if state == FORWARD:
        _, k = force_law(fwd[0], fwd[1], fwd[2], g_f, cos_j, sin_j)
        dpsi = force_law_phase(fwd[0], fwd[1], fwd[2], g_f, cos_j, sin_j)
        grad[0] = k
        grad[2] = p[N_P] * (dpsi - k * series(gte_rate[0], cos_j, sin_j))
    elif state == BACKSIDE:
        _, k = force_law(rev[0], rev[1], rev[2], -g_r, cos_j, sin_j)
        dpsi = force_law_phase(rev[0], rev[1], rev[2], -g_r, cos_j, sin_j)
        grad[0] = k
        grad[2] = -p[N_P] * (dpsi + k * series(gte_rate[1], cos_j, sin_j))
    if p[RELATIVE] == RELATIVE_RATE:  # damping -C e_dot, e_dot = e'^F(psi) N_p omega_p
        grad[2] -= p[DAMPING] * p[N_P] * p[N_P] * y[3] * series_slope(gte_rate[0], cos_j, sin_j)
        grad[3] = -p[DAMPING] * p[N_P] * series(gte_rate[0], cos_j, sin_j)
    return state


@kernel
def variational_rate(y, dy, v, p, gte, gte_rate, fwd, rev, period, state, cos_j, sin_j, grad, dv):
    """Fill ``dv = J(y) v + forcing`` for all sensitivity columns (``dy = f(y)`` given)."""
    force_gradient(y, p, gte, gte_rate, fwd, rev, state, cos_j, sin_j, grad)
    c_lam = 1.0 / p[M_EQ]
    prescribed = p[MODE] == PRESCRIBED
    c_phi = 0.0 if prescribed else p[R_P] * p[A] / p[I_P]
    for c in range(v.shape[1]):
        dfn = grad[0] * v[0, c] + grad[1] * v[1, c] + grad[2] * v[2, c] + grad[3] * v[3, c]
        dv[0, c] = v[1, c]
        dv[1, c] = -c_lam * dfn
        dv[2, c] = v[3, c]
        dv[3, c] = -c_phi * dfn
    if v.shape[1] > COL_PERIOD:
        dv[0, COL_PERIOD] += dy[0] / period
        dv[1, COL_PERIOD] += dy[1] / period
        if prescribed:  # the speed omega_p = 2 pi / (N_p T) moves with T: domega_p/dT = -omega_p / T
            dv[1, COL_PERIOD] += c_lam * grad[3] * y[3] / period
    if v.shape[1] > COL_TORQUE:
        if prescribed:
            dv[1, COL_TORQUE] += 1.0 / (p[R_P] * p[A] * p[M_EQ])
        else:
            dv[1, COL_TORQUE] += p[A] * p[R_P] / p[I_P]
            dv[3, COL_TORQUE] += 1.0 / p[I_P]


@kernel
def rk_step_variational(y, v, h, p, gte, gte_rate, fwd, rev, a, b, period, work, y_out, v_out):
    """One Runge-Kutta step of ``(y, V)``; ``y`` stages exactly as :func:`sbg_fmu.integrator.rk_step`."""
    k, kv, ytmp, vtmp, grad, cos_j, sin_j = work
    n_st = b.shape[0]
    n_col = v.shape[1]
    g_f, g_r = gaps(y, p, gte, cos_j, sin_j)
    state = contact_state(g_f, g_r)
    for s in range(n_st):
        for i in range(4):
            acc = y[i]
            for j in range(s):
                acc += h * a[s, j] * k[j, i]
            ytmp[i] = acc
            for c in range(n_col):
                accv = v[i, c]
                for j in range(s):
                    accv += h * a[s, j] * kv[j, i, c]
                vtmp[i, c] = accv
        derivatives(ytmp, p, gte, gte_rate, fwd, rev, cos_j, sin_j, k[s])
        variational_rate(ytmp, k[s], vtmp, p, gte, gte_rate, fwd, rev, period, state, cos_j, sin_j, grad, kv[s])
    for i in range(4):
        acc = 0.0
        for s in range(n_st):
            acc += b[s] * k[s, i]
        y_out[i] = y[i] + h * acc
        for c in range(n_col):
            accv = 0.0
            for s in range(n_st):
                accv += b[s] * kv[s, i, c]
            v_out[i, c] = v[i, c] + h * accv


@njit(cache=True, error_model="numpy")
def advance_variational(y, v, h, n_steps, p, gte, gte_rate, fwd, rev, a, b, period, base_work, work):
    """Integrate ``(y, V)`` in place over ``n_steps`` steps of ``h`` [s], splitting at contact events.

    ``base_work`` is :func:`sbg_fmu.integrator.workspace` (used by the event
    location), ``work`` is :func:`workspace`. Returns the number of located
    events, or -1 if the state became non-finite.
    """
    y_end = np.empty(4)
    v_end = np.empty_like(v)
    y_cross = np.empty(4)
    cos_j, sin_j = work[5], work[6]
    events = 0
    for _ in range(n_steps):
        remaining = h
        for sub in range(MAX_SUBSTEPS + 1):
            g_f0, g_r0 = gaps(y, p, gte, cos_j, sin_j)
            rk_step_variational(y, v, remaining, p, gte, gte_rate, fwd, rev, a, b, period, work, y_end, v_end)
            g_f1, g_r1 = gaps(y_end, p, gte, cos_j, sin_j)
            cross_f = (g_f0 > 0.0) != (g_f1 > 0.0)
            cross_r = (g_r0 < 0.0) != (g_r1 < 0.0)
            if sub == MAX_SUBSTEPS or not (cross_f or cross_r):
                break
            theta = earliest_crossing(y, y_end, remaining, cross_f, cross_r, p, gte, gte_rate, fwd, rev, a, b,
                                      base_work, y_cross)
            events += 1
            rk_step_variational(y, v, theta * remaining, p, gte, gte_rate, fwd, rev, a, b, period, work,
                                y_end, v_end)
            y[:] = y_cross
            v[:, :] = v_end
            remaining = remaining * (1.0 - theta)
        for i in range(4):
            if not np.isfinite(y_end[i]):
                return -1
        y[:] = y_end
        v[:, :] = v_end
    return events


def workspace(n_stages: int, n_harm: int, n_columns: int = N_COLUMNS):
    """Scratch arrays for :func:`rk_step_variational` and :func:`advance_variational`."""
    n = max(n_harm, 1)
    return (np.zeros((n_stages, 4)), np.zeros((n_stages, 4, n_columns)), np.zeros(4),
            np.zeros((4, n_columns)), np.zeros(4), np.zeros(n), np.zeros(n))
