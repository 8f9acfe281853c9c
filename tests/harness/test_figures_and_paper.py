"""The paper study end to end on a tiny plan: every figure written, the scorecard complete."""
import json

import pytest

from harness import scorecard
from harness.paper import FIGURE_COUNT, StudyPlan, plan_jobs, run_study, write_figures

TINY = StudyPlan(full_step=1.7, zoom_step=0.5, transient=20, record=150, trace_periods=8, trace_samples=8,
                 map_torques=(89.5, 179.04), backend="direct")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    return out, run_study(TINY, out, workers=2)


def test_plan_has_both_torques_stiffnesses_directions_and_the_zoom():
    names = set(plan_jobs(TINY, "x"))
    for t in ("179.04", "89.5"):
        for m in ("average", "adaptive"):
            for d in ("forward", "backward"):
                assert f"full_{m}_{d}_T{t}" in names
    assert {"zoom_adaptive_backward_T89.5", "zoom_adaptive_forward_T89.5", "zoom_average_backward_T89.5",
            "zoom_adaptive_backward_T179.04"} <= names


def test_every_figure_is_written_as_non_empty_png_and_pdf(study):
    out, s = study
    paths = write_figures(s, out / "figures")
    assert len(paths) == 2 * FIGURE_COUNT
    assert sorted(p.suffix for p in paths) == [".pdf"] * FIGURE_COUNT + [".png"] * FIGURE_COUNT
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)


def test_scorecard_covers_every_paper_item_with_an_allowed_verdict(study):
    out, s = study
    items = scorecard.score(s.sweeps)
    keys = {i.key for i in items}
    assert {"nominal.resonances", "nominal.average_backside", "nominal.adaptive_no_backside",
            "nominal.jump_near_2", "nominal.adaptive_stiffer", "nominal.adaptive_hysteresis", "low.2T",
            "low.chaos", "low.periodic_window", "low.doublings", "low.feigenbaum", "low.forward_chaotic",
            "case_I", "case_II", "periodic_2.60", "table3_rqa"} <= keys
    assert {i.verdict for i in items} <= {"reproduced", "shifted", "absent", "not evaluated"}
    md, js = scorecard.write(items, out)
    assert len(json.loads(js.read_text())) == len(items) and "| item |" in md.read_text()
