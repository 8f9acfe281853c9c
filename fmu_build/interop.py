"""Interoperability matrix: SBGMesh.fmu in fmpy, ecospy and libcosimpy (tool x check x result).

``python -m fmu_build.interop --out docs/interoperability.md`` builds the FMU
into a temporary folder (or takes ``--fmu``), runs :data:`SCENARIO` in each
engine and writes the matrix as Markdown. fmpy's ``simulate_fmu`` is the
reference; each co-simulation engine must reproduce its outputs at every
communication point to :data:`RTOL` (relative to each output's range).

The engines load the FMU into this Python process (pythonfmu needs a Python
host); ``sbg_fmu`` is imported first so all of them share its compiled kernels.
"""
from __future__ import annotations

import argparse
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

COMPARED = ("DTE", "DTE_bar", "DTE_dot", "DMT", "mesh_phase", "pinion_speed", "pinion_angle", "gear_speed",
            "gear_angle", "step_rms_DTE_bar")
RTOL = 1e-9
"""Agreement required with fmpy, relative to each output's range over the run."""


@dataclass(frozen=True)
class Scenario:
    """One co-simulation run: start values (parameters and constant inputs), fixed step, step count."""

    values: dict = field(default_factory=lambda: {"stiffness_model": "adaptive", "mode": "prescribed",
                                                  "T_m": 89.5, "n_s": 2.34 * 15688.0})
    step_ns: int = 100_000
    steps: int = 200

    @property
    def step(self) -> float:
        return self.step_ns * 1e-9


SCENARIO = Scenario()


@dataclass(frozen=True)
class Check:
    tool: str
    check: str
    passed: bool
    detail: str


def run_fmpy(fmu: Path, scenario: Scenario) -> dict:
    """fmpy.simulate_fmu outputs after each step, {name: array (steps,)}."""
    from fmpy import simulate_fmu
    result = simulate_fmu(str(fmu), start_values=scenario.values, stop_time=scenario.steps * scenario.step,
                          output_interval=scenario.step, output=list(COMPARED))
    return {name: np.asarray(result[name][1:scenario.steps + 1]) for name in COMPARED}


def run_ecospy(fmu: Path, scenario: Scenario) -> dict:
    """ecospy (fixed-step engine) outputs after each step."""
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure
    EcosLib.set_log_level("warn")
    structure = EcosSimulationStructure()
    structure.add_model("gear", str(fmu))
    structure.add_parameter_set("start", {f"gear::{k}": v for k, v in scenario.values.items()})
    sim = EcosSimulation(structure=structure, step_size=scenario.step)
    try:
        if not sim.init(parameter_set="start"):
            raise RuntimeError(f"ecospy init failed: {EcosLib.get_last_error()}")
        rows = []
        for _ in range(scenario.steps):
            sim.step()
            rows.append([sim.get_real(f"gear::{name}") for name in COMPARED])
        sim.terminate()
    finally:
        sim.free()
        structure.free()
    return dict(zip(COMPARED, np.array(rows).T))


def run_libcosimpy(fmu: Path, scenario: Scenario) -> dict:
    """libcosimpy (OSP libcosim, integer-nanosecond clock) outputs after each step."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=scenario.step_ns)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="gear"))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    for name, value in scenario.values.items():
        if isinstance(value, str):
            execution.string_initial_value(index, refs[name], value)
        else:
            execution.real_initial_value(index, refs[name], float(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = []
    for _ in range(scenario.steps):
        if not execution.step():
            raise RuntimeError(f"libcosim step failed: {execution.status()}")
        rows.append(observer.last_real_values(index, [refs[name] for name in COMPARED]))
    return dict(zip(COMPARED, np.array(rows).T))


def _agreement(reference: dict, other: dict) -> float:
    """Largest deviation over all compared outputs and steps, relative to each output's range."""
    worst = 0.0
    for name in COMPARED:
        ref, got = reference[name], other[name]
        scale = max(np.ptp(ref), np.max(np.abs(ref)) * 1e-12, 1e-300)
        worst = max(worst, float(np.max(np.abs(got - ref)) / scale))
    return worst


