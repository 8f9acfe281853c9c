"""Equations of motion of the gear pair, compiled (numba); plain arrays only.

State ``y = [lambda, lambda_dot, phi_p, omega_p]``: DTE along the line of
action [m] and its rate [m/s] (Eq. 7), pinion angle [rad] and speed [rad/s].
The mesh phase is ``psi = N_p phi_p`` [rad] (one mesh period = 2 pi), so a
speed change is continuous in phase.

Mesh force along the LOA (Eq. 8; damping as Eq. 13 or as Eq. 8, see below)::

    F_n = C v_d + F_el,
    F_el = P^F(lambda - e^F - b, psi)        forward contact  (lambda - e^F > b)
         = 0                                 separated
         = -P^R(-(lambda - e^R + b), psi)    backside contact (lambda - e^R < -b)

``P`` is the flank's force law (``sbg_fmu.mesh``): ``K(psi) d`` for average MS
(Eq. 17), the loaded TCA curves for adaptive MS (Eq. 18).

The damped rate ``v_d`` (:func:`damped_rate`) is chosen by ``ModelConfig.damping_on``:

* ``"dte_rate"`` (default): ``v_d = lambda_dot``, the paper's solved equation (13).
  The GTE of a 20-step TCA carries ten harmonics, and its derivative would
  inject the tenth at ten times the mesh frequency as a viscous forcing that
  the normalised model (13) does not have.
* ``"relative_rate"``: ``v_d = lambda_dot - e_dot`` with
  ``e_dot = de^F/dpsi N_p omega_p`` (Eq. 8), the rate of the drive flank's GTE
  in every contact state (forward, separated and backside). Eq. (8) has one
  GTE, that of the drive flank (Eq. 6); and with one ``e`` the damping force
  is a smooth function of ``(lambda_dot, psi, omega_p)``, so the field stays
  continuous at every contact transition: the event location and the
  variational equations (identity saltation matrix) rely on that. Taking the
  contacting flank's GTE instead would make the damping force jump by
  ``C (e_dot^F - e_dot^R)`` wherever backside contact begins or ends.

Damping acts in separation too (oil film, Sec. 4.4.1).

* prescribed speed (SDOF, Eq. 13 in SI units):
  ``m_eq lambda_ddot + F_n = T_m / (r_p a)``, ``omega_p`` held at the input;
* free rotation (2-DOF, Eqs. 4-5 with ``F_z = -a F_n``):
  ``I_p phi_ddot = T_m - r_p a F_n``, ``I_g theta_ddot = r_g a F_n - T_l``,
  ``lambda_ddot = a (r_p phi_ddot - r_g theta_ddot)``.

The mesh torque about the pinion axis is ``DMT = r_p a F_n`` [N m]; its mean
in steady state equals ``T_m`` (force balance). Eq. (19) writes ``r_p F_n``,
i.e. the same quantity divided by ``a``.
"""
from __future__ import annotations

from .fourier import harmonics, series
from .jit import kernel

# Indices into the parameter vector ``p``.
B, DAMPING, M_EQ, I_P, I_G, R_P, R_G, A, N_P, MODE, T_M, T_L, OMEGA_IN, RELATIVE = range(14)
N_PARAMS = 14
PRESCRIBED, FREE = 0.0, 1.0
DTE_RATE, RELATIVE_RATE = 0.0, 1.0
"""Values of ``p[RELATIVE]``: damping on ``lambda_dot`` (Eq. 13) or on ``lambda_dot - e_dot`` (Eq. 8)."""

# Contact states.
FORWARD, SEPARATED, BACKSIDE = 1, 0, -1


@kernel(inline="always")
def cell_of(d, width, n_cells):
    """Deflection cell ``int(d / width)`` of a force table, or ``n_cells`` (the linear tail) for any
    ``d`` past the table, including inf and NaN (never an index outside the table)."""
    return int(d / width) if d < n_cells * width else n_cells


