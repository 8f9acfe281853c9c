"""Runs of the direct API at a fixed speed: Poincaré samples, statistics, traces.

These helpers only sequence :meth:`sbg_fmu.Model.advance`; the harness does
the same through the FMU.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Model


@dataclass(frozen=True)
class SpeedRun:
    """Steady-state response at one speed.

    Attributes
    ----------
    omega_ratio : float
        ``omega_m / omega_n`` [-] (the paper's omega_n(T) of the run, Eq. 15: 19714 rad/s at 179.04 N m).
    poincare : numpy.ndarray, shape (record, 2)
        ``(lambda_bar, lambda_bar')`` once per mesh period (Eq. 10 units).
    rms_dte_bar, min_dte_bar, max_dte_bar : float
        RMS and extremes of ``lambda / b`` over the recorded periods [-].
    separation_fraction, backside_fraction : float
        Fraction of recorded time without contact / in backside contact [-].
    """

    omega_ratio: float
    poincare: np.ndarray
    rms_dte_bar: float
    min_dte_bar: float
    max_dte_bar: float
    separation_fraction: float
    backside_fraction: float


def set_omega_ratio(model: Model, ratio: float) -> None:
    """Set the pinion speed input so that ``omega_m / omega_n = ratio``."""
    if not ratio > 0.0:
        raise ValueError(f"`ratio` must be > 0, got {ratio!r}")
    model.set_inputs(n_s=model.gear.omega_ratio_to_rpm(ratio))


def poincare_point(model: Model) -> tuple[float, float]:
    """``(lambda_bar, lambda_bar')`` of the current state (Eq. 10)."""
    return model.y[0] / model.gear.half_backlash, model.dimensionless_rate()


def run_at_speed(model: Model, ratio: float, transient: int = 1000, record: int = 200) -> SpeedRun:
    """Continue ``model`` at ``omega_m/omega_n = ratio``: ``transient`` then ``record`` mesh periods.

    The transient is one ``advance``; the recorded periods are one
    :meth:`sbg_fmu.Model.advance_intervals` call (the same as one ``advance`` per
    mesh period, bit for bit). The statistics are the integrated ones of
    :class:`sbg_fmu.StepStatistics`, combined over the recorded periods. The
    mean DMT follows from the force balance of the integrated DTE
    (``m_eq * mean(lambda_ddot) = 0``) and is computed from the change of
    ``lambda_dot`` over the window: ``mean(DMT) = T_m - r_p a m_eq (dlambda_dot)/T``.
    """
    if transient < 0 or record < 1:
        raise ValueError("`transient` must be >= 0 and `record` >= 1")
    set_omega_ratio(model, ratio)
    period = model.mesh_period()
    if transient:
        model.advance(transient * period)
    rec = model.advance_intervals(period, record)
    b = model.gear.half_backlash
    points = np.column_stack((rec.y[:, 0] / b, rec.y[:, 1] / (b * model.gear.omega_n)))  # Eq. 10
    return SpeedRun(ratio, points, float(np.sqrt(_running_sum(rec.mean_square_dte_bar) / record)),
                    float(rec.min_dte_bar.min()), float(rec.max_dte_bar.max()),
                    float(_running_sum(rec.separation_fraction) / record),
                    float(_running_sum(rec.backside_fraction) / record))


def _running_sum(values: np.ndarray) -> float:
    """Sum in index order (``np.sum`` adds pairwise: a different rounding)."""
    return float(np.cumsum(values)[-1])


def trace(model: Model, periods: int, samples_per_period: int) -> dict:
    """Time history sampled ``samples_per_period`` times per mesh period.

    Returns a dict of arrays: ``t`` [s], ``dte_bar`` [-], ``dte_bar_rate``
    (``lambda_bar'``) [-], ``dmt`` [N m], ``contact`` [-], ``mesh_phase`` [rad].
    """
    if periods < 1 or samples_per_period < 1:
        raise ValueError("`periods` and `samples_per_period` must be >= 1")
    n = periods * samples_per_period
    h = model.mesh_period() / samples_per_period
    out = {k: np.empty(n) for k in ("t", "dte_bar", "dte_bar_rate", "dmt", "contact", "mesh_phase")}
    t0 = model.time
    for k in range(n):
        model.advance(h)
        o = model.outputs()
        out["t"][k] = t0 + (k + 1) * h
        out["dte_bar"][k] = o["DTE_bar"]
        out["dte_bar_rate"][k] = model.dimensionless_rate()
        out["dmt"][k] = o["DMT"]
        out["contact"][k] = o["contact"]
        out["mesh_phase"][k] = o["mesh_phase"]
    return out
