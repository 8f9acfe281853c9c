"""The scorecard: each claim of the paper (DESIGN.md, "What the paper reports") against our run.

Every verdict comes from a fixed criterion (the module constants below, fixed
before any model run and never moved to make an item pass):

* ``reproduced`` - the phenomenon is there and where the paper puts it (tolerance per item);
* ``shifted``    - the same phenomenon is there, elsewhere or with other values;
* ``absent``     - the phenomenon is not found (a different phenomenon elsewhere is absent too);
* ``refuted``    - the claim contradicts the model's structure (evidence given);
* ``not evaluated`` - only with a reason no run could remove.

Detectors (all on sweeps named as in :func:`harness.paper.plan_jobs`):

* fluctuation of a point: peak-to-peak of lambda_bar over the record,
  ``max_dte_bar - min_dte_bar`` (the RMS is dominated by the static mean);
* resonance near a target t: the largest fluctuation in ``[0.8 t, 1.25 t]``
  at least ``PEAK_RATIO`` times the window's median fluctuation; "at" t when
  within ``PEAK_TOL`` (relative);
* separation: more than ``SEPARATION_MIN`` of the recorded time; backside
  contact: more than ``BACKSIDE_MIN``;
* intervals match when they overlap after widening the paper's by ``INTERVAL_SLACK``;
  a located point matches within ``POINT_TOL``;
* a period doubling: neighbouring sweep points n -> 2n;
* "adaptive MS is stiffer": the linear resonance ratio sqrt(k_t / K0) of the
  adaptive law (tangent stiffness at the static load) against the average
  law's 1 (:func:`linear_resonance_ratio`).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .calibration import intervals

VERDICTS = ("reproduced", "shifted", "absent", "refuted", "not evaluated")
PEAK_RATIO = 1.25
PEAK_TOL = 0.10
SEPARATION_MIN = 0.01
BACKSIDE_MIN = 0.001
INTERVAL_SLACK = 0.02
POINT_TOL = 0.02
JUMP_FACTOR = 3.0
FEIGENBAUM_TOL = 1.0
"""|delta - 4.74| within which three cascade points reproduce the paper's estimate."""
NOMINAL, LOW = "179.04", "89.5"
TARGETS = (0.25, 1 / 3, 0.5, 1.0, 2.0)


@dataclass(frozen=True)
class Item:
    """One scorecard line: the paper's statement, ours (text), the verdict and the numbers behind it."""

    id: str
    paper: str
    ours: str
    verdict: str
    value: object = field(default=None)

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"`verdict` must be one of {VERDICTS}, got {self.verdict!r}")


def _fmt(iv) -> str:
    return ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in iv) if iv else "none"


def _overlaps(iv, lo, hi) -> bool:
    return any(a <= hi + INTERVAL_SLACK and b >= lo - INTERVAL_SLACK for a, b in iv)


def fluctuation(result) -> np.ndarray:
    """Peak-to-peak of lambda_bar per point [-] (NaN at unbounded points)."""
    p2p = result.column("max_dte_bar") - result.column("min_dte_bar")
    return np.where(result.column("regime") == "unbounded", np.nan, p2p)


def resonance(result, target: float):
    """``(ratio, peak / median)`` of the largest fluctuation in [0.8 t, 1.25 t], or None (< 3 points)."""
    r, f = result.column("omega_ratio"), fluctuation(result)
    sel = (r >= 0.8 * target) & (r <= 1.25 * target) & np.isfinite(f)
    if sel.sum() < 3:
        return None
    i = np.flatnonzero(sel)[np.argmax(f[sel])]
    median = float(np.median(f[sel]))
    return float(r[i]), float(f[i] / median) if median > 0 else math.inf


def _sw(sw, stiffness, direction, torque, kind="full"):
    return sw[f"{kind}_{stiffness}_{direction}_T{torque}"]