@kernel(inline="always")
def force_law(cells, width, end, d, cos_j, sin_j):
    """Flank force [N] and stiffness dF/dd [N/m] at deflection ``d >= 0`` [m]."""
    n_harm = (cells.shape[1] - 1) // 2
    n_cells = cells.shape[0]
    k = cell_of(d, width, n_cells)
    if k >= n_cells:
        u = d - n_cells * width
        force = end[0, 0] + end[0, 1] * u
        stiff = end[0, 1]
        for j in range(n_harm):
            c = 1 + j
            s = 1 + n_harm + j
            force += (end[c, 0] + end[c, 1] * u) * cos_j[j] + (end[s, 0] + end[s, 1] * u) * sin_j[j]
            stiff += end[c, 1] * cos_j[j] + end[s, 1] * sin_j[j]
        return force, stiff
    u = d - k * width
    q = cells[k]
    force = ((q[0, 3] * u + q[0, 2]) * u + q[0, 1]) * u + q[0, 0]
    stiff = (3.0 * q[0, 3] * u + 2.0 * q[0, 2]) * u + q[0, 1]
    for j in range(n_harm):
        c = 1 + j
        s = 1 + n_harm + j
        vc = ((q[c, 3] * u + q[c, 2]) * u + q[c, 1]) * u + q[c, 0]
        vs = ((q[s, 3] * u + q[s, 2]) * u + q[s, 1]) * u + q[s, 0]
        dc = (3.0 * q[c, 3] * u + 2.0 * q[c, 2]) * u + q[c, 1]
        ds = (3.0 * q[s, 3] * u + 2.0 * q[s, 2]) * u + q[s, 1]
        force += vc * cos_j[j] + vs * sin_j[j]
        stiff += dc * cos_j[j] + ds * sin_j[j]
    return force, stiff


@kernel(inline="always")
def gaps(y, p, gte, cos_j, sin_j):
    """Event functions ``g_F = lambda - e^F - b`` and ``g_R = lambda - e^R + b`` [m]."""
    n_harm = (gte.shape[1] - 1) // 2
    harmonics(p[N_P] * y[2], n_harm, cos_j, sin_j)
    g_f = y[0] - series(gte[0], cos_j, sin_j) - p[B]
    g_r = y[0] - series(gte[1], cos_j, sin_j) + p[B]
    return g_f, g_r


@kernel(inline="always")
def contact_state(g_f, g_r):
    """+1 forward contact, 0 separated, -1 backside contact."""
    if g_f > 0.0:
        return FORWARD
    if g_r < 0.0:
        return BACKSIDE
    return SEPARATED


@kernel(inline="always")
def elastic_force(y, p, gte, fwd, rev, cos_j, sin_j):
    """Elastic mesh force [N], its deflection stiffness [N/m] and the contact state.

    Same decision as :func:`gaps` + :func:`contact_state`; the coast-flank GTE is
    only evaluated when the drive flank is open.
    """
    n_harm = (gte.shape[1] - 1) // 2
    harmonics(p[N_P] * y[2], n_harm, cos_j, sin_j)
    g_f = y[0] - series(gte[0], cos_j, sin_j) - p[B]
    if g_f > 0.0:
        f, k = force_law(fwd[0], fwd[1], fwd[2], g_f, cos_j, sin_j)
        return f, k, FORWARD
    g_r = y[0] - series(gte[1], cos_j, sin_j) + p[B]
    if g_r < 0.0:
        f, k = force_law(rev[0], rev[1], rev[2], -g_r, cos_j, sin_j)
        return -f, k, BACKSIDE
    return 0.0, 0.0, SEPARATED


@kernel(inline="always")
def damped_rate(y, p, gte_rate, cos_j, sin_j):
    """Rate ``v_d`` [m/s] the mesh damping acts on: ``lambda_dot`` (Eq. 13) or, with
    ``p[RELATIVE] = RELATIVE_RATE``, ``lambda_dot - de^F/dpsi N_p omega_p`` (Eq. 8).

    The harmonics of ``psi = N_p phi_p`` must be preset in ``cos_j, sin_j``.
    """
    if p[RELATIVE] == RELATIVE_RATE:
        return y[1] - series(gte_rate[0], cos_j, sin_j) * p[N_P] * y[3]
    return y[1]


@kernel(inline="always")
def derivatives(y, p, gte, gte_rate, fwd, rev, cos_j, sin_j, dy):
    """Fill ``dy = dy/dt`` (Eqs. 4-5, 13); return the mesh force ``F_n`` [N]."""
    f_el, _, _ = elastic_force(y, p, gte, fwd, rev, cos_j, sin_j)
    f_n = p[DAMPING] * damped_rate(y, p, gte_rate, cos_j, sin_j) + f_el
    dy[0] = y[1]
    dy[2] = y[3]
    if p[MODE] == PRESCRIBED:
        dy[1] = (p[T_M] / (p[R_P] * p[A]) - f_n) / p[M_EQ]
        dy[3] = 0.0
    else:
        acc_p = (p[T_M] - p[R_P] * p[A] * f_n) / p[I_P]
        acc_g = (p[R_G] * p[A] * f_n - p[T_L]) / p[I_G]
        dy[1] = p[A] * (p[R_P] * acc_p - p[R_G] * acc_g)
        dy[3] = acc_p
    return f_n
