"""A point that diverges (average MS, backside contact) stops early and the sweep restarts from equilibrium."""
import numpy as np

from harness.backend import DirectBackend
from harness.spec import ModelSpec
from harness.sweep import UNBOUNDED_DTE_BAR, run_point
from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import set_omega_ratio

SPEC = ModelSpec(torque=179.04, stiffness="average", backend="direct")
ON_2T_BRANCH_AT_1_54 = np.array([
    # Model.get_state() of the backward average-MS sweep at 179.04 N m (step 0.005 from 3.5, 1000 + 200
    # mesh periods per point) after its point at 1.54: the large 2T branch with 17 % separation and
    # 36 % backside contact, whose next point (1.535) grows without bound.
    0.00017468408633518836, -2.9904179007420604, 246929.18257215773, 2529.9633333333336, 62.97736056152131,
    16977600.0, 179.04, 537.12, 2529.9633333333336, 36.0, 0.0]).astype("<f8").tobytes()


def test_the_divergence_at_1_535_is_dynamics_not_numerics_it_is_the_same_at_4x_resolution():
    amplitudes = []
    for scale in (1, 4):
        base = ModelConfig(stiffness_model="average")
        model = Model(base.with_(steps_per_mesh_period=36 * scale, steps_per_contact_period=32 * scale))
        model.set_state(np.frombuffer(ON_2T_BRANCH_AT_1_54, dtype="<f8"))
        set_omega_ratio(model, 1.535)
        s = model.advance(400 * model.mesh_period())
        amplitudes.append(max(-s.min_dte_bar, s.max_dte_bar))
    assert amplitudes[0] > 1e4  # from |lambda/b| ~ 5 to > 1e4 in 400 mesh periods
    assert abs(amplitudes[1] / amplitudes[0] - 1.0) < 1e-4


def test_a_diverging_point_is_unbounded_and_the_backend_restarts_from_the_given_state():
    backend = DirectBackend(SPEC, 1.54)
    start = backend.get_state()
    backend.set_state(ON_2T_BRANCH_AT_1_54)
    point = run_point(backend, 1.535, 1000, 200, restart=start)
    assert (point.period, point.regime) == (0, "unbounded")
    assert UNBOUNDED_DTE_BAR < max(-point.min_dte_bar, point.max_dte_bar) < 1e6  # caught early, far from overflow
    assert np.isnan(point.poincare).all() and point.poincare.shape == (200, 4)
    assert point.state == start and backend.get_state() == start
    after = run_point(backend, 1.53, 300, 50, restart=start)  # from static equilibrium: the bounded branch
    assert after.regime == "periodic" and 1.5 < after.min_dte_bar <= after.max_dte_bar < 3.0
