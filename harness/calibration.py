"""Calibration of the parameters the paper does not give: half backlash b and damping ratio xi.

Physical ranges (stated before looking at any result):

* b: AGMA-typical normal backlash for 5 diametral pitch is 0.004-0.008 in,
  i.e. a half backlash of about 50-100 um; we scan 25-100 um.
* xi: typical gear-mesh damping ratios 0.02-0.1.
* inertias: in prescribed-speed mode (the paper's SDOF model, Eq. 13) only
  m_eq enters, and m_eq is fixed by omega_n(179.04 N m) = sqrt(K0 / m_eq) =
  19714 rad/s (the paper's definition, Eq. 15) with K0 from Tables 8-9.

The second part (:func:`run_search`, ``sbg calibrate``) identifies these values
and the two modelling options for the paper's reading by the objective of
docs/calibration.md §5 (:func:`objective`).

A calibration is a grid of sweeps (same speeds, transients and records),
scored against the paper's qualitative picture with the fixed criteria of
:mod:`harness.regimes`; the figures show what each parameter does.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sbg_fmu import Model

from . import figures as F
from .spec import ModelSpec, model_config
from .parallel import run_sweeps
from .regimes import BACKSIDE_MIN, LOW_TORQUE, NOMINAL_TORQUE, doublings, intervals
from .rounding import first_doubling
from .sweep import SweepResult, SweepSpec

B_VALUES = (25e-6, 50e-6, 75e-6, 100e-6)
XI_VALUES = (0.02, 0.05, 0.1)


@dataclass(frozen=True)
class Grid:
    """A calibration grid: the sweep template and the values of b [m] and xi [-]."""

    template: SweepSpec
    half_backlash: tuple = B_VALUES
    damping_ratio: tuple = XI_VALUES

    def jobs(self, out: Path):
        """``[(spec, folder), ...]`` for every (b, xi)."""
        jobs = []
        for b in self.half_backlash:
            for xi in self.damping_ratio:
                model = replace(self.template.model, half_backlash=b, damping_ratio=xi)
                folder = Path(out) / f"b{b * 1e6:05.1f}um_xi{xi:.3f}"
                jobs.append((replace(self.template, model=model), folder))
        return jobs


def run_grid(grid: Grid, out, workers: int | None = None, scheduler=None) -> dict:
    """Run every sweep of ``grid`` into ``out``; return ``{(b, xi): SweepResult}``."""
    jobs = grid.jobs(Path(out))
    results = run_sweeps(jobs, workers=workers, scheduler=scheduler)
    return {(s.model.half_backlash, s.model.damping_ratio): r for (s, _), r in zip(jobs, results)}


def low_torque_zoom(backend: str = "direct", fmu_path=None, step: float = 0.01, transient: int = 1000,
                    record: int = 200) -> SweepSpec:
    """The paper's Fig. 18-a setting: adaptive MS, T_m = 89.5 N m, backward over [1.8, 2.8]."""
    return SweepSpec(ModelSpec(torque=LOW_TORQUE, stiffness="adaptive", backend=backend, fmu_path=fmu_path),
                     "backward", 1.8, 2.8, step, transient, record)


