"""The scorecard of `sbg paper`: each claim of the paper against our run, and remarks that are not claims.

The items (:class:`harness.items.Item`) come from detectors that test what the quoted claim says:
Sec. 4.1 in :mod:`harness.claims_nominal`, Secs. 4.2-4.4 in :mod:`harness.claims_low`, Tables 1 and 3
and the hyperchaos claim in :mod:`harness.cases`; thresholds and tolerances are named once, in
:mod:`harness.regimes`. Only the paper's claims are counted; arithmetic on the paper's own numbers and
quantities the paper does not report are ``remarks`` (listed, never counted).

A chaos test (:data:`harness.regimes.ChaosTest`, e.g. a surrogate-data test) plugs in through
``chaos_test``: it decides which aperiodic sweep points are chaotic in every chaos item and in the
choice of Case I's regime-matched point (:func:`harness.regimes.case_points`).
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .cases import case_items, case_remarks
from .claims_low import low_items
from .claims_nominal import fluctuation, nominal_items
from .items import VERDICTS, Item, counts
from .regimes import ChaosTest


@dataclass(frozen=True)
class Scorecard:
    """The counted ``items`` (the paper's claims) and the ``remarks`` (not counted) of one reading."""

    items: list
    remarks: list


def score(sweeps: dict, cases: dict | None = None, chaos_test: ChaosTest | None = None) -> Scorecard:
    """Score one reading.

    ``sweeps``: by name (:func:`harness.paper.plan_jobs`); ``cases``: ``{"analyses": {case: analysis or
    None}, "matches": case_points(...), "two_xi_omega_n": float}`` (:func:`harness.paper.analyse_cases`),
    or None to score the sweeps only; ``chaos_test``: see the module docstring.
    """
    items = nominal_items(sweeps) + low_items(sweeps, chaos_test)
    remarks = []
    if cases:
        items += case_items(cases["analyses"], cases["matches"], cases["two_xi_omega_n"])
        remarks += case_remarks(cases["analyses"], cases["matches"])
    return Scorecard(items, remarks)


def _tolerance_text(t) -> str:
    return ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in t.items()) if t else ""


def to_markdown(card: dict, header: str = "") -> str:
    """One reading: the counted items (with where and tolerance), their counts, then the remarks."""
    lines = [header, "", "| item | paper | our run | where | tolerance | verdict |", "|---|---|---|---|---|---|"]
    lines += [f"| {i.id} | {i.paper} | {i.ours} | {i.where or ''} | {_tolerance_text(i.tolerance)} | **{i.verdict}** |"
              for i in card["items"]]
    lines += ["", ", ".join(f"{v}: {n}" for v, n in counts(card["items"]).items())]
    if card.get("remarks"):
        lines += ["", "Remarks (not claims of the paper; not counted):", ""]
        lines += [f"* `{i.id}`: {i.paper} -- {i.ours} (**{i.verdict}**)" for i in card["remarks"]]
    return "\n".join(lines) + "\n"


def side_by_side(readings: dict) -> str:
    """Plain-text table: one row per item id, one verdict column per reading."""
    names = list(readings)
    ids = list(dict.fromkeys(i.id for r in readings.values() for i in r["items"]))
    by = {n: {i.id: i.verdict for i in readings[n]["items"]} for n in names}
    width = max(len(x) for x in ids) + 2
    out = ["item".ljust(width) + "".join(n.ljust(22) for n in names)]
    out += [x.ljust(width) + "".join(by[n].get(x, "-").ljust(22) for n in names) for x in ids]
    out += ["", "counts".ljust(width) + "".join(
        (" ".join(f"{v[:4]} {c}" for v, c in counts(readings[n]["items"]).items())).ljust(22) for n in names)]
    return "\n".join(out)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def _item_json(i: Item) -> dict:
    doc = {"id": i.id, "verdict": i.verdict, "paper": i.paper, "ours": i.ours, "value": i.value}
    doc.update({k: getattr(i, k) for k in ("where", "tolerance") if getattr(i, k) is not None})
    return _jsonable(doc)


def to_json(readings: dict) -> dict:
    """``{"readings": {NAME: {"omega_n", "parameters", "items": [{id, verdict, paper, ours, value[, where]
    [, tolerance]}], "remarks": [same]}}}``; only ``items`` are counted."""
    doc = {}
    for name, r in readings.items():
        doc[name] = {"omega_n": _jsonable(r["omega_n"]), "parameters": _jsonable(r["parameters"]),
                     "items": [_item_json(i) for i in r["items"]],
                     "remarks": [_item_json(i) for i in r.get("remarks", [])]}
    return {"readings": doc}


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write(readings: dict, folder, header: str = "") -> tuple[Path, Path]:
    """``scorecard.md`` (one table per reading) and ``scorecard.json`` (:func:`to_json`) into ``folder``."""
    folder = Path(folder)
    md, js = folder / "scorecard.md", folder / "scorecard.json"
    parts = [header] + [to_markdown(r, f"## Reading `{n}` (omega_n: {r['omega_n']} rad/s)")
                        for n, r in readings.items()]
    _write_atomic(md, "\n\n".join(parts))
    _write_atomic(js, json.dumps(to_json(readings), indent=1))
    return md, js


def to_text(card: dict) -> str:
    """Plain-text scorecard of one reading for the terminal (items, then remarks)."""
    out = [f"[{i.verdict:>13}] {i.id}\n    paper: {i.paper}\n    ours:  {i.ours}"
           + (f"\n    where: {i.where}" if i.where else "") for i in card["items"]]
    out += [f"[remark] {i.id}\n    {i.paper}\n    {i.ours}" for i in card.get("remarks", [])]
    return "\n".join(out)


__all__ = ["Item", "Scorecard", "VERDICTS", "counts", "fluctuation", "score", "side_by_side", "to_json",
           "to_markdown", "to_text", "write"]
