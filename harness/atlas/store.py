"""The atlas as a self-describing NetCDF dataset (xarray, h5netcdf engine), written row by row.

Layout of an output folder::

    rows/row_00000.nc   one file per finished row (the checkpoint), written atomically
    rows/row_00001.nc
    ...
    atlas.nc            the whole grid, assembled from the row files, written atomically

Dimensions: the second axis (``torque``, ``half_backlash`` or ``damping_ratio``),
the speed axis (``omega_ratio`` or ``speed_rpm``), ``direction`` (forward,
backward continuation), ``sample`` (last Poincaré samples), ``ic`` (seeded
initial conditions) and ``attractor``. Every variable carries ``units`` and
``long_name``; the global attributes hold the grid, the options, the model
parameters, the regime codes, the attractor tolerance and the software version.
"""
from __future__ import annotations

import json
import os
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from harness import classify as classify_mod

from . import attractors
from .engine import MAX_ATTRACTORS, REGIMES
from .grid import LONG_NAMES, UNITS, AtlasGrid, AtlasOptions, run_key

ENGINE = "h5netcdf"
DIRECTIONS = ("forward", "backward")
POINT_VARIABLES = {
    "period": ("1", "period n of an nT orbit (0: none found)"),
    "rms_dte_bar": ("1", "RMS of lambda/b over the recorded periods (integrated)"),
    "mean_dte_bar": ("1", "mean of lambda/b over the step ends of the recorded periods"),
    "std_dte_bar": ("1", "standard deviation of lambda/b over the step ends of the recorded periods"),
    "p2p_dte_bar": ("1", "peak-to-peak of lambda/b over the recorded periods (integrated extremes)"),
    "separation_fraction": ("1", "fraction of recorded time without contact"),
    "backside_fraction": ("1", "fraction of recorded time in backside contact"),
    "lle_per_period": ("1", "largest Lyapunov exponent per mesh period (variational equations)"),
    "lle_per_second": ("1/s", "largest Lyapunov exponent per second (variational equations)"),
    "lle_error": ("1", "uncertainty of lle_per_period: |lambda(N) - lambda(N/2)| of the running estimate"),
    "transient_periods": ("1", "mesh periods of the transient integrated (fewer than the option `transient`"
                               " where the point settled on a periodic orbit, option `settle_tol`)"),
}


def _version() -> str:
    try:
        return metadata.version("sbg-fmu")
    except metadata.PackageNotFoundError:
        return "unknown"


def row_dataset(grid: AtlasGrid, options: AtlasOptions, res: dict) -> xr.Dataset:
    """One row of results (a dict from :func:`harness.atlas.engine.run_rows`) as a Dataset."""
    xd, yd = grid.x.kind, grid.y.kind
    other = "speed_rpm" if xd == "omega_ratio" else "omega_ratio"
    xs = res[xd]
    data = {"regime": ((yd, "direction", xd), res["regime"][None],
                       {"long_name": "regime of the continuation point", "units": "1",
                        "flag_values": np.arange(len(REGIMES), dtype=np.int8),
                        "flag_meanings": " ".join(r.replace("-", "_") for r in REGIMES)})}
    for name, (unit, long) in POINT_VARIABLES.items():
        data[name] = ((yd, "direction", xd), res[name][None], {"units": unit, "long_name": long})
    for q, name, long in ((0, "poincare_dte_bar", "lambda/b"), (1, "poincare_dte_bar_rate", "lambda_bar' (Eq. 10)")):
        data[name] = ((yd, "direction", xd, "sample"), res["poincare"][None, ..., q],
                      {"units": "1", "long_name": f"Poincare section {long}, last samples (phase 0 mod 2 pi)"})
    data["n_attractors"] = ((yd, xd), res["n_attractors"][None],
                            {"units": "1", "long_name": "distinct attractors reached by the continuation runs"
                                                        " and the seeded initial conditions"})
    data["attractor_fraction"] = ((yd, xd, "attractor"), res["attractor_fraction"][None],
                                  {"units": "1", "long_name": "fraction of the seeded initial conditions reaching"
                                                              " each attractor (labels in order of first appearance)"})
    data["continuation_attractor"] = ((yd, "direction", xd), res["continuation_attractor"][None],
                                      {"units": "1", "long_name": "attractor label of the continuation run"})
    for name, long in (("ic_attractor", "attractor label"), ("ic_regime", "regime code"), ("ic_period", "period")):
        data[name] = ((yd, xd, "ic"), res[name][None], {"units": "1", "long_name": f"{long} of each seeded start"})
    coords = {yd: ((yd,), [float(grid.y.values()[res["row"]])], {"units": UNITS[yd], "long_name": LONG_NAMES[yd]}),
              xd: ((xd,), xs, {"units": UNITS[xd], "long_name": LONG_NAMES[xd]}),
              other: ((yd, xd), res[other][None], {"units": UNITS[other], "long_name": LONG_NAMES[other]}),
              "omega_n": ((yd,), [res["omega_n"]], {"units": "rad/s",
                                                    "long_name": "normalising frequency omega_n of the row's model"}),
              "direction": ("direction", list(DIRECTIONS))}
    return xr.Dataset(data, coords=coords, attrs={"run_key": run_key(grid, options), "row": int(res["row"])})


