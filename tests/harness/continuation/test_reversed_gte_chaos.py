"""With the GTE sign reversed (data set paper_study_gte) the low-torque case turns chaotic.

The data-consistent sign (data set ``paper_tables_gte``) gives period 1 -> 2 only (see docs/calibration.md);
the reversed one, with its calibrated options (GTE mean kept), gives 1T -> 2T -> 4T -> chaos on a
backward sweep at T_m = 89.5 N m, like the paper's Fig. 19 (on the paper's axis omega_n(89.5 N m) =
17987 rad/s, Eq. 15: first doubling at 2.463 against the paper's 2.55), then a 3T window over about
2.04-2.20 and chaos again below it (the paper: a periodic window over [2.03, 2.20], chaos in
[1.90, 2.03]). The chaos is checked at 1.92, inside the lower band, with two
independent estimators: the Benettin/QR spectrum of the variational equations and Rosenstein's
divergence curve of the Poincaré samples.
"""
import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import poincare_point, run_at_speed

from harness.analysis import AutoRegion, classify_period, fit_lyapunov, lle_rosenstein
from harness.continuation import PeriodMap
from harness.continuation.lyapunov import lyapunov_spectrum

CHAOTIC = 1.92


@pytest.fixture(scope="module")
def backward():
    model = Model(ModelConfig(data_set="paper_study_gte", reference_torque=89.5), torque=89.5)
    periods = {}
    for ratio in (2.52, 2.36, 2.27):
        run = run_at_speed(model, ratio, transient=200, record=200)
        periods[ratio] = classify_period(run.poincare)
    chaotic = run_at_speed(model, CHAOTIC, transient=200, record=6000)
    return model, periods, chaotic


def test_backward_sweep_doubles_period_then_turns_chaotic(backward):
    _, periods, chaotic = backward
    assert periods[2.36].period == 2 and periods[2.27].period == 4
    result = classify_period(chaotic.poincare)
    assert result.period == 0 and result.regime == "chaotic"


def test_variational_largest_exponent_agrees_with_rosenstein_on_the_chaotic_attractor(backward):
    model, _, chaotic = backward
    # 6000 periods, as many as the Rosenstein series: over 1500 the estimate scatters by +-6 % between
    # starts 1e-12 b apart (0.33-0.37 per period), over 6000 by 2 % (0.343-0.356)
    spectrum = lyapunov_spectrum(PeriodMap(model), np.array(poincare_point(model)), CHAOTIC,
                                 periods=6000, transient=50)
    largest = spectrum.per_mesh_period[0]
    assert largest > 0.2
    # the exponents of the extended phase space sum to the phase-volume contraction rate -C/m_eq
    assert spectrum.per_second.sum() == pytest.approx(-model.gear.damping / model.gear.m_eq, rel=1e-6)
    assert 2.0 < spectrum.kaplan_yorke < 3.0
    curve = lle_rosenstein(chaotic.poincare, theiler=5, horizon=15)
    estimate = fit_lyapunov(curve, AutoRegion(), samples_per_mesh_period=1.0)
    assert estimate.per_mesh_period == pytest.approx(largest, rel=0.10)


def test_continuation_locates_the_period_doubling_cascade_and_a_feigenbaum_ratio(tmp_path, backward):
    import argparse
    import json

    from sbg import continuation as cli

    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["continue", "--data-set", "paper_study_gte", "--stiffness", "adaptive",
                              "--torque", "89.5", "--omega-start", "2.6", "--omega-end", "2.15", "--cascade", "3",
                              "--max-points", "400", "--sweep-points", "2", "--out", str(tmp_path)])
    assert cli.run(args) == 0
    meta = json.loads((tmp_path / "continuation.json").read_text())
    points = meta["cascade_period_doublings"]
    assert len(points) == 4 and all(a > b for a, b in zip(points, points[1:]))
    # each doubling lies between the sweep points that show the periods on either side
    _, periods, _ = backward
    assert periods[2.52].period != 2 and periods[2.36].period == 2 and 2.36 < points[0] < 2.52
    assert periods[2.27].period == 4 and 2.27 < points[1] < 2.36
    # the cascade converges geometrically towards Feigenbaum's delta = 4.669 (three points: +-40 %)
    assert 3.0 < meta["feigenbaum_ratios"][-1] < 6.5
