"""Equations of motion of the gear pair, compiled (numba): the one implementation of the physics.

Every stepper (the general one in ``sbg_fmu.integrator``, the phase grid in
``sbg_fmu.phase_grid``, the variational equations in ``sbg_fmu.variational``)
evaluates the mesh through the building blocks here, inlined by numba:

* :func:`cell_cubic` -- the harmonic sum of one deflection cell of a force law
  (the cubic in the local deflection), with any weights: the harmonics of the
  phase for the force and its deflection derivative, their phase derivatives
  for ``dP/dpsi``; :func:`force_law` and :func:`force_law_phase` use it;
* :func:`gaps`, :func:`contact_state`, :func:`elastic_force` -- Eq. 14;
* :func:`damped_rate` and :func:`prescribed_acceleration` -- the right-hand
  side of Eq. 13; :func:`derivatives` -- the whole field.

Kernel arguments are grouped: ``p`` the parameter vector (indices ``P_*``),
``tables`` a :class:`MeshTables`, ``w`` the harmonic weights of the current
phase (``sbg_fmu.fourier.harmonics``).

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

from typing import NamedTuple

import numpy as np

from .fourier import harmonics, series
from .jit import kernel

# Indices into the parameter vector ``p`` (``P_`` keeps them apart from the Runge-Kutta ``a``, ``b``).
(P_B, P_DAMPING, P_M_EQ, P_I_P, P_I_G, P_R_P, P_R_G, P_A, P_N_P, P_MODE, P_T_M, P_T_L, P_OMEGA,
 P_RELATIVE) = range(14)
N_PARAMS = 14
PRESCRIBED, FREE = 0.0, 1.0
"""Values of ``p[P_MODE]``."""
DTE_RATE, RELATIVE_RATE = 0.0, 1.0
"""Values of ``p[P_RELATIVE]``: damping on ``lambda_dot`` (Eq. 13) or on ``lambda_dot - e_dot`` (Eq. 8)."""

# Contact states.
FORWARD, SEPARATED, BACKSIDE = 1, 0, -1


class ForceLaw(NamedTuple):
    """One flank's force law ``F(d, psi)`` [N] as the kernels read it.

    Attributes
    ----------
    cells : numpy.ndarray, shape (n_cells + 1, 2 s + 1, 4)
        Per deflection cell ``k`` and harmonic coefficient ``q`` (``sbg_fmu.fourier``
        layout) the cubic ``c0 + c1 u + c2 u^2 + c3 u^3`` [N] in ``u = d - k width`` [m].
        The last cell (``k = n_cells``) is the linear tail beyond the table
        (``c2 = c3 = 0``; Eq. 17/18 extended), valid for any ``d`` past it.
    width : float
        Cell width [m].
    """

    cells: np.ndarray
    width: float


class MeshTables(NamedTuple):
    """Everything the kernels need to evaluate the mesh (``sbg_fmu.fourier`` layout, ``s`` harmonics).

    Attributes
    ----------
    gte : numpy.ndarray, shape (2, 2 s + 1)
        GTE ``e^F, e^R`` [m] (Eq. 6).
    gte_rate : numpy.ndarray, shape (2, 2 s + 1)
        Their phase derivatives ``de/dpsi`` [m/rad].
    fwd, rev : ForceLaw
        Drive-flank and coast-flank force laws.
    """

    gte: np.ndarray
    gte_rate: np.ndarray
    fwd: ForceLaw
    rev: ForceLaw


def force_law_arrays(table) -> ForceLaw:
    """The kernel form of a ``sbg_fmu.mesh.ForceTable``: its cells with the linear tail appended."""
    tail = np.zeros((1, table.cells.shape[1], 4))
    tail[0, :, :2] = table.end
    return ForceLaw(np.ascontiguousarray(np.concatenate([table.cells, tail])), float(table.cell_width))


def set_inputs(p: np.ndarray, T_m: float | None = None, T_l: float | None = None,
               omega: float | None = None) -> None:
    """Write the inputs into a parameter vector: torques T_m, T_l [N m], pinion speed omega [rad/s]."""
    for index, value in ((P_T_M, T_m), (P_T_L, T_l), (P_OMEGA, omega)):
        if value is not None:
            p[index] = value


@kernel(inline="always")
def cell_of(d, width, n_cells):
    """Deflection cell ``int(d / width)`` of a force table, or ``n_cells`` (the linear tail) for any
    ``d`` past the table, including inf and NaN (never an index outside the table)."""
    return int(d / width) if d < n_cells * width else n_cells


@kernel(inline="always")
def cell_cubic(cells, k, w):
    """Harmonic sum of cell ``k`` of a force law with weights ``w``, shape ``(2 s + 1,)``:
    ``c_i = sum_q w[q] cells[k, q, i]``, the cubic ``(c0, c1, c2, c3)`` in the cell's local
    deflection (Eq. 17/18 at one phase: ``w`` from ``sbg_fmu.fourier.harmonics``; its phase
    derivative with ``sbg_fmu.fourier.slope_weights``)."""
    c0 = c1 = c2 = c3 = 0.0
    for q in range(w.shape[0]):
        wq = w[q]
        c0 += wq * cells[k, q, 0]
        c1 += wq * cells[k, q, 1]
        c2 += wq * cells[k, q, 2]
        c3 += wq * cells[k, q, 3]
    return c0, c1, c2, c3


@kernel(inline="always")
def cubic_value(c0, c1, c2, c3, u):
    """``c0 + c1 u + c2 u^2 + c3 u^3``, in the association every stepper uses."""
    return (c0 + c1 * u) + (u * u) * (c2 + c3 * u)


@kernel(inline="always")
def cubic_slope(c1, c2, c3, u):
    """``d/du (c0 + c1 u + c2 u^2 + c3 u^3) = c1 + u (2 c2 + 3 c3 u)``: the tangent stiffness of a
    force-law cell [N/m] (every stepper and the variational equations use this form)."""
    return c1 + u * (2.0 * c2 + 3.0 * c3 * u)


@kernel(inline="always")
def force_law(law, d, w):
    """Flank force [N] and stiffness dF/dd [N/m] of a :class:`ForceLaw` at deflection ``d >= 0`` [m]
    and the phase of the harmonic weights ``w``."""
    n_cells = law.cells.shape[0] - 1
    k = cell_of(d, law.width, n_cells)
    u = d - k * law.width
    c0, c1, c2, c3 = cell_cubic(law.cells, k, w)
    if k == n_cells:  # the linear tail, without the u^2 terms: finite for any finite d
        return c0 + c1 * u, c1
    return cubic_value(c0, c1, c2, c3, u), cubic_slope(c1, c2, c3, u)


@kernel(inline="always")
def force_law_phase(law, d, dw):
    """Phase derivative ``dP/dpsi`` [N/rad] of a :class:`ForceLaw` at deflection ``d`` [m];
    ``dw`` the phase-derivative weights (``sbg_fmu.fourier.slope_weights``)."""
    n_cells = law.cells.shape[0] - 1
    k = cell_of(d, law.width, n_cells)
    u = d - k * law.width
    c0, c1, c2, c3 = cell_cubic(law.cells, k, dw)
    if k == n_cells:
        return c0 + c1 * u
    return cubic_value(c0, c1, c2, c3, u)


@kernel(inline="always")
def gaps(y, p, gte, w):
    """Event functions ``g_F = lambda - e^F - b`` and ``g_R = lambda - e^R + b`` [m] (Eq. 14);
    fills ``w`` with the harmonic weights of ``psi = N_p phi_p``."""
    n_harm = (gte.shape[1] - 1) // 2
    harmonics(p[P_N_P] * y[2], n_harm, w)
    g_f = y[0] - series(gte[0], w) - p[P_B]
    g_r = y[0] - series(gte[1], w) + p[P_B]
    return g_f, g_r


@kernel(inline="always")
def contact_state(g_f, g_r):
    """+1 forward contact (``g_F > 0``), 0 separated, -1 backside contact (``g_R < 0``)."""
    if g_f > 0.0:
        return FORWARD
    if g_r < 0.0:
        return BACKSIDE
    return SEPARATED


@kernel(inline="always")
def elastic_force(y, p, tables, w):
    """Elastic mesh force ``F_el`` [N], its deflection stiffness [N/m] and the contact state (Eq. 14).

    Same decision as :func:`gaps` + :func:`contact_state`; the coast-flank GTE is
    only evaluated when the drive flank is open. Fills ``w`` (phase ``N_p phi_p``).
    """
    gte = tables.gte
    n_harm = (gte.shape[1] - 1) // 2
    harmonics(p[P_N_P] * y[2], n_harm, w)
    g_f = y[0] - series(gte[0], w) - p[P_B]
    if g_f > 0.0:
        f, k = force_law(tables.fwd, g_f, w)
        return f, k, FORWARD
    g_r = y[0] - series(gte[1], w) + p[P_B]
    if g_r < 0.0:
        f, k = force_law(tables.rev, -g_r, w)
        return -f, k, BACKSIDE
    return 0.0, 0.0, SEPARATED


@kernel(inline="always")
def damped_rate(y, p, gte_rate, w):
    """Rate ``v_d`` [m/s] the mesh damping acts on: ``lambda_dot`` (Eq. 13) or, with
    ``p[P_RELATIVE] = RELATIVE_RATE``, ``lambda_dot - (N_p omega_p) de^F/dpsi`` (Eq. 8).
    ``w``: the harmonic weights of the state's phase."""
    if p[P_RELATIVE] == RELATIVE_RATE:
        return y[1] - (p[P_N_P] * y[3]) * series(gte_rate[0], w)
    return y[1]


