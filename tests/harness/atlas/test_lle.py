"""The atlas LLE (phase-grid tangent stepper) against the general variational LLE
(harness.continuation.lyapunov) at a chaotic and a periodic point of paper_gte_reversed, 89.5 N m."""
from __future__ import annotations

import numpy as np
import pytest

from harness.atlas import lle
from harness.continuation import PeriodMap
from harness.continuation.lyapunov import lyapunov_spectrum
from sbg_fmu import Model, ModelConfig

PERIODS = 400


@pytest.fixture(scope="module")
def pmap():
    model = Model(ModelConfig(data_set="paper_gte_reversed", reference_torque=89.5), torque=89.5)
    return PeriodMap(model)


@pytest.mark.parametrize("ratio, chaotic", [(2.15, True), (2.4, False)])
def test_grid_lle_equals_the_general_variational_lle(pmap, ratio, chaotic):
    start = np.array([pmap.model.static_dte(89.5) / pmap.half_backlash, 0.0])
    z = pmap.iterate(start, 400, ratio=ratio)[-1]
    per_period, per_second, error = lle.largest_exponent(pmap, z, ratio, PERIODS)
    ref = lyapunov_spectrum(pmap, z, ratio, PERIODS, transient=0)
    period = pmap.period()
    run = ref.convergence[:, 0] * period
    ref_error = abs(run[-1] - run[PERIODS // 2 - 1])
    assert per_second == pytest.approx(per_period / period, rel=1e-12)
    assert abs(per_period - run[-1]) <= error + ref_error
    if chaotic:
        assert per_period > 0.1 and run[-1] > 0.1
    else:  # a periodic orbit: both runs follow the same orbit, the estimates agree to rounding
        assert per_period < 0.0
        assert abs(per_period - run[-1]) < 1e-6
