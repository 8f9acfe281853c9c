"""The claims of Sec. 4.1 (nominal torque 179.04 N m, Fig. 16) scored on the study's wide sweeps.

Criteria (thresholds in :mod:`harness.regimes`):

* fluctuation of a point: peak-to-peak of lambda_bar over the record (the RMS of Fig. 16-a is
  dominated by the static mean, lambda_bar ~ 2.15);
* resonance near t (t = 1/4, 1/3, 1/2 super-harmonic, 1 primary, 2 parametric): a local maximum of
  the fluctuation (:func:`harness.regimes.peaks`) inside ``[0.8 t, 1.25 t]``; each peak is assigned
  to one target only, the nearest in log ratio; the claim holds when both MS models have one and the
  adaptive one lies higher (Sec. 4.1: "there is a shift at excitation frequencies where a resonance
  occurs in the system with adaptive MS"; the adaptive system "is stiffer");
* sharp vs smooth transition near 2: largest step of the fluctuation between neighbours in
  (1.7, 2.5), average > ``JUMP_FACTOR`` x adaptive; needs 3 points per ``JUMP_SCALE``;
* backside contact: ``backside_fraction > BACKSIDE_MIN``; a band by :func:`harness.regimes.band`.
"""
from __future__ import annotations

import math

import numpy as np

from .items import Item, too_few
from .regimes import (BACKSIDE_MIN, MAJORITY, MIN_POINTS, NOMINAL_TORQUE, ROUNDING_SPREAD, band, in_window,
                      intervals, peaks, resolves_features)

TARGETS = (0.25, 1 / 3, 0.5, 1.0, 2.0)
WINDOW = (0.8, 1.25)
"""Relative window ``[0.8 t, 1.25 t]`` of a resonance near t (symmetric in log ratio)."""
JUMP_WINDOW = (1.7, 2.5)
JUMP_FACTOR = 3.0
JUMP_SCALE = 0.05
"""A jump is sharp when it happens within one grid step on a grid that resolves this width."""
AVERAGE_BACKSIDE = (0.463, 0.495)
NOMINAL = f"{NOMINAL_TORQUE:g}"


def fluctuation(result) -> np.ndarray:
    """Peak-to-peak of lambda_bar per point [-] (NaN at unbounded points)."""
    p2p = result.column("max_dte_bar") - result.column("min_dte_bar")
    return np.where(result.column("regime") == "unbounded", np.nan, p2p)


def sweep(sw, stiffness, direction, torque=NOMINAL, kind="full"):
    """The study's sweep ``{kind}_{stiffness}_{direction}_T{torque}`` (:func:`harness.paper.plan_jobs`)."""
    return sw[f"{kind}_{stiffness}_{direction}_T{torque}"]


def where(s) -> str:
    """Where an item was evaluated: the sweep's name-like description."""
    spec = s.spec
    return (f"{spec.model.stiffness} MS, {spec.direction}, T_m = {spec.model.torque:g} N m,"
            f" [{spec.omega_min:g}, {spec.omega_max:g}] step {spec.step:g}")


def assigned_peaks(result) -> dict:
    """``{target: Peak or None}``: each peak of the fluctuation assigned to its nearest target (log ratio)
    when inside that target's window; the largest height-over-base wins a target."""
    out = {t: None for t in TARGETS}
    for p in peaks(result.column("omega_ratio"), fluctuation(result)):
        t = min(TARGETS, key=lambda x: abs(math.log(p.ratio / x)))
        if WINDOW[0] * t <= p.ratio <= WINDOW[1] * t and (out[t] is None or p.over_base > out[t].over_base):
            out[t] = p
    return out


def _peak_text(p) -> str:
    return f"{p.ratio:.3f} (x{p.over_base:.2f} over its base)" if p else "no local maximum"


