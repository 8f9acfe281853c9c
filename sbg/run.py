"""``sbg run``: run the model at one speed and show the DTE time history.

Sequencing and I/O only; the physics is :class:`sbg_fmu.Model`. Matplotlib is
imported only when a figure is written.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sbg_fmu.model import Model
from sbg_fmu.parameters import ModelConfig
from sbg_fmu.simulate import run_at_speed, trace


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("run", help="run the gear-pair model at one speed; print and plot the DTE",
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--omega-ratio", type=float, default=2.34, help="omega_m / omega_n")
    p.add_argument("--torque", type=float, default=89.5, help="pinion torque T_m [N m]")
    p.add_argument("--stiffness", choices=("average", "adaptive"), default="adaptive")
    p.add_argument("--transient", type=int, default=1000, help="transient mesh periods")
    p.add_argument("--periods", type=int, default=20, help="mesh periods of the recorded time history")
    p.add_argument("--samples", type=int, default=64, help="samples per mesh period")
    p.add_argument("--out", type=Path, default=Path("out/run"), help="output folder for the figure")
    p.set_defaults(func=run)


def run(args) -> int:
    config = ModelConfig(stiffness_model=args.stiffness, reference_torque=args.torque)
    model = Model(config, torque=args.torque)
    steady = run_at_speed(model, args.omega_ratio, transient=args.transient, record=50)
    history = trace(model, args.periods, args.samples)
    print(f"SBG mesh, {args.stiffness} MS, T_m = {args.torque} N m, omega_m/omega_n = {args.omega_ratio}")
    print(f"  RMS(lambda/b) = {steady.rms_dte_bar:.4f}, range [{steady.min_dte_bar:.4f}, {steady.max_dte_bar:.4f}]")
    print(f"  separated {100 * steady.separation_fraction:.1f} % of the time,"
          f" backside {100 * steady.backside_fraction:.1f} %")
    print(f"  mean DMT = {np.mean(history['dmt']):.2f} N m (applied T_m = {args.torque} N m)")
    print("  lambda/b at the last Poincare samples:", np.round(steady.poincare[-8:, 0], 4))
    path = write_figure(history, args.out, model.mesh_period())
    print(f"  figure: {path}")
    return 0


def write_figure(history: dict, folder: Path, period: float) -> Path:
    """DTE time history in mesh periods (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    t = (history["t"] - history["t"][0]) / period
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, history["dte_bar"], lw=0.8)
    ax.axhspan(-1, 1, color="gold", alpha=0.25, label="backlash zone |lambda/b| < 1")
    ax.set_xlabel("time [mesh periods]")
    ax.set_ylabel("DTE  lambda / b  [-]")
    ax.legend(loc="upper right")
    fig.tight_layout()
    path = folder / "dte_time_history.png"
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)
    return path