def _resonances(sw) -> list[Item]:
    items = []
    for t in TARGETS:
        found, value, parts = {}, {}, []
        for name in ("average", "adaptive"):
            res = resonance(_sw(sw, name, "backward", NOMINAL), t)
            ok = res is not None and res[1] >= PEAK_RATIO
            found[name] = res[0] if ok else None
            value[name] = {"ratio": found[name], "peak_over_median": res[1] if res else None}
            parts.append(f"{name} " + (f"{res[0]:.3f} (x{res[1]:.2f})" if ok else
                                       f"none (best x{res[1]:.2f})" if res else "none"))
        if all(v is not None for v in found.values()):
            near = all(abs(v / t - 1) <= PEAK_TOL for v in found.values())
            verdict = "reproduced" if near else "shifted"
        else:
            verdict = "absent"
        items.append(Item(f"nominal.resonance_{t:.3g}", f"resonance near {t:.3g} in both MS models (softening jump)",
                          "peak-to-peak of lambda_bar: " + ", ".join(parts), verdict, value))
    return items


def _backside_nominal(sw) -> list[Item]:
    names = [("average", d) for d in ("forward", "backward")]
    avg = sorted(sum((intervals(s.column("omega_ratio"), s.column("backside_fraction") > BACKSIDE_MIN, s.spec.step)
                      for s in (_sw(sw, *n, NOMINAL) for n in names)), []))
    unb = sorted(p.omega_ratio for n in names for p in _sw(sw, *n, NOMINAL).points if p.regime == "unbounded")
    note = f"; unbounded growth at {', '.join(f'{x:.3f}' for x in unb)}" if unb else ""
    v1 = "reproduced" if _overlaps(avg, 0.463, 0.495) else "absent"
    ada = max(float(_sw(sw, "adaptive", d, NOMINAL).column("backside_fraction").max()) for d in ("forward", "backward"))
    return [Item("nominal.average_backside", "average MS: backside-contact (hardening) branch at 0.463-0.495",
                 f"backside > {BACKSIDE_MIN:.1%} of the time at {_fmt(avg)}{note}", v1,
                 {"intervals": avg, "unbounded": unb}),
            Item("nominal.adaptive_no_backside", "adaptive MS: no backside contact",
                 f"largest backside fraction {ada:.2e}", "reproduced" if ada <= BACKSIDE_MIN else "absent",
                 {"max_backside_fraction": ada})]


def _jump_near_2(sw) -> Item:
    jumps = {}
    for name in ("average", "adaptive"):
        s = _sw(sw, name, "backward", NOMINAL)
        r, f = s.column("omega_ratio"), fluctuation(s)
        o = np.argsort(r)
        steps = np.abs(np.diff(f[o]))
        sel = (r[o][1:] > 1.7) & (r[o][1:] < 2.5) & np.isfinite(steps)
        jumps[name] = float(steps[sel].max()) if sel.any() else 0.0
    ok = jumps["average"] > JUMP_FACTOR * jumps["adaptive"]
    return Item("nominal.jump_near_2", "average MS: sharp jump near 2; adaptive MS: smooth transition",
                f"largest step of the peak-to-peak in (1.7, 2.5): average {jumps['average']:.3f}, adaptive"
                f" {jumps['adaptive']:.3f} (criterion: average > {JUMP_FACTOR:g} x adaptive)",
                "reproduced" if ok else "absent", jumps)


def _stiffer(linear: dict | None) -> Item:
    paper = "adaptive MS stiffer: resonances shifted up"
    if not linear:
        return Item("nominal.adaptive_stiffer", paper, "linear resonance ratios not computed", "absent")
    ok = linear["adaptive"] > linear["average"]
    return Item("nominal.adaptive_stiffer", paper,
                f"linear resonance omega/omega_n: adaptive {linear['adaptive']:.3f}, average {linear['average']:.3f}",
                "reproduced" if ok else "absent", linear)


def _branches_differ(sw) -> Item:
    f, b = _sw(sw, "adaptive", "forward", NOMINAL), _sw(sw, "adaptive", "backward", NOMINAL)
    pf = dict(zip(np.round(f.column("omega_ratio"), 9), f.column("period")))
    pb = dict(zip(np.round(b.column("omega_ratio"), 9), b.column("period")))
    diff = sorted(float(r) for r in pf if r in pb and pf[r] != pb[r])
    six_two = [r for r in diff if pf[r] == 6 and pb[r] == 2]
    ours = f"periods differ at {len(diff)} points" + (f" ({diff[0]:.3f}-{diff[-1]:.3f})" if diff else "")
    return Item("nominal.adaptive_hysteresis", "adaptive MS: forward and backward differ, 6T vs 2T in a window",
                ours + f"; forward 6T with backward 2T at {len(six_two)} points",
                "reproduced" if six_two else "absent", {"differ": diff, "six_vs_two": six_two})