def _engine_checks(tool: str, runner, fmu: Path, scenario: Scenario, reference: dict | None) -> list[Check]:
    try:
        outputs = runner(fmu, scenario)
    except Exception as exc:  # noqa: BLE001 - the matrix reports any failure of a tool
        return [Check(tool, "loads, initializes and runs", False, f"{type(exc).__name__}: {exc}")]
    n = len(outputs[COMPARED[0]])
    finite = all(np.all(np.isfinite(v)) for v in outputs.values())
    checks = [Check(tool, "loads, initializes and runs", n == scenario.steps,
                    f"{n} of {scenario.steps} steps of {scenario.step:g} s"),
              Check(tool, "outputs finite", finite, "all compared outputs at every step")]
    if reference is not None:
        worst = _agreement(reference, outputs)
        checks.append(Check(tool, "outputs equal fmpy's", worst <= RTOL,
                            f"max deviation {worst:.1e} of the output range (limit {RTOL:g})"))
    return checks


def run_checks(fmu: Path, scenario: Scenario = SCENARIO) -> list[Check]:
    """Every check of the matrix on ``fmu``."""
    import sbg_fmu  # noqa: F401 - compiled once, shared by every engine in this process
    from .validate import validate

    report = validate(fmu)
    checks = [Check("fmpy", "validate_fmu", not report.fmpy_problems,
                    f"{len(report.fmpy_problems)} problem(s)" + "".join(f"; {p}" for p in report.fmpy_problems)),
              Check("fmu-manipulation-toolbox", "fmutool -check", report.fmutool_passed,
                    "compliant with FMI-2.0, no semantic error" if report.fmutool_passed else report.fmutool_output)]
    try:
        reference = run_fmpy(fmu, scenario)
        checks += _engine_checks("fmpy", lambda f, s: reference, fmu, scenario, None)
    except Exception as exc:  # noqa: BLE001
        reference = None
        checks.append(Check("fmpy", "simulate_fmu runs", False, f"{type(exc).__name__}: {exc}"))
    checks += _engine_checks("ecospy", run_ecospy, fmu, scenario, reference)
    checks += _engine_checks("libcosimpy", run_libcosimpy, fmu, scenario, reference)
    return checks


def markdown(checks: list[Check], scenario: Scenario = SCENARIO) -> str:
    """The matrix as a Markdown document."""
    from importlib.metadata import version

    def ver(dist):
        try:
            return version(dist)
        except Exception:  # noqa: BLE001
            return "not installed"

    lines = ["# SBGMesh.fmu interoperability", "",
             "Generated by `python -m fmu_build.interop --out docs/interoperability.md`; do not edit.", "",
             f"Scenario: start values {scenario.values}, {scenario.steps} fixed steps of {scenario.step:g} s. "
             f"Reference: fmpy `simulate_fmu`; an engine passes when every compared output "
             f"({', '.join(COMPARED)}) matches it at every step to {RTOL:g} of that output's range.", "",
             "Versions: " + ", ".join(f"{d} {ver(d)}" for d in
                                      ("fmpy", "pythonfmu", "ecospy", "libcosimpy", "fmu-manipulation-toolbox")),
             "", "| tool | check | result | detail |", "|---|---|---|---|"]
    for c in checks:
        detail = c.detail.replace("|", "\\|").replace("\n", " ")
        lines.append(f"| {c.tool} | {c.check} | {'pass' if c.passed else 'FAIL'} | {detail} |")
    passed = sum(c.passed for c in checks)
    lines += ["", f"{passed} of {len(checks)} checks pass.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fmu_build.interop", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="Markdown file to write")
    parser.add_argument("--fmu", help="an existing SBGMesh.fmu (default: build one)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="sbgmesh_interop_") as tmp:
        if args.fmu:
            fmu = Path(args.fmu)
        else:
            from .build import build
            fmu = build(tmp)
        checks = run_checks(fmu)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(markdown(checks))
    failed = [c for c in checks if not c.passed]
    print(f"wrote {out}: {len(checks) - len(failed)} of {len(checks)} checks pass")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
