"""Figures of drivetrain runs: speeds, DTE, DMT; the effect of a too-large step. Drawing only."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def _save(fig, dest: Path) -> Path:
    partial = dest.with_name(f".{dest.stem}.partial{dest.suffix}")
    fig.savefig(partial, dpi=120)
    plt.close(fig)
    os.replace(partial, dest)
    return dest


def overview(result, dest: str | os.PathLike, title: str = "") -> Path:
    """Speeds (motor, pinion; gear and load x ratio 3), lambda/b and DMT against time."""
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    t = result.t * 1e3
    for name, scale, label in (("motor.w", 1, "motor"), ("gear.pinion_speed", 1, "pinion"),
                               ("gear.gear_speed", 3, "gear x 3"), ("load.w", 3, "load x 3")):
        ax[0].plot(t, result[name] * scale, label=label, lw=0.8)
    ax[0].set_ylabel("speed [rad/s]")
    ax[0].legend(loc="best", fontsize=8)
    ax[1].plot(t, result["gear.DTE_bar"], lw=0.5)
    ax[1].axhline(1.0, color="k", lw=0.5, ls="--")
    ax[1].set_ylabel("DTE / b [-]")
    ax[2].plot(t, result["gear.DMT"], lw=0.5, label="DMT")
    ax[2].plot(t, result["shaft_in.tau"], lw=0.8, label="input shaft torque")
    ax[2].set_ylabel("torque [N m]")
    ax[2].set_xlabel("time [ms]")
    ax[2].legend(loc="best", fontsize=8)
    ax[0].set_title(title or result.engine)
    fig.tight_layout()
    return _save(fig, Path(dest))


def step_effect(results: dict, dest: str | os.PathLike) -> Path:
    """Pinion speed and input-shaft torque for several communication steps (label -> result)."""
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for label, r in results.items():
        ax[0].plot(r.t * 1e3, r["gear.pinion_speed"], lw=0.8, label=label)
        ax[1].plot(r.t * 1e3, r["shaft_in.tau"], lw=0.8, label=label)
    ax[0].set_ylabel("pinion speed [rad/s]")
    ax[1].set_ylabel("input shaft torque [N m]")
    ax[1].set_xlabel("time [ms]")
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, Path(dest))


def run_up(response, dest: str | os.PathLike) -> Path:
    """Peak-to-peak lambda/b and separation fraction against omega_m/omega_n during a run-up."""
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(response.omega_ratio, response.peak_to_peak, "o-", ms=3)
    ax[0].axvline(response.jump_at, color="r", lw=0.6, ls="--")
    ax[0].set_ylabel("peak-to-peak DTE / b [-]")
    ax[1].plot(response.omega_ratio, response.separation, "o-", ms=3)
    ax[1].set_ylabel("separation fraction [-]")
    ax[1].set_xlabel("omega_m / omega_n [-]")
    fig.tight_layout()
    return _save(fig, Path(dest))
