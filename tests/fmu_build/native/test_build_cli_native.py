"""``sbg build --native`` with build constants: another data set, its start values, the same numbers as
sbg_fmu.Model of that data set, and the constant refused at another value."""
from __future__ import annotations

import argparse

from fmpy import extract, read_model_description

from native_fmus import twin, twin_outputs
from sbg.build import add_parser
from sbg_fmi.driver import Driver

NAMES = ("DTE", "DMT", "contact", "step_rms_DTE_bar", "omega_n")


def test_a_build_for_another_data_set_runs_that_data_set_and_refuses_another(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["build", "--native", "--out", str(tmp_path), "--data-set", "kahraman_singh"])
    assert args.func(args) == 0
    printed = capsys.readouterr().out
    assert printed.count("fmpy.validate_fmu: 0 problem(s)") == 2 and printed.count("fmutool -check: passed") == 2
    unzipdir = extract(str(tmp_path / "SBGMeshNative.fmu"), str(tmp_path / "unzipped"))
    starts = {v.name: v.start for v in read_model_description(unzipdir).modelVariables}
    assert starts["data_set"] == "kahraman_singh" and float(starts["damping_ratio"]) == 0.05
    fmu = Driver(unzipdir, {"T_m": 150.0})
    refused = fmu.set(data_set="paper_tables_gte")  # after initialization: refused as a fixed parameter
    period = 60.0 / (12 * 15688.0)
    rows = []
    for _ in range(10):
        assert fmu.do_step(period / 2) == 0, fmu.messages
        rows.append(fmu.get(*NAMES[:-1]))
    omega_n = fmu.get("omega_n")["omega_n"]
    fmu.free()
    model = twin({"data_set": "kahraman_singh", "T_m": 150.0})
    expected = []
    for _ in range(10):
        model.advance(period / 2)
        expected.append(twin_outputs(model, NAMES[:-1]))
    assert rows == expected and omega_n == model.gear.omega_n
    assert refused == 3
    other = Driver(unzipdir, {"data_set": "paper_tables_gte"})
    assert other.init_status == 3 and "--data-set" in other.errors()[-1]
    other.free()
