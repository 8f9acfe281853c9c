"""Event location (``sbg_fmu.integrator.locate``) where rounding pins the gap near its root."""
from __future__ import annotations

import numpy as np

from sbg_fmu import Model, ModelConfig, integrator
from sbg_fmu.equations import P_B, P_OMEGA

# A state on the backside-impact attractor of the phase-grid regime test (89.5 N m
# with the low-torque gear: damping ratio 0.02, b = 25 um; adaptive MS, omega_m/omega_n = 1.8), as
# Model.get_state gives it, two steps before a step that enters backside contact. There Newton's
# iteration converges on the open side to |g_R| = 9.5e-16 b, and the step meant to take it just past
# the root (1e-14 of the step) moves lambda and the pinion angle (447.7 rad, ulp 5.7e-14 rad) by
# less than an ulp: the gap does not change.
STATE = [-2.6921641775299806e-05, -0.11064121035701047, 447.6769531365455, 2698.070614689277,
         0.1535111811067298, 30780.0, 89.5, 268.5, 2698.070614689277, 36.0, 0.0]
CONFIG = dict(reference_torque=89.5, damping_ratio=0.02, half_backlash=25e-6, stiffness_model="adaptive",
              damping_on="dte_rate")


def _two_steps(model: Model, angle: float) -> tuple[np.ndarray, float]:
    k = model.kernel_arrays()
    h = model.mesh_period() / model.step_count(model.mesh_period())
    y = model.y.copy()
    y[2], y[3] = angle, k.p[P_OMEGA]
    work = integrator.workspace(model.method, (k.tables.gte.shape[1] - 1) // 2)
    stats = np.zeros(integrator.N_STATS)
    assert integrator.advance(y, np.zeros((4, 0)), h, 2, k.p, k.tables, k.method, work, stats) == 0
    return y, stats[integrator.ST_EVENTS]


def test_a_crossing_the_gap_cannot_resolve_is_still_located_inside_its_step():
    """The step map is continuous: moving the pinion angle by one ulp moves the state after the
    contact transition by rounding only (it moved it by 1.2e-7 b when the last Newton step could not
    get past the root: the iterations ran out and the crossing went to the step's end)."""
    model = Model(ModelConfig(**CONFIG))
    model.set_state(STATE)
    b = model.kernel_arrays().p[P_B]
    angle = float(model.y[2])
    ends = [_two_steps(model, a) for a in (angle, np.nextafter(angle, -np.inf), np.nextafter(angle, np.inf))]
    assert all(events == 1 for _, events in ends)  # the backside contact begins in the second step
    for y, _ in ends[1:]:
        assert abs(y[0] - ends[0][0][0]) / b < 1e-12
