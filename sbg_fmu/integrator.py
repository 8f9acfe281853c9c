"""Fixed-step explicit Runge-Kutta integration with contact-event location.

The vector field is continuous but its derivative jumps where a flank comes
into or out of contact (``lambda - e = +-b``, Eq. 14). A Runge-Kutta step that
straddles such a kink loses its order (local error O(h^3)), so every step that
changes a gap sign is split at the located transition: the crossing fraction is
found by safeguarded Newton iteration on the event function of the method's own
partial step (first guess from cubic Hermite interpolation), the step is
finished from just past the crossing, and the remainder repeats the check.
A step of a communication interval ``H`` is ``H / n`` exactly, so any interval
is honoured and time is ``t0 + k h``, never a running sum.

Per accepted sub-step the kernel accumulates, exactly or to the method's
order: time in each contact state (exact up to located events), the integral
of ``lambda^2`` (4-point Gauss on the Hermite interpolant), and the extremes of
``lambda`` at sub-step ends and Gauss points.

One step splitting serves every stepper: :func:`split_step` (used by
:func:`advance` and by the phase-grid stepper for steps with a transition)
integrates the state ``y`` and, when the sensitivity matrix ``v`` has columns,
the variational equations of ``sbg_fmu.variational`` with the same stages, so
the state sequence does not depend on whether sensitivities are carried.

Kernel arguments: ``y`` state, shape (4,); ``v`` sensitivities, shape
(4, n_columns) (``n_columns = 0`` for none); ``p`` parameter vector
(``sbg_fmu.equations``); ``tables`` a :class:`sbg_fmu.equations.MeshTables`;
``method`` a :class:`Method`; ``work`` a :class:`Workspace`; ``stats`` the
statistics vector, shape (N_STATS,).

References
----------
E. Hairer, S. P. Norsett, G. Wanner, Solving Ordinary Differential Equations I,
2nd ed., Springer (1993), Sec. II.5 (Dormand-Prince 8(5,3)) and II.6 (dense
output, event location), doi:10.1007/978-3-540-78862-1.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .equations import BACKSIDE, P_B, P_N_P, SEPARATED, contact_state, derivatives, gaps
from .fourier import series, weights_array
from .jit import kernel
from .variational import variational_rate

MAX_SUBSTEPS = 16
"""Located transitions per step before the step is accepted as it is (chatter guard)."""
EVENT_TOL = 1e-13
"""Event tolerance relative to the half backlash (|g| below it ends the search)."""
EVENT_ITERATIONS = 40
"""Newton/bisection iterations of one event location."""
BRACKET_TOL = 1e-14
"""Width of the step-fraction bracket at which an event location stops (relative to the step)."""
HERMITE_ITERATIONS = 8
"""Newton iterations on the cubic Hermite interpolant for the first guess of a crossing."""

# Statistics vector layout (``stats`` argument of ``advance``).
ST_SUM_SQ, ST_MIN, ST_MAX, ST_T_SEP, ST_T_BACK, ST_EVENTS = range(6)
N_STATS = 6

_GAUSS_X = np.array([0.0694318442029737, 0.3300094782075719, 0.6699905217924281, 0.9305681557970263])
_GAUSS_W = np.array([0.1739274225687269, 0.3260725774312731, 0.3260725774312731, 0.1739274225687269])


def _hermite_basis(th: np.ndarray) -> np.ndarray:
    """Cubic Hermite basis (h00, h10, h01, h11) at fractions ``th``: shape (len(th), 4)."""
    t2, t3 = th * th, th * th * th
    return np.stack([2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + th, -2 * t3 + 3 * t2, t3 - t2], axis=-1)


_GAUSS_H = np.ascontiguousarray(_hermite_basis(_GAUSS_X))
"""The basis at the Gauss points (the interpolant there is a fixed combination of the ends)."""


class Method(NamedTuple):
    """An explicit Runge-Kutta method as the kernels read it.

    Attributes
    ----------
    a : numpy.ndarray, shape (n_stages, n_stages)
        Runge-Kutta matrix (strictly lower triangular).
    b : numpy.ndarray, shape (n_stages,)
        Weights of the solution.
    """

    a: np.ndarray
    b: np.ndarray


@dataclass(frozen=True)
class Tableau:
    """Explicit Runge-Kutta method: ``a`` (stages x stages), weights ``b``, order."""

    name: str
    order: int
    a: np.ndarray
    b: np.ndarray

    @property
    def stages(self) -> int:
        return self.b.size

    @property
    def arrays(self) -> Method:
        """The kernels' form of the method."""
        return Method(self.a, self.b)


