"""The claims of Secs. 4.2-4.4 (low torque 89.5 N m, Figs. 17-19, 23) scored on the [1.8, 2.8] zoom sweeps.

Criteria (thresholds and tolerances in :mod:`harness.regimes`):

* a located point (the first doubling, a case's speed) matches within
  :func:`harness.regimes.location_tolerance`;
* a band claim ("2T in [2.49, 2.55]", "chaos in [2.20, 2.49]") holds when most of the band's grid
  points show the property, at the best shift within the rounding spread
  (:func:`harness.regimes.band`); chaos bands count aperiodic points (period 0: "the system
  experiences an aperiodic behavior", Sec. 4.3), and, when a chaos test is given, only the aperiodic
  points it calls chaotic; the same phenomenon elsewhere (a run of 3 or more points nearer this band
  than any other band the paper names) is "shifted";
* the cascade and the Feigenbaum ratio are taken inside the periodic window the paper names
  ([2.03, 2.20], Fig. 23, widened by the tolerance): a chain n -> 2n -> 4n -> 8n of one branch;
  delta's tolerance is the range it takes when each located doubling moves by half a grid step.
"""
from __future__ import annotations

import itertools

import numpy as np

from .claims_nominal import fmt, sweep, where
from .items import Item
from .regimes import (BACKSIDE_MIN, FLIP_GAP, LOW_TORQUE, MAJORITY, MIN_POINTS, ROUNDING_SPREAD, ChaosTest, band, cascades, chaotic_mask,
                      doublings, in_window, intervals, location_tolerance, runs_near)

LOW = f"{LOW_TORQUE:g}"
FIRST_DOUBLING = 2.55
TWO_T = (2.49, 2.55)
CHAOS = {"low.chaos_2.20_2.49": (2.20, 2.49), "low.chaos_1.90_2.03": (1.90, 2.03)}
WINDOW = (2.03, 2.20)
CASCADE = (2.1025, 2.0475, 2.036)
FEIGENBAUM = 4.74
WINDOW_PERIODS = (12, 4, 8, 16)


def _zoom(sw, stiffness="adaptive", direction="backward"):
    return sweep(sw, stiffness, direction, LOW, "zoom")


def aperiodic_mask(s, chaos_test: ChaosTest | None = None) -> np.ndarray:
    """Aperiodic points (period 0); with a chaos test, only those it calls chaotic."""
    ap = s.column("period") == 0
    return ap & chaotic_mask(s, chaos_test) if chaos_test else ap


def first_doubling(s) -> Item:
    r, per = s.column("omega_ratio"), s.column("period")
    tol = location_tolerance(s.spec.step)
    first = next((a for a, n, _ in doublings(r, per, FLIP_GAP) if n == 1), None)
    paper = ("period 1 from 2.8 down to a period doubling at 2.55 (Sec. 4.3, Fig. 18-a: 2T in [2.49, 2.55];"
             " Sec. 4.4.3)")
    start = f"{int(per[0])}T at {r[0]:.3f}"
    if first is None:
        return Item("low.first_doubling", paper, f"{start}; no 1 -> 2 doubling", "absent", None, where(s),
                    {"location": tol})
    off = first - FIRST_DOUBLING
    return Item("low.first_doubling", paper, f"{start}; first 1 -> 2 doubling at {first:.4f} ({off:+.4f} from 2.55,"
                f" tolerance {tol:.3f})", "reproduced" if abs(off) <= tol else "shifted",
                {"ratio": first, "offset": off}, where(s), {"location": tol})


def band_item(iid, paper, s, mask, lo, hi, others=None) -> Item:
    """A band claim: most grid points of ``[lo, hi]`` (shifted by up to ``ROUNDING_SPREAD``) satisfy ``mask``.

    The shift is the rounding spread alone: the band is counted over grid points, so the half step that
    a located point adds (:func:`harness.regimes.location_tolerance`) is already in the count."""
    r, step = s.column("omega_ratio"), s.spec.step
    tol = ROUNDING_SPREAD
    n = int(in_window(r, lo, hi).sum())
    if n < MIN_POINTS:
        return Item(iid, paper, f"not evaluated: {n} grid point(s) in [{lo:.3f}, {hi:.3f}] (3 needed)",
                    "not evaluated", {"points": n}, where(s))
    runs = intervals(r, mask, step)
    b = band(r, mask, lo, hi, tol, step)
    centres = {"this": 0.5 * (lo + hi), **{k: 0.5 * (a + c) for k, (a, c) in (others or {}).items()}}
    near = runs_near(runs, centres, "this", step)
    verdict = "reproduced" if b.fraction > MAJORITY else ("shifted" if near else "absent")
    ours = (f"{b.fraction:.0%} of the {b.points} points of the band (best shift {b.shift:+.3f}); runs at {fmt(runs)}")
    return Item(iid, paper, ours, verdict, {"fraction": b.fraction, "points": b.points, "shift": b.shift,
                                            "runs": runs, "runs_near": near}, where(s),
                {"shift": tol, "majority": MAJORITY})


