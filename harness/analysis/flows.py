"""Dense traces of flows: the sampling scale, D2 on either side of it, and the LLE cross-check.

A flow sampled at a fixed step moves a distance ``delta`` (the *sampling
scale*, :func:`sampling_scale`) between successive samples. Above ``delta``
its samples trace continuous orbits; below, each orbit is a row of isolated
points. For a periodically forced flow sampled ``P`` times per forcing period
the samples lie on ``P`` stroboscopic sections (one per forcing phase), so at
radii below ``delta`` the correlation sum sees the dimension of one section
and above it that of the flow, one more (the flow direction):
``D2_flow = D2_section + 1``. For an autonomous flow (Lorenz) the samples are
drawn from the flow's own measure and both sides show the same dimension.
:func:`split_plateaus` finds the flattest plateau on each side.

The largest exponent of a forced flow can be measured twice: from the dense
trace (per sample, times ``P``) and from its stroboscopic section
(:func:`section`, per period); :func:`compare_exponents` says whether the two
agree within their stated uncertainties.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validation import as_points, as_series, check_int, check_positive
from .correlation import BINS_PER_DECADE, D2Estimate, NoPlateauError, plateau
from .options import Metric

SPLIT_WIDTH = BINS_PER_DECADE // 2  # radii in a plateau on one side of the scale: half a decade
AGREEMENT_SIGMAS = 2.0
STEP_BLOCK = 65_536  # successive steps measured per block by sampling_scale


def sampling_scale(points, metric: Metric = Metric.MAX) -> float:
    """Median distance between successive points [unit of points].

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
        A trace (or its delay embedding) in time order.
    metric : Metric, default Metric.MAX
        The norm of the correlation sums it is compared with.
    """
    pts = as_points(points, min_length=2)
    d = np.empty(pts.shape[0] - 1)
    for a in range(0, d.shape[0], STEP_BLOCK):  # blocks: no (n, dim) temporaries
        b = min(a + STEP_BLOCK, d.shape[0])
        step = pts[a + 1:b + 1] - pts[a:b]
        d[a:b] = (np.abs(step).max(axis=1) if metric is Metric.MAX
                  else np.sqrt((step ** 2).sum(axis=1)))
    return float(np.median(d, overwrite_input=True))  # d is ours: no sorted copy


@dataclass(frozen=True)
class Plateau:
    """A plateau of local slopes: value ± uncertainty [-] over radii r_low..r_high."""

    value: float
    uncertainty: float
    r_low: float
    r_high: float


@dataclass(frozen=True)
class ScalePlateaus:
    """The flattest plateau above the sampling scale (``flow``) and below it (``sampling``).

    scale : the sampling scale [unit of points]; flow, sampling : Plateau or
    None where that side has no half-decade window of finite slopes.
    """

    scale: float
    flow: Plateau | None
    sampling: Plateau | None


def _side(slopes: np.ndarray, radii: np.ndarray, keep: np.ndarray, width: int):
    if keep.sum() < width:
        return None
    try:
        return Plateau(*plateau(slopes[:, keep], radii[keep], width))
    except NoPlateauError:
        return None


def split_plateaus(est: D2Estimate, scale: float, n_top: int = 3,
                   width: int = SPLIT_WIDTH) -> ScalePlateaus:
    """Flattest plateaus of the top ``n_top`` dims' local slopes above and below ``scale``.

    A plateau above the scale lies wholly at radii >= ``scale``: the flow's
    dimension. One below lies wholly at radii <= ``scale``: for a forced flow
    sampled P times per period, the dimension of one stroboscopic section (a
    sampling artefact, one less than the flow's); for an autonomous flow the
    same dimension as above, if the data reach that far down.

    Parameters
    ----------
    est : D2Estimate
        From :func:`~harness.analysis.correlation.d2`.
    scale : float
        :func:`sampling_scale` of the largest embedding [unit of points], > 0.
    n_top : int, default 3
        Dims entering the plateau (the largest ones).
    width : int, default 5
        Radii per plateau window (half a decade at 10 radii per decade).
    """
    scale = check_positive(scale, "scale")
    n_top = check_int(n_top, "n_top", 1, len(est.dims))
    radii = est.sums[0].radii
    slopes = est.slopes[-n_top:]
    return ScalePlateaus(scale, _side(slopes, radii, radii >= scale, width),
                         _side(slopes, radii, radii <= scale, width))


def section(x, samples_per_period: int, phase: int = 0) -> np.ndarray:
    """Stroboscopic section of a trace sampled ``samples_per_period`` times per forcing period.

    ``x[phase::samples_per_period]``: one sample per period, at a fixed
    forcing phase, the Poincaré map's orbit.
    """
    x = as_series(x)
    p = check_int(samples_per_period, "samples_per_period", 1)
    return x[check_int(phase, "phase", 0, p - 1)::p]


@dataclass(frozen=True)
class Agreement:
    """Two estimates of one exponent [1/period] with their uncertainties, and the verdict.

    sigmas : |dense - section| / sqrt(u_dense^2 + u_section^2); agree :
    sigmas <= 2; why : one sentence.
    """

    dense: float
    dense_uncertainty: float
    section: float
    section_uncertainty: float
    sigmas: float
    agree: bool
    why: str


def compare_exponents(dense: float, dense_uncertainty: float, section_value: float,
                      section_uncertainty: float) -> Agreement:
    """Do the dense-trace and section exponents [1/period] agree within 2 combined sigmas?"""
    u = float(np.hypot(dense_uncertainty, section_uncertainty))
    diff = abs(dense - section_value)
    sig = diff / u if u > 0 else (0.0 if diff == 0 else np.inf)
    agree = bool(sig <= AGREEMENT_SIGMAS)
    why = (f"dense trace {dense:.4g} ± {dense_uncertainty:.2g}, section {section_value:.4g} ± "
           f"{section_uncertainty:.2g} per period: {sig:.1f} combined sigmas "
           f"{'<=' if agree else '>'} {AGREEMENT_SIGMAS:g}")
    if not agree:
        why += ("; the two fits see different stretches of their curves (each uncertainty "
                "says how much its slope depends on the fit region): look at both curves")
    return Agreement(float(dense), float(dense_uncertainty), float(section_value),
                     float(section_uncertainty), float(sig), agree, why)
