"""Physics checks of a drivetrain run: power balance, DTE against the SDOF model, run-up jump.

All take a :class:`~harness.cosim.master.Result` (any engine) and return plain
numbers in frozen dataclasses.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbg_fmu import Model, ModelConfig
from sbg_fmu.simulate import run_at_speed

from .master import Result
from .system import Drivetrain


@dataclass(frozen=True)
class PowerBalance:
    """Energy over a window [J]: input (motor), output (load drag), dissipation (shaft dampers,
    trapezoidal from the sampled damper power), change of kinetic and shaft elastic energy;
    ``relative_error = (input - output - dissipation - stored) / input``."""

    input: float
    output: float
    dissipation: float
    stored: float
    relative_error: float


def power_balance(result: Result, system: Drivetrain, start: float) -> PowerBalance:
    """Energy balance over ``[start, end]`` (the mesh damping, ~1e-5 of the power, is not counted)."""
    mask = result.window(start)
    t = result.t[mask]
    gear = Model(ModelConfig(mode="free"), speed=1.0).gear

    def delta(name):
        x = result[name][mask]
        return x[-1] - x[0]

    w_in = delta("motor.E_drive")
    w_out = delta("load.E_drag")
    damp = sum(np.trapezoid(result[f"{s}.P_damp"][mask], t) for s in ("shaft_in", "shaft_out"))
    j_m = system.component("motor").values["J"]
    j_l = system.component("load").values["J"]

    def energy(k):
        kinetic = 0.5 * (j_m * result["motor.w"][mask][k] ** 2 + gear.inertia_pinion * result["gear.pinion_speed"][mask][k] ** 2
                         + gear.inertia_gear * result["gear.gear_speed"][mask][k] ** 2 + j_l * result["load.w"][mask][k] ** 2)
        twists = {"shaft_in": result["motor.phi"][mask][k] - result["gear.pinion_angle"][mask][k],
                  "shaft_out": result["gear.gear_angle"][mask][k] - result["load.phi"][mask][k]}
        elastic = sum(0.5 * system.component(s).values["c"] * twist**2 for s, twist in twists.items())
        return kinetic + elastic

    stored = energy(-1) - energy(0)
    return PowerBalance(w_in, w_out, damp, stored, (w_in - w_out - damp - stored) / w_in)


@dataclass(frozen=True)
class DteComparison:
    """RMS and peak-to-peak of lambda/b in the drivetrain and in the prescribed-speed SDOF model at
    the same omega_m/omega_n (mean pinion speed of the window) and torque (mean input-shaft torque)."""

    omega_ratio: float
    torque: float
    speed_variation: float
    rms_drivetrain: float
    rms_sdof: float
    relative_difference: float
    peak_to_peak_drivetrain: float
    peak_to_peak_sdof: float
    peak_to_peak_relative_difference: float


def dte_against_sdof(result: Result, start: float, stiffness_model: str = "adaptive") -> DteComparison:
    """Compare the window's integrated RMS of lambda/b with :func:`sbg_fmu.simulate.run_at_speed`."""
    mask = result.window(start)
    speed = result["gear.pinion_speed"][mask]
    torque = float(np.mean(result["shaft_in.tau"][mask]))
    model = Model(ModelConfig(mode="prescribed", stiffness_model=stiffness_model, reference_torque=torque),
                  torque=torque)
    model.set_inputs(T_m=torque)
    ratio = model.gear.rpm_to_omega_ratio(float(np.mean(speed)) * 60.0 / (2.0 * np.pi))
    sdof = run_at_speed(model, ratio, transient=300, record=200)
    rms = float(np.sqrt(np.mean(result["gear.step_rms_DTE_bar"][mask] ** 2)))
    p2p = float(result["gear.step_max_DTE_bar"][mask].max() - result["gear.step_min_DTE_bar"][mask].min())
    p2p_sdof = sdof.max_dte_bar - sdof.min_dte_bar
    return DteComparison(ratio, torque, float((speed.max() - speed.min()) / speed.mean()), rms, sdof.rms_dte_bar,
                         (rms - sdof.rms_dte_bar) / sdof.rms_dte_bar, p2p, p2p_sdof, (p2p - p2p_sdof) / p2p_sdof)


JUMP_BINS = 3
"""Bins over which the run-up's jump is measured (about 0.03 in omega_m/omega_n with 35 bins)."""


@dataclass(frozen=True)
class RunUpResponse:
    """Run-up through a resonance, in bins of omega_m/omega_n: peak-to-peak lambda/b and separation
    fraction per bin; the largest rise of the peak-to-peak over :data:`JUMP_BINS` bins (the jump onto the
    softening branch), where it is, and the first bin with contact loss (separation fraction > 5 %)."""

    omega_ratio: np.ndarray
    peak_to_peak: np.ndarray
    separation: np.ndarray
    jump_at: float
    jump_size: float
    separation_onset: float
    max_separation: float


def run_up_response(result: Result, omega_n: float, teeth_pinion: int, bins: int = 35) -> RunUpResponse:
    """Bin the run-up by the pinion speed's omega_m/omega_n (the first 10 % of the run is skipped)."""
    mask = result.window(0.1 * result.t[-1])
    ratio = result["gear.pinion_speed"][mask] * teeth_pinion / omega_n
    edges = np.linspace(ratio.min(), ratio.max(), bins + 1)
    which = np.clip(np.digitize(ratio, edges) - 1, 0, bins - 1)
    lo, hi = result["gear.step_min_DTE_bar"][mask], result["gear.step_max_DTE_bar"][mask]
    sep = result["gear.step_separation_fraction"][mask]
    p2p = np.array([hi[which == k].max() - lo[which == k].min() if np.any(which == k) else np.nan
                    for k in range(bins)])
    frac = np.array([sep[which == k].mean() if np.any(which == k) else np.nan for k in range(bins)])
    centres = 0.5 * (edges[1:] + edges[:-1])
    rises = p2p[JUMP_BINS:] - p2p[:-JUMP_BINS]
    k = int(np.nanargmax(rises))
    lost = np.flatnonzero(frac > 0.05)
    onset = float(centres[lost[0]]) if lost.size else float("nan")
    return RunUpResponse(centres, p2p, frac, float(0.5 * (centres[k] + centres[k + JUMP_BINS])), float(rises[k]), onset,
                         float(np.nanmax(frac)))