def _dop853() -> Tableau:
    # Dormand-Prince 8(5,3) coefficients as published with scipy (Hairer, Norsett,
    # Wanner, Solving ODEs I, 1993): the first 12 stages give the 8th-order solution.
    from scipy.integrate._ivp import dop853_coefficients as dc
    n = dc.N_STAGES
    return Tableau("dop853", 8, np.ascontiguousarray(dc.A[:n, :n]), np.ascontiguousarray(dc.B))


RK4 = Tableau("rk4", 4,
              np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]], dtype=float),
              np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]))
DOP853 = _dop853()
METHODS = {t.name: t for t in (RK4, DOP853)}


def tableau(name: str) -> Tableau:
    """The method called ``name`` (``"dop853"`` or ``"rk4"``)."""
    if name not in METHODS:
        raise ValueError(f"unknown integration method {name!r}; choose one of {sorted(METHODS)}")
    return METHODS[name]


class Workspace(NamedTuple):
    """Scratch arrays of the steppers (allocated once per model; ``s`` harmonics).

    Attributes
    ----------
    k : numpy.ndarray, shape (n_stages, 4)
        Stage derivatives.
    y_stage, y_try, y_end, y_cross, y_keep : numpy.ndarray, shape (4,)
        Stage state, trial state of the event location, step end, state past the
        located crossing, crossing kept while a second one is located.
    w, dw : numpy.ndarray, shape (2 s + 1,)
        Harmonic weights of the current phase and their phase derivatives.
    kv : numpy.ndarray, shape (n_stages, 4, n_columns)
        Stage derivatives of the sensitivities.
    v_stage, v_end : numpy.ndarray, shape (4, n_columns)
        Stage sensitivities and those at the step end.
    grad : numpy.ndarray, shape (4,)
        Mesh-force gradient ``dF_n/dy`` (``sbg_fmu.variational.force_gradient``).
    v_none : numpy.ndarray, shape (4, 0)
        The empty sensitivity matrix (steps of the event location carry none).
    """

    k: np.ndarray
    y_stage: np.ndarray
    y_try: np.ndarray
    y_end: np.ndarray
    y_cross: np.ndarray
    y_keep: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    kv: np.ndarray
    v_stage: np.ndarray
    v_end: np.ndarray
    grad: np.ndarray
    v_none: np.ndarray


def workspace(method: Tableau, n_harm: int, n_columns: int = 0) -> Workspace:
    """Scratch arrays for a method, ``n_harm`` harmonics and ``n_columns`` sensitivity columns."""
    n = method.stages
    return Workspace(np.zeros((n, 4)), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4),
                     weights_array(n_harm), weights_array(n_harm), np.zeros((n, 4, n_columns)),
                     np.zeros((4, n_columns)), np.zeros((4, n_columns)), np.zeros(4), np.zeros((4, 0)))


@kernel(inline="always")
def rk_step(y, v, h, state, p, tables, method, work, y_out, v_out):
    """One explicit Runge-Kutta step of length ``h`` [s] from ``(y, v)`` into ``(y_out, v_out)``.

    ``y`` stages as in Hairer-Norsett-Wanner (1993) Eq. II.1.8 with ``method = (a, b)``;
    the sensitivities ``v``, shape (4, n_columns), follow with the same stages and
    the Jacobian of contact state ``state`` (``sbg_fmu.variational``); with
    ``n_columns = 0`` only ``y`` is integrated (``v_out`` untouched).
    """
    a, b = method
    k, ytmp, kv, vtmp = work.k, work.y_stage, work.kv, work.v_stage
    n_st = b.shape[0]
    n_col = v.shape[1]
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
        derivatives(ytmp, p, tables, work.w, k[s])
        if n_col > 0:
            variational_rate(ytmp, k[s], vtmp, p, tables, state, work.w, work.dw, work.grad, kv[s])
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