def doublings(ratios, periods) -> list[tuple[float, int, int]]:
    """Midpoints between sweep neighbours where the period doubles (n -> 2n), in sweep order."""
    return [(float(0.5 * (ratios[i - 1] + ratios[i])), int(periods[i - 1]), int(periods[i]))
            for i in range(1, len(ratios)) if periods[i - 1] > 0 and periods[i] == 2 * periods[i - 1]]


def _low_torque(sw) -> list[Item]:
    from harness.analysis import feigenbaum
    s = _sw(sw, "adaptive", "backward", LOW, "zoom")
    r, per, reg = s.column("omega_ratio"), s.column("period"), s.column("regime")
    k = int(np.argmax(per != 1)) if (per != 1).any() else len(per)
    end = float(r[k - 1]) if k else None
    items = [Item("low.period1_from_2.8", "period 1 from 2.8 down to 2.55",
                  f"period 1 from {r[0]:.3f} down to {end:.3f}" if k else f"{per[0]}T at {r[0]:.3f}",
                  ("reproduced" if abs(end - 2.55) <= POINT_TOL else "shifted") if k else "absent", end)]
    dbl = doublings(r, per)
    first = next((a for a, n, m in dbl if n == 1), None)
    items.append(Item("low.first_doubling", "period doubling 1T -> 2T at 2.55",
                      f"first 1 -> 2 doubling at {first:.4f}" if first else "no 1 -> 2 doubling",
                      ("reproduced" if abs(first - 2.55) <= POINT_TOL else "shifted") if first else "absent", first))
    two = intervals(r, per == 2, s.spec.step)
    items.append(Item("low.2T", "2T in [2.49, 2.55]", f"2T at {_fmt(two)}",
                      "reproduced" if _overlaps(two, 2.49, 2.55) else ("shifted" if two else "absent"), two))
    casc = [a for a, n, m in dbl if n >= 2][:3]
    paper_casc = (2.1025, 2.0475, 2.036)
    if len(casc) == 3:
        near = all(abs(a - p) <= POINT_TOL for a, p in zip(casc, paper_casc))
        delta = float(feigenbaum(casc).delta)
        items.append(Item("low.cascade", "cascade of doublings at 2.1025, 2.0475, 2.036",
                          "doublings beyond 2T: " + ", ".join(f"{a:.4f}" for a in casc),
                          "reproduced" if near else "shifted", casc))
        items.append(Item("low.feigenbaum", "Feigenbaum estimate 4.74 from the cascade", f"delta = {delta:.2f}",
                          "reproduced" if abs(delta - 4.74) <= FEIGENBAUM_TOL else "shifted", delta))
    else:
        text = f"{len(casc)} doublings beyond 2T found on the sweep (3 needed)"
        items.append(Item("low.cascade", "cascade of doublings at 2.1025, 2.0475, 2.036", text, "absent", casc))
        items.append(Item("low.feigenbaum", "Feigenbaum estimate 4.74 from the cascade", text, "absent"))
    chaos = intervals(r, reg == "chaotic", s.spec.step)
    for lo, hi in ((2.20, 2.49), (1.90, 2.03)):
        items.append(Item(f"low.chaos_{lo:.2f}_{hi:.2f}", f"chaos in [{lo:.2f}, {hi:.2f}]", f"chaotic at {_fmt(chaos)}",
                          "reproduced" if _overlaps(chaos, lo, hi) else ("shifted" if chaos else "absent"), chaos))
    items.append(_window(r, per, reg))
    items.append(_backside_low(s))
    f = _sw(sw, "adaptive", "forward", LOW, "zoom")
    fc = float(np.mean(f.column("regime") == "chaotic"))
    items.append(Item("low.forward_chaotic", "forward sweep mostly chaotic", f"chaotic fraction of forward points {fc:.2f}",
                      "reproduced" if fc > 0.5 else "absent", fc))
    items.append(_average_low(sw))
    return items


