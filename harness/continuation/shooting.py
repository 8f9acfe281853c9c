"""Shooting for ``nT``-periodic orbits: Newton on ``P^n(z) - z`` with the monodromy matrix.

References
----------
R. Seydel, Practical Bifurcation and Stability Analysis, 3rd ed., Springer
(2010), Ch. 7 (shooting, monodromy matrix, Floquet multipliers),
doi:10.1007/978-1-4419-1740-9.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .periodmap import MapValue, PeriodMap


class ConvergenceError(RuntimeError):
    """Newton's method did not converge (message gives iterations and residual)."""


@dataclass(frozen=True)
class NewtonOptions:
    """Newton iteration settings.

    Attributes
    ----------
    tol : float
        Convergence when ``|P^n(z) - z|_inf < tol`` (normalised units of
        Eq. 10) [-]. Default 1e-10.
    max_iter : int
        Iteration limit (default 12).
    max_correction : float
        Largest accepted Newton correction ``|dz|_inf`` [-]; larger ones are
        scaled down (damped Newton). Default 0.5.
    """

    tol: float = 1e-10
    max_iter: int = 12
    max_correction: float = 0.5

    def __post_init__(self):
        if not (math.isfinite(self.tol) and self.tol > 0.0):
            raise ValueError(f"`tol` must be finite and > 0, got {self.tol!r}")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise ValueError(f"`max_iter` must be an integer >= 1, got {self.max_iter!r}")
        if not self.max_correction > 0.0:
            raise ValueError(f"`max_correction` must be > 0, got {self.max_correction!r}")


@dataclass(frozen=True)
class PeriodicOrbit:
    """An ``nT``-periodic orbit of the stroboscopic map.

    Attributes
    ----------
    z : numpy.ndarray, shape (2,)
        Fixed point of ``P^n`` in ``(lambda/b, lambda_bar')`` [-] (Eq. 10).
    ratio : float
        ``omega_m / omega_n`` [-].
    torque : float
        Pinion torque ``T_m`` [N m].
    period_n : int
        Period in mesh periods ``n``.
    monodromy : numpy.ndarray, shape (2, 2)
        ``dP^n/dz`` at the orbit [-].
    multipliers : numpy.ndarray, shape (2,), complex
        Floquet multipliers (eigenvalues of ``monodromy``), largest modulus first.
    iterations : int
        Newton iterations used.
    residual : float
        ``|P^n(z) - z|_inf`` at ``z`` [-].
    """

    z: np.ndarray
    ratio: float
    torque: float
    period_n: int
    monodromy: np.ndarray
    multipliers: np.ndarray
    iterations: int
    residual: float

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle."""
        return bool(np.max(np.abs(self.multipliers)) < 1.0)


def floquet_multipliers(monodromy) -> np.ndarray:
    """Eigenvalues of a monodromy matrix, largest modulus first (complex array)."""
    mu = np.linalg.eigvals(np.asarray(monodromy, dtype=float)).astype(complex)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def orbit_from(value: MapValue, z, ratio, torque, n, iterations) -> PeriodicOrbit:
    """Package a converged map evaluation as a :class:`PeriodicOrbit`."""
    return PeriodicOrbit(np.array(z, dtype=float), float(ratio), float(torque), int(n),
                         value.jacobian.copy(), floquet_multipliers(value.jacobian), int(iterations),
                         float(np.max(np.abs(value.z - z))))


def shoot(pmap: PeriodMap, z0, n: int = 1, ratio: float | None = None, torque: float | None = None,
          options: NewtonOptions = NewtonOptions()) -> PeriodicOrbit:
    """Find a fixed point of ``P^n`` near ``z0`` by Newton's method.

    Solves ``(M - I) dz = -(P^n(z) - z)`` with ``M = dP^n/dz`` from the
    variational equations; the correction is damped to ``options.max_correction``.

    Parameters
    ----------
    pmap : PeriodMap
        The stroboscopic map.
    z0 : array_like, shape (2,)
        Initial guess ``(lambda/b, lambda_bar')`` [-].
    n : int
        Period in mesh periods (default 1).
    ratio, torque : float, optional
        ``omega_m/omega_n`` [-] and ``T_m`` [N m] (default: the map's current values).
    options : NewtonOptions
        Tolerances.

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    ConvergenceError
        If Newton does not converge within ``options.max_iter`` iterations, or
        ``M - I`` is singular (a fold or branch point of the period-``n`` branch).
    """
    z = np.array(z0, dtype=float)
    if z.shape != (2,) or not np.all(np.isfinite(z)):
        raise ValueError(f"`z0` must be a finite vector of length 2, got {z0!r}")
    pmap.set_parameters(ratio, torque)
    residual = math.inf
    for it in range(options.max_iter + 1):
        value = pmap(z, n)
        g = value.z - z
        residual = float(np.max(np.abs(g)))
        if residual < options.tol:
            return orbit_from(value, z, pmap.ratio, pmap.torque, n, it)
        if it == options.max_iter:
            break
        try:
            dz = np.linalg.solve(value.jacobian - np.eye(2), -g)
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(f"singular M - I at iteration {it} (fold or branch point)") from exc
        size = float(np.max(np.abs(dz)))
        if size > options.max_correction:
            dz *= options.max_correction / size
        z = z + dz
    raise ConvergenceError(f"shooting did not converge in {options.max_iter} iterations"
                           f" (residual {residual:.3g}, r = {pmap.ratio:.9g}, n = {n})")
