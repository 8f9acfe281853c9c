"""The sbg command line: help, the run subcommand, errors as messages."""
import pytest

from sbg.cli import build_parser, main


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
