"""The scorecard: each item of DESIGN.md's "What the paper reports" against our run.

Every verdict comes from a fixed, documented criterion (module constants
below, chosen before any run and never tuned to make an item appear):

* reproduced - the feature is there and where the paper puts it (tolerance per item);
* shifted    - the feature is there, but elsewhere or with other values;
* absent     - the feature is not found by the criterion;
* not evaluated - the study does not compute it (said why).

A resonance is the largest RMS(lambda_bar) in the window [0.8 t, 1.25 t]
around a target ratio t with an excess of at least ``PEAK_EXCESS`` over the
window's median; "at" the target means within ``PEAK_TOL`` (relative).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .calibration import intervals

PEAK_EXCESS = 0.05
PEAK_TOL = 0.10
SEPARATION_MIN = 0.01
BACKSIDE_MIN = 0.001
INTERVAL_SLACK = 0.02
"""Intervals "match" when they overlap after widening the paper's by this much."""


@dataclass(frozen=True)
class Item:
    """One scorecard line: the paper's statement, ours, and the verdict."""

    key: str
    paper: str
    ours: str
    verdict: str


def _fmt(iv) -> str:
    return ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in iv) if iv else "none"


def _overlaps(iv, lo, hi) -> bool:
    return any(a <= hi + INTERVAL_SLACK and b >= lo - INTERVAL_SLACK for a, b in iv)


def resonance(result, target: float):
    """``(ratio, excess, separated)`` of the resonance near ``target`` (see module docstring)."""
    r, rms = result.column("omega_ratio"), result.column("rms_dte_bar")
    sel = (r >= 0.8 * target) & (r <= 1.25 * target) & (result.column("regime") != "unbounded")
    if sel.sum() < 3:
        return None
    i = np.flatnonzero(sel)[np.argmax(rms[sel])]
    excess = rms[i] / np.median(rms[sel]) - 1.0
    return float(r[i]), float(excess), bool(result.points[i].separation_fraction > SEPARATION_MIN)


def _resonances(sw) -> Item:
    parts, found, near = [], 0, 0
    for t in (0.25, 1 / 3, 0.5, 1.0, 2.0):
        per = []
        for name in ("average", "adaptive"):
            res = resonance(sw[f"full_{name}_backward_T179.04"], t)
            if res and res[1] >= PEAK_EXCESS:
                found += 1
                near += abs(res[0] / t - 1) <= PEAK_TOL
                per.append(f"{name} {res[0]:.3f}{' (separation)' if res[2] else ''}")
            else:
                per.append(f"{name} none")
        parts.append(f"{t:.3g}: " + ", ".join(per))
    verdict = "reproduced" if near == 10 else ("shifted" if found else "absent")
    return Item("nominal.resonances", "resonances near 1/4, 1/3, 1/2, 1, 2 with softening jumps (contact loss)",
                "; ".join(parts) + f" [{near}/10 within {PEAK_TOL:.0%}]", verdict)


def _backside(sw) -> list[Item]:
    avg = sorted(sum((intervals(s.column("omega_ratio"), s.column("backside_fraction") > BACKSIDE_MIN, s.spec.step)
                      for k, s in sw.items() if k.startswith("full_average") and "T179" in k), []))
    ada = max(float(s.column("backside_fraction").max()) for k, s in sw.items()
              if k.startswith("full_adaptive") and "T179" in k)
    v1 = "reproduced" if _overlaps(avg, 0.463, 0.495) else ("shifted" if avg else "absent")
    unb = sorted(p.omega_ratio for k, s in sw.items() if k.startswith("full_average") and "T179" in k
                 for p in s.points if p.regime == "unbounded")
    note = f"; unbounded growth (|lambda/b| > 1e3) at {', '.join(f'{x:.3f}' for x in unb)}" if unb else ""
    return [Item("nominal.average_backside", "average MS: backside-contact (hardening) branch near 0.463-0.495",
                 f"backside > {BACKSIDE_MIN:.1%} of the time at {_fmt(avg)}{note}", v1),
            Item("nominal.adaptive_no_backside", "adaptive MS: no backside contact",
                 f"max backside fraction {ada:.2e}", "reproduced" if ada <= BACKSIDE_MIN else "absent")]


def _jump_near_2(sw) -> Item:
    jumps = {}
    for name in ("average", "adaptive"):
        s = sw[f"full_{name}_backward_T179.04"]
        keep = s.column("regime") != "unbounded"
        r, rms = s.column("omega_ratio")[keep], s.column("rms_dte_bar")[keep]
        o = np.argsort(r)
        sel = (r[o][1:] > 1.7) & (r[o][1:] < 2.5)
        jumps[name] = float(np.max(np.abs(np.diff(rms[o]))[sel])) if sel.any() else 0.0
    ok = jumps["average"] > 3.0 * jumps["adaptive"]
    return Item("nominal.jump_near_2", "average MS: sharp jump near 2; adaptive MS: smooth transition",
                f"largest RMS step in (1.7, 2.5): average {jumps['average']:.3f}, adaptive {jumps['adaptive']:.3f}"
                " (criterion: average > 3 x adaptive)", "reproduced" if ok else "absent")


