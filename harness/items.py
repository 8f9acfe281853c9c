"""A scorecard item (one claim of the paper against our run) and the verdict vocabulary.

* ``reproduced`` - the phenomenon is there and where the paper puts it (within the item's tolerance);
* ``shifted``    - the same phenomenon is there, elsewhere or with other values;
* ``absent``     - the phenomenon is not found (a different phenomenon elsewhere is absent too);
* ``refuted``    - the claim contradicts the model's structure (evidence given);
* ``not evaluated`` - the run cannot decide (too few grid points in the window, a precondition
  such as "Case I is chaotic" not met anywhere); the item says why.
"""
from __future__ import annotations

from dataclasses import dataclass, field

VERDICTS = ("reproduced", "shifted", "absent", "refuted", "not evaluated")


@dataclass(frozen=True)
class Item:
    """One scorecard line.

    ``paper``: the claim, with the section, figure or table it is quoted from; ``ours``: what the
    run shows (text); ``verdict``; ``value``: the numbers behind it; ``where``: the sweep or trace
    (and speed) it was evaluated on; ``tolerance``: the tolerance applied, with its numbers.
    """

    id: str
    paper: str
    ours: str
    verdict: str
    value: object = field(default=None)
    where: str | None = None
    tolerance: dict | None = None

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"`verdict` must be one of {VERDICTS}, got {self.verdict!r}")


def counts(items) -> dict:
    """Number of items per verdict."""
    return {v: sum(i.verdict == v for i in items) for v in VERDICTS}


def too_few(item_id: str, paper: str, n: int, lo: float, hi: float, where: str) -> Item:
    """The ``not evaluated`` item of a window the grid cannot see (fewer than 3 points)."""
    return Item(item_id, paper, f"not evaluated: {n} grid point(s) in [{lo:.3f}, {hi:.3f}] (3 needed)",
                "not evaluated", {"points": n}, where)


__all__ = ["Item", "VERDICTS", "counts", "too_few"]
