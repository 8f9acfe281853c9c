"""The calibration objective on sweeps with known answers, and `sbg calibrate` on a cheap case (ranking, cache)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from harness import calibration as C
from harness.store import read_sweep
from harness.sweep import PointResult, SweepResult

STEP = 0.0025


def _sweep(period, regime=None, backside=None) -> SweepResult:
    spec = C.search_spec(C.Candidate(50e-6, 0.02), step=STEP)
    pts = []
    for r in spec.ratios():
        n = period(r)
        reg = regime(r) if regime else ("periodic" if n > 0 else "chaotic")
        pts.append(PointResult(float(r), 1.0, 0.5, 1.5, n, reg, 0.0, backside(r) if backside else 0.0,
                               np.zeros((spec.record, 4)), b""))
    return SweepResult(spec, tuple(pts), "direct", "synthetic", 17987.0)


def _papers_picture(r):
    """The paper's Fig. 19 as a period function: 1T down to 2.55, 2T, chaos, the window 12 -> 4 -> 8 -> 16
    with doublings at 2.1025, 2.0475, 2.036, chaos below 2.03."""
    if r > 2.55:
        return 1
    if r > 2.49:
        return 2
    if r >= 2.20 or r < 2.03:
        return 0
    return 12 if r > 2.15 else 4 if r > 2.1025 else 8 if r > 2.0475 else 16 if r > 2.036 else 32


def test_the_papers_own_picture_scores_near_zero():
    j, detail = C.objective(_sweep(_papers_picture, backside=lambda r: 0.05 if abs(r - 2.09) < 0.002 else 0.0))
    t = detail["terms"]
    assert t["first_doubling"] == pytest.approx(STEP / 2)
    assert t["chaos_A"] <= STEP / 2 + 1e-12 and t["chaos_B"] <= STEP / 2 + 1e-12  # grid edges
    assert t["window"] <= STEP / 2 + 1e-12  # the chaotic points at the window's edges, half a step each
    assert t["case_I"] == 0.0 and t["case_II"] == 0.0
    assert t["cascade"] < 3 * STEP
    assert j == pytest.approx(sum(t.values())) and j < 0.02


def test_a_period_one_sweep_pays_every_missing_item():
    j, detail = C.objective(_sweep(lambda r: 1))
    assert detail["terms"] == {"first_doubling": 0.5, "chaos_A": pytest.approx(0.29), "chaos_B": pytest.approx(0.13),
                               "window": 0.0, "cascade": pytest.approx(0.6), "case_I": 0.1, "case_II": 0.1}
    assert j == pytest.approx(0.5 + 0.29 + 0.13 + 0.6 + 0.2)


def test_a_doubling_moved_by_0_1_costs_0_1_and_chaos_in_the_window_costs_its_length():
    base = C.objective(_sweep(lambda r: 1 if r > 2.5512 else 2))[1]["terms"]["first_doubling"]
    moved = C.objective(_sweep(lambda r: 1 if r > 2.4512 else 2))[1]["terms"]["first_doubling"]
    assert base == pytest.approx(STEP / 2) and moved == pytest.approx(0.1 - STEP / 2)
    inside = C.objective(_sweep(lambda r: 0 if 2.0488 <= r <= 2.1512 else 1))[1]["terms"]["window"]
    assert inside == pytest.approx(0.10 + STEP)


def _calibrate(out, *extra):
    from sbg.cli import build_parser
    args = build_parser().parse_args(["calibrate", "--out", str(out), "--data-set", "kahraman_singh", "--torque", "179.04",
                              "--b", "50e-6", "--xi", "0.01", "0.1", "--damping-on", "dte_rate", "--gte-mean", "removed",
                              "--omega-min", "1.9", "--omega-max", "2.1", "--step", "0.1", "--transient", "200",
                              "--record", "64", "--refine", "1", "--refine-step", "0.1", "--workers", "1", *extra])
    return args.func(args)


def test_calibrate_ranks_a_two_point_grid_by_the_objective_and_resumes_from_its_cache(tmp_path):
    # Analytic mesh (Kahraman-Singh, parametric): at xi = 0.01 the principal tongue near 2 doubles the
    # period, at xi = 0.1 the damping closes it; the lower J must rank first.
    assert _calibrate(tmp_path, "--no-continuation") == 0
    ranking = json.loads((tmp_path / "coarse" / "ranking.json").read_text())
    assert [r["candidate"]["damping_ratio"] for r in ranking] == sorted(
        [r["candidate"]["damping_ratio"] for r in ranking], key=lambda x: {r["candidate"]["damping_ratio"]: r["J"]
                                                                           for r in ranking}[x])
    assert ranking[0]["J"] <= ranking[1]["J"]
    for row in ranking:
        sweep = read_sweep(tmp_path / "coarse" / row["key"])
        assert row["J"] == pytest.approx(C.objective(sweep)[0])
    assert (tmp_path / "landscape.png").stat().st_size > 5000 and "| rank |" in (tmp_path / "ranking.md").read_text()
    stamp = (tmp_path / "coarse" / ranking[0]["key"] / "checkpoint").stat().st_mtime_ns
    assert _calibrate(tmp_path, "--no-continuation") == 0  # cached: same ranking, checkpoint untouched
    assert json.loads((tmp_path / "coarse" / "ranking.json").read_text()) == ranking
    assert (tmp_path / "coarse" / ranking[0]["key"] / "checkpoint").stat().st_mtime_ns == stamp


def test_an_infeasible_candidate_is_reported_with_the_models_reason(tmp_path):
    rows = C.run_search(tmp_path, [C.Candidate(1e-7, 0.02)], workers=1, step=0.5, transient=10, record=5)
    assert rows[0]["J"] is None and "half_backlash" in rows[0]["infeasible"]


def test_a_load_factor_candidate_keeps_the_plain_key_at_one_and_reaches_the_sweeps_model():
    plain, scaled = C.Candidate(50e-6, 0.02), C.Candidate(50e-6, 0.02, load_factor=1.321)
    assert plain.key == "b050.0um_xi0.020_dte_rate_removed" and scaled.key == plain.key + "_s1.321"
    assert C.search_spec(scaled).model.load_factor == 1.321
    assert [c.load_factor for c in C.candidates(b=(50e-6,), xi=(0.02,), damping_on=("dte_rate",), gte_mean=("kept",),
                                                load_factor=(1.0, 1.221))] == [1.0, 1.221]
    with pytest.raises(ValueError, match="load_factor"):
        C.ModelSpec(load_factor=1.2, backend="fmu", fmu_path="x.fmu")


def test_the_last_printed_digit_of_two_significant_figures_and_a_perturbation_within_half_of_it():
    from harness import rounding
    values = np.array([-2.1e-06, 3.7e-04, 8.7e-30, 0.0])
    np.testing.assert_allclose(rounding.last_digit_unit(values), [1e-7, 1e-5, 1e-31, 0.0], rtol=1e-12)
    rng = np.random.default_rng(1)
    table = np.tile(values, (50, 1))
    moved = rounding.perturbed(table, rng)
    assert np.all(np.abs(moved - table) <= 0.5 * rounding.last_digit_unit(table) * (1 + 1e-12))
    assert np.all(moved[:, 3] == 0.0) and np.ptp(moved[:, 0]) > 0.5e-7  # zeros stay, the rest spread


def test_a_rounding_sample_is_a_valid_data_set_whose_tables_round_back_to_the_printed_ones(tmp_path):
    from harness import rounding
    from sbg_fmu import datasets
    folder = rounding.write_sample("paper_study_gte", tmp_path / "s", np.random.default_rng(2))
    sample, base = datasets.load(folder), datasets.load("paper_study_gte")
    assert sample["gte_sign"] == base["gte_sign"] and sample.options == base.options
    for new, old in ((sample.forward, base.forward), (sample.reverse, base.reverse)):
        assert not np.array_equal(new, old)
        np.testing.assert_allclose(new, old, rtol=0.5 / 10 + 1e-12)  # within half a unit of the 2nd figure
        unit = rounding.last_digit_unit(old)
        assert np.all(np.round(new / np.where(unit > 0, unit, 1)) == np.round(old / np.where(unit > 0, unit, 1)))
