"""Progress bars: the usual tqdm bar on a terminal, plain lines in a log file or a pipe."""
import io

from harness.parallel import progress_bar


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_to_a_non_terminal_is_plain_lines_without_carriage_returns():
    out = io.StringIO()
    with progress_bar(stream=out, total=50, desc="sweep", unit="pt") as bar:
        for _ in range(50):
            bar.update(1)
    text = out.getvalue()
    assert "\r" not in text and "\x1b" not in text
    lines = text.splitlines()
    assert lines[0].startswith("sweep:   0%") and lines[-1].startswith("sweep: 100%") and "50/50" in lines[-1]
    assert len(lines) <= 3  # at most one line per interval, plus the first and the last


def test_progress_to_a_terminal_keeps_the_redrawn_bar():
    out = _Terminal()
    with progress_bar(stream=out, total=3, desc="sweep", mininterval=0) as bar:
        for _ in range(3):
            bar.update(1)
    assert "\r" in out.getvalue()