def resonances(sw) -> list[Item]:
    runs = {k: sweep(sw, k, "backward") for k in ("average", "adaptive")}
    found = {k: assigned_peaks(s) for k, s in runs.items()}
    items = []
    for t in TARGETS:
        lo, hi = WINDOW[0] * t, WINDOW[1] * t
        iid = f"nominal.resonance_{t:.3g}"
        paper = (f"resonance near {t:.3g} in both MS models, the adaptive one shifted up (Sec. 4.1, Fig. 16-a:"
                 " super-harmonic 1/4, 1/3, 1/2, primary 1, parametric 2)")
        where_ = "; ".join(where(s) for s in runs.values())
        n = min(int(in_window(s.column("omega_ratio"), lo, hi).sum()) for s in runs.values())
        if n < MIN_POINTS:
            items.append(too_few(iid, paper, n, lo, hi, where_))
            continue
        avg, ada = found["average"][t], found["adaptive"][t]
        value = {k: None if p is None else {"ratio": p.ratio, "height": p.height, "over_base": p.over_base}
                 for k, p in (("average", avg), ("adaptive", ada))}
        step = runs["adaptive"].spec.step
        if avg is None or ada is None:
            verdict = "absent"
        else:
            verdict = "reproduced" if ada.ratio > avg.ratio + 0.5 * step else "shifted"
        ours = f"local maxima of the peak-to-peak in [{lo:.3f}, {hi:.3f}]: average {_peak_text(avg)}, adaptive {_peak_text(ada)}"
        if verdict == "shifted":
            ours += " (adaptive not above average)"
        items.append(Item(iid, paper, ours, verdict, value, where_, {"window": [lo, hi], "peak_ratio": 1.25}))
    return items


def adaptive_stiffer(sw) -> Item:
    """Judged from the runs: the adaptive resonance above the average one at most resonance pairs."""
    runs = {k: sweep(sw, k, "backward") for k in ("average", "adaptive")}
    found = {k: assigned_peaks(s) for k, s in runs.items()}
    step = runs["adaptive"].spec.step
    pairs = {f"{t:.3g}": (found["average"][t].ratio, found["adaptive"][t].ratio) for t in TARGETS
             if found["average"][t] and found["adaptive"][t]}
    paper = "adaptive MS stiffer than average MS: its resonances lie at higher omega_m/omega_n (Sec. 4.1, Fig. 16)"
    where_ = "; ".join(where(s) for s in runs.values())
    if not pairs:
        return Item("nominal.adaptive_stiffer", paper, "not evaluated: no resonance found in both MS models",
                    "not evaluated", {"pairs": {}}, where_)
    up = [k for k, (a, b) in pairs.items() if b > a + 0.5 * step]
    ours = (f"adaptive above average at {len(up)} of {len(pairs)} resonance pairs: "
            + ", ".join(f"{k}: {a:.3f} -> {b:.3f}" for k, (a, b) in pairs.items()))
    verdict = "reproduced" if len(up) / len(pairs) > MAJORITY else "absent"
    return Item("nominal.adaptive_stiffer", paper, ours, verdict, {"pairs": pairs, "up": up}, where_,
                {"majority": MAJORITY})


def backside(sw) -> list[Item]:
    runs = [sweep(sw, "average", d) for d in ("forward", "backward")]
    lo, hi = AVERAGE_BACKSIDE
    paper = "average MS: backside contact, a hardening branch from 0.463 to 0.495 (Sec. 4.1, Fig. 16)"
    step = runs[0].spec.step
    tol = ROUNDING_SPREAD  # a band: counted over grid points (claims_low.band_item)
    where_ = "; ".join(where(s) for s in runs)
    n = min(int(in_window(s.column("omega_ratio"), lo, hi).sum()) for s in runs)
    ivs = sorted(sum((intervals(s.column("omega_ratio"), s.column("backside_fraction") > BACKSIDE_MIN, step)
                      for s in runs), []))
    unb = sorted(p.omega_ratio for s in runs for p in s.points if p.regime == "unbounded")
    note = f"; unbounded growth at {', '.join(f'{x:.3f}' for x in unb)}" if unb else ""
    if n < MIN_POINTS:
        first = too_few("nominal.average_backside", paper, n, lo, hi, where_)
    else:
        bands = [band(s.column("omega_ratio"), s.column("backside_fraction") > BACKSIDE_MIN, lo, hi, tol, step)
                 for s in runs]
        best = max(bands, key=lambda b: b.fraction)
        verdict = "reproduced" if best.fraction > MAJORITY else ("shifted" if ivs else "absent")
        first = Item("nominal.average_backside", paper,
                     f"backside > {BACKSIDE_MIN:.1%} of the time at {fmt(ivs)}; in the band (shift {best.shift:+.3f})"
                     f" {best.fraction:.0%} of {best.points} points{note}", verdict,
                     {"intervals": ivs, "unbounded": unb, "band_fraction": best.fraction, "shift": best.shift},
                     where_, {"shift": tol, "majority": MAJORITY})
    return [first, _adaptive_no_backside(sw)]


