"""Tables 1 and 3 and the hyperchaos claim scored from case analyses with known numbers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness import cases


def _case(d2=2.8, ky=2.73, lam=0.34, delay=2, m=7, rqa=None, n=32, omega_n=17987.0, ratio=2.34):
    omega_m = ratio * omega_n
    per_second = [lam * omega_m / (2 * math.pi), 0.0, -0.5 * omega_m / (2 * math.pi)]
    return {"samples_per_mesh_period": n, "omega_n": omega_n, "omega_ratio": ratio, "delay": delay, "delay_error": None, "embedding": m,
            "embedding_error": None, "lle": None, "d2": d2, "d2_error": None, "rqa": rqa, "rqa_error": None,
            "spectrum": {"per_second": per_second, "per_mesh_period": [lam, 0.0, -0.5],
                         "per_tau": [v / omega_n for v in per_second], "kaplan_yorke": ky,
                         "contraction_rate": sum(per_second)}}


def _match(paper, ratio, period=0, regime="chaotic"):
    return {"paper": paper, "ratio": ratio, "matched": ratio == paper,
            "at_paper": {"ratio": paper, "period": period, "regime": regime}}


MATCHED = {"case_I": _match(2.34, 2.34), "case_II": _match(2.09, 2.09, 8, "periodic")}


def _items(c1, c2, two_xi_omega_n=719.5, matches=MATCHED):
    return {i.id: i for i in cases.case_items({"case_I": c1, "case_II": c2}, matches, two_xi_omega_n)}


def _remarks(c1, matches=MATCHED):
    return {i.id: i for i in cases.case_remarks({"case_I": c1, "case_II": None}, matches)}


RQA_CHAOS = {"RR": 0.10, "DET": 0.99, "Lmax": 300, "ENT": 4.0, "TT": 5.0}
RQA_8T = {"RR": 0.20, "DET": 1.0, "Lmax": 3000, "ENT": 3.0, "TT": 4.0}


def test_the_papers_dimension_and_a_positive_exponent_are_reproduced():
    items = _items(_case(rqa=RQA_CHAOS), _case(rqa=RQA_8T))
    assert items["table1.d2"].verdict == "reproduced" and items["table1.d2"].value == 2.8
    assert items["table1.lle"].verdict == "reproduced"
    assert items["table1.d2"].where == "Case I trace at 2.3400 (the paper's speed, chaotic)"
    assert items["table1.embedding"].verdict == "reproduced"


def test_a_period_one_case_gives_no_positive_exponent_and_a_shifted_dimension():
    items = _items(_case(d2=1.0, ky=1.0, lam=-0.05), _case())
    assert items["table1.lle"].verdict == "absent"
    assert items["table1.d2"].verdict == "shifted"


def test_lle_units_and_kaplan_yorke_are_remarks_not_counted_items():
    items = _items(_case(), _case())
    assert "table1.lle_units" not in items and "table1.kaplan_yorke" not in items
    remarks = _remarks(_case())
    assert set(remarks) == {"table1.lle_units", "case_I.kaplan_yorke"}
    assert remarks["case_I.kaplan_yorke"].value["kaplan_yorke"] == 2.73


def test_the_two_table1_exponents_match_no_unit_of_the_study():
    item = _remarks(_case())["table1.lle_units"]
    assert item.verdict == "refuted" and item.value["ratio"] == pytest.approx(10.58 / 0.0173)
    # per second / per mesh period is the mesh frequency, about 6.7e3 here, not 612
    assert item.value["conversions"]["per second / per mesh period"] == pytest.approx(2.34 * 17987 / (2 * math.pi))


def test_hyperchaos_is_refuted_with_the_exponent_sum_against_minus_two_xi_omega_n():
    c1 = _case()
    item = _items(c1, _case(), two_xi_omega_n=-sum(c1["spectrum"]["per_second"]))["claims.hyperchaos"]
    assert item.verdict == "refuted"
    assert item.value["sum"] == pytest.approx(item.value["bound"])
    assert sum(v > 0 for v in item.value["exponents_per_second"]) == 1


def test_table3_orderings_item_by_item():
    items = _items(_case(rqa=RQA_CHAOS), _case(rqa=RQA_8T))
    for key in ("RR", "DET", "Lmax", "ENT", "TT"):
        assert items[f"table3.{key}"].verdict == "reproduced", key
    swapped = _items(_case(rqa=RQA_8T), _case(rqa=RQA_CHAOS))
    for key in ("RR", "DET", "Lmax", "ENT", "TT"):
        assert swapped[f"table3.{key}"].verdict == "absent", key
    assert "exceed" in items["table3.Lmax"].paper  # the paper's Lmax is longer than its recurrence plots


def test_table1_is_evaluated_at_the_regime_matched_point_and_says_where():
    matches = {"case_I": _match(2.34, 2.2175, period=2, regime="periodic"), "case_II": MATCHED["case_II"]}
    items = _items(_case(ratio=2.2175), _case(), matches=matches)
    assert items["table1.lle"].verdict == "reproduced"
    assert items["table1.lle"].where == "Case I trace at 2.2175 (chaotic point nearest 2.34; 2.34 is 2T here)"


def test_two_periodic_cases_are_not_scored_as_chaos_against_8t():
    # Case I is 2T at 2.34 and no chaotic point exists: Tables 1 and 3 are not evaluated, never "chaos vs 8T"
    matches = {"case_I": _match(2.34, None, period=2, regime="periodic"),
               "case_II": _match(2.09, 2.09, 3, "periodic")}
    items = _items(None, _case(rqa=RQA_8T), matches=matches)
    for key in ("RR", "DET", "Lmax", "ENT", "TT"):
        assert items[f"table3.{key}"].verdict == "not evaluated", key
        assert "Case I is 2T here" in items[f"table3.{key}"].ours
    for key in ("delay", "embedding", "lle", "d2"):
        assert items[f"table1.{key}"].verdict == "not evaluated", key
    assert items["claims.hyperchaos"].verdict == "refuted"  # structural, needs no chaotic point


def sine_trace(n: int, periods: int) -> dict:
    """A harness trace of a sine sampled n times per mesh period (the study's attributes)."""
    t = np.arange(n * periods) / n
    return {"dte_bar": 1.5 + 0.5 * np.sin(2 * np.pi * t),
            "attrs": {"samples_per_mesh_period": n, "dt": 1e-5, "omega_n": 17987.0}}


def test_analyse_trace_of_a_sampled_sine_finds_a_quarter_period_delay_and_no_positive_exponent():
    n = 32
    out = cases.analyse_trace(sine_trace(n, periods=200))
    assert abs(out["delay"] - n // 4) <= 3
    assert out["rqa"] is not None and out["rqa"]["DET"] > 0.95
    assert out["d2"] is None or out["d2"] < 1.5  # a closed curve: dimension 1


def test_lmax_of_a_smooth_periodic_trace_is_one_period_short_of_the_plot_never_n_minus_1():
    # a sine sampled 32 times per period (the study's rate): neighbours are closer than the threshold, so with a
    # Theiler window of 1 the diagonal next to the main one spans the plot (the artefact N - 1); with the band
    # one period wide the longest line is the diagonal one period off the main one, N - 32 points
    n = 32
    out = cases.analyse_trace(sine_trace(n, periods=20))
    assert out["rqa"]["Lmax"] < out["rqa_points"] - 1
    assert out["rqa"]["Lmax"] == out["rqa_points"] - n
