"""Variational equations of the gear-pair model: the mesh-force Jacobian, compiled (numba).

The state ``y = [lambda, lambda_dot, phi_p, omega_p]`` is integrated together
with a sensitivity matrix ``V`` of shape ``(4, n_columns)`` by the steppers of
``sbg_fmu.integrator`` (``n_columns = 0``: none). The columns used by the
continuation tools:

* columns 0-3: the tangent map ``dy(t)/dy(0)`` (``V(0) = I``);
* column ``COL_PERIOD``: ``T dy/dT = dy/d(ln T)`` at fixed mesh phase, for the
  prescribed-speed map over one mesh period ``T = 2 pi / (N_p omega_p)``. With
  ``s = t / T`` the flow is ``dX/ds = T f(X, psi0 + 2 pi s, omega_p(T))``, so
  ``W = T dX/dT`` obeys ``dW/dt = J W + f_{lambda, lambda_dot} - omega_p df/domega_p``
  with ``W(0) = 0`` (``domega_p/dT = -omega_p / T``; ``df/domega_p`` is non-zero
  only with damping on the relative rate, through ``e_dot``);
* column ``COL_TORQUE``: ``dy/dT_m`` (forcing ``df/dT_m``).

The Jacobian ``J = df/dy`` uses the mesh-force gradient of :func:`force_gradient`:
``dF_n/dlambda = dF_el/dd`` (the tangent stiffness of
:func:`sbg_fmu.equations.force_law`), ``dF_n/dlambda_dot = C`` and
``dF_n/dphi_p = N_p dF_el/dpsi`` with ``dF_el/dpsi = P_psi(d, psi) - P_d(d, psi) e'^F(psi)``
(forward flank) and ``-(P_psi + P_d e'^R)`` (backside), ``P_psi`` from
:func:`sbg_fmu.equations.force_law_phase`. Damping on the relative rate
(``damping_on="relative_rate"``, Eq. 8) leaves ``dF_n/dlambda`` and
``dF_n/dlambda_dot`` unchanged and adds the phase and speed dependence of
``-C e_dot``, ``e_dot = e'^F(psi) N_p omega_p`` (drive flank in every state):
``dF_n/dphi_p += -C N_p^2 omega_p e''^F(psi)`` and ``dF_n/domega_p = -C N_p e'^F(psi)``.
Within a sub-step the Jacobian uses the contact state of the sub-step's start.

The field is continuous across a contact transition (``F_el = 0`` on both
sides of ``g = 0``, and the damping term does not switch), so the jump of the
flow derivative, the saltation matrix ``I + (f^+ - f^-) n^T / (n^T f^-)``, is
the identity: no correction is applied at events. The sensitivities are the
Runge-Kutta method applied to the variational system with the Jacobian at each
stage (internal differentiation), i.e. the exact derivative of the discrete
step for fixed sub-step lengths.
"""
from __future__ import annotations

import numpy as np

from .equations import (BACKSIDE, FORWARD, P_A, P_DAMPING, P_I_P, P_M_EQ, P_MODE, P_N_P, P_R_P, P_RELATIVE,
                        PRESCRIBED, RELATIVE_RATE, force_law, force_law_phase, gaps)
from .fourier import series, slope_weights
from .jit import kernel

N_COLUMNS = 6
"""Columns of the continuation tools' sensitivity matrix: 4 tangent, period, torque."""
COL_PERIOD, COL_TORQUE = 4, 5


def tangent_matrix(n_columns: int = N_COLUMNS) -> np.ndarray:
    """Initial sensitivity matrix: the identity in the tangent columns, zero forcing columns;
    shape ``(4, n_columns)``."""
    v = np.zeros((4, n_columns))
    v[:, :min(4, n_columns)] = np.eye(4)[:, :min(4, n_columns)]
    return v


@kernel
def force_gradient(y, p, tables, state, w, dw, grad):
    """Fill ``grad = dF_n/dy`` [N/m, N s/m, N/rad, N s/rad] at ``y`` for contact state ``state``.

    The state is that of the sub-step (its start), not of the stage point:
    the Jacobian jumps at a transition and the stages of a sub-step that ends
    at a located event reach just past it. ``w``, ``dw``: scratch for the
    harmonic weights and their phase derivatives, shape ``(2 s + 1,)``.
    """
    g_f, g_r = gaps(y, p, tables.gte, w)  # also sets the harmonic weights of psi = N_p phi_p
    slope_weights(w, (w.shape[0] - 1) // 2, dw)
    grad[0] = 0.0
    grad[1] = p[P_DAMPING]
    grad[2] = 0.0
    grad[3] = 0.0
    if state == FORWARD:
        _, k = force_law(tables.fwd, g_f, w)
        grad[0] = k
        grad[2] = p[P_N_P] * (force_law_phase(tables.fwd, g_f, dw) - k * series(tables.gte_rate[0], w))
    elif state == BACKSIDE:
        _, k = force_law(tables.rev, -g_r, w)
        grad[0] = k
        grad[2] = -p[P_N_P] * (force_law_phase(tables.rev, -g_r, dw) + k * series(tables.gte_rate[1], w))
    if p[P_RELATIVE] == RELATIVE_RATE:  # the damping term -C e_dot, e_dot = e'^F(psi) N_p omega_p
        grad[2] -= p[P_DAMPING] * p[P_N_P] * p[P_N_P] * y[3] * series(tables.gte_rate[0], dw)
        grad[3] = -p[P_DAMPING] * p[P_N_P] * series(tables.gte_rate[0], w)
    return state


@kernel
def variational_rate(y, dy, v, p, tables, state, w, dw, grad, dv):
    """Fill ``dv = J(y) v + forcing``, shape ``(4, n_columns)``, for every sensitivity column
    (module docstring); ``dy = f(y)`` given, ``grad`` scratch of shape (4,)."""
    force_gradient(y, p, tables, state, w, dw, grad)
    c_lam = 1.0 / p[P_M_EQ]
    prescribed = p[P_MODE] == PRESCRIBED
    c_phi = 0.0 if prescribed else p[P_R_P] * p[P_A] / p[P_I_P]
    n_col = v.shape[1]
    for c in range(n_col):
        dfn = grad[0] * v[0, c] + grad[1] * v[1, c] + grad[2] * v[2, c] + grad[3] * v[3, c]
        dv[0, c] = v[1, c]
        dv[1, c] = -c_lam * dfn
        dv[2, c] = v[3, c]
        dv[3, c] = -c_phi * dfn
    if n_col > COL_PERIOD:
        dv[0, COL_PERIOD] += dy[0]
        dv[1, COL_PERIOD] += dy[1]
        if prescribed:  # omega_p = 2 pi / (N_p T): T domega_p/dT = -omega_p
            dv[1, COL_PERIOD] += c_lam * grad[3] * y[3]
    if n_col > COL_TORQUE:
        if prescribed:
            dv[1, COL_TORQUE] += 1.0 / (p[P_R_P] * p[P_A] * p[P_M_EQ])
        else:
            dv[1, COL_TORQUE] += p[P_A] * p[P_R_P] / p[P_I_P]
            dv[3, COL_TORQUE] += 1.0 / p[P_I_P]
