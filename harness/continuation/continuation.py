"""Pseudo-arclength continuation of ``nT``-periodic orbits in ``omega_m/omega_n`` or ``T_m``.

The unknowns are ``u = (z, mu)``: the section point ``z`` (Eq. 10 units) and the
scaled parameter ``mu = param / scale`` (``scale`` 1 for ``omega_m/omega_n``,
the start torque for ``T_m``). A branch point solves

    G(u) = P^n(z; mu) - z = 0,    t_k . (u - u_k - ds t_k) = 0,

with the tangent ``t_k`` spanning the null space of ``DG = [M - I, dP^n/dmu]``
(the cross product of its two rows), oriented along the previous tangent, so
folds are passed without changing the parameterisation. Step control: halve
on a failed corrector or a turn of the tangent by more than ``max_turn``,
grow by ``growth`` after a fast corrector.

References
----------
R. Seydel, Practical Bifurcation and Stability Analysis, 3rd ed., Springer
(2010), Ch. 4 (predictor-corrector, pseudo-arclength, step control),
doi:10.1007/978-1-4419-1740-9.
H. B. Keller, Numerical solution of bifurcation and nonlinear eigenvalue
problems, in Applications of Bifurcation Theory, Academic Press (1977) 359-384.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .periodmap import MapValue, PeriodMap
from .shooting import ConvergenceError, NewtonOptions, PeriodicOrbit, floquet_multipliers

PARAMETERS = ("ratio", "torque")
TEST_NOISE = 1e-9
"""A test-function sign change counts only if both values exceed this magnitude [-].

