"""The scorecard scores synthetic sweeps whose answers are known: each verdict and value asserted."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from harness import regimes, scorecard
from harness.paper import StudyPlan, plan_jobs
from harness.sweep import PointResult, SweepResult, SweepSpec

STEP = 0.0025
FULL_STEP = 0.01
TOL = regimes.location_tolerance(STEP)


def _sweep(spec: SweepSpec, p2p=None, mean=None, period=None, regime=None, backside=None) -> SweepResult:
    """A sweep over ``spec.ratios()``; each keyword is a function of the ratio (defaults: quiet period 1)."""
    pts = []
    for r in spec.ratios():
        a = p2p(r) if p2p else 0.1
        m = mean(r) if mean else 2.0
        n = period(r) if period else 1
        reg = regime(r) if regime else ("periodic" if n > 0 else "chaotic")
        pts.append(PointResult(float(r), m, m - a / 2, m + a / 2, n, reg, 0.0, backside(r) if backside else 0.0,
                               np.zeros((spec.record, 4)), b""))
    return SweepResult(spec, tuple(pts), "direct", "synthetic", 19714.0 if spec.model.torque > 100 else 17987.0)


def _study(full_step=FULL_STEP, zoom_step=STEP, **changes) -> dict:
    """Every sweep of the study (names of harness.paper.plan_jobs), quiet unless ``changes[name]`` says otherwise."""
    jobs = plan_jobs(StudyPlan(backend="direct", full_step=full_step, zoom_step=zoom_step, record=3, map_torques=(89.5,)),
                     "unused")
    return {name: _sweep(spec, **changes.get(name, {})) for name, (spec, _) in jobs.items()}


def _items(sweeps, **kw) -> dict:
    return {i.id: i for i in scorecard.score(sweeps, **kw).items}


def _peak(*at, height=0.5, width=0.01):
    return lambda r: 0.1 + sum(height * math.exp(-((r - a) / width) ** 2) for a in at)


FULL = "full_{}_backward_T179.04"
ZOOM = "zoom_adaptive_backward_T89.5"


def _both(average, adaptive):
    return {FULL.format("average"): {"p2p": average}, FULL.format("adaptive"): {"p2p": adaptive}}


# --- resonances (Sec. 4.1) ------------------------------------------------------------------------------

def test_a_resonance_in_both_models_with_the_adaptive_one_higher_is_reproduced():
    item = _items(_study(**_both(_peak(0.5), _peak(0.56))))["nominal.resonance_0.5"]
    assert item.verdict == "reproduced"
    assert item.value["average"]["ratio"] == pytest.approx(0.5) and item.value["adaptive"]["ratio"] == pytest.approx(0.56)
    assert item.value["average"]["over_base"] == pytest.approx(6.0, rel=1e-6)  # 0.6 over a 0.1 base


def test_an_adaptive_resonance_below_the_average_one_is_shifted_and_a_low_bump_is_absent():
    assert _items(_study(**_both(_peak(0.5), _peak(0.45))))["nominal.resonance_0.5"].verdict == "shifted"
    low = _items(_study(**_both(_peak(0.5, height=0.02), _peak(0.55, height=0.02))))["nominal.resonance_0.5"]
    assert low.verdict == "absent"  # 1.2 x its base < PEAK_RATIO 1.25


def test_a_window_edge_value_on_a_rising_response_is_not_a_resonance():
    # the response rises through [0.8, 1.25] and peaks at 1.4, outside the window of the primary resonance
    rising = _peak(1.4, width=0.3)
    item = _items(_study(**_both(rising, rising)))["nominal.resonance_1"]
    assert item.verdict == "absent" and item.value["average"] is None


def test_one_adaptive_peak_is_assigned_to_one_target_only():
    # average resonances at 0.25 and 0.333, a single adaptive peak at 0.28 (nearer 0.25 in log ratio)
    items = _items(_study(**_both(_peak(0.25, 1 / 3), _peak(0.28))))
    assert items["nominal.resonance_0.25"].value["adaptive"]["ratio"] == pytest.approx(0.28)
    assert items["nominal.resonance_0.333"].value["adaptive"] is None
    assert items["nominal.resonance_0.333"].verdict == "absent"


def test_a_change_of_the_static_mean_alone_is_not_a_resonance():
    sw = _study(**{FULL.format(k): {"mean": lambda r: 3.0 if abs(r - 1.0) < 0.02 else 2.0}
                   for k in ("average", "adaptive")})
    assert _items(sw)["nominal.resonance_1"].verdict == "absent"


def test_a_window_with_fewer_than_three_grid_points_is_not_evaluated():
    items = _items(_study(full_step=0.1, **_both(_peak(0.5), _peak(0.56))))
    assert items["nominal.resonance_0.25"].verdict == "not evaluated"  # 0.2, 0.3 in [0.2, 0.3125]
    assert items["nominal.resonance_0.25"].value == {"points": 2}
    assert items["nominal.resonance_0.333"].verdict == "not evaluated"


def test_adaptive_stiffness_is_judged_from_the_resonances_of_the_runs():
    up = _items(_study(**_both(_peak(0.5, 1.0, 2.0), _peak(0.56, 1.2, 2.3))))["nominal.adaptive_stiffer"]
    assert up.verdict == "reproduced" and len(up.value["up"]) == 3
    down = _items(_study(**_both(_peak(0.5, 1.0, 2.0), _peak(0.46, 0.85, 2.3))))["nominal.adaptive_stiffer"]
    assert down.verdict == "absent" and down.value["up"] == ["2"]
    assert _items(_study())["nominal.adaptive_stiffer"].verdict == "not evaluated"


# --- backside contact, jump near 2, hysteresis (Sec. 4.1) --------------------------------------------------

def test_backside_contact_at_the_papers_nominal_branch_elsewhere_and_on_a_coarse_grid():
    at = _study(**{"full_average_forward_T179.04": {"backside": lambda r: 0.05 if 0.46 <= r <= 0.50 else 0.0}})
    item = _items(at)["nominal.average_backside"]
    assert item.verdict == "reproduced" and item.value["intervals"] == [(pytest.approx(0.46), pytest.approx(0.5))]
    assert item.tolerance["shift"] == regimes.ROUNDING_SPREAD
    elsewhere = _study(**{"full_average_forward_T179.04": {"backside": lambda r: 0.05 if 1.54 <= r <= 1.60 else 0.0}})
    assert _items(elsewhere)["nominal.average_backside"].verdict == "shifted"
    ada = _study(**{"full_adaptive_forward_T179.04": {"backside": lambda r: 0.2 if r > 3 else 0.0}})
    item = _items(ada)["nominal.adaptive_no_backside"]
    assert item.verdict == "absent" and item.value["max_backside_fraction"] == 0.2
    coarse = _items(_study(full_step=0.1))["nominal.adaptive_no_backside"]
    assert coarse.verdict == "not evaluated"  # a step of 0.1 cannot see a 0.032-wide branch


def test_a_jump_of_known_size_in_average_ms_only_is_the_sharp_versus_smooth_transition():
    sw = _study(**{FULL.format("average"): {"p2p": lambda r: 0.6 if r < 2.0 else 0.1}})
    item = _items(sw)["nominal.jump_near_2"]
    assert item.verdict == "reproduced" and item.value == {"average": pytest.approx(0.5), "adaptive": 0.0}
    both = _study(**{FULL.format(k): {"p2p": lambda r: 0.6 if r < 2.0 else 0.1} for k in ("average", "adaptive")})
    assert _items(both)["nominal.jump_near_2"].verdict == "absent"
    assert _items(_study(full_step=0.1))["nominal.jump_near_2"].verdict == "not evaluated"


def test_forward_hysteresis_6t_against_2t_and_other_periods():
    sw = _study(**{"full_adaptive_forward_T179.04": {"period": lambda r: 6 if 2.2 <= r <= 2.3 else 1},
                   "full_adaptive_backward_T179.04": {"period": lambda r: 2 if 2.2 <= r <= 2.3 else 1}})
    item = _items(sw)["nominal.adaptive_hysteresis"]
    assert item.verdict == "reproduced" and len(item.value["six_vs_two"]) == 11
    other = _study(**{"full_adaptive_forward_T179.04": {"period": lambda r: 3 if 2.2 <= r <= 2.3 else 1}})
    assert _items(other)["nominal.adaptive_hysteresis"].verdict == "shifted"
    assert _items(_study())["nominal.adaptive_hysteresis"].verdict == "absent"


# --- the low-torque route to chaos (Secs. 4.3, 4.4) -------------------------------------------------------

def test_the_first_doubling_within_the_rounding_tolerance_is_reproduced_and_beyond_it_shifted():
    items = _items(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.55 + 1e-9 else 2}}))
    item = items["low.first_doubling"]
    assert item.verdict == "reproduced" and item.value["ratio"] == pytest.approx(2.55 + STEP / 2)
    assert item.tolerance == {"location": pytest.approx(TOL)} and "tolerance" in item.ours
    assert "low.period1_from_2.8" not in items  # one discrepancy, one item
    near = _items(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.55 - 0.8 * TOL else 2}}))["low.first_doubling"]
    assert near.verdict == "reproduced"
    far = _items(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.4633 else 2}}))["low.first_doubling"]
    assert far.verdict == "shifted" and far.value["offset"] == pytest.approx(2.4633 + STEP / 2 - 2.55, abs=STEP)


def _bands(*bands):
    return {"period": lambda r: 0 if any(a <= r <= b for a, b in bands) else 1}


def test_chaotic_bands_at_the_papers_intervals_are_reproduced():
    items = _items(_study(**{ZOOM: _bands((2.20, 2.49), (1.90, 2.03))}))
    assert items["low.chaos_2.20_2.49"].verdict == items["low.chaos_1.90_2.03"].verdict == "reproduced"
    assert items["low.chaos_2.20_2.49"].value["fraction"] == 1.0
    assert items["case_I.regime"].verdict == "reproduced"


def test_a_single_chaotic_point_does_not_make_a_band():
    # one aperiodic point at 2.22 in the 0.29-wide band, the rest 2T/4T
    items = _items(_study(**{ZOOM: {"period": lambda r: 0 if abs(r - 2.22) < 1e-3 else 2}}))
    item = items["low.chaos_2.20_2.49"]
    assert item.verdict == "absent" and item.value["fraction"] < 0.05


def test_a_chaotic_band_elsewhere_is_shifted_and_counts_for_the_nearer_paper_band_only():
    items = _items(_study(**{ZOOM: _bands((1.80, 1.87))}))
    assert items["low.chaos_1.90_2.03"].verdict == "shifted"
    assert items["low.chaos_2.20_2.49"].verdict == "absent"
    assert items["case_I.regime"].verdict == "shifted"
    assert _items(_study())["low.chaos_1.90_2.03"].verdict == "absent"


def test_a_2t_band_needs_most_of_its_points_within_the_rounding_spread():
    items = _items(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.55 else 2 if r > 2.49 else 0}}))
    assert items["low.2T"].verdict == "reproduced"
    sliver = _items(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.55 else 2 if r > 2.545 else 0}}))
    assert sliver["low.2T"].verdict == "absent"
    # ours ends at 2.46 (the first doubling 0.09 low): more than the rounding spread away, on a coarse grid too
    for step in (STEP, 0.02):
        low = _items(_study(zoom_step=step, **{ZOOM: {"period": lambda r: 1 if r > 2.465 else 2 if r > 2.29 else 0}}))
        assert low["low.2T"].verdict == "shifted", step


def _papers_window(r):
    if r > 2.20 or r < 2.03:
        return 0
    return 12 if r > 2.15 else 4 if r > 2.1025 else 8 if r > 2.0475 else 16 if r > 2.036 else 32


def test_the_papers_cascade_inside_the_window_gives_its_points_and_feigenbaum_ratio():
    items = _items(_study(**{ZOOM: {"period": _papers_window}}))
    assert items["low.cascade"].verdict == "reproduced"
    np.testing.assert_allclose(items["low.cascade"].value["ratios"], [2.1025, 2.0475, 2.036], atol=STEP)
    fb = items["low.feigenbaum"]
    assert fb.verdict == "reproduced"
    assert fb.value["delta"] == pytest.approx((2.1025 - 2.0475) / (2.0475 - 2.036), rel=0.25)
    lo, hi = fb.value["range"]
    assert lo < fb.value["delta"] < hi


def test_a_cascade_outside_the_papers_window_is_not_its_cascade():
    # the main cascade 1 -> 2 -> 4 -> 8 above the window (2.46, 2.29, 2.23), chaos below 2.22
    def period(r):
        if r < 1.96:  # and an 8 -> 16 doubling in the lower chaotic band, at 1.9563
            return 8 if r > 1.9563 else 16 if r > 1.945 else 0
        return 1 if r > 2.4633 else 2 if r > 2.2888 else 4 if r > 2.2337 else 8 if r > 2.224 else 0
    items = _items(_study(**{ZOOM: {"period": period}}))
    assert items["low.cascade"].verdict == "absent" and items["low.feigenbaum"].verdict == "absent"
    assert "2.2888" in items["low.cascade"].ours  # the doublings found elsewhere are named


def test_a_feigenbaum_ratio_far_from_4_74_is_shifted():
    def period(r):
        if r > 2.20 or r < 2.03:
            return 0
        return 4 if r > 2.15 else 8 if r > 2.10 else 16 if r > 2.05 else 32
    fb = _items(_study(**{ZOOM: {"period": period}}))["low.feigenbaum"]
    assert fb.value["delta"] == pytest.approx(1.0, abs=0.15) and fb.verdict == "shifted"


def test_feigenbaum_range_is_unbounded_when_the_grid_cannot_separate_the_doublings():
    delta, lo, hi = __import__("harness.claims_low", fromlist=["x"]).feigenbaum_range([2.1, 2.05, 2.049], 0.001)
    assert delta == pytest.approx(50.0) and hi == math.inf


def test_the_periodic_window_12_4_8_16_between_chaotic_bands():
    item = _items(_study(**{ZOOM: {"period": _papers_window}}))["low.periodic_window"]
    assert item.verdict == "reproduced"
    (lo, hi, seq), = item.value
    assert seq[:4] == [12, 4, 8, 16] and lo == pytest.approx(2.03, abs=STEP) and hi == pytest.approx(2.20)
    three = _items(_study(**{ZOOM: {"period": lambda r: 0 if r > 2.22 or r < 2.03 else 3}}))["low.periodic_window"]
    assert three.verdict == "shifted"


def test_average_ms_mainly_periodic_survives_one_chaotic_point():
    one = _items(_study(**{"zoom_average_backward_T89.5": {
        "period": lambda r: 0 if abs(r - 1.805) < 1e-3 else (2 if r < 2.2 else 1)}}))["low.average_ms"]
    assert one.verdict == "reproduced" and one.value["periodic_fraction"] > 0.99
    chaotic = _items(_study(**{"zoom_average_backward_T89.5": {"period": lambda r: 0},
                               "zoom_average_forward_T89.5": {"period": lambda r: 0 if r < 2.6 else 2}}))
    assert chaotic["low.average_ms"].verdict == "absent"


def test_case_ii_is_8t_with_backside_contact_and_2t_is_shifted():
    eight = _items(_study(**{ZOOM: {"period": lambda r: 8 if abs(r - 2.09) < 0.01 else 1,
                                    "backside": lambda r: 0.02 if 2.03 <= r <= 2.20 else 0.0}}))
    assert eight["case_II.regime"].verdict == "reproduced"
    assert eight["low.backside"].verdict == "reproduced"
    two = _items(_study(**{ZOOM: {"period": lambda r: 2 if abs(r - 2.09) < 0.01 else 1,
                                  "backside": lambda r: 0.02 if abs(r - 2.09) < 0.002 else 0.0}}))
    assert two["case_II.regime"].verdict == "shifted" and two["low.backside"].verdict == "absent"


def test_a_chaos_test_plugs_into_the_chaos_items():
    sw = _study(**{ZOOM: _bands((2.20, 2.49), (1.90, 2.03))})
    never = _items(sw, chaos_test=lambda point: False)
    assert never["low.chaos_2.20_2.49"].verdict == "absent" and never["case_I.regime"].verdict == "absent"
    assert _items(sw, chaos_test=lambda point: True)["low.chaos_2.20_2.49"].verdict == "reproduced"


# --- output ------------------------------------------------------------------------------------------------

def test_an_unknown_verdict_is_refused():
    with pytest.raises(ValueError, match="verdict"):
        scorecard.Item("x", "p", "o", "maybe")


def test_scorecard_json_keeps_the_schema_with_where_tolerance_and_remarks(tmp_path):
    card = scorecard.score(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.55 else 2}}))
    remark = scorecard.Item("table1.lle_units", "p", "o", "refuted")
    readings = {name: {"omega_n": {"89.5": 17987.1, "179.04": 19714.0}, "parameters": {"data_set": name},
                       "items": card.items, "remarks": [remark]} for name in ("paper_tables_gte", "paper_study_gte")}
    md, js = scorecard.write(readings, tmp_path)
    doc = json.loads(js.read_text())
    assert set(doc) == {"readings"} and set(doc["readings"]) == {"paper_tables_gte", "paper_study_gte"}
    entry = doc["readings"]["paper_tables_gte"]
    assert set(entry) == {"omega_n", "parameters", "items", "remarks"} and entry["omega_n"]["89.5"] == 17987.1
    assert all({"id", "verdict", "paper", "ours", "value"} <= set(i) <= {"id", "verdict", "paper", "ours", "value",
                                                                         "where", "tolerance"} for i in entry["items"])
    first = next(i for i in entry["items"] if i["id"] == "low.first_doubling")
    assert first["where"].startswith("adaptive MS, backward, T_m = 89.5") and first["tolerance"]["location"] == TOL
    assert [r["id"] for r in entry["remarks"]] == ["table1.lle_units"]
    assert "table1.lle_units" not in {i["id"] for i in entry["items"]}
    assert "Remarks (not claims" in md.read_text()
    text = scorecard.side_by_side(readings)
    assert "paper_study_gte" in text and "low.first_doubling" in text


def test_the_first_doubling_is_found_across_one_unresolved_point_at_the_flip():
    # the grid point nearest a flip often reads aperiodic (multiplier -1: a slow transient)
    sw = _study(**{ZOOM: {"period": lambda r: 1 if r > 2.551 else 0 if r > 2.549 else 2}})
    item = _items(sw)["low.first_doubling"]
    assert item.verdict == "reproduced" and item.value["ratio"] == pytest.approx(2.55)
