"""Mesh stiffness models: GTE, average MS (Eq. 17) and adaptive MS (Eq. 18).

Conventions (all along the line of action, LOA):

* ``x`` is the torque on the gear [N m]; a mesh force ``F`` [N] along the LOA
  gives ``x = r_g a F`` (Eq. 4 with ``F_z = -a F_n``), and a gear rotation
  ``dtheta`` [rad] is the LOA displacement ``r_g a dtheta`` [m].
* Tables 8/9 give, per mesh step ``i``, the loaded gear rotation
  ``f_i(x)`` (Eq. 2); ``f_i(0) = a10`` is the unloaded TE (GTE, Fig. 5) and
  ``|f_i(x) - a10|`` the elastic torsional deflection.
* GTE (Eq. 6): ``e(psi) = -r_g a (a10(psi) - mean a10)`` [m]; the DTE
  ``lambda = (r_p phi_p - r_g theta_g) a`` (Eq. 7) grows when the gear lags, so
  a gear-rotation error enters with a minus sign. The mean unloaded rotation is
  a kinematic offset of ``theta_g``: it fixes the zero of ``lambda`` and is not
  part of the clearance, so ``b`` is the half backlash at mean GTE.
* Forward contact: deflection ``d = lambda - e^F - b > 0``; backside contact:
  ``d = -(lambda - e^R + b) > 0`` (Eq. 8, 14).

A force law is stored as harmonic coefficient functions of the deflection,
``F(d, psi) = A_0(d) + sum_j A_j(d) cos(j psi) + B_j(d) sin(j psi)``, each
piecewise cubic (C1 Hermite) on a uniform deflection grid and linear beyond
its end. Average MS is the special case ``A_j(d) = k_j d`` (exact); adaptive
MS interpolates, at fixed deflection, the per-step force-deflection curves
``F_i(d)`` (the inverse of the loaded TCA curves). At every step node this is
the exact solution of the implicit relation ``F = K_i(DMT) d`` with
``DMT`` the elastic mesh torque (Eq. 1 at the current load); between nodes it is
trigonometric interpolation of the same data (Eq. 3).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import fourier

FORCE_GRID_CELLS = 1024
"""Cells of the uniform deflection grid of an adaptive force table."""
COMPLIANCE_BAND = (0.5, 1.5)
"""A TCA curve is trusted while its tangent compliance stays within these
multiples of the linear-zone compliance (monotone with margin)."""
TABLE_REACH = 3.0
"""The adaptive table spans this multiple of the largest trusted deflection, so
that its C1 junction to the linear tail lies beyond any motion of interest
(inside, the law is a C2 spline)."""
TRANSITION_WIDTH = 200.0
"""Gear-torque width [N m] of the compliance transition past the trusted range."""
SCAN_POINTS = 4001
"""Torque samples used to scan a polynomial for its valid range."""


@dataclass(frozen=True)
class ForceTable:
    """A force-deflection law ``F(d, psi)`` [N] for one flank.

    Attributes
    ----------
    cells : numpy.ndarray, shape (n_cells, 2 s + 1, 4)
        Cubic coefficients ``c0..c3`` in the local coordinate ``u = d - k h``
        of each harmonic coefficient function on cell ``k``.
    cell_width : float
        Grid spacing ``h`` [m].
    end : numpy.ndarray, shape (2 s + 1, 2)
        Value [N] and slope [N/m] of each harmonic function at the grid end;
        the law is linear beyond it.
    """

    cells: np.ndarray
    cell_width: float
    end: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "cells", np.ascontiguousarray(self.cells, dtype=float))
        object.__setattr__(self, "end", np.ascontiguousarray(self.end, dtype=float))
        object.__setattr__(self, "cell_width", float(self.cell_width))

    @property
    def grid_end(self) -> float:
        return self.cells.shape[0] * self.cell_width


@dataclass(frozen=True)
class MeshModel:
    """Everything the kernel needs to evaluate the mesh: plain arrays.

    Attributes
    ----------
    gte : numpy.ndarray, shape (2, 2 s + 1)
        Fourier coefficients of ``e^F`` and ``e^R`` [m] (Eq. 6).
    forward, reverse : ForceTable
        Drive-flank and coast-flank force laws.
    k_mean : float
        Mean forward secant stiffness at the data set's nominal torque [N/m]
        (``K0`` of :func:`mean_secant_stiffness` there; the inertias are scaled
        so that ``sqrt(K0 / m_eq)`` is the paper's 19714 rad/s).
    k_max : float
        Largest tangent stiffness of either law over the table range [N/m];
        sets the fastest contact frequency for step-size selection.
    valid_force : tuple of float
        Per flank, the smallest mesh force [N] up to which every step's TCA
        polynomial is used as published; beyond, the linear extension.
    """

    gte: np.ndarray
    forward: ForceTable
    reverse: ForceTable
    k_mean: float
    k_max: float
    valid_force: tuple


def deflection_sign(table: np.ndarray) -> float:
    """Sign ``s`` with ``s (f(x) - a10) > 0`` for small positive gear torque."""
    signs = np.sign(table[:, 8])
    if not np.all(signs == signs[0]) or signs[0] == 0:
        raise ValueError("the linear coefficient a9 must have one sign across all mesh steps")
    return float(signs[0])


def torsional_deflection(coef: np.ndarray, torque, sign: float) -> np.ndarray:
    """Elastic torsional deflection ``|f(x) - a10|`` [rad] of one step (Eq. 2)."""
    return sign * (np.polyval(coef, torque) - coef[-1])


def linear_zone_compliance(table: np.ndarray, sign: float, nominal: float) -> float:
    """Median tangent compliance [rad/(N m)] of the steps at the nominal gear torque.

    The paper observes that the straight (linear-zone) part of the curves is
    hardly affected by the mesh position (Sec. 2.1): one compliance for all
    steps is what each curve is extended towards.
    """
    deriv = np.array([sign * np.polyval(np.polyder(c), nominal) for c in table])
    if np.median(deriv) <= 0.0:
        raise ValueError(f"TCA curves not monotone at the nominal gear torque {nominal:.1f} N m")
    return float(np.median(deriv))


def valid_torque(coef: np.ndarray, sign: float, c_lin: float, limit: float) -> float:
    """End [N m] of the trusted range of one step's TCA polynomial.

    Scanning up from zero torque, the tangent compliance ``d|f - a10|/dx``
    falls from its Hertzian value into the band ``COMPLIANCE_BAND * c_lin``;
    the curve is trusted until it leaves that band again, or up to ``limit``
    (the published fit range). Past that point the fitted 9th-order
    polynomials drift to zero compliance (non-monotone, then negative) or blow
    up, the first sign of over-fit; a cut exactly at the turning point would
    extend the curve with an unbounded stiffness.
    """
    x = np.linspace(0.0, limit, SCAN_POINTS)
    ratio = sign * np.polyval(np.polyder(coef), x) / c_lin
    inside = (ratio >= COMPLIANCE_BAND[0]) & (ratio <= COMPLIANCE_BAND[1])
    if not inside.any():
        raise ValueError("TCA curve never reaches the linear-zone compliance band")
    entered = int(np.argmax(inside))
    left = np.nonzero(~inside[entered:])[0]
    return float(x[entered + left[0]]) if left.size else float(limit)


def transition(coef, sign, x_valid, c_lin):
    """Cubic compliance transition ``c(s) = c0 + c1 s + c2 s^2 + c3 s^3`` past ``x_valid``.

    Matches the polynomial's compliance and its slope at ``x_valid`` and reaches
    ``c_lin`` with zero slope after ``TRANSITION_WIDTH`` N m: the deflection
    curve is C2 everywhere (no kink for the integrator), monotone, and linear
    at high load, as the paper reports.
    """
    c0 = sign * np.polyval(np.polyder(coef), x_valid)
    c1 = sign * np.polyval(np.polyder(coef, 2), x_valid)
    w = TRANSITION_WIDTH
    c3 = (2.0 * (c0 - c_lin) + c1 * w) / w**3
    c2 = -(c1 + 3.0 * c3 * w * w) / (2.0 * w)
    s = np.linspace(0.0, w, 201)
    if np.min(c0 + s * (c1 + s * (c2 + s * c3))) <= 0.0:
        raise ValueError(f"compliance transition past {x_valid:.1f} N m is not monotone")
    return np.array([c0, c1, c2, c3])


@dataclass(frozen=True)
class StepCurve:
    """The loaded-TCA curve of one mesh step, extended past its trusted range.

    Attributes
    ----------
    coef : numpy.ndarray, shape (10,)
        Polynomial ``a1..a10`` of Eq. (2).
    sign : float
        Deflection sign (:func:`deflection_sign`).
    x_valid : float
        End of the trusted range [N m gear torque] (:func:`valid_torque`).
    c_lin : float
        Linear-zone compliance [rad/(N m)] (:func:`linear_zone_compliance`).
    """

    coef: np.ndarray
    sign: float
    x_valid: float
    c_lin: float

    def deflection(self, torque):
        """Torsional deflection [rad] and compliance [rad/(N m)] at gear torque ``torque`` [N m]."""
        torque = np.asarray(torque, dtype=float)
        inside = np.minimum(torque, self.x_valid)
        deflection = torsional_deflection(self.coef, inside, self.sign)
        compliance = self.sign * np.polyval(np.polyder(self.coef), inside)
        c = transition(self.coef, self.sign, self.x_valid, self.c_lin)
        s = np.clip(torque - self.x_valid, 0.0, TRANSITION_WIDTH)
        deflection = deflection + s * (c[0] + s * (c[1] / 2 + s * (c[2] / 3 + s * c[3] / 4)))
        deflection = deflection + self.c_lin * np.maximum(torque - self.x_valid - TRANSITION_WIDTH, 0.0)
        compliance = np.where(torque > self.x_valid, c[0] + s * (c[1] + s * (c[2] + s * c[3])), compliance)
        return deflection, compliance

    def force(self, lever: float, delta):
        """Force [N] and stiffness dF/dd [N/m] at LOA deflections ``delta`` [m].

        Solves ``lever * deflection(lever * F) = delta`` (``lever = r_g a``) on
        the extended, monotone curve by bisection refined with Newton steps.
        """
        target = np.asarray(delta, dtype=float) / lever
        c_min = min(self.c_lin, float(self.deflection(self.x_valid)[1])) * 0.5
        lo = np.zeros_like(target)
        hi = np.full_like(target, self.x_valid + TRANSITION_WIDTH + target.max() / c_min + 1.0)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            too_far = self.deflection(mid)[0] > target
            hi = np.where(too_far, mid, hi)
            lo = np.where(too_far, lo, mid)
        x = 0.5 * (lo + hi)
        for _ in range(2):
            d, c = self.deflection(x)
            x = x - (d - target) / c
        c = self.deflection(x)[1]
        return x / lever, 1.0 / (lever * lever * c)

    def secant(self, lever: float, force: float) -> float:
        """Secant mesh stiffness ``F / d`` [N/m] at mesh force ``force`` [N] (Eq. 1)."""
        return force / (lever * float(self.deflection(lever * force)[0]))


def step_curves(table: np.ndarray, nominal: float, limit: float) -> list[StepCurve]:
    """The extended curves of all steps of a table (nominal and limit: gear torque [N m])."""
    sign = deflection_sign(table)
    c_lin = linear_zone_compliance(table, sign, nominal)
    return [StepCurve(c, sign, valid_torque(c, sign, c_lin, limit), c_lin) for c in table]


def spline_cells(nodes: np.ndarray, values: np.ndarray, slopes: np.ndarray) -> np.ndarray:
    """C2 cubic-spline coefficients per cell, clamped to the exact end slopes.

    Returns shape (n_nodes - 1, ..., 4) with ``c0..c3`` in the local coordinate.
    A C2 law keeps the Runge-Kutta error of a step that crosses a grid node at
    O(h^5) (a C1 Hermite table would give O(h^4)).
    """
    from scipy.interpolate import CubicSpline
    spline = CubicSpline(nodes, values, axis=0, bc_type=((1, slopes[0]), (1, slopes[-1])))
    return np.moveaxis(spline.c[::-1], 0, -1)


def linear_table(stiffness_coef: np.ndarray, grid_end: float) -> ForceTable:
    """Force law ``F = K(psi) d`` for a Fourier series ``K`` [N/m] (exact)."""
    coef = np.asarray(stiffness_coef, dtype=float)
    cells = np.zeros((1, coef.size, 4))
    cells[0, :, 1] = coef
    end = np.stack([coef * grid_end, coef], axis=-1)
    return ForceTable(cells, float(grid_end), end)


def adaptive_table(curves, lever, delta_end, n_cells=FORCE_GRID_CELLS, load_factor: float = 1.0) -> ForceTable:
    """Adaptive force law from the per-step loaded TCA curves (Eq. 18).

    ``load_factor`` s (hypothesis, :class:`sbg_fmu.ModelConfig`): the stiffness is read at
    s x the load, ``F = K_i(s F) d`` with ``K_i`` the curve's secant, whose solution is
    ``F_s(d) = F_1(s d) / s`` and ``dF_s/dd = F_1'(s d)``; s = 1 is the plain law.
    """
    nodes = np.linspace(0.0, delta_end, n_cells + 1)
    forces = np.empty((len(curves), nodes.size))
    stiffness = np.empty_like(forces)
    for i, curve in enumerate(curves):
        forces[i], stiffness[i] = curve.force(lever, load_factor * nodes)
        forces[i] /= load_factor
    value_coef = fourier.coefficients(forces.T)
    slope_coef = fourier.coefficients(stiffness.T)
    cells = spline_cells(nodes, value_coef, slope_coef)
    end = np.stack([value_coef[-1], slope_coef[-1]], axis=-1)
    return ForceTable(cells, float(nodes[1] - nodes[0]), end)


def trusted_deflection(curves, lever) -> float:
    """Largest LOA deflection [m] reached at the end of the steps' compliance transitions."""
    return max(lever * float(c.deflection(c.x_valid + TRANSITION_WIDTH)[0]) for c in curves)


def gte_coefficients(table: np.ndarray, lever: float, sign: float, keep_mean: bool = False) -> np.ndarray:
    """GTE along the LOA [m] from the unloaded rotations ``a10`` (Eq. 6).

    ``e = sign * lever * (a10 - mean a10)`` (zero mean), or with ``keep_mean``
    ``e = sign * lever * a10`` (the flank's mean unloaded rotation kept, which
    shifts the whole flank by ``sign * lever * mean a10``); ``sign = -1`` (data
    set ``paper``) makes the static DTE under load equal ``-lever * f(x)`` up to
    that mean, the tables' own loaded TE.
    """
    a10 = table[:, 9]
    return fourier.coefficients(sign * lever * (a10 if keep_mean else a10 - a10.mean()))


def mean_secant_stiffness(forward, lever, lever_pinion, nominal_torque, torque, valid_torque_limit) -> float:
    """Mean forward secant stiffness ``K0(T)`` [N/m] at pinion torque ``torque`` [N m] (Eqs. 1, 15, 17).

    The mean over the mesh steps of ``F / d`` at the mesh force ``F = T / (r_p a)``
    on the extended Table-8 curves: the average-MS stiffness whose mean Eq. (15)
    normalises to 1, hence the paper's ``omega_n(T) = sqrt(K0(T) / m_eq)``.
    ``lever``/``lever_pinion`` are ``r_g a`` and ``r_p a`` [m]; ``nominal_torque``
    [N m] fixes the linear-zone compliance; ``valid_torque_limit`` [N m gear torque]
    is the published fit range.
    """
    curves = step_curves(forward, lever * nominal_torque / lever_pinion, valid_torque_limit)
    return float(np.mean([c.secant(lever, torque / lever_pinion) for c in curves]))


def tca_mesh(forward, reverse, lever, lever_pinion, nominal_torque, reference_torque, valid_torque_limits,
             adaptive: bool, gte_sign: float, keep_mean: bool = False, load_factor: float = 1.0) -> MeshModel:
    """Mesh model from loaded-TCA tables.

    Parameters
    ----------
    forward, reverse : numpy.ndarray, shape (n_steps, 10)
        Polynomial coefficients ``a1..a10`` (Tables 8, 9).
    lever, lever_pinion : float
        ``r_g a`` and ``r_p a`` [m].
    nominal_torque : float
        The data set's nominal pinion torque [N m], where the linear-zone
        compliance is taken and ``k_mean`` is evaluated.
    reference_torque : float
        Pinion torque [N m] at which average MS is evaluated (Eq. 17).
    valid_torque_limits : tuple of float
        Published fit range [N m gear torque] for forward and reverse curves.
    adaptive : bool
        Adaptive MS (Eq. 18) if true, average MS (Eq. 17) otherwise.
    gte_sign : float
        Sign with which the unloaded rotations enter the GTE (:func:`gte_coefficients`).
    keep_mean : bool
        Keep each flank's mean unloaded rotation in its GTE (:func:`gte_coefficients`).
    load_factor : float
        Adaptive law read at this multiple of the load (hypothesis; :func:`adaptive_table`).
        The trusted force range shrinks by the same factor.
    """
    x_nominal = lever * nominal_torque / lever_pinion
    flanks = [step_curves(t, x_nominal, limit) for t, limit in zip((forward, reverse), valid_torque_limits)]
    nominal_force = nominal_torque / lever_pinion
    reference_force = reference_torque / lever_pinion
    k_mean = float(np.mean([c.secant(lever, nominal_force) for c in flanks[0]]))
    secants = [np.array([c.secant(lever, reference_force) for c in curves]) for curves in flanks]
    if adaptive:
        reach = TABLE_REACH * max(1.0, 1.0 / load_factor)
        laws = [adaptive_table(curves, lever, reach * trusted_deflection(curves, lever), load_factor=load_factor)
                for curves in flanks]
    else:
        laws = [linear_table(fourier.coefficients(k), 1.0) for k in secants]
    k_max = max(max_tangent_stiffness(law) for law in laws)
    gte = np.stack([gte_coefficients(t, lever, gte_sign, keep_mean) for t in (forward, reverse)])
    scale = load_factor if adaptive else 1.0
    valid_force = tuple(min(c.x_valid for c in curves) / lever / scale for curves in flanks)
    return MeshModel(gte, laws[0], laws[1], k_mean, k_max, valid_force)


def max_tangent_stiffness(law: ForceTable, n_phase: int = 256) -> float:
    """Largest tangent stiffness dF/dd [N/m] of a law over its nodes and a phase grid."""
    psi = np.linspace(0.0, 2.0 * np.pi, n_phase, endpoint=False)
    slopes = np.concatenate([law.cells[:, :, 1], law.end[None, :, 1]])
    return float(np.abs(fourier.evaluate_many(slopes, psi)).max())


def analytic_mesh(k_mean, variation, gte_amplitude, reverse_ratio, grid_end) -> MeshModel:
    """Kahraman-Singh SDOF mesh: ``K = k0 (1 + eps cos psi)``, ``e = e_a cos psi``.

    Parameters
    ----------
    k_mean : float
        Mean mesh stiffness ``k0`` [N/m].
    variation : float
        Relative stiffness fluctuation ``eps`` (0 gives constant stiffness), ``|eps| < 1``.
    gte_amplitude : float
        GTE amplitude ``e_a`` [m] (same on both flanks).
    reverse_ratio : float
        Backside stiffness as a fraction of the forward one.

    References
    ----------
    A. Kahraman, R. Singh, Non-linear dynamics of a spur gear pair, J. Sound Vib.
    142 (1990) 49-75, doi:10.1016/0022-460X(90)90582-K.
    """
    if not 0.0 <= abs(variation) < 1.0:
        raise ValueError(f"stiffness_variation must satisfy |eps| < 1, got {variation}")
    if k_mean <= 0.0 or reverse_ratio <= 0.0:
        raise ValueError("mesh_stiffness and reverse_stiffness_ratio must be positive")
    stiffness = np.array([k_mean, k_mean * variation, 0.0])
    gte = np.array([[0.0, gte_amplitude, 0.0], [0.0, gte_amplitude, 0.0]])
    laws = (linear_table(stiffness, grid_end), linear_table(stiffness * reverse_ratio, grid_end))
    k_max = k_mean * (1.0 + abs(variation)) * max(1.0, reverse_ratio)
    return MeshModel(gte, laws[0], laws[1], float(k_mean), float(k_max), (np.inf, np.inf))
