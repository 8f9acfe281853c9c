"""Case I (2.34) and Case II (2.09) analysed as the paper's Tables 1 and 3 do, and scored.

Every setting is fixed here, before any run (never moved to make an item pass):

* delay: first minimum of the AMI (32 bins) up to two mesh periods; embedding:
  FNN below 10 % (Theiler window one delay), up to m = 10;
* LLE: Rosenstein on the delay embedding (Theiler window one mesh period,
  horizon five mesh periods), automatic linear region; reported per sample,
  per second and per mesh period, next to the variational largest exponent;
* D2: correlation sums of m - 1, m, m + 1 with the scaling region fixed at
  ``D2_REGION`` = 0.2-0.5 in lambda_bar (0.2-0.5 b): above the step between
  samples, below the attractor's size (the small-radius plateau sees the
  stroboscopic sections of the densely sampled trace); the figure shows the region;
* D_KY: Kaplan-Yorke dimension of the variational spectrum
  (:func:`harness.continuation.lyapunov.lyapunov_spectrum`);
* RQA (Table 3): last 100 mesh periods, delay embedding of the case, threshold
  ``RQA_EPS`` of the embedded attractor's diameter (the paper's cited rule of
  thumb, at most 10 %), lmin 2, Theiler window one mesh period: the main diagonal
  and the band of neighbours a smooth trajectory makes recurrent by sampling are
  excluded, so Lmax is at most N minus one mesh period (with a window of 1 the
  diagonal next to the main one spans the whole plot and Lmax = N - 1).

Preconditions (:func:`harness.regimes.case_points`): Table 1 describes Case I's chaos and Table 3
compares chaos with a periodic orbit, so each is evaluated where the regime exists: at the paper's
speed if the regime matches there, else at the regime-matched point (Case I: the chaotic point
nearest 2.34; Case II: the periodic point with backside contact nearest 2.09), each item saying where;
with no such point the item is ``not evaluated`` and says what the paper's speed is here.
The LLE units (arithmetic on the paper's two numbers) and the Kaplan-Yorke dimension (a quantity the
paper does not report) are remarks (:func:`case_remarks`), not counted.
"""
from __future__ import annotations

import math

import numpy as np

from .items import Item

D2_REGION = (0.2, 0.5)
D2_TOL = 0.3
"""|D2 - 2.8| within which D2 is the paper's: the spread of the local slopes over the fixed region."""
DELAY_TOL = 0.25
"""Relative delay tolerance (in mesh periods): a quarter, the AMI minimum's usual flatness."""
LLE_MIN = 1e-3
"""A variational exponent above 1e-3 per mesh period is positive (the zero exponent's estimate is ~1e-5)."""
RQA_EPS = 0.10
RQA_PERIODS = 100
PAPER_TABLE1 = {"D2": 2.8, "LLE_matlab": 10.58, "LLE_tisean": 0.0173, "delay": 13, "embedding": 7,
                "samples": 1762112, "interval": 16}
PAPER_TABLE3 = {"case_I": {"RR": 0.1465, "DET": 0.9998, "Lmax": 40121, "ENT": 5.6, "TT": 102.99},
                "case_II": {"RR": 0.2275, "DET": 1.0, "Lmax": 44979, "ENT": 4.23, "TT": 84.84}}
PAPER_RP = {"case_I": (7, 13, 26800), "case_II": (6, 10, 30000)}
"""(embedding, delay, points over the last 100 periods) of the paper's Table 3 RPs."""


def _try(fn):
    try:
        return fn(), None
    except (ValueError, RuntimeError) as exc:
        return None, str(exc)


