"""Regression against established tools' numbers on the same stored series.

tests/data/analysis/peer_reference.json holds pyunicorn 1.0.0 and nolds 0.6.2
results on henon_x_2000.npy (regenerate with make_reference.py there). The
peers are not imported here. Convention mapping:
* pyunicorn keeps the line of identity in RR and in vertical lines but not in
  diagonal lines, i.e. our ``theiler=0``; it reports ENT in nats (ours: bits);
  its recurrence is ``d < eps`` (ours ``d <= eps``: no ties in this data).
* nolds' lyap_r excludes ``|i - j| <= min_tsep`` (our theiler = min_tsep + 1),
  follows ``trajectory_len`` steps (our horizon = trajectory_len - 1) and fits
  the whole curve; its corr_dim counts ``d <= r`` over the full matrix
  including the n self-pairs, divided by n(n - 1): C_nolds = C_ours + 1/(n - 1).
"""
import json
from pathlib import Path

import numpy as np
import pytest

from harness.analysis import (FixedRecurrenceRate, LinearRegion, Metric, RecurrenceThreshold,
                              correlation_sum, embed, fit_lyapunov, lle_rosenstein, rqa)

DATA = Path(__file__).resolve().parents[2] / "data" / "analysis"
REF = json.loads((DATA / "peer_reference.json").read_text())
X = np.load(DATA / "henon_x_2000.npy")
PTS = embed(X, 2, 1)


def ours_as_pyunicorn(res):
    return {"RR": res.RR, "DET": res.DET, "L": res.L, "Lmax": res.Lmax,
            "ENT_nats": res.ENT * np.log(2.0), "LAM": res.LAM, "TT": res.TT, "Vmax": res.Vmax}


@pytest.mark.parametrize("key, metric", [("euclidean_threshold_0.2", Metric.EUCLIDEAN),
                                         ("supremum_threshold_0.2", Metric.MAX)])
def test_fixed_threshold_rqa_equals_pyunicorn_with_its_conventions(key, metric):
    want = REF["pyunicorn"][key]
    got = ours_as_pyunicorn(rqa(PTS, RecurrenceThreshold(0.2), theiler=0, lmin=2, metric=metric))
    for name, value in got.items():
        assert value == pytest.approx(want[name], rel=1e-9), name


def test_fixed_rate_rqa_agrees_with_pyunicorn_to_one_pair():
    # Both select the threshold for RR = 0.05; they may differ by the last pair.
    want = REF["pyunicorn"]["euclidean_rate_0.05"]
    got = ours_as_pyunicorn(rqa(PTS, FixedRecurrenceRate(0.05), theiler=0, lmin=2))
    assert got["RR"] == pytest.approx(want["RR"], abs=2.0 / PTS.shape[0] ** 2)
    for name in ("DET", "L", "ENT_nats", "LAM", "TT"):
        assert got[name] == pytest.approx(want[name], rel=2e-3), name
    assert (got["Lmax"], got["Vmax"]) == (want["Lmax"], want["Vmax"])


def test_rosenstein_curve_fit_reproduces_nolds_lyap_r():
    curve = lle_rosenstein(PTS, theiler=11, horizon=11)
    est = fit_lyapunov(curve, LinearRegion(0, 12))
    assert est.per_sample == pytest.approx(REF["nolds"]["lyap_r"], rel=1e-9)


def test_correlation_sum_slope_reproduces_nolds_corr_dim():
    radii = np.array(REF["nolds"]["corr_dim_rvals"])
    cs = correlation_sum(PTS, r_min=radii[0], r_max=radii[-1], theiler=0,
                         metric=Metric.EUCLIDEAN)
    np.testing.assert_allclose(cs.radii, radii, rtol=1e-12)  # 10 radii per decade, as nolds'
    n = PTS.shape[0]
    slope = np.polyfit(np.log(radii), np.log(cs.values + 1.0 / (n - 1)), 1)[0]
    assert slope == pytest.approx(REF["nolds"]["corr_dim"], rel=1e-6)