def _stiffer(sw) -> Item:
    ra = resonance(sw["full_adaptive_backward_T179.04"], 1.0)
    rv = resonance(sw["full_average_backward_T179.04"], 1.0)
    if not (ra and rv):
        return Item("nominal.adaptive_stiffer", "adaptive MS stiffer: resonances shifted up", "no primary peak", "absent")
    verdict = "reproduced" if ra[0] > rv[0] else "absent"
    return Item("nominal.adaptive_stiffer", "adaptive MS stiffer: resonances shifted up",
                f"primary resonance: adaptive {ra[0]:.3f}, average {rv[0]:.3f}", verdict)


def _branches_differ(sw) -> Item:
    f, b = sw["full_adaptive_forward_T179.04"], sw["full_adaptive_backward_T179.04"]
    pf = dict(zip(np.round(f.column("omega_ratio"), 9), f.column("period")))
    pb = dict(zip(np.round(b.column("omega_ratio"), 9), b.column("period")))
    diff = np.array(sorted(r for r in pf if r in pb and pf[r] != pb[r]))
    six_two = [r for r in diff if pf[r] == 6 and pb[r] == 2]
    ours = f"periods differ at {len(diff)} points" + (f", {diff.min():.3f}-{diff.max():.3f}" if diff.size else "")
    ours += f"; forward 6T with backward 2T at {len(six_two)} points"
    verdict = "reproduced" if six_two else ("shifted" if diff.size else "absent")
    return Item("nominal.adaptive_hysteresis", "adaptive MS: forward and backward differ (6T vs 2T in a window)",
                ours, verdict)


def _doublings(ratios, periods):
    """Backward-ordered points where the period doubles (n -> 2n) between neighbours."""
    pts = []
    for i in range(1, len(ratios)):
        if periods[i - 1] > 0 and periods[i] == 2 * periods[i - 1]:
            pts.append((float(0.5 * (ratios[i - 1] + ratios[i])), int(periods[i - 1]), int(periods[i])))
    return pts


def _low_torque(sw) -> list[Item]:
    from harness.analysis import feigenbaum
    s = sw["zoom_adaptive_backward_T89.5"]
    r, per, reg = s.column("omega_ratio"), s.column("period"), s.column("regime")
    items = []
    k = 0
    while k < len(per) and per[k] == 1:
        k += 1
    first = f"period-1 from {r[0]:.3f} down to {r[k - 1]:.3f}" if k else f"starts with {per[0]}T at {r[0]:.3f}"
    items.append(Item("low.period1_from_2.8", "period-1 down from 2.8", first,
                      "reproduced" if k and r[k - 1] <= 2.56 else ("shifted" if k else "absent")))
    two = intervals(r, per == 2, s.spec.step)
    items.append(Item("low.2T", "2T in [2.49, 2.55]", f"2T at {_fmt(two)}",
                      "reproduced" if _overlaps(two, 2.49, 2.55) else ("shifted" if two else "absent")))
    dbl = _doublings(r, per)
    items.append(Item("low.doublings", "period doubling at 2.55; cascade 2.1025, 2.0475, 2.036 (Feigenbaum 4.74)",
                      "doublings (ratio: n->2n): " + (", ".join(f"{a:.4f}: {n}->{m}" for a, n, m in dbl) or "none"),
                      "reproduced" if any(abs(a - 2.55) <= INTERVAL_SLACK for a, _, _ in dbl)
                      else ("shifted" if dbl else "absent")))
    casc = [a for a, n, m in dbl if n >= 2]
    if len(casc) >= 3:
        est = feigenbaum(casc[:3])
        items.append(Item("low.feigenbaum", "Feigenbaum estimate 4.74 from 2.1025, 2.0475, 2.036",
                          f"first three doublings from 2T on: {', '.join(f'{c:.4f}' for c in casc[:3])};"
                          f" delta = {est.delta:.2f}", "shifted"))
    else:
        items.append(Item("low.feigenbaum", "Feigenbaum estimate 4.74 from 2.1025, 2.0475, 2.036",
                          f"{len(casc)} doublings beyond 2T found (3 needed)", "absent"))
    chaos = intervals(r, reg == "chaotic", s.spec.step)
    both = _overlaps(chaos, 2.20, 2.49) and _overlaps(chaos, 1.90, 2.03)
    items.append(Item("low.chaos", "chaos in [2.20, 2.49] and [1.90, 2.03]", f"chaotic at {_fmt(chaos)}",
                      "reproduced" if both else ("shifted" if chaos else "absent")))
    win = [int(p) for p, x in zip(per, r) if 2.03 - INTERVAL_SLACK <= x <= 2.20 + INTERVAL_SLACK]
    seq = [p for i, p in enumerate(win) if i == 0 or p != win[i - 1]]
    multi = [p for p in seq if p > 2]
    items.append(Item("low.periodic_window", "periodic window in [2.03, 2.20]: 12 -> 4 -> 8 -> 16",
                      "periods met going down through [2.01, 2.22]: " + (" -> ".join(map(str, seq)) or "none"),
                      "reproduced" if multi[:4] == [12, 4, 8, 16] else ("shifted" if multi else "absent")))
    f = sw["zoom_adaptive_forward_T89.5"]
    fc = float(np.mean(f.column("regime") == "chaotic"))
    bc = float(np.mean(reg == "chaotic"))
    items.append(Item("low.forward_chaotic", "forward sweep mostly chaotic",
                      f"chaotic fraction of points: forward {fc:.2f}, backward {bc:.2f}",
                      "reproduced" if fc > 0.5 else ("shifted" if fc > 0 else "absent")))
    return items


