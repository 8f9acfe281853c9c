"""Detector primitives shared by the scorecard and the calibration: runs, doublings, peaks, bands.

Every threshold the scorecard and the calibration use is named here, once, with its reason
(fixed before any model run; never moved to make an item pass):

* ``SEPARATION_MIN`` = 1 % and ``BACKSIDE_MIN`` = 0.1 % of the recorded time: a point has tooth
  separation / backside contact (the classifier's ``separation_fraction`` /
  ``backside_fraction``). 0.1 % of 200 mesh periods is a fifth of a mesh period in contact.
* ``MIN_POINTS`` = 3: a window holding fewer grid points cannot show a local maximum, a run or a
  fraction; its claim is ``not evaluated`` (a coarse grid says so instead of "absent").
* ``MAJORITY`` = 1/2: a band claim ("chaos in [a, b]", "2T in [a, b]") holds when most of the
  band's grid points show the property, not one point; the band may move by up to
  ``ROUNDING_SPREAD`` (:func:`band`).
* ``PEAK_RATIO`` = 1.25: a resonance is a local maximum of the fluctuation whose height is at
  least 1.25 x its base (height - prominence, the higher of the two minima that separate it
  from a higher point): a 25 % rise over its surroundings.
* Location tolerance (:func:`location_tolerance`): ``ROUNDING_SPREAD`` (two standard deviations of
  the first doubling over a Monte Carlo of the last printed digit of Tables 8-9, the precision
  the paper gives its own data to; docs/calibration.md §6) plus half the grid step (a located
  point is known to half a step; a band, counted over grid points, moves by the spread alone).
* ``FLIP_GAP`` = 1: a doubling n -> 2n may have one unresolved (aperiodic) point between its two
  branches (:func:`doublings`), the slow transient at the flip itself.
* ``FEATURE_WIDTH`` = 0.032: the narrowest feature the paper locates (the hardening branch at
  0.463-0.495, Sec. 4.1); an absence claim over a whole sweep ("no backside contact") is only
  evaluated on a grid that puts ``MIN_POINTS`` points across such a feature.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks

NOMINAL_TORQUE = 179.04
"""The paper's nominal pinion torque T_m [N m] (Table 4, Sec. 4.1)."""
LOW_TORQUE = 89.5
"""The paper's low-level torque [N m] (Sec. 4.2, Eq. 22)."""
SEPARATION_MIN = 0.01
BACKSIDE_MIN = 0.001
MIN_POINTS = 3
FLIP_GAP = 1
MAJORITY = 0.5
PEAK_RATIO = 1.25
ROUNDING_SPREAD = 0.041
"""Two standard deviations [omega_m/omega_n] of the first doubling at 89.5 N m over the Monte Carlo of
the tables' last digit: 40 samples of ``paper_study_gte``, sd 0.0205, range 2.436-2.511 about the
unperturbed 2.4633 (``python -m harness.rounding --samples 40 --seed 0``, docs/calibration.md §6)."""
FEATURE_WIDTH = 0.495 - 0.463


def location_tolerance(step: float) -> float:
    """Tolerance [omega_m/omega_n] of a located point on a grid of ``step``: rounding spread + step / 2."""
    return ROUNDING_SPREAD + 0.5 * step


def resolves_features(step: float) -> bool:
    """True when a grid of ``step`` puts ``MIN_POINTS`` points across the narrowest located feature."""
    return (MIN_POINTS - 1) * step <= FEATURE_WIDTH + 1e-12


def intervals(ratios: np.ndarray, mask: np.ndarray, step: float) -> list[tuple[float, float]]:
    """Maximal runs of consecutive grid points where ``mask`` holds, as ``(low, high)``."""
    order = np.argsort(ratios)
    r, m = np.asarray(ratios)[order], np.asarray(mask)[order]
    runs, start = [], None
    for i, flag in enumerate(m):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == len(m) - 1 or r[i + 1] - r[i] > 1.5 * step):
            end = i if flag else i - 1
            runs.append((float(r[start]), float(r[end])))
            start = None
    return runs


def doublings(ratios, periods, gap: int = 0) -> list[tuple[float, int, int]]:
    """Period doublings n -> 2n along the sweep (sweep order), as ``(midpoint, n, 2n)``.

    Between sweep neighbours, or (``gap`` > 0) across up to ``gap`` aperiodic points: at a flip the
    multiplier is -1 and the transient decays too slowly to settle within the run, so the grid point
    nearest the bifurcation often reads aperiodic (period 0). The midpoint is that of the bracket.
    """
    out = []
    for i in range(1, len(ratios)):
        j = i - 1
        while j > 0 and periods[j] == 0 and i - 1 - j < gap:
            j -= 1
        if periods[j] > 0 and periods[i] == 2 * periods[j] and all(periods[k] == 0 for k in range(j + 1, i)):
            out.append((float(0.5 * (ratios[j] + ratios[i])), int(periods[j]), int(periods[i])))
    return out


def cascades(dbl: list[tuple[float, int, int]]) -> list[list[tuple[float, int, int]]]:
    """Chains of doublings n -> 2n -> 4n ... of one branch, each in sweep order (longest first)."""
    chains: list[list] = []
    for d in dbl:
        for chain in chains:
            if chain[-1][2] == d[1]:
                chain.append(d)
                break
        else:
            chains.append([d])
    return sorted(chains, key=len, reverse=True)


def in_window(ratios, lo: float, hi: float) -> np.ndarray:
    """Mask of the grid points in ``[lo, hi]`` (a 1e-9 margin absorbs the grid's rounding)."""
    r = np.asarray(ratios)
    return (r >= lo - 1e-9) & (r <= hi + 1e-9)