def _in_window_chain(s):
    r, per = s.column("omega_ratio"), s.column("period")
    tol = location_tolerance(s.spec.step)
    dbl = doublings(r, per, FLIP_GAP)
    inside = [d for d in dbl if WINDOW[0] - tol <= d[0] <= WINDOW[1] + tol]
    chains = cascades(inside)
    return (chains[0][:3] if chains and len(chains[0]) >= 3 else None), dbl, tol


def cascade(s) -> list[Item]:
    chain, dbl, tol = _in_window_chain(s)
    paper_c = ("period doublings at 2.1025, 2.0475, 2.036 inside the periodic window [2.03, 2.20]"
               " (Sec. 4.4.4, Fig. 23)")
    paper_d = "Feigenbaum constant estimated 4.74 from these three doublings (Sec. 4.4.4, Fig. 23)"
    if chain is None:
        text = ("fewer than 3 chained doublings inside [2.03, 2.20] (+- tolerance); doublings on the sweep: "
                + (", ".join(f"{a:.4f} ({n}->{m})" for a, n, m in dbl) or "none"))
        return [Item("low.cascade", paper_c, text, "absent", [list(d) for d in dbl], where(s), {"location": tol}),
                Item("low.feigenbaum", paper_d, "no cascade in the window", "absent", None, where(s))]
    pts = [a for a, _, _ in chain]
    off = [a - p for a, p in zip(pts, CASCADE)]
    ok = all(abs(o) <= tol for o in off)
    items = [Item("low.cascade", paper_c, "chained doublings in the window: " + ", ".join(
        f"{a:.4f} ({n}->{m})" for a, n, m in chain), "reproduced" if ok else "shifted",
        {"ratios": pts, "offsets": off}, where(s), {"location": tol})]
    delta, lo, hi = feigenbaum_range(pts, 0.5 * s.spec.step)
    if not np.isfinite(hi):
        items.append(Item("low.feigenbaum", paper_d, f"delta = {delta:.2f}, unbounded within half a grid step",
                          "not evaluated", {"delta": delta}, where(s)))
    else:
        items.append(Item("low.feigenbaum", paper_d, f"delta = {delta:.2f} (range {lo:.2f}-{hi:.2f} over half a"
                          " grid step per doubling)", "reproduced" if lo <= FEIGENBAUM <= hi else "shifted",
                          {"delta": delta, "range": [lo, hi]}, where(s), {"delta_range": [lo, hi]}))
    return items


def feigenbaum_range(points, error: float) -> tuple[float, float, float]:
    """``(delta, min, max)`` of ``(p1 - p2) / (p2 - p3)`` with each point moved by up to ``error``.

    ``max`` is inf when ``p2 - p3`` can vanish within the error (the grid cannot resolve delta).
    """
    p1, p2, p3 = points
    delta = (p1 - p2) / (p2 - p3)
    vals = []
    for e1, e2, e3 in itertools.product((-error, error), repeat=3):
        den = (p2 + e2) - (p3 + e3)
        if den * (p2 - p3) <= 0:
            return float(delta), float("nan"), float("inf")
        vals.append(((p1 + e1) - (p2 + e2)) / den)
    return float(delta), float(min(vals)), float(max(vals))


def periodic_window(s, chaos_test: ChaosTest | None = None) -> Item:
    """A run of >= 3 periodic points with aperiodic points on both sides (sweep order)."""
    r, per = s.column("omega_ratio"), s.column("period")
    ap = np.flatnonzero(aperiodic_mask(s, chaos_test))
    tol = location_tolerance(s.spec.step)
    windows = []
    for a, b in zip(ap, ap[1:]):
        if b - a > MIN_POINTS and (per[a + 1:b] > 0).all():
            seq = [int(p) for i, p in enumerate(per[a + 1:b]) if i == 0 or p != per[a + i]]
            windows.append((float(min(r[a + 1], r[b - 1])), float(max(r[a + 1], r[b - 1])), seq))
    paper = ("periodic window in [2.03, 2.20] amongst the chaos, going down 12 -> 4 -> 8 -> 16 (Secs. 4.3,"
             " 4.4.3, Figs. 19, 23)")
    if not windows:
        return Item("low.periodic_window", paper, "no run of 3+ periodic points between aperiodic points", "absent",
                    [], where(s), {"location": tol})
    lo, hi = WINDOW

    def covers(w):
        return w[0] <= lo + tol and w[1] >= hi - tol

    def ordered(seq):
        it = iter(seq)
        return all(any(p == q for q in it) for p in WINDOW_PERIODS)

    ok = any(covers(w) and ordered(w[2]) for w in windows)
    text = "; ".join(f"[{a:.3f}, {b:.3f}]: {' -> '.join(map(str, seq))}" for a, b, seq in windows)
    return Item("low.periodic_window", paper, text, "reproduced" if ok else "shifted", windows, where(s),
                {"location": tol})


