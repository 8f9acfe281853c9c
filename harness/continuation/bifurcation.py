"""Branch switching at period doubling, period-doubling cascades, Feigenbaum ratios.

At a period doubling of the ``n``-branch a multiplier of ``M_n`` is -1 with
eigenvector ``v``; for ``P^{2n}`` the point is a pitchfork (``M_n^2`` has the
multiplier +1) and the ``2n`` branch leaves ``(z*, mu*)`` along ``(v, 0)``. The
switch predicts ``u* + h (v, 0)`` and corrects on the ``2n`` map with that
direction as the arclength normal (Seydel 2010, Sec. 5.6 and 7.6).

References
----------
R. Seydel, Practical Bifurcation and Stability Analysis, 3rd ed., Springer
(2010), doi:10.1007/978-1-4419-1740-9.
M. J. Feigenbaum, Quantitative universality for a class of nonlinear
transformations, J. Stat. Phys. 19 (1978) 25-52, doi:10.1007/BF01020332.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .continuation import (Bifurcation, ContinuationOptions, _System, _scale, continue_branch,
                           correct)
from .periodmap import PeriodMap
from .shooting import ConvergenceError, PeriodicOrbit, orbit_from

SWITCH_AMPLITUDE = 1e-3
"""Default offset ``h`` along the critical eigenvector [-] (Eq. 10 units)."""
FEIGENBAUM_DELTA = 4.669201609102990
"""Feigenbaum's constant delta (Feigenbaum 1978)."""


@dataclass(frozen=True)
class Cascade:
    """A followed period-doubling cascade.

    Attributes
    ----------
    branches : tuple of Branch
        Period ``n, 2n, 4n, ...`` branches, each up to its first period doubling.
    period_doublings : tuple of Bifurcation
        The located period doublings, one per branch that has one.
    feigenbaum : numpy.ndarray
        Ratios ``delta_k`` (:func:`feigenbaum_ratios`) of the located points.
    """

    branches: tuple
    period_doublings: tuple
    feigenbaum: np.ndarray


def switch_at_period_doubling(pmap: PeriodMap, point: Bifurcation, parameter: str = "ratio",
                              amplitude: float = SWITCH_AMPLITUDE,
                              options: ContinuationOptions = ContinuationOptions()):
    """First point of the doubled branch at a located period doubling.

    Parameters
    ----------
    pmap : PeriodMap
        The stroboscopic map.
    point : Bifurcation
        A located ``"period_doubling"``.
    parameter : {"ratio", "torque"}
        Parameter of the continuation that found ``point``.
    amplitude : float
        Offset ``h`` along the critical eigenvector [-].
    options : ContinuationOptions
        Corrector tolerances (``options.newton``).

    Returns
    -------
    (PeriodicOrbit, numpy.ndarray)
        The ``2n`` orbit and the direction ``u - u*`` (scaled unknowns) along
        which the new branch leaves the bifurcation.
    """
    if point.kind != "period_doubling":
        raise ValueError(f"`point` must be a period doubling, got kind {point.kind!r}")
    if not amplitude > 0.0:
        raise ValueError(f"`amplitude` must be > 0, got {amplitude!r}")
    pmap.set_parameters(point.ratio, point.torque)
    seed = PeriodicOrbit(point.z, point.ratio, point.torque, point.period_n, np.eye(2), np.ones(2), 0, 0.0)
    scale = _scale(seed, parameter)
    system = _System(pmap, 2 * point.period_n, parameter, scale)
    mu = (point.ratio if parameter == "ratio" else point.torque) / scale
    u_star = np.append(point.z, mu)
    normal = np.append(point.eigenvector, 0.0)
    u, _, value, iters = correct(system, u_star + amplitude * normal, normal, options.newton)
    half = pmap(u[:2], point.period_n, **system.param(u)).z
    if np.max(np.abs(half - u[:2])) < 10.0 * amplitude * 1e-3:
        raise ConvergenceError("branch switching fell back onto the period-n branch")
    pmap.set_parameters(**system.param(u))
    orbit = orbit_from(value, u[:2], pmap.ratio, pmap.torque, 2 * point.period_n, iters)
    return orbit, u - u_star


def feigenbaum_ratios(points) -> np.ndarray:
    """``delta_k = (r_k - r_{k+1}) / (r_{k+1} - r_{k+2})`` of successive period-doubling points.

    Parameters
    ----------
    points : array_like, shape (m,)
        Parameter values of the period doublings ``n -> 2n -> 4n ...`` in cascade order.

    Returns
    -------
    numpy.ndarray, shape (max(m - 2, 0),)
        Approximations of Feigenbaum's ``delta = 4.6692...`` (Feigenbaum 1978).
    """
    r = np.asarray(points, dtype=float)
    if r.ndim != 1:
        raise ValueError(f"`points` must be one-dimensional, got shape {r.shape}")
    if r.size < 3:
        return np.zeros(0)
    return (r[:-2] - r[1:-1]) / (r[1:-1] - r[2:])


def follow_cascade(pmap: PeriodMap, orbit: PeriodicOrbit, bounds: tuple[float, float], levels: int = 4,
                   options: ContinuationOptions = ContinuationOptions(), direction: float = 1.0,
                   amplitude: float = SWITCH_AMPLITUDE) -> Cascade:
    """Follow ``orbit``'s branch to its period doubling, switch to ``2n``, repeat ``levels`` times.

    Each level's step limits shrink with the doubling (the cascade contracts
    geometrically); a failed switch ends the cascade.
    """
    if not (isinstance(levels, int) and levels >= 1):
        raise ValueError(f"`levels` must be an integer >= 1, got {levels!r}")
    opts = replace(options, stop_at_period_doubling=True)
    branches, doublings = [], []
    branch = continue_branch(pmap, orbit, bounds, opts, direction=direction)
    branches.append(branch)
    for _ in range(levels - 1):
        pds = [b for b in branch.bifurcations if b.kind == "period_doubling"]
        if not pds:
            break
        doublings.append(pds[0])
        try:
            orbit2, away = switch_at_period_doubling(pmap, pds[0], opts.parameter, amplitude, opts)
        except ConvergenceError:
            break
        step = max(opts.step / 3.0, opts.step_min)
        opts = replace(opts, step=step, step_max=max(opts.step_max / 3.0, step))
        amplitude = amplitude / 2.0
        branch = continue_branch(pmap, orbit2, bounds, opts, initial_tangent=away)
        branches.append(branch)
    else:
        pds = [b for b in branch.bifurcations if b.kind == "period_doubling"]
        if pds:
            doublings.append(pds[0])
    values = [b.ratio if opts.parameter == "ratio" else b.torque for b in doublings]
    return Cascade(tuple(branches), tuple(doublings), feigenbaum_ratios(values))
