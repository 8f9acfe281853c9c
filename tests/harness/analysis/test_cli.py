"""`sbg analyze` through add_parser/run on a parser built here."""
import argparse
import json

import h5py
import numpy as np
import pytest

from harness.analysis import ami, systems
from sbg import analyze as cli
from harness.analysis.embedding import first_local_minimum

RQA_KEYS = {"RR", "DET", "L", "Lmax", "DIV", "ENT", "TND", "LAM", "TT", "Vmax"}
SINE_ARGS = ["--dim", "2", "--delay", "25", "--threshold", "0.1", "--metric", "euclidean",
             "--lmin", "2", "--theiler", "1"]


def run(argv):
    parser = argparse.ArgumentParser(prog="sbg")
    cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def analyze_json(path, *extra, capsys, status=0):
    assert run(["analyze", str(path), "--json", *extra]) == status
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def henon_x():
    return systems.henon(4000)[:, 0]


@pytest.fixture
def sine_file(tmp_path):
    path = tmp_path / "sine.npy"
    np.save(path, np.sin(2 * np.pi * np.arange(1000) / 100))  # 100 samples per period
    return path


def period1_stroboscopic_series(n=3000):
    """Once-per-period samples of a damped linear oscillator under periodic forcing: the
    stroboscopic map y <- M y + c (M a contraction) settles on its fixed point, period 1."""
    a = 0.6 * np.array([[np.cos(1.0), -np.sin(1.0)], [np.sin(1.0), np.cos(1.0)]])
    y, c = np.zeros(2), np.array([1.0, 0.5])
    out = np.empty(n)
    for i in range(n + 500):
        y = a @ y + c
        if i >= 500:
            out[i - 500] = y[0]
    return out


def test_json_report_on_an_npy_series_has_the_contract_keys(tmp_path, henon_x, capsys):
    path = tmp_path / "henon.npy"
    np.save(path, np.c_[henon_x, np.zeros_like(henon_x)])  # first column is analysed
    out = analyze_json(path, "--dim", "2", "--delay", "1", "--theiler", "1",
                       "--recurrence-rate", "0.05", capsys=capsys)
    assert set(out["rqa"]["measures"]) == RQA_KEYS and out["ran"] == ["lle", "d2", "rqa",
                                                                      "zero_one"]
    assert out["lle"]["units"] == "1/sample"
    assert out["lle"]["value"] == pytest.approx(0.419, rel=0.1)  # Hénon, per iteration
    assert out["rqa"]["measures"]["RR"] == pytest.approx(0.05, abs=1e-4)
    assert out["zero_one"]["K"] > 0.8


def test_h5_trace_reports_lle_per_second_from_its_dt(tmp_path, henon_x, capsys):
    path = tmp_path / "trace.h5"
    with h5py.File(path, "w") as f:
        f["dte_bar"] = henon_x
        f.attrs["dt"] = 1e-3
        f.attrs["samples_per_mesh_period"] = 1.0
    out = analyze_json(path, "--dim", "2", "--delay", "1", "--theiler", "1", "--only", "lle",
                       capsys=capsys)
    assert out["lle"]["units"] == "1/s"
    assert out["lle"]["value"] == pytest.approx(out["lle"]["per_sample"] / 1e-3)
    assert out["lle"]["per_mesh_period"] == pytest.approx(out["lle"]["per_sample"])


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
    out = analyze_json(path, "--figures", str(tmp_path / "figs"), capsys=capsys)
    assert out["kind"] == "flow"
    assert 5 <= out["delay"] <= 12  # first AMI minimum of Lorenz x, ~0.16 time units
    assert out["d2"]["value"] == pytest.approx(2.05, abs=0.25)  # short series: a loose check
    names = {p.name for p in (tmp_path / "figs").iterdir()}
    assert names == {"recurrence_plot.png", "ami.png", "fnn.png", "divergence.png",
                     "correlation_slopes.png"}