def _window(r, per, reg) -> Item:
    """A periodic window: a run of periodic points with chaotic points on both sides (in sweep order)."""
    chaotic = np.flatnonzero(reg == "chaotic")
    windows = []
    for a, b in zip(chaotic, chaotic[1:]):
        if b - a > 1 and (per[a + 1:b] > 0).all():
            seq = [int(p) for i, p in enumerate(per[a + 1:b]) if i == 0 or p != per[a + i]]
            windows.append((float(min(r[a + 1], r[b - 1])), float(max(r[a + 1], r[b - 1])), seq))
    paper = "periodic window in [2.03, 2.20] between chaotic bands: 12 -> 4 -> 8 -> 16"
    if not windows:
        return Item("low.periodic_window", paper, "no periodic run between chaotic points", "absent", [])
    ok = any(_overlaps([(lo, hi)], 2.03, 2.20) and seq[:4] == [12, 4, 8, 16] for lo, hi, seq in windows)
    text = "; ".join(f"[{lo:.3f}, {hi:.3f}]: {' -> '.join(map(str, seq))}" for lo, hi, seq in windows)
    return Item("low.periodic_window", paper, text, "reproduced" if ok else "shifted", windows)


def _backside_low(s) -> Item:
    r, back = s.column("omega_ratio"), s.column("backside_fraction")
    iv = intervals(r, back > BACKSIDE_MIN, s.spec.step)
    return Item("low.backside", "backside contact (hardening) in the window [2.03, 2.20] (Secs. 4.3, 4.5)",
                f"backside > {BACKSIDE_MIN:.1%} of the time at {_fmt(iv)}",
                "reproduced" if _overlaps(iv, 2.03, 2.20) else ("shifted" if iv else "absent"), iv)


def _average_low(sw) -> Item:
    runs = [_sw(sw, "average", d, LOW, "zoom") for d in ("backward", "forward")]
    chaotic = sum(int((s.column("regime") == "chaotic").sum()) for s in runs)
    multi = sorted({int(p) for s in runs for p in s.column("period") if p > 1})
    ok = chaotic == 0 and bool(multi)
    return Item("low.average_ms", "average MS at 89.5 N m: periodic to nT-periodic, a subharmonic jump, no chaos (Sec. 4.2)",
                f"chaotic points {chaotic}; periods > 1 seen: {multi or 'none'}", "reproduced" if ok else "absent",
                {"chaotic_points": chaotic, "periods": multi})


def _at(s, x):
    r = s.column("omega_ratio")
    return s.points[int(np.argmin(np.abs(r - x)))]


def _sweep_cases(sw) -> list[Item]:
    s = _sw(sw, "adaptive", "backward", LOW, "zoom")
    c1, c2, c3 = _at(s, 2.34), _at(s, 2.09), _at(s, 2.60)
    return [
        Item("case_I.regime", "2.34 chaotic", f"sweep point {c1.omega_ratio:.4f}: {c1.regime}, period {c1.period}",
             "reproduced" if c1.regime == "chaotic" else "absent", {"regime": c1.regime, "period": c1.period}),
        Item("case_II.regime", "2.09: 8T with backside contact",
             f"sweep point {c2.omega_ratio:.4f}: {c2.regime}, period {c2.period}, backside {c2.backside_fraction:.2e}",
             "reproduced" if c2.period == 8 and c2.backside_fraction > BACKSIDE_MIN else "absent",
             {"period": c2.period, "backside_fraction": c2.backside_fraction}),
        Item("periodic_2.60", "2.60 periodic (RP diagonals one period apart)",
             f"sweep point {c3.omega_ratio:.4f}: {c3.regime}, period {c3.period}",
             "reproduced" if c3.period == 1 else ("shifted" if c3.period > 1 else "absent"), c3.period),
    ]


def score(sweeps: dict, linear: dict | None = None, cases: list | None = None) -> list[Item]:
    """Every scorecard item: sweeps by name (:func:`harness.paper.plan_jobs`), the linear resonance
    ratios of :func:`linear_resonance_ratio` per stiffness, and items of the case analysis
    (:func:`harness.cases.case_items`), appended as given."""
    return (_resonances(sweeps) + _backside_nominal(sweeps) + [_jump_near_2(sweeps), _stiffer(linear),
            _branches_differ(sweeps)] + _low_torque(sweeps) + _sweep_cases(sweeps) + list(cases or []))


