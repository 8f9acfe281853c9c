"""The sbg command line: help, the run subcommand, errors as messages."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sbg.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[2]


def test_help_lists_every_registered_subcommand(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for action in build_parser()._subparsers._group_actions:
        for name in action.choices:
            assert name in out


def test_run_prints_the_steady_state_and_writes_the_figure(tmp_path, capsys):
    code = main(["run", "--omega-ratio", "1.5", "--transient", "50", "--periods", "2", "--samples", "16",
                 "--out", str(tmp_path)])
    assert code == 0
    out = capsys.readouterr().out
    assert "RMS(lambda/b)" in out and "mean DMT" in out
    figure = tmp_path / "dte_time_history.png"
    assert figure.stat().st_size > 1000


def test_bad_argument_values_give_a_message_not_a_traceback(tmp_path, capsys):
    code = main(["run", "--omega-ratio", "-1", "--out", str(tmp_path)])
    assert code == 2
    assert "error: `ratio` must be > 0" in capsys.readouterr().err


def test_every_command_name_is_registered_by_the_module_it_maps_to():
    for name in COMMANDS:
        parser = build_parser(name)
        choices = parser._subparsers._group_actions[0].choices
        assert name in choices
    full = build_parser()._subparsers._group_actions[0].choices
    assert list(full) == list(COMMANDS)


def test_analyze_loads_neither_the_model_nor_the_fmi_stack(tmp_path):
    # `sbg analyze` imports its own module alone: about 65 MB less than every subcommand's.
    data = tmp_path / "x.npy"
    np.save(data, np.sin(0.37 * np.arange(2000)) + 0.01 * np.random.default_rng(0).normal(size=2000))
    script = ("import sys; from sbg.cli import main; code = main(['analyze', '--only', 'zero_one', "
              f"{str(data)!r}]); print(code, sorted({{m.split('.')[0] for m in sys.modules}} & "
              "{'sbg_fmu', 'sbg_fmi', 'fmpy', 'fmu_build', 'pythonfmu', 'fmiglue'}), "
              "sorted(m for m in sys.modules if m.startswith('sbg.')))")
    out = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    assert out == "0 [] ['sbg.analyze', 'sbg.cli']"


def test_help_before_a_command_name_lists_every_command(capsys):
    with pytest.raises(SystemExit):
        main(["-h", "analyze"])
    out = capsys.readouterr().out
    assert "atlas" in out and "cosim" in out and "analyze" in out