@dataclass(frozen=True)
class Band:
    """How much of a band ``[lo, hi]`` shows a property, at the best shift within the tolerance.

    ``fraction`` of the ``points`` grid points in ``[lo + shift, hi + shift]`` show it;
    ``shift`` [omega_m/omega_n] is the one (|shift| <= tolerance) that gives the largest fraction.
    """

    fraction: float
    points: int
    shift: float


def band(ratios, mask, lo: float, hi: float, tolerance: float, step: float) -> Band:
    """Largest fraction of a band's grid points where ``mask`` holds, over shifts within ``tolerance``."""
    r, m = np.asarray(ratios), np.asarray(mask, dtype=bool)
    n_shift = max(1, int(round(tolerance / step))) if step > 0 else 1
    best = Band(0.0, int(in_window(r, lo, hi).sum()), 0.0)
    for shift in np.linspace(-tolerance, tolerance, 2 * n_shift + 1):
        sel = in_window(r, lo + shift, hi + shift)
        if sel.sum() >= MIN_POINTS:
            frac = float(m[sel].mean())
            if frac > best.fraction or (frac == best.fraction and abs(shift) < abs(best.shift)):
                best = Band(frac, int(sel.sum()), float(shift))
    return best


def runs_near(runs, centres: dict, name, step: float) -> list[tuple[float, float]]:
    """Runs of at least ``MIN_POINTS`` points whose centre is nearer ``centres[name]`` than any other centre."""
    out = []
    for a, b in runs:
        if (b - a) < (MIN_POINTS - 1) * step - 1e-9:
            continue
        mid = 0.5 * (a + b)
        if min(centres, key=lambda k: abs(centres[k] - mid)) == name:
            out.append((a, b))
    return out


@dataclass(frozen=True)
class Peak:
    """A local maximum of a response curve: ``ratio``, ``height``, ``prominence`` (scipy's)."""

    ratio: float
    height: float
    prominence: float

    @property
    def over_base(self) -> float:
        """Height over the base ``height - prominence`` (inf on a zero base)."""
        base = self.height - self.prominence
        return self.height / base if base > 0 else float("inf")


def peaks(ratios, values) -> list[Peak]:
    """Local maxima of ``values`` over ``ratios`` with ``height >= PEAK_RATIO x base``.

    NaN points (unbounded runs) are dropped; an end point of the sweep is never a peak (the
    response may still rise beyond it); a flat top counts once, at its middle (scipy's
    ``find_peaks`` and ``peak_prominences``).
    """
    r, v = np.asarray(ratios, dtype=float), np.asarray(values, dtype=float)
    order = np.argsort(r)
    r, v = r[order], v[order]
    ok = np.isfinite(v)
    r, v = r[ok], v[ok]
    idx, props = find_peaks(v, prominence=0.0)
    found = [Peak(float(r[i]), float(v[i]), float(p)) for i, p in zip(idx, props["prominences"])]
    return [p for p in found if p.over_base >= PEAK_RATIO]


ChaosTest = Callable[[object], bool]
"""Decides whether one sweep point (:class:`harness.sweep.PointResult`) is chaotic.

The default, :func:`classified_chaotic`, reads the classifier's verdict (0-1 test on the Poincaré
samples, :mod:`harness.classify`). A surrogate-data test plugs in here: any callable taking the
point (its ``poincare`` samples) and returning True for chaos."""


def classified_chaotic(point) -> bool:
    """The classifier's verdict: ``point.regime == "chaotic"``."""
    return point.regime == "chaotic"


def chaotic_mask(sweep, chaos_test: ChaosTest | None = None) -> np.ndarray:
    """Per point of a sweep, True where ``chaos_test`` (default :func:`classified_chaotic`) says chaos."""
    test = chaos_test or classified_chaotic
    return np.array([bool(test(p)) for p in sweep.points], dtype=bool)


def case_points(sweep, chaos_test: ChaosTest | None = None) -> dict:
    """Regime-matched points of the paper's cases on the backward low-torque sweep.

    Case I (paper 2.34, chaotic): 2.34 if chaotic there, else the chaotic point nearest 2.34;
    Case II (paper 2.09, 8T with backside contact): 2.09 if periodic with backside contact there,
    else the nearest such point. ``{case: {"paper", "ratio" (None: no such point), "at_paper"
    (the sweep point nearest the paper's speed: ratio, period, regime), "matched" (bool)}}``.
    """
    r, per = sweep.column("omega_ratio"), sweep.column("period")
    back = sweep.column("backside_fraction") > BACKSIDE_MIN
    masks = {"case_I": (2.34, chaotic_mask(sweep, chaos_test)), "case_II": (2.09, (per > 0) & back)}
    out = {}
    for case, (paper, mask) in masks.items():
        i = int(np.argmin(np.abs(r - paper)))
        p = sweep.points[i]
        at = {"ratio": float(r[i]), "period": int(p.period), "regime": p.regime}
        if mask[i]:
            out[case] = {"paper": paper, "ratio": float(r[i]), "at_paper": at, "matched": True}
            continue
        cand = np.flatnonzero(mask)
        j = int(cand[np.argmin(np.abs(r[cand] - paper))]) if cand.size else None
        out[case] = {"paper": paper, "ratio": None if j is None else float(r[j]), "at_paper": at, "matched": False}
    return out


__all__ = ["BACKSIDE_MIN", "Band", "ChaosTest", "FEATURE_WIDTH", "LOW_TORQUE", "MAJORITY", "MIN_POINTS",
           "NOMINAL_TORQUE", "PEAK_RATIO", "Peak", "ROUNDING_SPREAD", "SEPARATION_MIN", "band", "cascades",
           "case_points", "chaotic_mask", "classified_chaotic", "doublings", "in_window", "intervals",
           "location_tolerance", "peaks", "resolves_features", "runs_near"]
