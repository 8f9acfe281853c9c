"""``sbg cosim --out DIR``: build the FMUs, write the SSP packages, run the drivetrain, plot, check.

Writes into DIR (each file atomically: written beside, then renamed):
``fmus/*.fmu``, ``drivetrain.ssp`` (steady operation) and
``drivetrain_runup.ssp`` (run-up), ``steady.csv`` (every recorded signal at
every communication point), ``steady.png`` (speeds, DTE, DMT),
``summary.json`` (step choice, power balance, DTE against the SDOF model),
with the fmpy engine ``step_effect.png`` (the chosen step against a too-large one) and,
with ``--run-up``, ``runup.csv``, ``runup.png`` and ``runup_response.png``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

ENGINES = ("fmpy", "ecospy", "libcosim")
TOO_LARGE_STEP = 2e-4
"""Ten times the chosen step, above the critical step of :mod:`.stability` (1.26e-4 s)."""
STEP_DEMO_TIME = 0.01
"""Length [s] of the step-size demonstration runs."""


def add_parser(subparsers) -> None:
    """Register ``cosim`` (sets ``func=run``)."""
    p = subparsers.add_parser(
        "cosim", formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        help="drivetrain co-simulation (motor, shafts, gear FMU, load) from an SSP package",
        description="Builds SBGMesh.fmu and the companion FMUs, writes the SSP packages of the helicopter-like"
                    " drivetrain, runs the steady case (and optionally a run-up through the resonance), plots"
                    " speeds, DTE and DMT, and checks the power balance and the DTE against the SDOF model.")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--engine", choices=ENGINES, default="fmpy",
                   help="fmpy: the harness's own master; ecospy / libcosim: the SSP engines")
    p.add_argument("--algorithm", choices=("jacobi", "gauss-seidel"), default="jacobi",
                   help="coupling scheme of the fmpy master")
    p.add_argument("--stop-time", type=float, default=0.05, metavar="S", help="steady run length [s]")
    p.add_argument("--run-up", action="store_true", help="also run the run-up through the resonance")
    p.set_defaults(func=run)


def _write_csv(result, dest: Path) -> None:
    names = list(result.signals)
    data = np.column_stack([result.t] + [result[n] for n in names])
    partial = dest.with_name(f".{dest.name}.partial")
    np.savetxt(partial, data, delimiter=",", header=",".join(["time"] + names), comments="", fmt="%.17g")
    os.replace(partial, dest)


def _write_json(data: dict, dest: Path) -> None:
    partial = dest.with_name(f".{dest.name}.partial")
    partial.write_text(json.dumps(data, indent=1, default=float))
    os.replace(partial, dest)


def _run(engine, algorithm, system, ssp_file, dirs):
    from harness.cosim import engines, master
    record = master.default_record(system)
    if engine == "fmpy":
        return master.run(system, dirs, algorithm, record=record)
    runner = engines.run_ecospy if engine == "ecospy" else engines.run_libcosim
    return runner(ssp_file, system, record)


def run(args) -> int:
    import sbg_fmu  # noqa: F401 - imported first: the FMUs reuse this process's compiled kernels
    from fmu_build.build import build as build_gear
    from fmu_build.companions import build_all

    from harness.cosim import checks, master, plots, ssp, stability, system

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fmus = {**build_all(out / "fmus"), system.GEAR_FMU: build_gear(out / "fmus")}
    params = system.DrivetrainParameters(stop_time=args.stop_time)
    steady = system.build(params)
    gear = sbg_fmu.Model(sbg_fmu.ModelConfig(mode="free"), speed=1.0).gear
    choice = stability.choose_step(params, 2 * math.pi / (gear.teeth_pinion * system.speed_of_ratio(
        sbg_fmu.Model(sbg_fmu.ModelConfig(mode="free"), speed=1.0), 1.2)))
    steady_ssp = ssp.write(steady, fmus, out / "drivetrain.ssp")
    runup = system.build(params, system.RunUp())
    runup_ssp = ssp.write(runup, fmus, out / "drivetrain_runup.ssp")
    with tempfile.TemporaryDirectory(prefix="sbg_cosim_") as tmp:
        dirs = master.extract_all(fmus, tmp)
        result = _run(args.engine, args.algorithm, steady, steady_ssp, dirs)
        _write_csv(result, out / "steady.csv")
        plots.overview(result, out / "steady.png", f"steady drivetrain ({result.engine}, H = {steady.step:g} s)")
        start = 0.4 * steady.stop_time
        summary = {"engine": result.engine, "step": steady.step, "step_choice": {
            "mode_frequencies_rad_s": choice.mode_frequencies.tolist(), "critical_step_s": choice.critical_step,
            "chosen_step_s": choice.chosen_step, "omega_max_h": choice.omega_max_h},
            "power_balance": asdict(checks.power_balance(result, steady, start)),
            "dte_vs_sdof": asdict(checks.dte_against_sdof(result, start))}
        if args.run_up:
            r2 = _run(args.engine, args.algorithm, runup, runup_ssp, dirs)
            _write_csv(r2, out / "runup.csv")
            plots.overview(r2, out / "runup.png", f"run-up ({r2.engine})")
            axis = system.run_up_gear(params, system.RunUp()).gear  # the run-up's torque, not the steady one's
            response = checks.run_up_response(r2, axis.omega_n, axis.teeth_pinion)
            plots.run_up(response, out / "runup_response.png")
            summary["run_up"] = {"jump_at_omega_ratio": response.jump_at, "jump_size": response.jump_size,
                                 "separation_onset_omega_ratio": response.separation_onset,
                                 "max_separation_fraction": response.max_separation}
        if args.engine == "fmpy":  # what a too-large step does (the fmpy master stops at a refused step)
            short = {"H = %g s" % h: master.run(steady, dirs, args.algorithm, step=h, stop_time=STEP_DEMO_TIME,
                                                stop_on_error=True)
                     for h in (steady.step, TOO_LARGE_STEP)}
            plots.step_effect(short, out / "step_effect.png")
            summary["too_large_step"] = {label: {"failure": r.failure, "input_torque_peak_to_peak":
                                                 float(np.ptp(r["shaft_in.tau"]))} for label, r in short.items()}
    _write_json(summary, out / "summary.json")
    print(json.dumps(summary, indent=1, default=float))
    return 0
