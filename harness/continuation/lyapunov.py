"""Lyapunov spectrum from the variational equations (Benettin/QR), Kaplan-Yorke dimension.

Prescribed-speed mode: the extended phase space is ``(lambda, lambda_dot, phi_p)``
(3-D; the pinion speed is a parameter), so the spectrum has three exponents,
one of them the zero exponent of the phase (time) direction: the tangent map
is block triangular, ``[[M, c], [0, 1]]``. Tangent vectors are integrated with
:func:`sbg_fmu.integrator.advance` (variational equations of ``sbg_fmu.variational``) and
re-orthonormalised by QR once per ``renormalise`` mesh periods, in the scaled
coordinates ``(lambda / b, lambda_dot / (b omega_n), N_p phi_p)``; the
exponents are the time means of ``log |R_ii|``.

The sum of the exponents is the mean phase-volume contraction rate, the trace
of the Jacobian: ``-C / m_eq = -2 xi omega_n`` [1/s] exactly, in every contact
state (the elastic force does not depend on ``lambda_dot``).

References
----------
G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Lyapunov characteristic
exponents for smooth dynamical systems and for Hamiltonian systems; a method
for computing all of them, Meccanica 15 (1980) 9-20 and 21-30,
doi:10.1007/BF02128236.
J. L. Kaplan, J. A. Yorke, Chaotic behavior of multidimensional difference
equations, in Functional Differential Equations and Approximation of Fixed
Points, Lecture Notes in Mathematics 730, Springer (1979) 204-227,
doi:10.1007/BFb0064319.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbg_fmu import integrator
from sbg_fmu.model import SolverError

from .periodmap import PeriodMap


@dataclass(frozen=True)
class LyapunovSpectrum:
    """Lyapunov exponents of a prescribed-speed orbit (extended phase space, 3-D).

    Attributes
    ----------
    per_second : numpy.ndarray, shape (3,)
        Exponents in decreasing order [1/s].
    per_mesh_period : numpy.ndarray, shape (3,)
        The same per mesh period ``T = 2 pi / omega_m`` [1/period].
    per_tau : numpy.ndarray, shape (3,)
        The same per unit of ``tau = omega_n t`` (Eq. 10) [-].
    kaplan_yorke : float
        Kaplan-Yorke dimension of the attractor in the extended space [-].
    contraction_rate : float
        Exact phase-volume contraction rate ``-C / m_eq`` [1/s].
    convergence : numpy.ndarray, shape (n_renorm, 3)
        Running estimates [1/s] after each re-orthonormalisation.
    ratio : float
        ``omega_m / omega_n`` [-].
    periods : int
        Mesh periods averaged (after the transient).
    """

    per_second: np.ndarray
    per_mesh_period: np.ndarray
    per_tau: np.ndarray
    kaplan_yorke: float
    contraction_rate: float
    convergence: np.ndarray
    ratio: float
    periods: int


def kaplan_yorke_dimension(exponents) -> float:
    """``D_KY = j + sum_{i<=j} lambda_i / |lambda_{j+1}|`` (Kaplan & Yorke 1979).

    ``j`` is the largest index with a non-negative partial sum of the
    exponents sorted in decreasing order; 0 if the largest is negative, the
    full dimension if the total sum is non-negative.
    """
    lam = np.sort(np.asarray(exponents, dtype=float))[::-1]
    if lam.ndim != 1 or lam.size == 0:
        raise ValueError("`exponents` must be a non-empty one-dimensional array")
    partial = np.cumsum(lam)
    if partial[0] < 0.0:
        return 0.0
    j = int(np.nonzero(partial >= 0.0)[0][-1]) + 1
    if j == lam.size:
        return float(lam.size)
    return float(j + partial[j - 1] / abs(lam[j]))


def lyapunov_spectrum(pmap: PeriodMap, z0, ratio: float, periods: int, transient: int = 200,
                      renormalise: int = 1) -> LyapunovSpectrum:
    """Benettin/QR Lyapunov spectrum of the orbit through ``z0`` at ``omega_m/omega_n = ratio``.

    Parameters
    ----------
    pmap : PeriodMap
        The stroboscopic map (prescribed speed).
    z0 : array_like, shape (2,)
        Start ``(lambda/b, lambda_bar')`` on the section [-].
    ratio : float
        ``omega_m / omega_n`` [-].
    periods : int
        Mesh periods averaged.
    transient : int
        Mesh periods integrated first (base integrator, not averaged).
    renormalise : int
        Mesh periods between QR re-orthonormalisations.

    Returns
    -------
    LyapunovSpectrum

    Choosing parameters
    -------------------
    The transient must reach the attractor; the error of the estimate falls
    like ``1/(periods T)`` for a periodic orbit and like ``periods^-1/2`` on a
    chaotic attractor, so check ``convergence`` rather than trusting one
    number. ``renormalise`` = 1 keeps the tangent vectors far from overflow for
    any exponent below ~700 per period.
    """
    for name, value, low in (("periods", periods, 1), ("transient", transient, 0), ("renormalise", renormalise, 1)):
        if not (isinstance(value, (int, np.integer)) and value >= low):
            raise ValueError(f"`{name}` must be an integer >= {low}, got {value!r}")
    if periods % renormalise:
        raise ValueError("`periods` must be a multiple of `renormalise`")
    pmap.set_parameters(ratio=ratio)
    z = pmap.iterate(z0, transient)[-1] if transient else np.asarray(z0, dtype=float)
    y = pmap.to_state(z)
    scale = np.array([1.0 / pmap.half_backlash, 1.0 / (pmap.half_backlash * pmap.omega_n), pmap.teeth])
    work = integrator.workspace(pmap.model.method, pmap.n_harm, 3)
    stats = np.zeros(integrator.N_STATS)
    q = np.zeros((4, 3))
    q[0, 0], q[1, 1], q[2, 2] = 1.0 / scale[0], 1.0 / scale[1], 1.0 / scale[2]
    period = pmap.period()
    steps = pmap.steps_per_period()
    n_renorm = periods // renormalise
    logs = np.zeros(3)
    conv = np.empty((n_renorm, 3))
    for k in range(n_renorm):
        for _ in range(renormalise):
            if integrator.advance(y, q, period / steps, steps, pmap.p, pmap.kernel.tables, pmap.kernel.method,
                                  work, stats) != 0:
                raise SolverError(f"non-finite state in the Lyapunov run at r = {ratio:.9g}")
        qs, r = np.linalg.qr(scale[:, None] * q[:3])
        signs = np.sign(np.diag(r))
        logs += np.log(np.abs(np.diag(r)))
        q[:3] = (qs * signs) / scale[:, None]
        conv[k] = logs / ((k + 1) * renormalise * period)
    per_second = np.sort(conv[-1])[::-1]
    rate = -pmap.model.gear.damping / pmap.model.gear.m_eq
    return LyapunovSpectrum(per_second, per_second * period, per_second / pmap.omega_n,
                            kaplan_yorke_dimension(per_second), float(rate), conv, float(ratio), int(periods))
