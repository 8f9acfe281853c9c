"""CLI: every subcommand has --help with the specified options; a tiny sweep and trace run."""
import csv

import pytest

from sbg.cli import build_parser as parser


@pytest.mark.parametrize("command,options", [
    ("sweep", ["--torque", "--stiffness", "--direction", "--omega-min", "--omega-max", "--step", "--transient",
               "--record", "--out", "--scheduler", "--workers", "--resume", "--data-set"]),
    ("trace", ["--sweep", "--omega", "--periods", "--samples", "--out"]),
    ("paper", ["--out", "--quick", "--scheduler", "--workers", "--data-set"]),
])
def test_help_lists_the_specified_options(command, options, capsys):
    with pytest.raises(SystemExit) as exc:
        parser().parse_args([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for option in options:
        assert option in text, option


def test_tiny_sweep_then_trace_through_the_cli(tmp_path, capsys):
    out = tmp_path / "sweep"
    args = parser().parse_args(["sweep", "--torque", "89.5", "--stiffness", "adaptive", "--direction", "backward",
                                "--omega-min", "2.2", "--omega-max", "2.3", "--step", "0.05", "--transient", "20",
                                "--record", "150", "--out", str(out), "--backend", "direct"])
    assert args.func(args) == 0
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["omega_ratio"]) for r in rows] == [2.3, 2.25, 2.2]
    trace = tmp_path / "trace.h5"
    args = parser().parse_args(["trace", "--sweep", str(out), "--omega", "2.2", "--periods", "5", "--samples", "8",
                                "--out", str(trace)])
    assert args.func(args) == 0
    assert trace.stat().st_size > 0
    assert "continued from the backward sweep point 2.2000" in capsys.readouterr().out


def test_sweep_rejects_a_missing_fmu(tmp_path):
    args = parser().parse_args(["sweep", "--torque", "89.5", "--out", str(tmp_path), "--fmu", str(tmp_path / "no.fmu")])
    with pytest.raises(ValueError, match="does not exist"):
        args.func(args)

def test_sweep_data_set_option_reaches_the_model(tmp_path):
    # 2T at 2.36 with the reversed GTE sign; period 1 there with the data-consistent sign (paper's axis, Eq. 15).
    periods = {}
    for data_set in ("paper_tables_gte", "paper_study_gte"):
        out = tmp_path / data_set
        args = parser().parse_args(["sweep", "--torque", "89.5", "--direction", "backward", "--omega-min", "2.36",
                                    "--omega-max", "2.52", "--step", "0.16", "--transient", "200", "--record", "64",
                                    "--data-set", data_set, "--out", str(out), "--backend", "direct"])
        assert args.func(args) == 0
        with open(out / "summary.csv") as fh:
            periods[data_set] = [int(r["period"]) for r in csv.DictReader(fh)][-1]
    assert periods == {"paper_tables_gte": 1, "paper_study_gte": 2}