def test_sine_keeps_rqa_lle_and_d2_when_the_zero_one_test_lacks_samples(sine_file, capsys):
    out = analyze_json(sine_file, *SINE_ARGS, capsys=capsys)
    assert out["ran"] == ["lle", "d2", "rqa"]
    assert out["zero_one"] == {"skipped": "zero_one needs at least 100 samples after keeping "
                                          "every 25th (one per delay), got 40"}
    assert set(out["rqa"]["measures"]) == RQA_KEYS and out["rqa"]["eps"] == 0.1
    assert out["rqa"]["measures"]["DET"] > 0.99  # a sine is deterministic
    assert out["lle"]["result"].startswith("no divergence")  # a periodic orbit: a result
    assert out["d2"]["value"] == pytest.approx(1.0, abs=0.15)  # a closed curve (was 0.000)


def test_sine_text_report_names_the_skipped_estimator_and_its_reason(sine_file, capsys):
    assert run(["analyze", str(sine_file), *SINE_ARGS]) == 0
    text = capsys.readouterr().out
    assert "0-1 test K            skipped: zero_one needs at least 100 samples" in text
    assert "RQA (975 points, eps = 0.1)" in text and "no divergence" in text


def test_exit_2_with_the_reason_when_no_requested_estimator_can_run(sine_file, capsys):
    assert run(["analyze", str(sine_file), *SINE_ARGS, "--only", "zero_one"]) == 2
    captured = capsys.readouterr()
    assert "no estimator could run (zero_one needs at least 100 samples" in captured.err
    assert "Traceback" not in captured.err


def test_skip_leaves_every_other_estimator_and_marks_the_skipped_one(sine_file, capsys):
    out = analyze_json(sine_file, *SINE_ARGS, "--skip", "lle,zero_one", capsys=capsys)
    assert out["ran"] == ["d2", "rqa"] and out["lle"] == {"skipped": "not requested"}


@pytest.mark.parametrize("flag", ["--only", "--skip"])
def test_an_unknown_estimator_name_is_rejected_with_the_valid_names(sine_file, capsys, flag):
    assert run(["analyze", str(sine_file), flag, "rqa,lyapunov"]) == 2
    err = capsys.readouterr().err
    assert f"{flag}: unknown estimator 'lyapunov'; choose from lle, d2, rqa, zero_one" in err


def test_henon_map_gets_delay_1_not_a_minimum_of_the_ami_floor(tmp_path, henon_x, capsys):
    assert first_local_minimum(ami(henon_x, 400).values) > 10  # the old rule's choice
    path = tmp_path / "henon.npy"
    np.save(path, henon_x)
    out = analyze_json(path, capsys=capsys)
    assert out["kind"] == "map" and out["delay"] == 1 and out["embedding_dimension"] == 2
    assert out["lle"]["value"] == pytest.approx(0.41922, rel=0.05)  # Sprott 2003
    assert out["d2"]["value"] == pytest.approx(1.21, abs=0.05)  # Grassberger & Procaccia 1983
    assert out["zero_one"]["K"] > 0.9


def test_logistic_map_gets_delay_1_and_exponent_ln2(tmp_path, capsys):
    path = tmp_path / "logistic.npy"
    np.save(path, systems.logistic(4000))
    out = analyze_json(path, capsys=capsys)
    assert out["kind"] == "map" and out["delay"] == 1
    assert out["lle"]["value"] == pytest.approx(np.log(2.0), rel=0.03)


def test_period_1_stroboscopic_series_reports_no_divergence_as_its_result(tmp_path, capsys):
    path = tmp_path / "p1.npy"
    np.save(path, period1_stroboscopic_series())
    out = analyze_json(path, capsys=capsys)
    assert out["delay"] == 1 and "constant to round-off" in out["delay_choice"]
    assert out["lle"]["result"] == "no divergence (periodic or quasi-periodic)"
    assert "constant to round-off" in out["d2"]["skipped"]
    assert "give a threshold" in out["rqa"]["skipped"]
    assert abs(out["zero_one"]["K"]) < 0.1  # regular
    out = analyze_json(path, "--threshold", "0.01", capsys=capsys)
    assert out["rqa"]["measures"]["RR"] == 1.0  # a fixed point recurs everywhere