def _adaptive_no_backside(sw) -> Item:
    runs = [sweep(sw, "adaptive", d) for d in ("forward", "backward")]
    paper = "adaptive MS: not any trace of backside contact (Sec. 4.1)"
    where_ = "; ".join(where(s) for s in runs)
    step = runs[0].spec.step
    if not resolves_features(step):
        return Item("nominal.adaptive_no_backside", paper,
                    f"not evaluated: step {step:g} cannot resolve a 0.032-wide branch (needs <= 0.016)",
                    "not evaluated", None, where_)
    ada = max(float(s.column("backside_fraction").max()) for s in runs)
    at = [float(s.column("omega_ratio")[np.argmax(s.column("backside_fraction"))]) for s in runs]
    return Item("nominal.adaptive_no_backside", paper, f"largest backside fraction {ada:.2e} (at {', '.join(f'{x:.3f}' for x in at)})",
                "reproduced" if ada <= BACKSIDE_MIN else "absent", {"max_backside_fraction": ada}, where_,
                {"backside_min": BACKSIDE_MIN})


def jump_near_2(sw) -> Item:
    paper = ("near 2, average MS: a clear sharp jump; adaptive MS: a smooth behaviour (Sec. 4.1, Figs. 16-a to c)")
    runs = {k: sweep(sw, k, "backward") for k in ("average", "adaptive")}
    where_ = "; ".join(where(s) for s in runs.values())
    step = runs["average"].spec.step
    if (MIN_POINTS - 1) * step > JUMP_SCALE + 1e-12:
        return Item("nominal.jump_near_2", paper, f"not evaluated: step {step:g} cannot tell a jump from a"
                    f" smooth rise (needs 3 points per {JUMP_SCALE:g})", "not evaluated", None, where_)
    jumps = {}
    for name, s in runs.items():
        r, f = s.column("omega_ratio"), fluctuation(s)
        o = np.argsort(r)
        steps = np.abs(np.diff(f[o]))
        sel = (r[o][1:] > JUMP_WINDOW[0]) & (r[o][1:] < JUMP_WINDOW[1]) & np.isfinite(steps)
        jumps[name] = float(steps[sel].max()) if sel.any() else 0.0
    ok = jumps["average"] > JUMP_FACTOR * jumps["adaptive"]
    return Item("nominal.jump_near_2", paper,
                f"largest step of the peak-to-peak in {JUMP_WINDOW}: average {jumps['average']:.3f}, adaptive"
                f" {jumps['adaptive']:.3f} (criterion: average > {JUMP_FACTOR:g} x adaptive)",
                "reproduced" if ok else "absent", jumps, where_, {"factor": JUMP_FACTOR})


def hysteresis(sw) -> Item:
    f, b = sweep(sw, "adaptive", "forward"), sweep(sw, "adaptive", "backward")
    pf = dict(zip(np.round(f.column("omega_ratio"), 9), f.column("period")))
    pb = dict(zip(np.round(b.column("omega_ratio"), 9), b.column("period")))
    diff = sorted(float(r) for r in pf if r in pb and pf[r] != pb[r])
    six_two = [r for r in diff if pf[r] == 6 and pb[r] == 2]
    ours = f"periods differ at {len(diff)} points" + (f" ({diff[0]:.3f}-{diff[-1]:.3f})" if diff else "")
    verdict = "reproduced" if six_two else ("shifted" if diff else "absent")
    return Item("nominal.adaptive_hysteresis",
                "adaptive MS: forward and backward sweeps differ, forward 6T and backward 2T in a window (Sec. 4.1,"
                " Fig. 16-a to c)", ours + f"; forward 6T with backward 2T at {len(six_two)} points", verdict,
                {"differ": diff, "six_vs_two": six_two}, f"{where(f)}; {where(b)}")


def fmt(iv) -> str:
    return ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in iv) if iv else "none"


def nominal_items(sw) -> list[Item]:
    """Every Sec. 4.1 item, in a fixed order."""
    return resonances(sw) + backside(sw) + [jump_near_2(sw), adaptive_stiffer(sw), hysteresis(sw)]


__all__ = ["TARGETS", "assigned_peaks", "fluctuation", "nominal_items"]