def grids(backend: str = "direct", fmu_path=None) -> dict:
    """The calibration grids of docs/calibration.md, by folder name.

    * ``zoom89``: adaptive MS, 89.5 N m, backward over [1.8, 2.8] (step 0.01),
      b in :data:`B_VALUES` x xi in :data:`XI_VALUES` - what b and xi do to the
      paper's low-torque window;
    * ``back179_forward`` / ``back179_backward``: average MS, 179.04 N m over
      [0.35, 0.65] (step 0.005), b in (25, 50, 100) um x xi in (0.02, 0.05) -
      where backside contact (the paper's 0.463-0.495 hardening branch) needs b;
    * ``wide89_backward`` / ``wide89_forward``: the ``zoom89`` setting over [1.4, 2.8],
      b in (50, 100) um x xi in (0.02, 0.03) - how far the 2T branch reaches, hysteresis;
    * ``xi001``: the same, backward, b = 50 um, xi = 0.01 (below the range, for orientation).
    """
    nominal = SweepSpec(ModelSpec(torque=NOMINAL_TORQUE, stiffness="average", backend=backend, fmu_path=fmu_path),
                        "forward", 0.35, 0.65, 0.005, 1000, 200)

    def wide(direction):
        return replace(low_torque_zoom(backend, fmu_path, step=0.01), omega_min=1.4, direction=direction)

    return {"zoom89": Grid(low_torque_zoom(backend, fmu_path, step=0.01)),
            "back179_forward": Grid(nominal, (25e-6, 50e-6, 100e-6), (0.02, 0.05)),
            "back179_backward": Grid(replace(nominal, direction="backward"), (25e-6, 50e-6, 100e-6), (0.02, 0.05)),
            **{f"wide89_{d}": Grid(wide(d), (50e-6, 100e-6), (0.02, 0.03)) for d in ("backward", "forward")},
            "xi001": Grid(wide("backward"), (50e-6,), (0.01,))}


def run_calibration(out, workers: int | None = None, scheduler=None, backend: str = "direct",
                    fmu_path=None) -> dict:
    """Run every grid of :func:`grids` into ``out/<name>``; return ``{name: {(b, xi): SweepResult}}``."""
    return {name: run_grid(g, Path(out) / name, workers, scheduler) for name, g in grids(backend, fmu_path).items()}


def write_calibration_figures(results: dict, folder) -> list[Path]:
    """Small-multiple figures of :func:`run_calibration` results (PNG + PDF)."""
    paths = []
    for name, res in results.items():
        title = {"zoom89": "adaptive MS, 89.5 N m, backward: Poincare lambda_bar by regime",
                 "back179_forward": "average MS, 179.04 N m, forward: RMS lambda_bar",
                 "back179_backward": "average MS, 179.04 N m, backward: RMS lambda_bar",
                 "wide89_backward": "adaptive MS, 89.5 N m, backward over [1.4, 2.8]",
                 "wide89_forward": "adaptive MS, 89.5 N m, forward over [1.4, 2.8]",
                 "xi001": "adaptive MS, 89.5 N m, backward, xi = 0.01 (outside the range)"}.get(name, name)
        fig = F.grid_bifurcations(res, title=title, rms=name.startswith("back"))
        paths += F.save(fig, folder, f"calibration_{name}", dpi=80)
    return paths


# --- Identification of the paper reading's unstated values (docs/calibration.md §5) -------------------

SEARCH_B = (25e-6, 50e-6, 75e-6, 100e-6)
SEARCH_XI = (0.01, 0.02, 0.035, 0.05, 0.1)
SEARCH_DAMPING_ON = ("dte_rate", "relative_rate")
SEARCH_GTE_MEAN = ("removed", "kept")
PAPER_FIRST_DOUBLING = 2.55
PAPER_CHAOS = ((2.20, 2.49), (1.90, 2.03))
PAPER_WINDOW = (2.03, 2.20)
PAPER_CASCADE = (2.1025, 2.0475, 2.036)
MISSING_DOUBLING, MISSING_CASCADE_POINT = 0.5, 0.2
CASE_I_PENALTY, CASE_II_PENALTY = 0.1, 0.05


SEARCH_LOAD_FACTOR = (1.0,)
LOAD_FACTOR_READINGS = {"1/a": 1.321, "1/cos(beta)": 1.221}
"""The adaptive law's load factor s of the two readings of the paper (hypothesis, :class:`sbg_fmu.ModelConfig`)."""


