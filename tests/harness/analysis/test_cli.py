"""`sbg analyze` through add_parser/run on a parser built here."""
import argparse
import json

import h5py
import numpy as np
import pytest

from harness.analysis import cli, systems

JSON_KEYS = {"delay", "embedding_dimension", "lle", "lle_units", "d2", "rqa", "zero_one_K"}
RQA_KEYS = {"RR", "DET", "L", "Lmax", "DIV", "ENT", "TND", "LAM", "TT", "Vmax"}


def run(argv):
    parser = argparse.ArgumentParser(prog="sbg")
    cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


@pytest.fixture(scope="module")
def henon_x():
    return systems.henon(4000)[:, 0]


def test_json_report_on_an_npy_series_has_the_contract_keys(tmp_path, henon_x, capsys):
    path = tmp_path / "henon.npy"
    np.save(path, np.c_[henon_x, np.zeros_like(henon_x)])  # first column is analysed
    assert run(["analyze", str(path), "--json", "--dim", "2", "--delay", "1",
                "--theiler", "1", "--recurrence-rate", "0.05"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert JSON_KEYS <= set(out) and set(out["rqa"]) == RQA_KEYS
    assert out["lle_units"] == "1/sample"
    assert out["lle"] == pytest.approx(0.419, rel=0.1)  # Hénon, per iteration
    assert out["rqa"]["RR"] == pytest.approx(0.05, abs=1e-4)
    assert isinstance(out["zero_one_K"], float) and out["zero_one_K"] > 0.8


def test_h5_trace_reports_lle_per_second_from_its_dt(tmp_path, henon_x, capsys):
    path = tmp_path / "trace.h5"
    with h5py.File(path, "w") as f:
        f["dte_bar"] = henon_x
        f.attrs["dt"] = 1e-3
        f.attrs["samples_per_mesh_period"] = 1.0
    assert run(["analyze", str(path), "--json", "--dim", "2", "--delay", "1", "--theiler", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["lle_units"] == "1/s"
    assert out["lle"] == pytest.approx(out["lle_per_sample"] / 1e-3)
    assert out["lle_per_mesh_period"] == pytest.approx(out["lle_per_sample"])


def test_csv_with_header_and_chosen_embedding_prints_a_readable_report(tmp_path, henon_x,
                                                                       capsys):
    path = tmp_path / "x.csv"
    np.savetxt(path, henon_x, delimiter=",", header="x", comments="")
    assert run(["analyze", str(path), "--dim", "2", "--delay", "1", "--theiler", "1",
                "--threshold", "0.1", "--metric", "max", "--dt", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "largest Lyapunov exp." in text and "1/s" in text and "DET" in text


def test_automatic_embedding_and_figures_on_a_flow(tmp_path, lorenz_states, capsys):
    path = tmp_path / "lorenz.npy"
    np.save(path, lorenz_states[:16_000:2, 0])  # dt = 0.02
    assert run(["analyze", str(path), "--json", "--figures", str(tmp_path / "figs")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 5 <= out["delay"] <= 12  # first AMI minimum of Lorenz x, ~0.16 time units
    assert out["d2"] == pytest.approx(2.05, abs=0.25)  # short series: a loose check
    names = {p.name for p in (tmp_path / "figs").iterdir()}
    assert names == {"recurrence_plot.png", "ami.png", "fnn.png", "divergence.png",
                     "correlation_slopes.png"}


@pytest.mark.parametrize("make, argv_extra, word", [
    (lambda d: d / "missing.npy", [], "does not exist"),
    (lambda d: (d / "x.txt").write_text("1\n2\n") and d / "x.txt", [], ".npy, .csv or .h5"),
    (lambda d: np.save(d / "short.npy", np.arange(5.0)) or d / "short.npy", ["--dim", "2",
                                                                             "--delay", "1"],
     "at least 200"),
    (lambda d: np.save(d / "ok.npy", np.random.default_rng(0).normal(size=500)) or d / "ok.npy",
     ["--dim", "2", "--delay", "1", "--threshold", "-1"], "--threshold"),
    (lambda d: d / "any.npy", ["--recurrence-rate", "1.5"], "--recurrence-rate"),
    (lambda d: d / "any.npy", ["--lmin", "0"], "--lmin"),
])
def test_bad_input_gives_a_message_and_exit_status_2(tmp_path, capsys, make, argv_extra, word):
    path = make(tmp_path)
    assert run(["analyze", str(path), *argv_extra]) == 2
    err = capsys.readouterr().err
    assert "sbg analyze: error:" in err and word in err and "Traceback" not in err


def test_h5_without_dt_is_rejected_by_name(tmp_path, capsys):
    path = tmp_path / "nodt.h5"
    with h5py.File(path, "w") as f:
        f["dte_bar"] = np.zeros(100)
    assert run(["analyze", str(path)]) == 2
    assert "'dt'" in capsys.readouterr().err
