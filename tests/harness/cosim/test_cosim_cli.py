"""``sbg cosim --out DIR``: registers on a subparsers object and writes its files."""
import argparse
import json

from sbg import cosim as cli


def test_cosim_cli_runs_the_example_and_writes_plots_and_summary(tmp_path):
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["cosim", "--out", str(tmp_path), "--engine", "ecospy", "--stop-time", "0.01"])
    assert args.func(args) == 0
    for name in ("drivetrain.ssp", "drivetrain_runup.ssp", "steady.csv", "steady.png", "summary.json"):
        assert (tmp_path / name).is_file(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["step"] == 2e-5
    assert not list(tmp_path.glob(".*partial*"))