def _cases(sw) -> list[Item]:
    s = sw["zoom_adaptive_backward_T89.5"]
    r = s.column("omega_ratio")

    def at(x):
        p = s.points[int(np.argmin(np.abs(r - x)))]
        return p

    c1, c2, c3 = at(2.34), at(2.09), at(2.60)
    return [
        Item("case_I", "2.34 chaotic; delay 13, embedding 7, D2 ~ 2.8, LLE > 0",
             f"sweep point {c1.omega_ratio:.4f}: {c1.regime}, period {c1.period}"
             " (delay, embedding, D2, LLE: run the analysis CLI on traces/case_I_2.34.h5)",
             "reproduced" if c1.regime == "chaotic" else "absent"),
        Item("case_II", "2.09: 8T, 8 Poincaré points, lines at multiples of omega_m/8",
             f"sweep point {c2.omega_ratio:.4f}: {c2.regime}, period {c2.period}",
             "reproduced" if c2.period == 8 else ("shifted" if c2.period > 1 else "absent")),
        Item("periodic_2.60", "2.60 periodic (RP diagonals 241 samples apart at 241 samples/period)",
             f"sweep point {c3.omega_ratio:.4f}: {c3.regime}, period {c3.period}"
             + (" (so RP diagonals are 241 samples apart)" if c3.period == 1 else ""),
             "reproduced" if c3.period == 1 else ("shifted" if c3.period > 1 else "absent")),
        Item("table3_rqa", "RQA orderings chaotic vs 8T: RR lower, DET lower, ENT higher, TT higher",
             "not computed by `sbg paper` (RQA of traces/*.h5 with the analysis CLI)", "not evaluated"),
        Item("claims.hyperchaos", "paper claims hyperchaos at 2.34",
             "a 1-DOF forced oscillator has a 3-D extended phase space: at most one positive exponent,"
             " so no hyperchaos (analytic, no run needed)", "not evaluated"),
    ]


def score(sweeps: dict) -> list[Item]:
    """Every scorecard item for the study's sweeps (names as in :func:`harness.paper.plan_jobs`)."""
    return [_resonances(sweeps)] + _backside(sweeps) + [
        _jump_near_2(sweeps), _stiffer(sweeps), _branches_differ(sweeps)] + _low_torque(sweeps) + _cases(sweeps)


def to_markdown(items, header: str = "") -> str:
    lines = [header, "", "| item | paper | our run | verdict |", "|---|---|---|---|"]
    lines += [f"| {i.key} | {i.paper} | {i.ours} | **{i.verdict}** |" for i in items]
    counts = {v: sum(i.verdict == v for i in items) for v in ("reproduced", "shifted", "absent", "not evaluated")}
    lines += ["", ", ".join(f"{v}: {n}" for v, n in counts.items())]
    return "\n".join(lines) + "\n"


def write(items, folder, header: str = "") -> tuple[Path, Path]:
    folder = Path(folder)
    md, js = folder / "scorecard.md", folder / "scorecard.json"
    md.write_text(to_markdown(items, header))
    js.write_text(json.dumps([asdict(i) for i in items], indent=1))
    return md, js


def to_text(items) -> str:
    """Plain-text scorecard for the terminal."""
    out = []
    for i in items:
        out.append(f"[{i.verdict:>13}] {i.key}\n    paper: {i.paper}\n    ours:  {i.ours}")
    return "\n".join(out)