@kernel(inline="always")
def prescribed_acceleration(load, damping, v_d, f_el, inv_m):
    """``lambda_ddot`` [m/s^2] of Eq. 13 in SI units, ``(T_m / (r_p a) - C v_d - F_el) / m_eq``.

    ``load = T_m / (r_p a)`` [N], ``damping = C`` [N s/m], ``v_d`` the damped rate [m/s],
    ``f_el`` [N], ``inv_m = 1 / m_eq`` [1/kg]. Shared by every prescribed-speed stepper.
    """
    return (load - damping * v_d - f_el) * inv_m


@kernel(inline="always")
def derivatives(y, p, tables, w, dy):
    """Fill ``dy = dy/dt`` (Eqs. 4-5, 13) and return the mesh force ``F_n`` [N].

    ``y``, ``dy``: shape (4,) (module docstring); ``w``: scratch for the harmonic
    weights, shape (2 s + 1,), left at the phase of ``y``.
    """
    f_el, _, _ = elastic_force(y, p, tables, w)
    v_d = damped_rate(y, p, tables.gte_rate, w)
    f_n = p[P_DAMPING] * v_d + f_el
    dy[0] = y[1]
    dy[2] = y[3]
    if p[P_MODE] == PRESCRIBED:
        dy[1] = prescribed_acceleration(p[P_T_M] / (p[P_R_P] * p[P_A]), p[P_DAMPING], v_d, f_el, 1.0 / p[P_M_EQ])
        dy[3] = 0.0
    else:
        acc_p = (p[P_T_M] - p[P_R_P] * p[P_A] * f_n) / p[P_I_P]
        acc_g = (p[P_R_G] * p[P_A] * f_n - p[P_T_L]) / p[P_I_G]
        dy[1] = p[P_A] * (p[P_R_P] * acc_p - p[P_R_G] * acc_g)
        dy[3] = acc_p
    return f_n
