"""The scorecard scores synthetic sweeps whose answers are known: each verdict and value asserted."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness import scorecard
from harness.spec import ModelSpec
from harness.paper import plan_jobs, StudyPlan
from harness.sweep import PointResult, SweepResult, SweepSpec

STEP = 0.0025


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


def _study(**changes) -> dict:
    """Every sweep of the study (names of harness.paper.plan_jobs), quiet unless ``changes[name]`` says otherwise."""
    jobs = plan_jobs(StudyPlan(backend="direct", full_step=0.01, zoom_step=STEP, map_torques=(89.5,)), "unused")
    return {name: _sweep(spec, **changes.get(name, {})) for name, (spec, _) in jobs.items()}


def _items(sweeps, **kw) -> dict:
    return {i.id: i for i in scorecard.score(sweeps, **kw)}


def _peak(at, height, width=0.01):
    return lambda r: 0.1 + height * math.exp(-((r - at) / width) ** 2)


FULL = "full_{}_backward_T179.04"
ZOOM = "zoom_adaptive_backward_T89.5"


def test_a_resonance_of_known_height_at_the_target_is_reproduced_with_its_ratio():
    sw = _study(**{FULL.format(k): {"p2p": _peak(0.5, 0.5)} for k in ("average", "adaptive")})
    item = _items(sw)["nominal.resonance_0.5"]
    assert item.verdict == "reproduced"
    assert item.value["average"]["ratio"] == pytest.approx(0.5) and item.value["adaptive"]["ratio"] == pytest.approx(0.5)
    assert item.value["average"]["peak_over_median"] == pytest.approx(6.0, rel=1e-6)


def test_a_resonance_12_percent_off_is_shifted_and_one_below_the_fixed_height_is_absent():
    off = _study(**{FULL.format(k): {"p2p": _peak(0.56, 0.5)} for k in ("average", "adaptive")})
    assert _items(off)["nominal.resonance_0.5"].verdict == "shifted"
    low = _study(**{FULL.format(k): {"p2p": _peak(0.5, 0.02)} for k in ("average", "adaptive")})
    assert _items(low)["nominal.resonance_0.5"].verdict == "absent"  # 1.2 x the median < PEAK_RATIO 1.25


def test_a_change_of_the_static_mean_alone_is_not_a_resonance():
    # the RMS would rise by 50 % (mean 2 -> 3), the fluctuation does not change
    sw = _study(**{FULL.format(k): {"mean": lambda r: 3.0 if abs(r - 1.0) < 0.02 else 2.0} for k in ("average", "adaptive")})
    assert _items(sw)["nominal.resonance_1"].verdict == "absent"


def test_a_jump_of_known_size_in_average_ms_only_is_the_sharp_versus_smooth_transition():
    sw = _study(**{FULL.format("average"): {"p2p": lambda r: 0.6 if r < 2.0 else 0.1}})
    item = _items(sw)["nominal.jump_near_2"]
    assert item.verdict == "reproduced" and item.value == {"average": pytest.approx(0.5), "adaptive": 0.0}
    both = _study(**{FULL.format(k): {"p2p": lambda r: 0.6 if r < 2.0 else 0.1} for k in ("average", "adaptive")})
    assert _items(both)["nominal.jump_near_2"].verdict == "absent"


def test_backside_contact_at_the_papers_nominal_interval_and_elsewhere():
    at = _study(**{"full_average_forward_T179.04": {"backside": lambda r: 0.05 if 0.46 <= r <= 0.50 else 0.0}})
    item = _items(at)["nominal.average_backside"]
    assert item.verdict == "reproduced" and item.value["intervals"] == [(pytest.approx(0.46), pytest.approx(0.5))]
    elsewhere = _study(**{"full_average_forward_T179.04": {"backside": lambda r: 0.05 if 1.54 <= r <= 1.60 else 0.0}})
    assert _items(elsewhere)["nominal.average_backside"].verdict == "absent"  # another phenomenon, not "shifted"
    ada = _study(**{"full_adaptive_forward_T179.04": {"backside": lambda r: 0.2 if r > 3 else 0.0}})
    item = _items(ada)["nominal.adaptive_no_backside"]
    assert item.verdict == "absent" and item.value["max_backside_fraction"] == 0.2


def test_a_period_doubling_placed_at_2_55_is_reproduced_and_at_2_30_shifted():
    sw = _study(**{ZOOM: {"period": lambda r: 1 if r > 2.55 + 1e-9 else 2}})
    items = _items(sw)
    assert items["low.first_doubling"].verdict == "reproduced"
    assert items["low.first_doubling"].value == pytest.approx(2.55 + STEP / 2)
    assert items["low.period1_from_2.8"].verdict == "reproduced"
    assert items["low.2T"].verdict == "reproduced"
    moved = _items(_study(**{ZOOM: {"period": lambda r: 1 if r > 2.30 + 1e-9 else 2}}))
    assert moved["low.first_doubling"].verdict == "shifted"
    assert moved["low.first_doubling"].value == pytest.approx(2.30 + STEP / 2)
    assert moved["low.2T"].verdict == "shifted"


def test_the_papers_cascade_gives_its_points_and_a_feigenbaum_ratio_near_4_74():
    def period(r):
        return 1 if r > 2.55 else 2 if r > 2.1025 else 4 if r > 2.0475 else 8 if r > 2.036 else 16
    items = _items(_study(**{ZOOM: {"period": period}}))
    assert items["low.cascade"].verdict == "reproduced"
    np.testing.assert_allclose(items["low.cascade"].value, [2.1025, 2.0475, 2.036], atol=STEP)
    assert items["low.feigenbaum"].verdict == "reproduced"
    assert items["low.feigenbaum"].value == pytest.approx((2.1025 - 2.0475) / (2.0475 - 2.036), rel=0.15)
    none = _items(_study())
    assert none["low.cascade"].verdict == none["low.feigenbaum"].verdict == "absent"


def _bands(*bands):
    return {"period": lambda r: 0 if any(a <= r <= b for a, b in bands) else 1}


def test_chaotic_bands_at_the_papers_intervals_elsewhere_and_nowhere():
    items = _items(_study(**{ZOOM: _bands((2.20, 2.49), (1.90, 2.03))}))
    assert items["low.chaos_2.20_2.49"].verdict == items["low.chaos_1.90_2.03"].verdict == "reproduced"
    assert items["case_I.regime"].verdict == "reproduced"
    low_only = _items(_study(**{ZOOM: _bands((1.80, 1.85))}))
    assert low_only["low.chaos_2.20_2.49"].verdict == low_only["low.chaos_1.90_2.03"].verdict == "shifted"
    assert low_only["case_I.regime"].verdict == "absent"
    assert _items(_study())["low.chaos_1.90_2.03"].verdict == "absent"


def test_the_periodic_window_12_4_8_16_between_chaotic_bands():
    def period(r):
        if r > 2.20 or r < 2.03:
            return 0
        return 12 if r > 2.15 else 4 if r > 2.10 else 8 if r > 2.06 else 16
    item = _items(_study(**{ZOOM: {"period": period}}))["low.periodic_window"]
    assert item.verdict == "reproduced"
    (lo, hi, seq), = item.value
    assert seq == [12, 4, 8, 16] and lo == pytest.approx(2.03) and hi == pytest.approx(2.20)


def test_case_ii_is_8t_with_backside_contact_and_2t_is_absent_not_shifted():
    eight = _items(_study(**{ZOOM: {"period": lambda r: 8 if abs(r - 2.09) < 0.01 else 1,
                                    "backside": lambda r: 0.02 if abs(r - 2.09) < 0.01 else 0.0}}))
    assert eight["case_II.regime"].verdict == "reproduced"
    assert eight["low.backside"].verdict == "reproduced"
    two = _items(_study(**{ZOOM: {"period": lambda r: 2 if abs(r - 2.09) < 0.01 else 1}}))
    assert two["case_II.regime"].verdict == "absent" and two["low.backside"].verdict == "absent"


def test_forward_hysteresis_6t_against_2t():
    sw = _study(**{"full_adaptive_forward_T179.04": {"period": lambda r: 6 if 2.2 <= r <= 2.3 else 1},
                   "full_adaptive_backward_T179.04": {"period": lambda r: 2 if 2.2 <= r <= 2.3 else 1}})
    item = _items(sw)["nominal.adaptive_hysteresis"]
    assert item.verdict == "reproduced" and len(item.value["six_vs_two"]) == 11


def test_adaptive_stiffer_is_scored_on_the_linear_resonance_ratio():
    assert _items(_study(), linear={"average": 1.0, "adaptive": 1.22})["nominal.adaptive_stiffer"].verdict == "reproduced"
    assert _items(_study(), linear={"average": 1.0, "adaptive": 0.9})["nominal.adaptive_stiffer"].verdict == "absent"


def test_linear_resonance_ratio_is_the_tangent_over_secant_stiffness_of_table_8():
    from sbg_fmu import datasets
    data = datasets.load("paper_tables_gte")
    a = math.cos(math.radians(data["pressure_angle"])) * math.cos(math.radians(data["spiral_angle"]))
    r_p, r_g = data["mean_radius_pinion"], data["mean_radius_gear"]
    torque = 89.5  # gear torque 268.5 N m: every step inside its trusted range, the raw polynomials hold
    x, force = torque * r_g / r_p, torque / (r_p * a)
    sign = np.sign(data.forward[0, 8])
    compliance = sign * np.array([np.polyval(np.polyder(c), x) for c in data.forward])
    deflection = sign * np.array([np.polyval(c, x) - c[-1] for c in data.forward])
    k_t, k_0 = np.mean(1 / ((r_g * a) ** 2 * compliance)), np.mean(force / (r_g * a * deflection))
    ratio = scorecard.linear_resonance_ratio("paper_tables_gte", "adaptive", torque)
    assert ratio == pytest.approx(math.sqrt(k_t / k_0), rel=1e-9) and ratio > 1.0
    assert scorecard.linear_resonance_ratio("paper_tables_gte", "average", torque) == 1.0


def test_an_unknown_verdict_is_refused():
    with pytest.raises(ValueError, match="verdict"):
        scorecard.Item("x", "p", "o", "maybe")


def test_scorecard_json_has_the_issue_schema_for_two_readings(tmp_path):
    items = scorecard.score(_study())
    readings = {name: {"omega_n": {"89.5": 17987.1, "179.04": 19714.0}, "parameters": {"data_set": name},
                       "items": items} for name in ("paper_tables_gte", "paper_study_gte")}
    md, js = scorecard.write(readings, tmp_path)
    import json
    doc = json.loads(js.read_text())
    assert set(doc) == {"readings"} and set(doc["readings"]) == {"paper_tables_gte", "paper_study_gte"}
    entry = doc["readings"]["paper_tables_gte"]
    assert set(entry) == {"omega_n", "parameters", "items"} and entry["omega_n"]["89.5"] == 17987.1
    assert all(set(i) == {"id", "verdict", "paper", "ours", "value"} for i in entry["items"])
    assert {i["verdict"] for i in entry["items"]} <= set(scorecard.VERDICTS)
    text = scorecard.side_by_side(readings)
    assert "paper_study_gte" in text and "low.first_doubling" in text