def test_fnn_that_never_falls_below_10_percent_does_not_stop_the_run(tmp_path, capsys):
    path = tmp_path / "noise.npy"
    np.save(path, np.random.default_rng(1).normal(size=2000))
    out = analyze_json(path, "--only", "rqa", capsys=capsys)
    assert out["dimension_choice"].startswith("FNN never fell below 10 %")
    assert f"m = {out['embedding_dimension']}, where it is lowest" in out["dimension_choice"]
    assert out["ran"] == ["rqa"]


def test_kind_map_forces_delay_1_on_a_flow(tmp_path, lorenz_states, capsys):
    path = tmp_path / "lorenz.npy"
    np.save(path, lorenz_states[:4000:2, 0])
    out = analyze_json(path, "--kind", "map", "--dim", "3", "--only", "zero_one",
                       capsys=capsys)
    assert out["delay"] == 1 and out["delay_choice"] == "kind map (given), delay 1"


def _write(path, content: bytes):
    path.write_bytes(content)
    return path


@pytest.mark.parametrize("make, argv_extra, word", [
    (lambda d: d / "missing.npy", [], "does not exist"),
    (lambda d: d, [], "is a directory, not a file"),
    (lambda d: (d / "x.txt").write_text("1\n2\n") and d / "x.txt", [], ".npy, .csv or .h5"),
    (lambda d: _write(d / "zero.npy", b""), [], "is empty (0 bytes)"),
    (lambda d: np.save(d / "e.npy", np.array([])) or d / "e.npy", [],
     "the series has 0 samples; sbg analyze needs at least 200"),
    (lambda d: _write(d / "junk.npy", b"\x80\x04 not an array at all"), [],
     "is not a .npy file (it does not start with the NumPy format header)"),
    (lambda d: _write(d / "one.csv", b"1.5\n"), [],
     "the series has 1 sample; sbg analyze needs at least 200"),
    (lambda d: np.save(d / "n.npy", np.where(np.isin(np.arange(4000), [10, 20, 30, 3999]),
                                             np.nan, 1.0)) or d / "n.npy", [],
     "has 4 NaN at samples 10, 20, 30, 3999"),
    (lambda d: np.save(d / "short.npy", np.arange(5.0)) or d / "short.npy", ["--dim", "2",
                                                                             "--delay", "1"],
     "at least 200"),
    (lambda d: np.save(d / "ok.npy", np.random.default_rng(0).normal(size=500)) or d / "ok.npy",
     ["--dim", "2", "--delay", "1", "--threshold", "-1"], "--threshold"),
    (lambda d: d / "any.npy", ["--recurrence-rate", "1.5"], "--recurrence-rate"),
    (lambda d: d / "any.npy", ["--lmin", "0"], "--lmin"),
])
def test_bad_input_gives_one_line_and_exit_status_2(tmp_path, capsys, make, argv_extra, word):
    path = make(tmp_path)
    assert run(["analyze", str(path), *argv_extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sbg analyze: error:") and word in err
    assert err.count("\n") == 1 and "Traceback" not in err and "pickle" not in err


def test_h5_without_dt_is_rejected_by_name(tmp_path, capsys):
    path = tmp_path / "nodt.h5"
    with h5py.File(path, "w") as f:
        f["dte_bar"] = np.zeros(100)
    assert run(["analyze", str(path)]) == 2
    assert "'dt'" in capsys.readouterr().err


def test_surrogates_flag_reports_each_statistic_its_range_and_a_nonlinear_verdict_for_henon(
        tmp_path, henon_x, capsys):
    path = tmp_path / "henon.npy"
    np.save(path, henon_x)
    out = analyze_json(path, "--only", "lle", "--surrogates", "19", capsys=capsys)
    sur = out["surrogates"]
    pe = sur["tests"]["prediction_error"]
    assert pe["rejected"] and pe["rank"] == 1 and pe["alpha"] == pytest.approx(0.05)
    assert pe["value"] < pe["surrogate_range"][0]
    assert sur["verdict"].startswith("nonlinear") and sur["n_surrogates"] == 19
