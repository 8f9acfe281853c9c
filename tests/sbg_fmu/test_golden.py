"""Golden regression set: the default resolution reproduces the stored 4x-resolution steady states."""
from __future__ import annotations

import numpy as np
import pytest

import golden

STORED = golden.load()


def test_golden_set_records_its_provenance_and_covers_every_regime_model_and_data_set():
    assert STORED["command"] == golden.COMMAND and STORED["scale"] == golden.GOLDEN_SCALE
    assert STORED["git_commit"] and STORED["tolerance"] == golden.TOLERANCE
    points = [golden.GoldenPoint(**e["point"]) for e in STORED["points"]]
    assert points == list(golden.POINTS)  # the file is regenerated whenever the documented points change
    assert {p.regime for p in points} == {"contact", "separation", "backside"}
    assert {(p.data_set, p.stiffness_model) for p in points} == {
        (d, s) for d in ("paper_tables_gte", "paper_study_gte") for s in ("average", "adaptive")}


@pytest.mark.parametrize("entry", STORED["points"], ids=[e["point"]["name"] for e in STORED["points"]])
def test_default_resolution_reproduces_the_golden_steady_state(entry):
    """Poincaré points, RMS and extremes of DTE_bar within 1e-6 b, contact fractions within 1e-6
    (at the default resolution, or at the golden one where the default misses the standard)."""
    point = golden.GoldenPoint(**entry["point"])
    run = golden.compute(point, point.check_scale)
    assert golden.regime_of(run) == point.regime
    stored = entry["values"]
    np.testing.assert_allclose(run.poincare, stored["poincare"], rtol=0, atol=golden.TOLERANCE)
    for key in ("rms_dte_bar", "min_dte_bar", "max_dte_bar", "separation_fraction", "backside_fraction"):
        assert getattr(run, key) == pytest.approx(stored[key], rel=0, abs=golden.TOLERANCE), key
