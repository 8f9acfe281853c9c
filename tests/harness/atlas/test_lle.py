"""The atlas LLE (phase-grid tangent stepper) against the general variational LLE
(harness.continuation.lyapunov) at a chaotic (1.92) and a periodic (2.4) point of paper_study_gte, 89.5 N m."""
from __future__ import annotations

import numpy as np
import pytest

from harness.atlas import lle
from harness.continuation import PeriodMap
from harness.continuation.lyapunov import lyapunov_spectrum
from sbg_fmu import Model, ModelConfig

PERIODS = {True: 4000, False: 400}
"""Periods of the estimate. On a chaotic attractor the two steppers' trajectories part after about
100 periods (rounding grows at the LLE), so each estimate samples a different stretch: over 400 periods
they differ by up to 20 % (more than their running uncertainties), over 4000 by 1-3 % (2.6 % after
the event-location fixes of December 2026 moved both trajectories by rounding)."""
CHAOTIC_SPREAD = 0.03
"""Relative spread of two 4000-period estimates from different stretches of the chaotic attractor
(measured, above): the chaotic point's estimates must agree within it or within their running
uncertainties, whichever is larger."""


@pytest.fixture(scope="module")
def pmap():
    model = Model(ModelConfig(data_set="paper_study_gte", reference_torque=89.5), torque=89.5)
    return PeriodMap(model)


@pytest.mark.parametrize("ratio, chaotic", [(1.92, True), (2.4, False)])
def test_grid_lle_equals_the_general_variational_lle(pmap, ratio, chaotic):
    start = np.array([pmap.model.static_dte(89.5) / pmap.half_backlash, 0.0])
    z = pmap.iterate(start, 400, ratio=ratio)[-1]
    periods = PERIODS[chaotic]
    per_period, per_second, error = lle.largest_exponent(pmap, z, ratio, periods)
    ref = lyapunov_spectrum(pmap, z, ratio, periods, transient=0)
    period = pmap.period()
    run = ref.convergence[:, 0] * period
    ref_error = abs(run[-1] - run[periods // 2 - 1])
    assert per_second == pytest.approx(per_period / period, rel=1e-12)
    spread = CHAOTIC_SPREAD * abs(run[-1]) if chaotic else 0.0
    assert abs(per_period - run[-1]) <= max(error + ref_error, spread)
    if chaotic:
        assert per_period > 0.1 and run[-1] > 0.1
    else:  # a periodic orbit: both runs follow the same orbit, the estimates agree to rounding
        assert per_period < 0.0
        assert abs(per_period - run[-1]) < 1e-6
