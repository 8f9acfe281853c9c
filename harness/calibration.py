"""Calibration of the parameters the paper does not give: half backlash b and damping ratio xi.

Physical ranges (stated before looking at any result):

* b: AGMA-typical normal backlash for 5 diametral pitch is 0.004-0.008 in,
  i.e. a half backlash of about 50-100 um; we scan 25-100 um.
* xi: typical gear-mesh damping ratios 0.02-0.1.
* inertias: in prescribed-speed mode (the paper's SDOF model, Eq. 13) only
  m_eq enters, and m_eq is fixed by omega_n = sqrt(K0 / m_eq) = 19714 rad/s
  (the paper's definition) with K0 from Tables 8-9: the inertias are not free.

A calibration is a grid of sweeps (same speeds, transients and records),
scored against the paper's qualitative picture with fixed criteria
(:func:`window_features`); the figures show what each parameter does.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .backend import ModelSpec
from .parallel import run_sweeps
from .store import read_sweep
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
        from dataclasses import replace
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


def load_grid(grid: Grid, out) -> dict:
    """Read a grid written by :func:`run_grid`."""
    return {(s.model.half_backlash, s.model.damping_ratio): read_sweep(f) for s, f in grid.jobs(Path(out))}


def intervals(ratios: np.ndarray, mask: np.ndarray, step: float) -> list[tuple[float, float]]:
    """Maximal runs of consecutive grid points where ``mask`` holds, as ``(low, high)``."""
    order = np.argsort(ratios)
    r, m = ratios[order], mask[order]
    runs, start = [], None
    for i, flag in enumerate(m):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == len(m) - 1 or r[i + 1] - r[i] > 1.5 * step):
            end = i if flag else i - 1
            runs.append((float(r[start]), float(r[end])))
            start = None
    return runs


def window_features(result: SweepResult) -> dict:
    """What a sweep shows, by fixed criteria (the same in calibration and scorecard).

    * ``nT``: for each n seen, the intervals of points classified nT;
    * ``aperiodic``: intervals of points with period 0 (chaotic, quasi-periodic
      or unresolved), ``chaotic`` those classified chaotic;
    * ``separation``: intervals with tooth separation > 1 % of the time;
    * ``backside``: intervals with backside contact > 0.1 % of the time.
    """
    ratios = result.column("omega_ratio")
    step = result.spec.step
    period = result.column("period")
    regime = result.column("regime")
    out = {"nT": {}}
    for n in sorted(set(int(p) for p in period if p > 0)):
        out["nT"][n] = intervals(ratios, period == n, step)
    out["aperiodic"] = intervals(ratios, period == 0, step)
    out["chaotic"] = intervals(ratios, regime == "chaotic", step)
    out["separation"] = intervals(ratios, result.column("separation_fraction") > 0.01, step)
    out["backside"] = intervals(ratios, result.column("backside_fraction") > 0.001, step)
    return out


def grid_table(results: dict) -> str:
    """Markdown table of :func:`window_features` for every grid cell."""
    lines = ["| b [um] | xi | periods seen (n: first interval) | aperiodic intervals | chaotic intervals |",
             "|---|---|---|---|---|"]
    for (b, xi), r in sorted(results.items()):
        f = window_features(r)
        nt = ", ".join(f"{n}T: {iv[0][0]:.3f}-{iv[0][1]:.3f}" for n, iv in f["nT"].items() if n > 1) or "1T only"
        ap = ", ".join(f"{a:.3f}-{c:.3f}" for a, c in f["aperiodic"]) or "none"
        ch = ", ".join(f"{a:.3f}-{c:.3f}" for a, c in f["chaotic"]) or "none"
        lines.append(f"| {b * 1e6:.0f} | {xi:.3f} | {nt} | {ap} | {ch} |")
    return "\n".join(lines)


def write_features(results: dict, path) -> Path:
    """JSON of :func:`window_features` per cell (for the docs)."""
    doc = {f"b={b * 1e6:.0f}um xi={xi:.3f}": window_features(r) for (b, xi), r in sorted(results.items())}
    Path(path).write_text(json.dumps(doc, indent=1, default=str))
    return Path(path)


def low_torque_zoom(backend: str = "direct", fmu_path=None, step: float = 0.01, transient: int = 1000,
                    record: int = 200) -> SweepSpec:
    """The paper's Fig. 18-a setting: adaptive MS, T_m = 89.5 N m, backward over [1.8, 2.8]."""
    return SweepSpec(ModelSpec(torque=89.5, stiffness="adaptive", backend=backend, fmu_path=fmu_path),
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
    from dataclasses import replace
    nominal = SweepSpec(ModelSpec(torque=179.04, stiffness="average", backend=backend, fmu_path=fmu_path),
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
    from . import figures as F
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