def linear_resonance_ratio(data_set: str, stiffness: str, torque: float) -> float:
    """Primary (linear) resonance ``omega / omega_n(T)`` of the model linearised at the static load [-].

    Average MS is linear with the secant stiffness ``K0(T)``, so 1 by Eq. (15);
    adaptive MS has the tangent stiffness ``k_t(T) = mean_i dF/dd`` of the
    force-deflection curves at the static mesh force ``F = T / (r_p a)``, so
    ``sqrt(k_t / K0)`` (> 1 for curves that stiffen with load, Hertzian contact).
    """
    if stiffness == "average":
        return 1.0
    from sbg_fmu import ModelConfig, datasets, mesh
    from sbg_fmu.parameters import normalising_frequency
    data = datasets.load(data_set)
    config = ModelConfig(data_set=data_set)
    a = math.cos(math.radians(data["pressure_angle"])) * math.cos(math.radians(data["spiral_angle"]))
    lever, lever_p = data["mean_radius_gear"] * a, data["mean_radius_pinion"] * a
    curves = mesh.step_curves(data.forward, lever * data["nominal_torque"] / lever_p, data["forward_valid_torque"])
    x = torque * data["mean_radius_gear"] / data["mean_radius_pinion"]
    k_t = float(np.mean([1.0 / (lever * lever * float(c.deflection(x)[1])) for c in curves]))
    from sbg_fmu.parameters import equivalent_mass
    return math.sqrt(k_t / equivalent_mass(config, data)) / normalising_frequency(config, torque)


def counts(items) -> dict:
    return {v: sum(i.verdict == v for i in items) for v in VERDICTS}


def to_markdown(items, header: str = "") -> str:
    lines = [header, "", "| item | paper | our run | verdict |", "|---|---|---|---|"]
    lines += [f"| {i.id} | {i.paper} | {i.ours} | **{i.verdict}** |" for i in items]
    lines += ["", ", ".join(f"{v}: {n}" for v, n in counts(items).items())]
    return "\n".join(lines) + "\n"


def side_by_side(readings: dict) -> str:
    """Plain-text table: one row per item id, one verdict column per reading."""
    names = list(readings)
    ids = list(dict.fromkeys(i.id for r in readings.values() for i in r["items"]))
    by = {n: {i.id: i.verdict for i in readings[n]["items"]} for n in names}
    width = max(len(x) for x in ids) + 2
    out = ["item".ljust(width) + "".join(n.ljust(22) for n in names)]
    out += [x.ljust(width) + "".join(by[n].get(x, "-").ljust(22) for n in names) for x in ids]
    out += ["", "counts".ljust(width) + "".join(
        (" ".join(f"{v[:4]} {c}" for v, c in counts(readings[n]["items"]).items())).ljust(22) for n in names)]
    return "\n".join(out)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def to_json(readings: dict) -> dict:
    """``{"readings": {NAME: {"omega_n": {...}, "parameters": {...}, "items": [...]}}}`` (issue 12 schema)."""
    doc = {}
    for name, r in readings.items():
        doc[name] = {"omega_n": _jsonable(r["omega_n"]), "parameters": _jsonable(r["parameters"]),
                     "items": [_jsonable({"id": i.id, "verdict": i.verdict, "paper": i.paper, "ours": i.ours,
                                          "value": i.value}) for i in r["items"]]}
    return {"readings": doc}


def write(readings: dict, folder, header: str = "") -> tuple[Path, Path]:
    """``scorecard.md`` (one table per reading) and ``scorecard.json`` (:func:`to_json`) into ``folder``."""
    folder = Path(folder)
    md, js = folder / "scorecard.md", folder / "scorecard.json"
    parts = [header] + [to_markdown(r["items"], f"## Reading `{n}` (omega_n: {r['omega_n']} rad/s)")
                        for n, r in readings.items()]
    md.write_text("\n\n".join(parts))
    js.write_text(json.dumps(to_json(readings), indent=1))
    return md, js


def to_text(items) -> str:
    """Plain-text scorecard of one reading for the terminal."""
    return "\n".join(f"[{i.verdict:>13}] {i.id}\n    paper: {i.paper}\n    ours:  {i.ours}" for i in items)


__all__ = ["Item", "VERDICTS", "counts", "doublings", "fluctuation", "linear_resonance_ratio", "resonance", "score",
           "side_by_side", "to_json", "to_markdown", "to_text", "write"]
