"""``sbg continue``: argument registration, files written, metadata consistent with the branch."""
from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from sbg import continuation as cli


def _parse(argv):
    parser = argparse.ArgumentParser(prog="sbg")
    cli.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_continue_writes_branches_metadata_and_figure(tmp_path):
    out = tmp_path / "run"
    args = _parse(["continue", "--stiffness", "average", "--torque", "89.5", "--omega-start", "2.14",
                   "--omega-end", "2.08", "--cascade", "1", "--max-points", "60", "--sweep-points", "3",
                   "--damping-ratio", "0.05",
                   "--out", str(out)])
    assert args.func is cli.run
    assert cli.run(args) == 0
    meta = json.loads((out / "continuation.json").read_text())
    data = np.load(out / "branches.npz")
    assert data["branch0_z"].shape == (data["branch0_ratio"].size, 2)
    assert data["sweep_poincare"].shape == (3, 32, 2)
    pds = [b for b in meta["bifurcations"] if b["kind"] == "period_doubling" and b["period_n"] == 1]
    assert len(pds) == 1 and 2.08 < pds[0]["ratio"] < 2.14
    assert (out / "continuation.png").stat().st_size > 10_000
    assert not list(out.glob("*.tmp"))


def test_continue_rejects_equal_speeds_by_name(tmp_path):
    args = _parse(["continue", "--omega-start", "2.0", "--omega-end", "2.0", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="omega-start"):
        cli.run(args)


def test_continue_in_torque_locates_the_flip_with_multiplier_minus_one(tmp_path):
    out = tmp_path / "torque"
    args = _parse(["continue", "--stiffness", "adaptive", "--torque", "150", "--torque-end", "140",
                   "--omega-start", "2.46", "--cascade", "0", "--max-points", "40", "--damping-ratio", "0.05",
                   "--out", str(out)])
    assert cli.run(args) == 0
    meta = json.loads((out / "continuation.json").read_text())
    assert meta["parameter"] == "torque"
    pds = [b for b in meta["bifurcations"] if b["kind"] == "period_doubling"]
    assert len(pds) == 1
    assert 140.0 < pds[0]["torque"] < 150.0 and pds[0]["ratio"] == pytest.approx(2.46)
    mu = np.array(pds[0]["multipliers_re"]) + 1j * np.array(pds[0]["multipliers_im"])
    assert np.min(np.abs(mu + 1.0)) < 1e-7