@dataclass(frozen=True)
class Candidate:
    """One combination of the values the paper does not state (b [m], xi [-], damping term, GTE mean), and the
    adaptive law's load factor s (hypothesis; 1 is the model)."""

    half_backlash: float
    damping_ratio: float
    damping_on: str = "dte_rate"
    gte_mean: str = "removed"
    load_factor: float = 1.0

    @property
    def key(self) -> str:
        key = f"b{self.half_backlash * 1e6:05.1f}um_xi{self.damping_ratio:.3f}_{self.damping_on}_{self.gte_mean}"
        return key if self.load_factor == 1.0 else f"{key}_s{self.load_factor:.3f}"


def candidates(b=SEARCH_B, xi=SEARCH_XI, damping_on=SEARCH_DAMPING_ON, gte_mean=SEARCH_GTE_MEAN,
               load_factor=SEARCH_LOAD_FACTOR) -> list[Candidate]:
    """Every combination, in a fixed order."""
    return [Candidate(bb, x, d, g, s) for bb in b for x in xi for d in damping_on for g in gte_mean
            for s in load_factor]


def _covered(chaos, lo, hi) -> float:
    """Length of [lo, hi] covered by the intervals ``chaos`` (each widened by half a grid step outside)."""
    return float(sum(max(0.0, min(hi, b) - max(lo, a)) for a, b in chaos))


def objective(result: SweepResult) -> tuple[float, dict]:
    """``(J, terms)`` of a backward low-torque sweep against the paper's located points (docs §5)."""
    r, per, reg = result.column("omega_ratio"), result.column("period"), result.column("regime")
    h = result.spec.step
    dbl = doublings(r, per)
    first = next((a for a, n, _ in dbl if n == 1), None)
    terms = {"first_doubling": abs(first - PAPER_FIRST_DOUBLING) if first is not None else MISSING_DOUBLING}
    chaos = [(a - h / 2, b + h / 2) for a, b in intervals(r, reg == "chaotic", h)]
    for name, (lo, hi) in zip(("chaos_A", "chaos_B"), PAPER_CHAOS):
        terms[name] = (hi - lo) - _covered(chaos, lo, hi)
    terms["window"] = _covered(chaos, *PAPER_WINDOW)
    casc = [a for a, n, _ in dbl if n >= 2][:3]
    terms["cascade"] = sum(abs(a - p) for a, p in zip(casc, PAPER_CASCADE)) + MISSING_CASCADE_POINT * (3 - len(casc))
    i1, i2 = int(np.argmin(np.abs(r - 2.34))), int(np.argmin(np.abs(r - 2.09)))
    terms["case_I"] = 0.0 if reg[i1] == "chaotic" else CASE_I_PENALTY
    terms["case_II"] = (CASE_II_PENALTY * (per[i2] != 8)
                        + CASE_II_PENALTY * (result.points[i2].backside_fraction <= BACKSIDE_MIN))
    terms = {k: float(v) for k, v in terms.items()}
    located = {"first_doubling": first, "cascade": casc, "chaos": [(float(a), float(b)) for a, b in chaos]}
    return float(sum(terms.values())), {"terms": terms, "located": located}


def search_spec(c: Candidate, data_set: str = "paper_study_gte", step: float = 0.01, transient: int = 500,
                record: int = 200, omega=(1.8, 2.8), torque: float = LOW_TORQUE) -> SweepSpec:
    """The backward adaptive-MS sweep of one candidate (direct backend)."""
    model = ModelSpec(torque=torque, stiffness="adaptive", data_set=data_set, backend="direct",
                      half_backlash=c.half_backlash, damping_ratio=c.damping_ratio, damping_on=c.damping_on,
                      gte_mean=c.gte_mean, load_factor=c.load_factor)
    return SweepSpec(model, "backward", omega[0], omega[1], step, transient, record)


def _feasible(spec: SweepSpec) -> str | None:
    """None, or the model's refusal (e.g. the flanks' GTE overlapping the clearance)."""
    try:
        Model(model_config(spec.model), torque=spec.model.torque)
    except ValueError as exc:
        return str(exc)
    return None


