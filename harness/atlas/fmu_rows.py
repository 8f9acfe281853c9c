"""Rows of the atlas computed through an FMU (``sbg atlas --fmu PATH``): each row is the forward and the
backward :func:`harness.sweep.run_point` sweep on :class:`harness.fmu.FmuBackend`.

This is what :mod:`harness.atlas.engine` computes with the batch kernel for the continuation lanes
(the same calls, the same unbounded rule and restart), taken through the FMU instead: one instance
per row and direction, one ``fmi2DoStep`` per recorded mesh period. Seeded initial conditions, the
largest Lyapunov exponent and early settling need the model's state and kernels directly, so an FMU
atlas refuses them (:class:`harness.atlas.grid.AtlasOptions`); the mean and standard deviation of
DTE_bar over the record are not among the FMU's outputs (:data:`NOT_THROUGH_AN_FMU`: NaN).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from harness.backend import open_backend
from harness.spec import model_config
from harness.sweep import CLASSIFY_COLUMNS, run_point
from sbg_fmu.model import Model

from . import attractors
from .engine import BACKWARD, FORWARD, REGIMES, _attractors, _empty_row
from .grid import AtlasGrid, AtlasOptions


def _direction(grid: AtlasGrid, options: AtlasOptions, row: int, ratios: np.ndarray) -> list:
    """The points of one continuation sweep over ``ratios`` (in that order) through the FMU."""
    spec = replace(grid.row_spec(row), backend="fmu", fmu_path=options.fmu)
    backend = open_backend(spec, float(ratios[0]))
    try:
        start = backend.get_state()
        return [run_point(backend, float(r), options.transient, options.record, restart=start) for r in ratios]
    finally:
        backend.close()


NOT_THROUGH_AN_FMU = ("mean_dte_bar", "std_dte_bar")
"""Statistics the FMU does not give: the batch kernel's mean and standard deviation of DTE_bar over the
step ends of the recorded periods (:mod:`harness.atlas.store`); the FMU's per-step outputs are the
RMS, the extremes and the contact fractions. They are NaN in an FMU atlas (the Poincare points' mean is another quantity)."""


def _statistics(point) -> dict:
    """The atlas's per-point statistics of one sweep point from the FMU's outputs (as engine._lane_run's)."""
    return {"rms_dte_bar": point.rms_dte_bar, "mean_dte_bar": np.nan, "std_dte_bar": np.nan,
            "p2p_dte_bar": point.max_dte_bar - point.min_dte_bar,
            "separation_fraction": point.separation_fraction, "backside_fraction": point.backside_fraction}


def run_rows(grid: AtlasGrid, options: AtlasOptions, rows, progress=None) -> list[dict]:
    """As :func:`harness.atlas.engine.run_rows` (same arrays), through ``options.fmu``."""
    nx, keep = grid.x.count, options.keep_poincare
    out = []
    for r in rows:
        spec = grid.row_spec(r)
        gear = Model(model_config(spec), torque=spec.torque).gear
        xs = grid.x.values()
        if grid.x.kind == "omega_ratio":
            ratio, rpm = xs, np.array([gear.omega_ratio_to_rpm(x) for x in xs])
        else:
            rpm, ratio = xs, np.array([gear.rpm_to_omega_ratio(n) for n in xs])
        res = _empty_row(nx, options)
        res.update(omega_n=gear.omega_n, omega_ratio=ratio, speed_rpm=rpm, row=r)
        runs = {}
        for j, order in ((FORWARD, np.arange(nx)), (BACKWARD, np.arange(nx)[::-1])):
            for c, point in zip(order, _direction(grid, options, r, ratio[order])):
                c = int(c)
                res["regime"][j, c] = REGIMES.index(point.regime)
                res["period"][j, c] = point.period
                res["transient_periods"][j, c] = options.transient
                poincare = point.poincare[:, CLASSIFY_COLUMNS]
                if point.regime != "unbounded":
                    for name, value in _statistics(point).items():
                        res[name][j, c] = value
                    res["poincare"][j, c] = poincare[-keep:]
                runs.setdefault(c, {})[j] = attractors.Run(point.period, point.regime, poincare.copy())
        if progress is not None:
            progress(nx)
        for c, point in runs.items():
            _attractors(point, res, c)
        out.append(res)
    return out
