"""How far the rounding of Tables 8-9 moves the first period doubling: a Monte Carlo over the last digit.

The paper prints each polynomial coefficient with two significant figures. A coefficient printed
``-2.1e-06`` is any value in ``[-2.15e-06, -2.05e-06)``; each sample draws every coefficient of
both tables uniformly within half a unit of its last printed digit (row 21 kept equal to row 1),
rebuilds the model (its omega_n too: the axis moves with the tables, as the paper's would) and
locates the first doubling of the period-1 orbit by its Floquet multiplier
(:func:`first_doubling`). The spread of these locations is the location tolerance of the
scorecard (:data:`harness.regimes.ROUNDING_SPREAD`); docs/calibration.md §6 gives the run.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sbg_fmu import Model, datasets
from sbg_fmu.simulate import run_at_speed

from .spec import ModelSpec, model_config
from .continuation import PeriodMap
from .continuation.shooting import ConvergenceError, shoot
from .regimes import LOW_TORQUE

SIGNIFICANT = 2
"""Significant figures of the printed coefficients (Tables 8-9)."""
COLUMNS = datasets.POLY_COLUMNS


def last_digit_unit(values: np.ndarray, significant: int = SIGNIFICANT) -> np.ndarray:
    """The unit of the last printed digit of each value (0 for 0): ``10**(floor(log10|x|) - significant + 1)``."""
    v = np.abs(np.asarray(values, dtype=float))
    out = np.zeros_like(v)
    nz = v > 0
    out[nz] = 10.0 ** (np.floor(np.log10(v[nz])) - significant + 1)
    return out


def perturbed(table: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``table`` with every entry moved uniformly within half a unit of its last printed digit."""
    return table + rng.uniform(-0.5, 0.5, table.shape) * last_digit_unit(table)


def _write_csv(path: Path, table: np.ndarray, source: str) -> None:
    rows = np.vstack([table, table[:1]])
    lines = [f"# {source}", ",".join(COLUMNS)]
    lines += [",".join([str(i + 1)] + [repr(float(x)) for x in row]) for i, row in enumerate(rows)]
    path.write_text("\n".join(lines) + "\n")


def write_sample(base: str, folder, rng: np.random.Generator) -> Path:
    """A copy of data set ``base`` in ``folder`` with both tables perturbed (:func:`perturbed`)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    data = datasets.load(base)
    meta = json.loads((datasets.resolve(base) / "parameters.json").read_text())
    meta["name"] = f"{meta.get('name', base)}_rounding_sample"
    meta["mesh"] = {**meta["mesh"], "forward": "forward.csv", "reverse": "reverse.csv"}
    for name, table in (("forward", data.forward), ("reverse", data.reverse)):
        _write_csv(folder / f"{name}.csv", perturbed(table, rng), f"{base} {name} table, last digit perturbed")
    (folder / "parameters.json").write_text(json.dumps(meta, indent=1))
    return folder


def first_doubling(spec: ModelSpec, start: float = 2.8, end: float = 2.2, step: float = 0.02,
                   resolution: float = 1e-4) -> float | None:
    """First period doubling [omega_m/omega_n] of the period-1 orbit followed down from ``start``.

    The orbit is shot (Newton on the stroboscopic map) at ``start`` from a settled run, then at
    ``start - k step`` from the previous fixed point; where the most negative real Floquet
    multiplier first passes -1 the crossing is bisected to ``resolution``. None if it never does
    down to ``end`` (or the orbit is lost: a fold).
    """
    model = Model(model_config(spec), torque=spec.torque)
    pmap = PeriodMap(model)
    run = run_at_speed(model, start, transient=2000, record=1)

    def lowest(z, ratio):
        orbit = shoot(pmap, z, 1, ratio=ratio, torque=spec.torque)
        return orbit.z, float(min(m.real for m in orbit.multipliers if abs(m.imag) < 1e-12) if
                              any(abs(m.imag) < 1e-12 for m in orbit.multipliers) else 0.0)

    try:
        z, mu = lowest(run.poincare[-1][:2], start)
        hi = start
        for k in range(1, int(round((start - end) / step)) + 1):
            lo = start - k * step
            z_lo, mu_lo = lowest(z, lo)
            if mu_lo < -1.0:
                while hi - lo > resolution:
                    mid = 0.5 * (lo + hi)
                    z_mid, mu_mid = lowest(z, mid)
                    if mu_mid < -1.0:
                        lo = mid
                    else:
                        hi, z = mid, z_mid
                return 0.5 * (lo + hi)
            z, hi = z_lo, lo
    except ConvergenceError:
        return None
    return None


@dataclass(frozen=True)
class RoundingSpread:
    """Result of :func:`monte_carlo`: the nominal location, every sample's, and their spread [omega_m/omega_n]."""

    nominal: float | None
    samples: tuple
    failed: int
    mean: float
    sd: float

    @property
    def spread(self) -> float:
        """Two standard deviations: the location tolerance."""
        return 2.0 * self.sd


def monte_carlo(spec: ModelSpec, n: int, folder, rng: np.random.Generator, **locate) -> RoundingSpread:
    """Locate the first doubling of ``spec`` and of ``n`` rounding samples of its data set (direct backend)."""
    from dataclasses import replace
    nominal = first_doubling(spec, **locate)
    values, failed = [], 0
    for k in range(n):
        sample = write_sample(spec.data_set, Path(folder) / f"sample_{k:03d}", rng)
        try:
            x = first_doubling(replace(spec, data_set=str(sample)), **locate)
        except (ValueError, datasets.DataSetError):
            x = None
        if x is None:
            failed += 1
        else:
            values.append(x)
    arr = np.array(values)
    return RoundingSpread(nominal, tuple(values), failed, float(arr.mean()) if arr.size else math.nan,
                          float(arr.std(ddof=1)) if arr.size > 1 else math.nan)


def spread_spec(data_set: str = "paper_study_gte", **model) -> ModelSpec:
    """The Monte Carlo's model: adaptive MS at 89.5 N m, direct backend, the data set's defaults."""
    return ModelSpec(torque=LOW_TORQUE, stiffness="adaptive", data_set=data_set, backend="direct", **model)


__all__ = ["RoundingSpread", "first_doubling", "last_digit_unit", "monte_carlo", "perturbed", "spread_spec",
           "write_sample"]


def main(argv=None) -> int:
    """``python -m harness.rounding --samples N --out DIR [--data-set NAME] [--seed S]``: the Monte Carlo,
    printed and written to ``DIR/rounding.json``."""
    import argparse
    import os
    p = argparse.ArgumentParser(prog="python -m harness.rounding", description=main.__doc__)
    p.add_argument("--samples", type=int, default=30)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--data-set", default="paper_study_gte")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    res = monte_carlo(spread_spec(args.data_set), args.samples, args.out / "samples", np.random.default_rng(args.seed))
    doc = {"data_set": args.data_set, "samples": args.samples, "seed": args.seed, "nominal": res.nominal,
           "locations": list(res.samples), "failed": res.failed, "mean": res.mean, "sd": res.sd,
           "spread_2sd": res.spread, "min": min(res.samples, default=None), "max": max(res.samples, default=None)}
    tmp = args.out / f".rounding.json.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(doc, indent=1))
    os.replace(tmp, args.out / "rounding.json")
    print(json.dumps({k: v for k, v in doc.items() if k != "locations"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
