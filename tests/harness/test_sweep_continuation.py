"""Continuation: the state carries over from point to point (hysteresis on a known jump).

At T_m = 89.5 N m, adaptive MS, xi = 0.02, the parametric resonance near
omega_m/omega_n = 2 has a softening 2T branch with tooth separation that a
backward sweep follows below the instability boundary (above 2.28 on the paper's axis
omega_n(89.5 N m), Eq. 15) while a forward sweep from a static start stays on the period-1
branch up to 2.16. The two directions must therefore give different responses at 2.10;
that only happens if the state is carried over.
"""
import math

import numpy as np

from harness.spec import ModelSpec
from harness.sweep import SweepSpec, run_sweep

MODEL = ModelSpec(torque=89.5, stiffness="adaptive", damping_ratio=0.02, backend="direct")


def test_backward_and_forward_sweeps_differ_at_2_10_hysteresis():
    back = run_sweep(SweepSpec(MODEL, "backward", 2.10, 2.21, 0.11, 400, 200))
    fwd = run_sweep(SweepSpec(MODEL, "forward", 1.99, 2.10, 0.11, 400, 200))
    b, f = back.points[-1], fwd.points[-1]
    assert b.omega_ratio == f.omega_ratio == 2.10
    assert b.period == 2 and b.separation_fraction > 0.01
    assert f.separation_fraction == 0.0 and f.min_dte_bar > 1.0  # teeth stay in contact
    assert b.rms_dte_bar != f.rms_dte_bar


def test_mesh_phase_at_poincare_samples_is_fixed_over_the_whole_sweep():
    r = run_sweep(SweepSpec(MODEL, "backward", 2.0, 2.3, 0.1, 50, 200))
    phase = np.concatenate([p.poincare[:, 2] for p in r.points])
    dist = np.minimum(phase, 2 * math.pi - phase)  # distance from phase 0 on the circle
    assert np.max(dist) < 1e-6


def test_backward_grid_is_descending_and_forward_ascending():
    b = SweepSpec(MODEL, "backward", 1.8, 2.8, 0.005).ratios()
    f = SweepSpec(MODEL, "forward", 1.8, 2.8, 0.005).ratios()
    assert b[0] == 2.8 and b[-1] == 1.8 and np.all(np.diff(b) < 0) and b.size == 201
    np.testing.assert_array_equal(f, b[::-1])