def case_regimes(s, chaos_test: ChaosTest | None = None) -> list[Item]:
    """Cases I, II and the periodic case as sweep points (Secs. 4.4.1, 4.4.4, 4.6.4)."""
    r, per = s.column("omega_ratio"), s.column("period")
    back = s.column("backside_fraction") > BACKSIDE_MIN
    tol = location_tolerance(s.spec.step)
    chaotic = chaotic_mask(s, chaos_test)

    def nearest(mask, x):
        idx = np.flatnonzero(mask)
        return None if not idx.size else int(idx[np.argmin(np.abs(r[idx] - x))])

    def at(x):
        p = s.points[int(np.argmin(np.abs(r - x)))]
        return f"sweep point {p.omega_ratio:.4f}: {p.regime}, period {p.period}, backside {p.backside_fraction:.2e}"

    items = []
    i = nearest(chaotic, 2.34)
    v = "absent" if i is None else ("reproduced" if abs(r[i] - 2.34) <= tol else "shifted")
    items.append(Item("case_I.regime", "2.34 chaotic (Sec. 4.4.1, Fig. 20)", at(2.34) + (
        f"; nearest chaotic point {r[i]:.4f}" if i is not None else "; no chaotic point"), v,
        {"nearest_chaotic": None if i is None else float(r[i])}, where(s), {"location": tol}))
    eight = nearest((per == 8) & back, 2.09)
    periodic_back = nearest((per > 0) & back, 2.09)
    if eight is not None and abs(r[eight] - 2.09) <= tol:
        v = "reproduced"
    else:
        v = "shifted" if (eight is not None or periodic_back is not None) else "absent"
    items.append(Item("case_II.regime", "2.09 8T-periodic with backside contact (Secs. 4.4.4, 4.5, Figs. 24-25)",
                      at(2.09) + (f"; nearest 8T with backside {r[eight]:.4f}" if eight is not None else
                                  "; no 8T point with backside contact"), v,
                      {"nearest_8T_backside": None if eight is None else float(r[eight]),
                       "nearest_periodic_backside": None if periodic_back is None else float(r[periodic_back])},
                      where(s), {"location": tol}))
    c3 = s.points[int(np.argmin(np.abs(r - 2.60)))]
    items.append(Item("periodic_2.60", "2.60 periodic: RP diagonals one period (241 samples) apart (Sec. 4.6.4,"
                      " Fig. 28)", at(2.60), "reproduced" if c3.period == 1 else
                      ("shifted" if c3.period > 1 else "absent"), c3.period, where(s)))
    return items


def low_items(sw, chaos_test: ChaosTest | None = None) -> list[Item]:
    """Every Secs. 4.2-4.4 item, in a fixed order."""
    s = _zoom(sw)
    per = s.column("period")
    ap = aperiodic_mask(s, chaos_test)
    items = [first_doubling(s),
             band_item("low.2T", "2T-periodic in [2.49, 2.55] (Sec. 4.3, Fig. 18-a)", s, per == 2, *TWO_T)]
    items += cascade(s)
    for iid, (lo, hi) in CHAOS.items():
        others = {k: v for k, v in CHAOS.items() if k != iid}
        items.append(band_item(iid, f"chaos (aperiodic) in [{lo:.2f}, {hi:.2f}] (Sec. 4.3, Figs. 18-a, 19)", s, ap,
                               lo, hi, others))
    items.append(periodic_window(s, chaos_test))
    items.append(band_item("low.backside", "backside contact (hardening) in the nT-periodic zone [2.03, 2.20]"
                           " (Sec. 4.3, Fig. 17-a; Sec. 4.5)", s, s.column("backside_fraction") > BACKSIDE_MIN,
                           *WINDOW))
    f = _zoom(sw, direction="forward")
    fc = float(aperiodic_mask(f, chaos_test).mean())
    items.append(Item("low.forward_chaotic", "forward sweep: mainly chaotic (Sec. 4.3, Fig. 18-b)",
                      f"aperiodic fraction of the forward points {fc:.2f}",
                      "reproduced" if fc > MAJORITY else "absent", fc, where(f), {"majority": MAJORITY}))
    items.append(_average_low(sw))
    return items + case_regimes(s, chaos_test)


def _average_low(sw) -> Item:
    runs = [_zoom(sw, "average", d) for d in ("backward", "forward")]
    periodic = float(np.mean(np.concatenate([s.column("period") > 0 for s in runs])))
    multi = sorted({int(p) for s in runs for p in s.column("period") if p > 1})
    ok = periodic > MAJORITY and bool(multi)
    return Item("low.average_ms", "average MS at 89.5 N m: mainly periodic to nT-periodic responses (Sec. 4.3,"
                " Fig. 17-c)", f"periodic fraction {periodic:.3f}; periods > 1 seen: {multi or 'none'}",
                "reproduced" if ok else "absent", {"periodic_fraction": periodic, "periods": multi},
                "; ".join(where(s) for s in runs), {"majority": MAJORITY})


__all__ = ["CASCADE", "FEIGENBAUM", "aperiodic_mask", "band_item", "feigenbaum_range", "low_items"]