def run_search(out, cands, workers: int | None = None, **spec_kw) -> list[dict]:
    """Sweep every candidate (cached in ``out/<key>``, resumable), score it; rows sorted by J (best first).

    Writes ``out/ranking.json`` atomically. Infeasible candidates get ``J = None`` and their reason.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, jobs = [], []
    for c in cands:
        spec = search_spec(c, **spec_kw)
        reason = _feasible(spec)
        rows.append({"candidate": c, "key": c.key, "J": None, "infeasible": reason})
        if reason is None:
            jobs.append((len(rows) - 1, spec))
    results = run_sweeps([(s, out / rows[i]["key"]) for i, s in jobs], workers=workers)
    for (i, _), res in zip(jobs, results):
        rows[i]["J"], detail = objective(res)
        rows[i].update(detail)
    rows.sort(key=lambda row: (row["J"] is None, row["J"] if row["J"] is not None else 0.0, row["key"]))
    doc = [{**{k: v for k, v in row.items() if k != "candidate"}, "candidate": row["candidate"].__dict__}
           for row in rows]
    tmp = out / f".ranking.json.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(doc, indent=1, default=float))
    os.replace(tmp, out / "ranking.json")
    return rows


def continuation_first_doubling(c: Candidate, data_set: str = "paper_study_gte", start: float = 2.8,
                                end: float = 2.0, torque: float = LOW_TORQUE) -> float | None:
    """First period doubling of the period-1 branch followed down from ``start`` (None if none), by its
    Floquet multiplier (:func:`harness.rounding.first_doubling`)."""
    return first_doubling(search_spec(c, data_set, torque=torque).model, start=start, end=end)


def ranking_table(rows, limit: int | None = None) -> str:
    """Markdown table of a ranking (best first)."""
    lines = ["| rank | b [um] | xi | damping on | GTE mean | s | J | first doubling | chaos A / B uncovered | cascade |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for k, row in enumerate(rows[:limit], 1):
        c = row["candidate"]
        head = (f"| {k} | {c.half_backlash * 1e6:.0f} | {c.damping_ratio:g} | {c.damping_on} | {c.gte_mean} |"
                f" {c.load_factor:g} |")
        if row["J"] is None:
            lines.append(head + f" infeasible | {row['infeasible'][:60]} | | |")
            continue
        t, loc = row["terms"], row["located"]
        fd = f"{loc['first_doubling']:.4f}" if loc["first_doubling"] is not None else "none"
        lines.append(head + f" {row['J']:.3f} | {fd} | {t['chaos_A']:.2f} / {t['chaos_B']:.2f} |"
                     f" {', '.join(f'{a:.4f}' for a in loc['cascade']) or 'none'} |")
    return "\n".join(lines)


def landscape_figure(rows):
    """J over (xi, b), one panel per (damping term, GTE mean); infeasible cells blank."""
    ok = [r for r in rows if r["J"] is not None]
    panels = sorted({(r["candidate"].damping_on, r["candidate"].gte_mean) for r in rows})
    bs = sorted({r["candidate"].half_backlash for r in rows})
    xis = sorted({r["candidate"].damping_ratio for r in rows})
    vmax = max([r["J"] for r in ok] or [1.0])
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.2), squeeze=False)
    for ax, (d, g) in zip(axes[0], panels):
        grid = np.full((len(bs), len(xis)), np.nan)
        for r in ok:
            c = r["candidate"]
            if (c.damping_on, c.gte_mean) == (d, g):
                grid[bs.index(c.half_backlash), xis.index(c.damping_ratio)] = r["J"]
        im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0.0, vmax=vmax, cmap="viridis_r")
        ax.set_xticks(range(len(xis)), [f"{x:g}" for x in xis], fontsize=7)
        ax.set_yticks(range(len(bs)), [f"{b * 1e6:.0f}" for b in bs], fontsize=7)
        ax.set(xlabel="xi", ylabel="b [um]", title=f"damping on {d}, GTE mean {g}")
        ax.title.set_fontsize(8)
    fig.colorbar(im, ax=axes[0].tolist(), label="J [omega_m/omega_n]")
    return fig