@kernel(inline="always")
def copy_state(dst, src):
    """``dst[:] = src`` for state vectors (slice assignment needs numba's NRT)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@kernel
def gap_rate(y, p, gte_rate, which, w):
    """Time derivative of gap ``which`` (0: forward, 1: backside) [m/s]; harmonic weights ``w`` preset."""
    return y[1] - series(gte_rate[which], w) * p[P_N_P] * y[3]


@kernel
def _hermite_guess(g0, r0, g1, r1, h):
    """Root in (0, 1) of the cubic Hermite interpolant of a gap over one step."""
    theta = g0 / (g0 - g1)
    for _ in range(HERMITE_ITERATIONS):
        t2 = theta * theta
        t3 = t2 * theta
        v = ((2 * t3 - 3 * t2 + 1) * g0 + (t3 - 2 * t2 + theta) * h * r0
             + (-2 * t3 + 3 * t2) * g1 + (t3 - t2) * h * r1)
        dv = ((6 * t2 - 6 * theta) * g0 + (3 * t2 - 4 * theta + 1) * h * r0
              + (-6 * t2 + 6 * theta) * g1 + (3 * t2 - 2 * theta) * h * r1)
        if dv == 0.0:
            break
        step = v / dv
        theta -= step
        if theta <= 0.0 or theta >= 1.0 or abs(step) < BRACKET_TOL:
            break
    if not 0.0 < theta < 1.0:
        theta = g0 / (g0 - g1)
    return theta


@kernel
def locate(y0, y1, hs, which, p, tables, method, work, y_out):
    """Fraction of the step ``hs`` [s] at which gap ``which`` (0: forward, 1: backside) changes sign.

    Safeguarded Newton iteration on the gap of the method's own partial step
    from ``y0`` (first guess: cubic Hermite interpolation between ``y0`` and the
    step end ``y1``), keeping a bracket. Writes into ``y_out`` the state at the
    first iterate past the crossing and returns its step fraction.
    """
    ytry, w = work.y_try, work.w
    g0 = gaps(y0, p, tables.gte, w)[which]
    r0 = gap_rate(y0, p, tables.gte_rate, which, w)
    g1 = gaps(y1, p, tables.gte, w)[which]
    r1 = gap_rate(y1, p, tables.gte_rate, which, w)
    lo, hi = 0.0, 1.0
    copy_state(y_out, y1)
    theta = _hermite_guess(g0, r0, g1, r1, hs)
    tol = EVENT_TOL * p[P_B]
    creep = BRACKET_TOL
    for _ in range(EVENT_ITERATIONS):
        rk_step(y0, work.v_none, theta * hs, SEPARATED, p, tables, method, work, ytry, work.v_none)
        g = gaps(ytry, p, tables.gte, w)[which]
        r = gap_rate(ytry, p, tables.gte_rate, which, w)
        # the side test of contact_state: g_F > 0 is forward contact, g_R < 0 backside (g = 0 is open)
        past = ((g > 0.0) != (g0 > 0.0)) if which == 0 else ((g < 0.0) != (g0 < 0.0))
        if past:
            hi = theta
            copy_state(y_out, ytry)
        else:
            lo = theta
        if hi - lo <= BRACKET_TOL or (past and abs(g) <= tol):
            break
        newton = -g / (r * hs) if r != 0.0 else 0.0
        if not past and abs(g) <= tol:
            # converged on the old side: step just past the root to close the bracket. Where the gap
            # cannot resolve so small a step (lambda and the phase move by less than their ulps, so g
            # stays put) the step doubles each time; a fixed one crept on until the iterations ran out
            # and the crossing went to the step's end (errors of 1e-7 b in one step, measured)
            newton = 2.0 * abs(newton) + creep
            creep *= 2.0
        nxt = theta + newton
        theta = nxt if lo < nxt < hi else 0.5 * (lo + hi)
    return hi


@kernel(inline="always")
def _hermite(y0, y1, hs, th):
    """Cubic Hermite interpolant of lambda over a sub-step at fraction ``th``."""
    t2 = th * th
    t3 = t2 * th
    return ((2 * t3 - 3 * t2 + 1) * y0[0] + (t3 - 2 * t2 + th) * hs * y0[1]
            + (-2 * t3 + 3 * t2) * y1[0] + (t3 - t2) * hs * y1[1])


@kernel
def earliest_crossing(y0, y1, hs, cross_f, cross_r, p, tables, method, work, y_out):
    """Step fraction of the first gap sign change in a step (and the state past it, in ``y_out``).

    ``cross_f``/``cross_r``: whether the forward/backside gap changed sign over the step; when
    both did, the earlier crossing is kept.
    """
    theta = 2.0
    if cross_f:
        theta = locate(y0, y1, hs, 0, p, tables, method, work, y_out)
    if cross_r:
        y_keep = work.y_keep  # the forward crossing, kept while the backside one is located
        copy_state(y_keep, y_out)
        theta_r = locate(y0, y1, hs, 1, p, tables, method, work, y_out)
        if theta_r > theta:
            copy_state(y_out, y_keep)
        else:
            theta = theta_r
    return theta


@kernel(inline="always")
def reset_statistics(stats):
    """Empty a statistics vector: sums and times 0, ``min = +inf``, ``max = -inf``."""
    for i in range(stats.shape[0]):
        stats[i] = 0.0
    stats[ST_MIN] = np.inf
    stats[ST_MAX] = -np.inf


@kernel
def _accumulate(stats, y0, y1, hs, state):
    """Add one sub-step (constant contact state) to the statistics."""
    m0 = hs * y0[1]
    m1 = hs * y1[1]
    for q in range(4):
        lam = _GAUSS_H[q, 0] * y0[0] + _GAUSS_H[q, 1] * m0 + _GAUSS_H[q, 2] * y1[0] + _GAUSS_H[q, 3] * m1
        stats[ST_SUM_SQ] += _GAUSS_W[q] * hs * lam * lam
    # extremes: sub-step end and the interior stationary points of the interpolant
    stats[ST_MIN] = min(stats[ST_MIN], y1[0])
    stats[ST_MAX] = max(stats[ST_MAX], y1[0])
    # the cubic lies within the hull of its Bezier points y0, y0 + m0/3, y1 - m1/3, y1: when
    # the inner two are inside the extremes so far, no interior point can extend them
    p1 = y0[0] + m0 / 3.0
    p2 = y1[0] - m1 / 3.0
    if max(p1, p2) > stats[ST_MAX] or min(p1, p2) < stats[ST_MIN]:
        d = y1[0] - y0[0]
        qa = -6.0 * d + 3.0 * (m0 + m1)
        qb = 6.0 * d - 4.0 * m0 - 2.0 * m1
        r0 = r1 = -1.0
        if qa == 0.0:
            if qb != 0.0:
                r0 = -m0 / qb
        else:
            disc = qb * qb - 4.0 * qa * m0
            if disc >= 0.0:
                sq = np.sqrt(disc)
                r0 = (-qb - sq) / (2.0 * qa)
                r1 = (-qb + sq) / (2.0 * qa)
        for th in (r0, r1):
            if 0.0 < th < 1.0:
                lam = _hermite(y0, y1, hs, th)
                stats[ST_MIN] = min(stats[ST_MIN], lam)
                stats[ST_MAX] = max(stats[ST_MAX], lam)
    if state == SEPARATED:
        stats[ST_T_SEP] += hs
    elif state == BACKSIDE:
        stats[ST_T_BACK] += hs


@kernel
def split_step(y, v, h, g_f1, g_r1, p, tables, method, work, stats):
    """One step of length ``h`` [s] from ``(y, v)`` (gaps ``g_f1, g_r1`` at ``y``), split at located events.

    Each sub-step that changes a gap sign is cut at the crossing located by
    :func:`earliest_crossing`; the sensitivities (if ``v`` has columns) are
    carried to the crossing by a step of the located length. Leaves the step end
    in ``work.y_end`` and ``work.v_end`` (``y``, ``v`` hold the last event state,
    or the start), accumulates the sub-steps into ``stats`` and returns the gaps
    at the step end. The one step splitting of every stepper.
    """
    y_end, y_cross, v_end = work.y_end, work.y_cross, work.v_end
    w = work.w
    remaining = h
    state = contact_state(g_f1, g_r1)
    for sub in range(MAX_SUBSTEPS + 1):
        g_f0, g_r0 = g_f1, g_r1  # the gaps at the end of the previous (sub-)step
        state = contact_state(g_f0, g_r0)
        rk_step(y, v, remaining, state, p, tables, method, work, y_end, v_end)
        g_f1, g_r1 = gaps(y_end, p, tables.gte, w)
        cross_f = (g_f0 > 0.0) != (g_f1 > 0.0)
        cross_r = (g_r0 < 0.0) != (g_r1 < 0.0)
        if sub == MAX_SUBSTEPS or not (cross_f or cross_r):
            break
        theta = earliest_crossing(y, y_end, remaining, cross_f, cross_r, p, tables, method, work, y_cross)
        stats[ST_EVENTS] += 1.0
        if v.shape[1] > 0:  # the sensitivities at the crossing (y_end is overwritten, y_cross kept)
            rk_step(y, v, theta * remaining, state, p, tables, method, work, y_end, v_end)
            copy_matrix(v, v_end)
        _accumulate(stats, y, y_cross, theta * remaining, state)
        copy_state(y, y_cross)
        remaining = remaining * (1.0 - theta)
        g_f1, g_r1 = gaps(y, p, tables.gte, w)
    _accumulate(stats, y, y_end, remaining, state)
    return g_f1, g_r1


@kernel(inline="always")
def all_finite(y):
    """Whether every entry of a state vector is finite."""
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return False
    return True


@kernel(inline="always")
def copy_matrix(dst, src):
    """``dst[:, :] = src`` for sensitivity matrices (without numba's NRT)."""
    for i in range(src.shape[0]):
        for c in range(src.shape[1]):
            dst[i, c] = src[i, c]


@kernel
def advance(y, v, h, n_steps, p, tables, method, work, stats):
    """Integrate ``y`` (and ``v``) in place over ``n_steps`` steps of length ``h`` [s].

    Parameters
    ----------
    y : numpy.ndarray, shape (4,)
        State ``[lambda, lambda_dot, phi_p, omega_p]`` (``sbg_fmu.equations``).
    v : numpy.ndarray, shape (4, n_columns)
        Sensitivities (``sbg_fmu.variational``); ``n_columns = 0`` for none.
        ``work`` must be built for the same ``n_columns``.
    h : float
        Step [s]; ``n_steps`` : int, number of steps.
    p, tables, method, work, stats
        Parameter vector, :class:`sbg_fmu.equations.MeshTables`, :class:`Method`,
        :class:`Workspace`, statistics (``ST_*`` layout), accumulated.

    Returns
    -------
    int
        0 on success, 1 if the state became non-finite (``y``, ``v`` are then
        left at the last finite state).
    """
    y_end, v_end = work.y_end, work.v_end
    g_f1, g_r1 = gaps(y, p, tables.gte, work.w)
    for _ in range(n_steps):
        g_f1, g_r1 = split_step(y, v, h, g_f1, g_r1, p, tables, method, work, stats)
        if not all_finite(y_end):
            return 1
        copy_state(y, y_end)
        copy_matrix(v, v_end)
    return 0
