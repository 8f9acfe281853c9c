"""Running the atlas: files, resume after a kill, Dask, CLI, bad input."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from harness.atlas import AtlasGrid, AtlasOptions, Axis, run_atlas
from harness.atlas.run import AtlasInterrupted
from sbg.cli import main

GRID = AtlasGrid(Axis("omega_ratio", 2.0, 2.3, 3), Axis("torque", 89.5, 179.04, 3), data_set="paper_study_gte")
OPTIONS = AtlasOptions(transient=100, record=40, initial_conditions=2, seed=7, keep_poincare=8, rows_per_chunk=1)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("atlas_full")
    return out, run_atlas(GRID, OPTIONS, out=out)


def test_atlas_file_is_self_describing(uninterrupted):
    out, ds = uninterrupted
    on_disk = xr.open_dataset(out / "atlas.nc", engine="h5netcdf").load()
    xr.testing.assert_identical(on_disk, ds)
    assert ds.regime.dims == ("torque", "direction", "omega_ratio")
    assert ds.lle_per_second.attrs["units"] == "1/s" and ds.torque.attrs["units"] == "N.m"
    assert ds.omega_n.attrs["units"] == "rad/s" and np.all(ds.omega_n.values > 0)
    assert ds.attrs["software_version"] and "paper_study_gte" in ds.attrs["grid"]
    assert sorted(p.name for p in (out / "rows").iterdir()) == [f"row_{i:05d}.nc" for i in range(3)]
    assert not list(out.glob(".*.tmp")) and not list((out / "rows").glob(".*.tmp"))


def test_resume_after_a_kill_equals_an_uninterrupted_run(uninterrupted, tmp_path):
    """Stopped by a hook after row 1 (two rows on disk), then resumed: identical dataset."""
    _, full = uninterrupted

    def kill(row):
        if row == 1:
            raise AtlasInterrupted("killed after row 1")

    with pytest.raises(AtlasInterrupted):
        run_atlas(GRID, OPTIONS, out=tmp_path, on_row=kill)
    assert sorted(p.name for p in (tmp_path / "rows").iterdir()) == ["row_00000.nc", "row_00001.nc"]
    computed = []
    resumed = run_atlas(GRID, OPTIONS, out=tmp_path, resume=True, on_row=computed.append)
    assert computed == [2]
    xr.testing.assert_identical(resumed, full)


def test_settled_run_resumes_and_chunks_to_identical_results(tmp_path):
    """With settle_tol (early ends, extrapolation jumps) a killed and resumed run, and the rows batched
    together, equal the uninterrupted one-row-per-chunk run."""
    options = AtlasOptions(**{**OPTIONS.as_dict(), "ic_box": OPTIONS.ic_box, "transient": 300,
                              "settle_tol": 1e-10})
    full = run_atlas(GRID, options)
    assert np.any(full.transient_periods.values < 300)

    def kill(row):
        if row == 0:
            raise AtlasInterrupted("killed after row 0")

    with pytest.raises(AtlasInterrupted):
        run_atlas(GRID, options, out=tmp_path, on_row=kill)
    xr.testing.assert_identical(run_atlas(GRID, options, out=tmp_path, resume=True), full)
    together = run_atlas(GRID, AtlasOptions(**{**options.as_dict(), "ic_box": options.ic_box, "rows_per_chunk": 3}))
    xr.testing.assert_identical(together, full)


def test_resume_refuses_rows_of_another_run(uninterrupted):
    out, _ = uninterrupted
    with pytest.raises(ValueError, match="another atlas run"):
        run_atlas(GRID, AtlasOptions(transient=100, record=40, seed=8), out=out, resume=True)


def test_chunking_does_not_change_results(uninterrupted):
    """Three rows as one batch of lanes equal three batches of one row."""
    _, full = uninterrupted
    together = run_atlas(GRID, AtlasOptions(**{**OPTIONS.as_dict(), "ic_box": OPTIONS.ic_box, "rows_per_chunk": 3}))
    xr.testing.assert_identical(together, full)


def test_dask_local_cluster_equals_local_run(uninterrupted):
    """Chunks of rows on a two-process LocalCluster give the local result exactly."""
    from distributed import Client, LocalCluster
    _, full = uninterrupted
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        distributed = run_atlas(GRID, OPTIONS, scheduler=client)
    xr.testing.assert_identical(distributed, full)


def test_cli_writes_the_atlas_and_figures(tmp_path, capsys):
    code = main(["atlas", "--data-set", "paper_study_gte", "--x-range", "2.0:2.3:3", "--y-range", "89.5:89.5:1",
                 "--transient", "50", "--record", "20", "--keep-poincare", "4", "--initial-conditions", "1",
                 "--figures", "--strip", "89.5", "--out", str(tmp_path)])
    assert code == 0
    for name in ("atlas.nc", "atlas_regimes.png", "atlas_coexistence.png", "atlas_strip_89.5.png"):
        assert (tmp_path / name).stat().st_size > 0
    captured = capsys.readouterr()
    assert "atlas.nc" in captured.out
    # stderr is not a terminal here: the progress bar writes plain lines, never carriage returns
    assert "\r" not in captured.err and "atlas: 100%" in captured.err, captured.err[-500:]


@pytest.mark.parametrize("make, match", [
    (lambda: Axis("omega_ratio", 2.0, 1.0, 3), "start"),
    (lambda: Axis("omega_ratio", 1.0, 2.0, 0), "count"),
    (lambda: Axis("pressure", 1.0, 2.0, 3), "kind"),
    (lambda: AtlasGrid(Axis("torque", 1.0, 2.0, 2), Axis("torque", 1.0, 2.0, 2)), "speed axis"),
    (lambda: AtlasOptions(record=2), "record"),
    (lambda: AtlasOptions(initial_conditions=-1), "initial_conditions"),
    (lambda: AtlasOptions(keep_poincare=300), "keep_poincare"),
    (lambda: AtlasOptions(settle_tol=-1e-10), "settle_tol"),
    (lambda: AtlasOptions(settle_tol=1e-6), "settle_tol"),
    (lambda: AtlasOptions(settle_jumps=-1), "settle_jumps"),
])
def test_bad_grid_or_options_name_the_argument(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_cli_reports_bad_range_with_exit_2(tmp_path, capsys):
    assert main(["atlas", "--x-range", "3.0:1.0:4", "--out", str(tmp_path)]) == 2
    assert "start" in capsys.readouterr().err
