"""sweep.h5 / summary.csv format, and checkpoint-resume giving identical results."""
import csv

import h5py
import numpy as np
import pytest

from harness.spec import ModelSpec
from harness.checkpoint import Checkpoint
from harness.parallel import sweep_to_folder
from harness.store import SUMMARY_COLUMNS, read_sweep, write_sweep
from harness.sweep import SweepInterrupted, SweepSpec, run_sweep

SPEC = SweepSpec(ModelSpec(torque=89.5, damping_ratio=0.02, backend="direct"), "backward", 2.0, 2.2, 0.05, 60, 150)


def assert_same(a, b):
    assert len(a.points) == len(b.points)
    for p, q in zip(a.points, b.points):
        for name in SUMMARY_COLUMNS:
            assert getattr(p, name) == getattr(q, name), name
        np.testing.assert_array_equal(p.poincare, q.poincare)
        assert p.state == q.state


@pytest.fixture(scope="module")
def uninterrupted():
    return run_sweep(SPEC)


def test_summary_csv_has_exactly_the_specified_columns(uninterrupted, tmp_path):
    _, summary = write_sweep(uninterrupted, tmp_path)
    with open(summary) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["omega_ratio", "rms_dte_bar", "min_dte_bar", "max_dte_bar", "period", "regime",
                       "separation_fraction", "backside_fraction"]
    assert len(rows) == 1 + len(SPEC.ratios())
    assert float(rows[1][0]) == 2.2 and int(rows[1][4]) >= 0


def test_hdf5_is_self_describing_and_round_trips(uninterrupted, tmp_path):
    h5, _ = write_sweep(uninterrupted, tmp_path)
    with h5py.File(h5) as f:
        for key in ("direction", "omega_min", "omega_max", "step", "transient", "record", "model.torque",
                    "model.stiffness", "model.damping_ratio", "model.half_backlash", "backend", "classifier"):
            assert key in f.attrs, key
        assert f.attrs["model.damping_ratio"] == 0.02
        assert all("units" in f[c].attrs for c in SUMMARY_COLUMNS)
        assert list(f["poincare"].attrs["columns"]) == ["dte_bar", "dte_bar_rate", "mesh_phase", "dmt"]
        assert f["poincare"].shape == (len(SPEC.ratios()), SPEC.record, 4)
    assert_same(read_sweep(tmp_path), uninterrupted)
    assert not list(tmp_path.glob(".*tmp"))  # atomic writes leave no temporaries


def test_killed_sweep_resumes_to_identical_results(uninterrupted, tmp_path):
    ckpt = Checkpoint(tmp_path / "ckpt")

    def kill_after_third(i, point):
        if i == 2:
            raise SweepInterrupted("killed")

    with pytest.raises(SweepInterrupted):
        run_sweep(SPEC, checkpoint=ckpt, stop=kill_after_third)
    assert len(ckpt.load(SPEC)) == 3
    resumed = run_sweep(SPEC, checkpoint=Checkpoint(tmp_path / "ckpt"))
    assert_same(resumed, uninterrupted)


def test_resume_refuses_a_checkpoint_of_another_spec(tmp_path):
    small = SweepSpec(SPEC.model, "backward", 2.15, 2.2, 0.05, 10, 150)
    sweep_to_folder(small, tmp_path)
    other = SweepSpec(SPEC.model, "forward", 2.15, 2.2, 0.05, 10, 150)
    with pytest.raises(ValueError, match="another sweep spec"):
        Checkpoint(tmp_path / "checkpoint").load(other)