def global_attributes(grid: AtlasGrid, options: AtlasOptions) -> dict:
    """Metadata of the whole atlas (JSON strings where a value is structured)."""
    return {"title": "Regime atlas of the spiral-bevel-gear pair (sbg atlas)",
            "software": "sbg-fmu", "software_version": _version(),
            "grid": json.dumps(grid.as_dict(), sort_keys=True),
            "options": json.dumps({k: v for k, v in options.as_dict().items() if k != "rows_per_chunk"},
                                  sort_keys=True),
            "run_key": run_key(grid, options),
            "data_set": grid.data_set, "stiffness_model": grid.stiffness,
            "classifier": f"{classify_mod.CLASSIFIER_NAME} (max_period {classify_mod.MAX_PERIOD},"
                          f" rtol {classify_mod.RTOL}, atol {classify_mod.ATOL})",
            "regime_codes": json.dumps(dict(enumerate(REGIMES))),
            "attractor_tolerance_b": attractors.ATTRACTOR_TOL,
            "attractor_distance": "modified Hausdorff distance of the Poincare sets in units of b",
            "max_attractors_stored": MAX_ATTRACTORS,
            "continuation": "rows swept forward (ascending speed) and backward with continuation,"
                            " as harness.sweep; unbounded points restart from static equilibrium",
            "initial_conditions": f"{options.initial_conditions} per point, uniform box of half widths"
                                  f" {list(options.ic_box)} in (lambda_bar, lambda_bar') around the static"
                                  f" equilibrium, numpy SeedSequence([{options.seed}, row, column])"}


def atomic_write(ds: xr.Dataset, path: Path) -> None:
    """Write ``ds`` to ``path`` through a temporary file and :func:`os.replace`."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    ds.to_netcdf(tmp, engine=ENGINE)
    os.replace(tmp, path)


def row_path(folder: Path, row: int) -> Path:
    return Path(folder) / "rows" / f"row_{row:05d}.nc"


def finished_rows(folder: Path, key: str) -> dict[int, xr.Dataset]:
    """Row datasets in ``folder/rows`` (loaded into memory); a row of another run is an error."""
    rows = {}
    for f in sorted((Path(folder) / "rows").glob("row_*.nc")):
        with xr.open_dataset(f, engine=ENGINE) as ds:
            if ds.attrs.get("run_key") != key:
                raise ValueError(f"{f} belongs to another atlas run (grid or options differ); start afresh"
                                 f" without --resume or use another --out")
            rows[int(f.stem.split("_")[1])] = ds.load()
    return rows


def assemble(grid: AtlasGrid, options: AtlasOptions, rows: dict[int, xr.Dataset]) -> xr.Dataset:
    """The whole atlas from its row datasets (all rows must be present)."""
    missing = [r for r in range(grid.y.count) if r not in rows]
    if missing:
        raise ValueError(f"rows {missing} are missing")
    ds = xr.concat([rows[r] for r in range(grid.y.count)], dim=grid.y.kind)
    ds.attrs = global_attributes(grid, options)
    return ds