The map derivatives are accurate to about 1e-12; where a multiplier stays at
+-1 along a branch segment (a line of periodic orbits of the linear,
average-MS model in permanent contact, at the edge of a parametric
instability tongue), the test function is roundoff with a random sign."""


@dataclass(frozen=True)
class ContinuationOptions:
    """Settings of :func:`continue_branch`.

    Attributes
    ----------
    parameter : {"ratio", "torque"}
        Continuation parameter: ``omega_m/omega_n`` [-] or ``T_m`` [N m].
    step, step_min, step_max : float
        Initial, smallest and largest arclength step in the scaled unknowns [-].
    max_points : int
        Branch points computed at most.
    growth : float
        Step growth factor after a corrector of at most ``fast_iterations``.
    fast_iterations : int
        Corrector iterations counted as fast.
    max_turn : float
        Largest accepted angle [rad] between consecutive tangents.
    newton : NewtonOptions
        Corrector tolerances.
    location_tol : float
        Bisection/secant tolerance of bifurcation location in the arclength
        (bounds the parameter error in scaled units) [-].
    detect : bool
        Detect and locate folds and period doublings.
    stop_at_period_doubling : bool
        End the branch at the first period doubling (for cascades).
    """

    parameter: str = "ratio"
    step: float = 0.005
    step_min: float = 1e-6
    step_max: float = 0.02
    max_points: int = 400
    growth: float = 1.5
    fast_iterations: int = 3
    max_turn: float = 0.5
    newton: NewtonOptions = field(default_factory=lambda: NewtonOptions(tol=1e-10, max_iter=8))
    location_tol: float = 1e-10
    detect: bool = True
    stop_at_period_doubling: bool = False

    def __post_init__(self):
        if self.parameter not in PARAMETERS:
            raise ValueError(f"`parameter` must be one of {PARAMETERS}, got {self.parameter!r}")
        if not 0.0 < self.step_min <= self.step <= self.step_max:
            raise ValueError("`step_min`, `step`, `step_max` must satisfy 0 < step_min <= step <= step_max")
        if not (isinstance(self.max_points, int) and self.max_points >= 2):
            raise ValueError(f"`max_points` must be an integer >= 2, got {self.max_points!r}")
        if not self.growth >= 1.0:
            raise ValueError(f"`growth` must be >= 1, got {self.growth!r}")
        if not 0.0 < self.max_turn < math.pi:
            raise ValueError(f"`max_turn` must be in (0, pi), got {self.max_turn!r}")
        if not self.location_tol > 0.0:
            raise ValueError(f"`location_tol` must be > 0, got {self.location_tol!r}")


@dataclass(frozen=True)
class Bifurcation:
    """A located fold, period doubling or branch point on a branch.

    Attributes
    ----------
    kind : {"fold", "period_doubling", "branch_point"}
        Multiplier crossing +1 with a turn of the parameter (fold), -1
        (period doubling), or +1 without a turn (branch point).
    ratio, torque : float
        Location: ``omega_m/omega_n`` [-] and ``T_m`` [N m].
    z : numpy.ndarray, shape (2,)
        Orbit point at the bifurcation [-] (Eq. 10).
    period_n : int
        Period of the branch (mesh periods).
    multipliers : numpy.ndarray, shape (2,), complex
        Floquet multipliers at the located point.
    eigenvector : numpy.ndarray, shape (2,)
        Unit eigenvector of the critical multiplier (real).
    index : int
        The bifurcation lies between branch points ``index`` and ``index + 1``.
    """

    kind: str
    ratio: float
    torque: float
    z: np.ndarray
    period_n: int
    multipliers: np.ndarray
    eigenvector: np.ndarray
    index: int


@dataclass(frozen=True)
class Branch:
    """A continued branch of ``nT``-periodic orbits.

    Attributes
    ----------
    parameter : str
        ``"ratio"`` or ``"torque"``.
    period_n : int
        Period in mesh periods.
    ratio, torque : numpy.ndarray, shape (m,)
        ``omega_m/omega_n`` [-] and ``T_m`` [N m] of each point.
    z : numpy.ndarray, shape (m, 2)
        Orbit point ``(lambda/b, lambda_bar')`` [-] (Eq. 10).
    multipliers : numpy.ndarray, shape (m, 2), complex
        Floquet multipliers, largest modulus first.
    stable : numpy.ndarray, shape (m,), bool
        All multipliers inside the unit circle.
    bifurcations : tuple of Bifurcation
        Located bifurcations in branch order.
    stop_reason : str
        Why the continuation ended.
    """

    parameter: str
    period_n: int
    ratio: np.ndarray
    torque: np.ndarray
    z: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    bifurcations: tuple
    stop_reason: str

    @property
    def values(self) -> np.ndarray:
        """The continuation parameter along the branch."""
        return self.ratio if self.parameter == "ratio" else self.torque


class _System:
    """``G(u)`` and ``DG(u)`` of the continuation problem for one map and period."""

    def __init__(self, pmap: PeriodMap, n: int, parameter: str, scale: float):
        self.pmap, self.n, self.parameter, self.scale = pmap, n, parameter, scale

    def param(self, u) -> dict:
        return {self.parameter: float(u[2] * self.scale)}

    def evaluate(self, u) -> tuple[np.ndarray, np.ndarray, MapValue]:
        value = self.pmap(u[:2], self.n, **self.param(u))
        d_mu = value.d_ratio if self.parameter == "ratio" else value.d_torque
        jac = np.column_stack([value.jacobian - np.eye(2), d_mu * self.scale])
        return value.z - u[:2], jac, value


def tangent(jac: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
    """Unit null vector of a 2x3 Jacobian (cross product of its rows), along ``previous``."""
    t = np.cross(jac[0], jac[1])
    norm = float(np.linalg.norm(t))
    if norm == 0.0 or not math.isfinite(norm):
        raise ConvergenceError("degenerate continuation Jacobian (rank < 2)")
    t /= norm
    if previous is not None and float(t @ previous) < 0.0:
        t = -t
    return t


def correct(system: _System, u_pred: np.ndarray, normal: np.ndarray, newton: NewtonOptions):
    """Newton corrector on ``[G(u); normal . (u - u_pred)] = 0``; returns ``(u, jac, value, iterations)``."""
    u = np.array(u_pred, dtype=float)
    for it in range(newton.max_iter + 1):
        g, jac, value = system.evaluate(u)
        h = float(normal @ (u - u_pred))
        if max(float(np.max(np.abs(g))), abs(h)) < newton.tol:
            return u, jac, value, it
        if it == newton.max_iter:
            break
        try:
            du = np.linalg.solve(np.vstack([jac, normal]), -np.append(g, h))
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError("singular corrector matrix") from exc
        size = float(np.max(np.abs(du)))
        if not math.isfinite(size):
            raise ConvergenceError("non-finite corrector step")
        if size > newton.max_correction:
            du *= newton.max_correction / size
        u = u + du
    raise ConvergenceError(f"corrector did not converge in {newton.max_iter} iterations")


def test_functions(monodromy: np.ndarray) -> tuple[float, float]:
    """Fold and period-doubling test functions ``det(M - I)`` and ``det(M + I)`` [-]."""
    eye = np.eye(monodromy.shape[0])
    return float(np.linalg.det(monodromy - eye)), float(np.linalg.det(monodromy + eye))


def critical_eigenvector(monodromy: np.ndarray, target: float) -> np.ndarray:
    """Unit real eigenvector of the multiplier closest to ``target`` (+1 or -1)."""
    mu, vecs = np.linalg.eig(monodromy)
    k = int(np.argmin(np.abs(mu - target)))
    v = np.real(vecs[:, k])
    return v / np.linalg.norm(v)


def locate(system: _System, u_k, t_k, ds, which: int, options: ContinuationOptions):
    """Zero of a test function between branch points ``u_k`` and ``u_k + ds t_k`` (corrected).

    The points between are parameterised by the arclength ``sigma`` in
    ``[0, ds]`` (corrector with predictor ``u_k + sigma t_k`` and normal
    ``t_k``); Brent's method (bisection safeguarding the secant) brackets the
    sign change of ``det(M - I)`` (``which = 0``) or ``det(M + I)`` (``which = 1``)
    to ``options.location_tol`` in ``sigma``.
    Returns ``(u, value)`` at the located point.
    """
    from scipy.optimize import brentq

    cache = {}

    def test(sigma):
        u, _, value, _ = correct(system, u_k + sigma * t_k, t_k, options.newton)
        cache[sigma] = (u, value)
        return test_functions(value.jacobian)[which]

    sigma = brentq(test, 0.0, ds, xtol=options.location_tol, rtol=4 * np.finfo(float).eps)
    if sigma not in cache:
        test(sigma)
    return cache[sigma]


def _bifurcation(system, u, value, kind, target, index) -> Bifurcation:
    par = system.pmap
    return Bifurcation(kind, par.ratio, par.torque, u[:2].copy(), system.n,
                       floquet_multipliers(value.jacobian), critical_eigenvector(value.jacobian, target), index)


def _scale(orbit: PeriodicOrbit, parameter: str) -> float:
    return 1.0 if parameter == "ratio" else max(abs(orbit.torque), 1.0)


def continue_branch(pmap: PeriodMap, orbit: PeriodicOrbit, bounds: tuple[float, float],
                    options: ContinuationOptions = ContinuationOptions(), direction: float = 1.0,
                    initial_tangent: np.ndarray | None = None) -> Branch:
    """Follow the branch of ``orbit`` by pseudo-arclength continuation.

    Parameters
    ----------
    pmap : PeriodMap
        The stroboscopic map.
    orbit : PeriodicOrbit
        A converged starting orbit (:func:`harness.continuation.shoot`).
    bounds : tuple of float
        The branch ends when the parameter leaves ``[min(bounds), max(bounds)]``.
    options : ContinuationOptions
        Steps, tolerances, detection.
    direction : float
        Initial direction of the parameter (sign), unless ``initial_tangent`` is given.
    initial_tangent : numpy.ndarray, shape (3,), optional
        Orientation of the first tangent in the scaled unknowns ``(z, mu)``.

    Returns
    -------
    Branch
        Points, Floquet multipliers, stability and located bifurcations.
    """
    lo, hi = min(bounds), max(bounds)
    scale = _scale(orbit, options.parameter)
    system = _System(pmap, orbit.period_n, options.parameter, scale)
    start = orbit.ratio if options.parameter == "ratio" else orbit.torque
    u = np.append(orbit.z, start / scale)
    pmap.set_parameters(orbit.ratio, orbit.torque)
    g, jac, value = system.evaluate(u)
    t = tangent(jac)
    if initial_tangent is not None:
        t = t if float(t @ initial_tangent) >= 0.0 else -t
    elif t[2] * direction < 0.0:
        t = -t
    points, values, found = [u], [value], []
    tests = test_functions(value.jacobian)
    ds, reason = options.step, "max_points"
    while len(points) < options.max_points:
        try:
            u_new, jac_new, value_new, iters = correct(system, u + ds * t, t, options.newton)
            t_new = tangent(jac_new, t)
            if float(t_new @ t) < math.cos(options.max_turn):
                raise ConvergenceError("tangent turned too far")
        except ConvergenceError:
            ds *= 0.5
            if ds < options.step_min:
                reason = "step below step_min"
                break
            continue
        tests_new = test_functions(value_new.jacobian)
        index = len(points) - 1
        stop = False
        if options.detect:
            for which, target in ((1, -1.0), (0, 1.0)):
                if tests[which] * tests_new[which] < 0.0 and min(abs(tests[which]), abs(tests_new[which])) > TEST_NOISE:
                    u_b, value_b = locate(system, u, t, ds, which, options)
                    kind = "period_doubling" if which == 1 else ("fold" if t[2] * t_new[2] < 0.0 else "branch_point")
                    found.append(_bifurcation(system, u_b, value_b, kind, target, index))
                    stop = stop or (which == 1 and options.stop_at_period_doubling)
        points.append(u_new)
        values.append(value_new)
        u, t, tests = u_new, t_new, tests_new
        if stop:
            reason = "period doubling"
            break
        if not lo <= u[2] * scale <= hi:
            reason = "parameter bound"
            break
        if len(points) > 3 and np.linalg.norm(u - points[0]) < ds:
            reason = "closed loop"
            break
        if iters <= options.fast_iterations:
            ds = min(ds * options.growth, options.step_max)
    return _branch(system, orbit, points, values, found, reason)


def _branch(system, orbit, points, values, found, reason) -> Branch:
    u = np.array(points)
    mu = np.array([floquet_multipliers(v.jacobian) for v in values])
    par = u[:, 2] * system.scale
    n = len(points)
    ratio = par if system.parameter == "ratio" else np.full(n, orbit.ratio)
    torque = par if system.parameter == "torque" else np.full(n, orbit.torque)
    stable = np.max(np.abs(mu), axis=1) < 1.0
    return Branch(system.parameter, system.n, ratio, torque, u[:, :2].copy(), mu, stable, tuple(found), reason)