def analyse_trace(trace: dict, spectrum=None) -> dict:
    """Delay, embedding, LLE, D2 and RQA of a trace's lambda_bar (plus the variational ``spectrum``)."""
    from harness import analysis as A
    x = np.asarray(trace["dte_bar"], dtype=float)
    a = trace["attrs"]
    n, dt = int(a["samples_per_mesh_period"]), float(a["dt"])
    out = {"samples": int(x.size), "samples_per_mesh_period": n, "dt": dt, "omega_n": float(a["omega_n"]),
           "omega_ratio": float(a.get("omega_ratio", math.nan))}
    delay, out["delay_error"] = _try(lambda: A.delay_from_ami(A.ami(x, max_lag=2 * n)))
    out["delay"] = delay = delay or max(1, n // 4)
    m, out["embedding_error"] = _try(lambda: A.dimension_from_fnn(
        A.fnn(x, max_dim=10, delay=delay, theiler=delay, n_ref=min(2000, x.size // 2), rng=np.random.default_rng(0))))
    out["embedding"] = m = m or 3
    pts = A.embed(x, m, delay)
    lle, out["lle_error"] = _try(lambda: A.fit_lyapunov(
        A.lle_rosenstein(pts, theiler=n, horizon=5 * n, n_ref=min(1000, pts.shape[0] // 2),
                         rng=np.random.default_rng(0)), A.AutoRegion(), dt=dt, samples_per_mesh_period=n))
    out["lle"] = None if lle is None else {"per_sample": lle.per_sample, "per_second": lle.per_second,
                                           "per_mesh_period": lle.per_mesh_period}
    dims = tuple(d for d in (m - 1, m, m + 1) if d >= 1)
    d2, out["d2_error"] = _try(lambda: A.d2(x, dims=dims, delay=delay, theiler=n, r_min=0.02, r_max=2.0,
                                            n_ref=min(1000, x.size // 2), rng=np.random.default_rng(0)))
    out["d2"] = None
    if d2 is not None:
        radii = d2.sums[0].radii
        sel = (radii >= D2_REGION[0]) & (radii <= D2_REGION[1])
        mid = d2.slopes[len(dims) // 2][sel]
        out["d2"] = float(np.nanmean(mid)) if np.isfinite(mid).any() else None
        out["d2_curves"] = {"radii": radii, "slopes": d2.slopes, "dims": dims}
    tail = x[-RQA_PERIODS * n:]
    rp = A.embed(tail, m, delay)
    eps = RQA_EPS * float(np.ptp(tail)) * math.sqrt(m)
    res, out["rqa_error"] = _try(lambda: A.rqa(rp, A.RecurrenceThreshold(eps), theiler=n, lmin=2))
    out["rqa"] = None if res is None else {k: float(getattr(res, k)) for k in ("RR", "DET", "Lmax", "ENT", "TT")}
    out["rqa_points"] = int(rp.shape[0])
    if spectrum is not None:
        out["spectrum"] = {"per_second": list(map(float, spectrum.per_second)),
                           "per_mesh_period": list(map(float, spectrum.per_mesh_period)),
                           "per_tau": list(map(float, spectrum.per_tau)),
                           "kaplan_yorke": float(spectrum.kaplan_yorke),
                           "contraction_rate": float(spectrum.contraction_rate)}
    return out


def variational_spectrum(model_spec, trace: dict, periods: int):
    """Lyapunov spectrum at the trace's speed from its last Poincaré sample (direct model, same physics)."""
    from sbg_fmu import Model

    from .spec import model_config
    from .continuation import PeriodMap
    from .continuation.lyapunov import lyapunov_spectrum
    model = Model(model_config(model_spec), torque=model_spec.torque)
    pmap = PeriodMap(model)
    # the trace ends after a whole number of mesh periods: its last sample is on the section psi = 0
    z0 = np.array([trace["dte_bar"][-1], trace["dte_bar_rate"][-1]])
    ratio = float(trace["attrs"]["omega_ratio"]) * float(trace["attrs"]["omega_n"]) / model.gear.omega_n
    return lyapunov_spectrum(pmap, z0, ratio, periods=periods, transient=50)


CASE_TEXT = {"case_I": ("Case I", 2.34, "chaotic"), "case_II": ("Case II", 2.09, "periodic with backside contact")}


def _regime_word(at: dict) -> str:
    return f"{at['period']}T" if at["period"] > 0 else ("chaotic" if at["regime"] == "chaotic" else "aperiodic")


def case_where(case: str, match: dict) -> str:
    """Where a case item was evaluated, or why not: e.g. "Case I trace at 2.3175 (chaotic point nearest 2.34;
    2.34 is 2T here)"."""
    name, paper, want = CASE_TEXT[case]
    here = f"{paper} is {_regime_word(match['at_paper'])} here"
    if match["ratio"] is None:
        return f"{name}: no {want} point on the backward zoom sweep ({here})"
    if match["matched"]:
        at = "the paper's speed" if abs(match["ratio"] - paper) < 1e-9 else f"the sweep point nearest {paper}"
        return f"{name} trace at {match['ratio']:.4f} ({at}, {want})"
    return f"{name} trace at {match['ratio']:.4f} ({want} point nearest {paper}; {here})"


def _not_evaluated(iid: str, paper: str, case: str, match: dict) -> Item:
    name, p, want = CASE_TEXT[case]
    return Item(iid, paper, f"not evaluated ({name} is {_regime_word(match['at_paper'])} here: no {want} point"
                " on the sweep)", "not evaluated", None, case_where(case, match))


def _table1(c1: dict, where: str) -> list[Item]:
    p, n = PAPER_TABLE1, c1["samples_per_mesh_period"]
    items = []
    paper_delay_periods = p["delay"] / (PAPER_RP["case_I"][2] / RQA_PERIODS)
    ours = c1["delay"] / n
    items.append(Item("table1.delay", f"delay 13 samples ({paper_delay_periods:.4f} mesh periods at the paper's"
                      " 268 samples per period of Table 3) (Table 1, Fig. 21-a)",
                      f"delay {c1['delay']} samples = {ours:.4f} mesh periods"
                      + (f" ({c1['delay_error']})" if c1["delay_error"] else ""),
                      "reproduced" if abs(ours / paper_delay_periods - 1) <= DELAY_TOL else "shifted",
                      {"samples": c1["delay"], "mesh_periods": ours}, where, {"relative": DELAY_TOL}))
    items.append(Item("table1.embedding", "embedding dimension 7 (FNN, Table 1, Fig. 21-b)", f"m = {c1['embedding']}"
                      + (f" ({c1['embedding_error']})" if c1["embedding_error"] else ""),
                      "reproduced" if c1["embedding"] == p["embedding"] else "shifted", c1["embedding"], where))
    spec = c1.get("spectrum")
    lam = spec["per_mesh_period"][0] if spec else None
    lle = c1["lle"]
    text = (f"variational {lam:+.4f} per mesh period ({spec['per_second'][0]:+.1f} /s, {spec['per_tau'][0]:+.4f} per tau)"
            if spec else "no variational spectrum")
    if lle:
        text += (f"; Rosenstein {lle['per_mesh_period']:+.4f} per mesh period, {lle['per_second']:+.1f} /s,"
                 f" {lle['per_sample']:+.5f} per sample")
    items.append(Item("table1.lle", "largest Lyapunov exponent positive (MATLAB +10.58, TISEAN +0.0173; Table 1,"
                      " Sec. 4.4.2)", text, "reproduced" if lam is not None and lam > LLE_MIN else "absent",
                      {"variational": spec, "rosenstein": lle}, where, {"positive_above": LLE_MIN}))
    d2 = c1["d2"]
    items.append(Item("table1.d2", f"correlation dimension 2.8 (Table 1, Fig. 22; scaling region r in {D2_REGION} b"
                      " here)", f"D2 = {d2:.2f} over r/b in {D2_REGION}" if d2 is not None else
                      f"no D2 ({c1['d2_error']})",
                      ("reproduced" if abs(d2 - p["D2"]) <= D2_TOL else "shifted") if d2 is not None else "absent", d2,
                      where, {"absolute": D2_TOL}))
    return items


def case_remarks(analyses: dict, matches: dict) -> list[Item]:
    """Remarks on Case I that are not the paper's claims: the LLE units, the Kaplan-Yorke dimension."""
    c1 = analyses.get("case_I")
    if not c1:
        return []
    where = case_where("case_I", matches["case_I"])
    p = PAPER_TABLE1
    factor = p["LLE_matlab"] / p["LLE_tisean"]
    omega_m = c1["omega_ratio"] * c1["omega_n"]
    conversions = {"per second / per mesh period": omega_m / (2 * math.pi),
                   "per second / per tau": c1["omega_n"], "per mesh period / per tau": 2 * math.pi / c1["omega_ratio"],
                   "per second / per sample at 268 per period": 268 * omega_m / (2 * math.pi),
                   "per second / per sample at 268/16 per period": 268 / 16 * omega_m / (2 * math.pi)}
    best = min(conversions, key=lambda k: abs(math.log(conversions[k] / factor)))
    remarks = [Item("table1.lle_units", "Table 1's two LLEs (+10.58, +0.0173) as one exponent in two units",
                    f"their ratio is {factor:.1f}; the unit factors of this case are "
                    + ", ".join(f"{k} {v:.4g}" for k, v in conversions.items())
                    + f"; the nearest ({best}) is off by x{conversions[best] / factor:.3g}",
                    "refuted" if abs(math.log(conversions[best] / factor)) > math.log(1.5) else "reproduced",
                    {"ratio": factor, "conversions": conversions}, where)]
    spec = c1.get("spectrum")
    if spec:
        ky = spec["kaplan_yorke"]
        remarks.append(Item("case_I.kaplan_yorke", "Kaplan-Yorke dimension (the paper reports none; its D2 is 2.8)",
                            f"D_KY = {ky:.2f} from the variational spectrum", "not evaluated",
                            {"kaplan_yorke": ky, "d2": c1["d2"]}, where))
    return remarks


def _hyperchaos(c1: dict | None, two_xi_omega_n: float, where: str) -> Item:
    spec = c1.get("spectrum") if c1 else None
    text = ("prescribed speed: the extended phase space (lambda, lambda_dot, phase) is 3-D, one exponent is the"
            " phase direction's 0 and the sum is -C/m_eq = -2 xi omega_n, so at most one exponent is positive")
    value = {"bound": -two_xi_omega_n}
    if spec:
        ps = spec["per_second"]
        text += (f"; measured: ({', '.join(f'{v:+.1f}' for v in ps)}) /s, sum {sum(ps):+.1f} /s against"
                 f" -2 xi omega_n = {-two_xi_omega_n:+.1f} /s")
        value.update(exponents_per_second=ps, sum=sum(ps))
    return Item("claims.hyperchaos", "hyperchaos at 2.34, from D2 ~ 2.8 (Sec. 4.4.2)", text, "refuted", value,
                where if spec else "Eq. (13): structure of the model")


def _table3(c1: dict, c2: dict, where: str) -> list[Item]:
    items = []
    words = {"RR": "lower", "DET": "lower", "Lmax": "lower", "ENT": "higher", "TT": "higher"}
    for key, word in words.items():
        p1, p2 = PAPER_TABLE3["case_I"][key], PAPER_TABLE3["case_II"][key]
        paper = f"{key}: chaos {p1:g} vs 8T {p2:g}, chaos {word} (Table 3, Sec. 4.6.4)"
        if key == "Lmax":
            paper += f"; note: both exceed the RPs' {PAPER_RP['case_I'][2]} and {PAPER_RP['case_II'][2]} points"
        r1, r2 = c1.get("rqa"), c2.get("rqa")
        if not (r1 and r2):
            items.append(Item(f"table3.{key}", paper, "RQA not computed: " + str(c1.get("rqa_error") or
                                                                               c2.get("rqa_error")), "absent",
                              None, where))
            continue
        same = (r1[key] < r2[key]) if word == "lower" else (r1[key] > r2[key])
        if key == "DET" and p1 < p2 and r1[key] == r2[key]:
            same = False
        items.append(Item(f"table3.{key}", paper, f"chaos {r1[key]:.4g} vs periodic {r2[key]:.4g}",
                          "reproduced" if same else "absent", {"case_I": r1[key], "case_II": r2[key]}, where,
                          {"theiler": "one mesh period"}))
    return items


def case_items(analyses: dict, matches: dict, two_xi_omega_n: float) -> list[Item]:
    """Counted items of Tables 1 and 3 and the hyperchaos claim.

    ``analyses``: ``{"case_I", "case_II"}`` -> :func:`analyse_trace` result of the regime-matched trace, or
    None; ``matches``: :func:`harness.regimes.case_points`.
    """
    c1, c2 = analyses.get("case_I"), analyses.get("case_II")
    m1, m2 = matches["case_I"], matches["case_II"]
    w1 = case_where("case_I", m1)
    if c1:
        items = _table1(c1, w1)
    else:
        items = [_not_evaluated(f"table1.{k}", f"Table 1: {k} of Case I's chaos", "case_I", m1)
                 for k in ("delay", "embedding", "lle", "d2")]
    items.append(_hyperchaos(c1, two_xi_omega_n, w1))
    if c1 and c2:
        items += _table3(c1, c2, f"{w1}; {case_where('case_II', m2)}")
    else:
        case, m = ("case_I", m1) if not c1 else ("case_II", m2)
        items += [_not_evaluated(f"table3.{k}", f"Table 3: {k}, chaos vs 8T", case, m)
                  for k in ("RR", "DET", "Lmax", "ENT", "TT")]
    return items


__all__ = ["D2_REGION", "analyse_trace", "case_items", "case_remarks", "case_where", "variational_spectrum"]
