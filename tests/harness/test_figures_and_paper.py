"""The paper study end to end on a tiny plan: every figure written, the scorecard complete."""
import json

import pytest

from harness import scorecard
from harness.paper import StudyPlan, figure_count, plan_jobs, reading_scorecard, run_study, write_figures
from sbg_fmu.parameters import normalising_frequency

TINY = StudyPlan(full_step=1.7, zoom_step=0.5, transient=20, record=150, trace_periods=40, trace_samples=8,
                 spectrum_periods=20, map_torques=(89.5, 179.04), backend="direct")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_tables_gte")
    return out, run_study(TINY, out, workers=2)


def test_plan_has_both_torques_stiffnesses_directions_and_the_zoom():
    names = set(plan_jobs(TINY, "x"))
    for t in ("179.04", "89.5"):
        for m in ("average", "adaptive"):
            for d in ("forward", "backward"):
                assert f"full_{m}_{d}_T{t}" in names
    assert {"zoom_adaptive_backward_T89.5", "zoom_adaptive_forward_T89.5", "zoom_average_backward_T89.5",
            "zoom_adaptive_backward_T179.04"} <= names


def test_the_load_factor_reaches_the_adaptive_sweeps_only():
    jobs = plan_jobs(StudyPlan(backend="direct", overrides={"load_factor": 1.221}), "x")
    factors = {name: spec.model.load_factor for name, (spec, _) in jobs.items()}
    assert {f for n, f in factors.items() if "adaptive" in n} == {1.221}
    assert {f for n, f in factors.items() if "average" in n} == {1.0}


def test_every_figure_is_written_as_non_empty_png_and_pdf(study):
    out, s = study
    paths = write_figures(s, out / "figures")
    n = figure_count(s)
    assert len(paths) == 2 * n
    assert sorted(p.suffix for p in paths) == [".pdf"] * n + [".png"] * n
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)


def test_reading_scorecard_covers_every_paper_claim_in_the_issue_schema(study):
    out, s = study
    card = reading_scorecard(s)
    ids = {i.id for i in card["items"]}
    assert {"nominal.resonance_0.25", "nominal.resonance_2", "nominal.average_backside", "nominal.adaptive_stiffer",
            "low.first_doubling", "low.chaos_2.20_2.49", "low.chaos_1.90_2.03", "low.periodic_window", "low.cascade",
            "low.backside", "low.average_ms", "case_I.regime", "case_II.regime", "table1.delay", "table1.embedding",
            "table1.lle", "table1.d2", "claims.hyperchaos",
            "table3.RR", "table3.DET", "table3.Lmax", "table3.ENT", "table3.TT"} <= ids
    assert not ids & {"table1.lle_units", "table1.kaplan_yorke", "case_I.kaplan_yorke"}  # remarks, not claims
    assert {i.verdict for i in card["items"]} <= set(scorecard.VERDICTS)
    assert all(i.where for i in card["items"] if i.id.startswith(("low.", "case_", "table")))
    assert card["omega_n"]["89.5"] == pytest.approx(normalising_frequency("paper_tables_gte", 89.5))
    assert card["omega_n"]["179.04"] == pytest.approx(normalising_frequency("paper_tables_gte", 179.04))
    md, js = scorecard.write({"paper_tables_gte": card}, out)
    doc = json.loads(js.read_text())["readings"]["paper_tables_gte"]
    assert len(doc["items"]) == len(card["items"]) and "| item |" in md.read_text()
    if s.cases["case_I"] is not None:  # Case I traced at its regime-matched (chaotic) point
        assert {r.id for r in card["remarks"]} == {"table1.lle_units", "case_I.kaplan_yorke"}
        spectrum = s.cases["case_I"]["spectrum"]
        assert sum(spectrum["per_second"]) == pytest.approx(spectrum["contraction_rate"], rel=1e-6)
    else:
        assert card["remarks"] == [] and card["items"][-1].verdict == "not evaluated"


def test_a_period_one_poincare_map_is_drawn_on_at_least_the_minimum_span():
    import numpy as np

    from harness import figures as F
    samples = np.column_stack([2.15 + 1e-11 * np.arange(50), -0.3 + 1e-11 * np.arange(50), np.zeros(50), np.zeros(50)])
    fig = F.poincare_maps(samples)
    ax = fig.axes[1]
    assert min(np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim())) >= F.MIN_SPAN * (1 - 1e-9)  # not a 1e-11 "cloud"


def test_the_studys_chaos_test_decides_the_scorecards_chaos_items(study):
    from dataclasses import replace
    _, s = study
    never = {i.id: i for i in reading_scorecard(replace(s, chaos_test=lambda point: False))["items"]}
    always = {i.id: i for i in reading_scorecard(replace(s, chaos_test=lambda point: True))["items"]}
    assert never["low.forward_chaotic"].value == 0.0
    forward = s.sweeps["zoom_adaptive_forward_T89.5"]
    assert always["low.forward_chaotic"].value == float((forward.column("period") == 0).mean())
