"""Independent sweeps in local worker processes give results identical to serial runs."""
import numpy as np

from harness.spec import ModelSpec
from harness.parallel import run_sweeps
from harness.sweep import SweepSpec


def test_process_pool_results_identical_to_serial(tmp_path):
    model = ModelSpec(torque=89.5, damping_ratio=0.02, backend="direct")
    specs = [SweepSpec(model, d, 2.0, 2.1, 0.05, 50, 150) for d in ("forward", "backward")]
    serial = run_sweeps([(s, tmp_path / f"s{i}") for i, s in enumerate(specs)], workers=1)
    pooled = run_sweeps([(s, tmp_path / f"p{i}") for i, s in enumerate(specs)], workers=2)
    for a, b in zip(serial, pooled):
        assert a.spec == b.spec
        for p, q in zip(a.points, b.points):
            np.testing.assert_array_equal(p.poincare, q.poincare)
            assert (p.rms_dte_bar, p.period, p.state) == (q.rms_dte_bar, q.period, q.state)
    assert (tmp_path / "p1" / "summary.csv").exists() and (tmp_path / "p1" / "sweep.h5").exists()
