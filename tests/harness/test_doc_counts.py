"""The scorecard counts the README and docs/paper_study.md quote are those of the committed scorecards.

docs/scorecards/<study>.json is `sbg paper`'s scorecard.json of the run the docs describe (the
command is in docs/paper_study.md). A count statement in the docs has one form,
"`READING` (STUDY): R reproduced, S shifted, A absent, F refuted, N not evaluated", so this test finds
every one; a free-form count ("7 of 36 claims reproduced") is refused, as it could go stale unseen.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from harness.items import VERDICTS

ROOT = Path(__file__).resolve().parents[2]
DOCS = (ROOT / "README.md", ROOT / "docs" / "paper_study.md")
SCORECARDS = ROOT / "docs" / "scorecards"
STATEMENT = re.compile(r"`(\w+)` \(([\w.]+)\): (\d+) reproduced, (\d+) shifted, (\d+) absent, (\d+) refuted,"
                       r" (\d+) not evaluated")
FREE_FORM = re.compile(r"\d+ of \d+ claims")


def _counts(study: str) -> dict:
    doc = json.loads((SCORECARDS / f"{study}.json").read_text())
    return {name: tuple(sum(i["verdict"] == v for i in r["items"]) for v in VERDICTS)
            for name, r in doc["readings"].items()}


def _statements(path: Path) -> list:
    text = " ".join(path.read_text().split())  # a statement may wrap across lines
    return [(m.group(1), m.group(2), tuple(int(g) for g in m.groups()[2:])) for m in STATEMENT.finditer(text)]


def test_the_scan_reads_a_wrapped_statement():
    text = "x `paper_study_gte` (full): 1 reproduced, 2\n  shifted, 3 absent, 4 refuted, 5 not evaluated y"
    assert STATEMENT.search(" ".join(text.split())).groups() == ("paper_study_gte", "full", "1", "2", "3", "4", "5")


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_count_the_doc_quotes_is_the_committed_scorecards(path):
    statements = _statements(path)
    assert statements, f"{path.name} quotes no scorecard counts"
    for reading, study, numbers in statements:
        assert (SCORECARDS / f"{study}.json").exists(), f"{path.name} quotes a {study} study with no scorecard"
        assert _counts(study)[reading] == numbers, f"{path.name}: {reading} ({study})"
    assert not FREE_FORM.search(" ".join(path.read_text().split())), f"{path.name}: a free-form count"


def test_both_docs_quote_every_reading_of_the_full_study():
    readings = set(_counts("full"))
    for path in DOCS:
        assert {r for r, study, _ in _statements(path) if study == "full"} == readings, path.name
