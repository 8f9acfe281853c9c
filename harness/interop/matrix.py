"""Interoperability matrix: SBGMesh.fmu in fmpy, ecospy, libcosimpy and a C host (tool x check x result).

``python -m harness.interop.matrix --out docs/interoperability.md --fresh-env DIR``
builds the FMU into a temporary folder (or takes ``--fmu``), prepares a host
the way a new user would (:func:`fresh_env`: a new virtual environment with
the FMU's ``requirements.txt`` and the host packages only, the project not
installed), runs :data:`SCENARIO` in each engine there, each in its own
process (:func:`run_in`), then the C host (:data:`C_HOST_SOURCE`, built with gcc
and fmpy's FMI 2.0 headers; it dlopens the FMU's binary as OMSimulator or
Dymola do) with the environment ``sbg host-env`` prints for that interpreter
(:func:`run_c_host`), and writes the matrix as Markdown between the
markers :data:`BEGIN` and :data:`END` of ``--out`` (the rest of the file is
kept). fmpy's ``simulate_fmu`` is the reference; each co-simulation engine must
reproduce its outputs at every communication point to :data:`RTOL` (relative
to each output's range), and every host process must exit normally (status 0 after
its exit handlers: the abort of docs/interoperability.md). Without
``--fresh-env``/``--python`` the engines run in new processes of this interpreter.

The engine runners import only numpy and the engine: this file also runs as a
plain script in the fresh environment (:data:`_RUNNER`).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..regimes import LOW_TORQUE

COMPARED = ("DTE", "DTE_bar", "DTE_dot", "DMT", "mesh_phase", "pinion_speed", "pinion_angle", "gear_speed",
            "gear_angle", "step_rms_DTE_bar")
RTOL = 1e-9
"""Agreement required with fmpy, relative to each output's range over the run."""
HOSTS = ("fmpy", "ecospy", "libcosimpy")
"""Host packages installed into a fresh environment, at this environment's versions."""
C_HOST = "C host (dlopen)"
C_HOST_SOURCE = Path(__file__).resolve().parent / "c_host" / "host.c"
"""A minimal non-Python FMI 2.0 co-simulation host (dlopen, instantiate, set, step, get, free)."""
BEGIN, END = "<!-- interop-matrix:begin -->", "<!-- interop-matrix:end -->"
"""Markers of the generated matrix in the Markdown file; text outside them is kept."""


@dataclass(frozen=True)
class Scenario:
    """One co-simulation run: start values (parameters and constant inputs), fixed step, step count."""

    values: dict = field(default_factory=lambda: {"stiffness_model": "adaptive", "mode": "prescribed",
                                                  "T_m": LOW_TORQUE, "n_s": 2.34 * 15688.0})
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


_RUNNER = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("interop_runner", sys.argv[1])
interop = sys.modules["interop_runner"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(interop)
tool, fmu, scenario = sys.argv[2], sys.argv[3], interop.Scenario(**json.loads(sys.argv[4]))
outputs = getattr(interop, "run_" + tool)(fmu, scenario)
print(json.dumps({name: [float(x) for x in values] for name, values in outputs.items()}), flush=True)
"""


def run_in(python: str | os.PathLike, tool: str, fmu: Path, scenario: Scenario = SCENARIO) -> dict:
    """``run_<tool>`` in a new process of interpreter ``python`` (outputs as arrays, ``"wall_s"``: the
    process's wall time [s], a cold start: a new extraction and the FMU's first instantiation, and
    ``"exit_status"``: the process's, after its normal exit); RuntimeError with the exit code and the
    end of stderr if it printed no outputs."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PYTHONNOUSERSITE"] = "1"
    with tempfile.TemporaryDirectory(prefix="sbgmesh_host_") as cwd:
        start = time.perf_counter()
        proc = subprocess.run([str(python), "-c", _RUNNER, str(Path(__file__).resolve()), tool, str(fmu),
                               json.dumps(asdict(scenario))], capture_output=True, text=True, cwd=cwd, env=env,
                              timeout=1800)
        wall = time.perf_counter() - start
    try:
        printed = json.loads(proc.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        raise RuntimeError(f"{tool} host process exited with {proc.returncode}: {proc.stderr[-1500:]}") from None
    outputs = {name: np.asarray(values) for name, values in printed.items()}
    outputs.update(wall_s=wall, exit_status=proc.returncode)
    return outputs


def build_c_host(folder: str | os.PathLike) -> Path:
    """Compile :data:`C_HOST_SOURCE` into ``folder`` with gcc and the FMI 2.0 headers fmpy ships."""
    import fmpy

    host = Path(folder) / "c_host"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-I", str(Path(fmpy.__file__).parent / "c-code"),
                    "-o", str(host), str(C_HOST_SOURCE), "-ldl"], check=True, capture_output=True, text=True)
    return host


def run_c_host(fmu: Path, scenario: Scenario = SCENARIO, python: str | os.PathLike = sys.executable) -> dict:
    """:data:`SCENARIO` in the C host, with nothing in its environment but ``PATH`` and the lines
    ``sbg host-env FMU --python PYTHON`` prints (:func:`harness.interop.host_env.host_environment`);
    outputs as :func:`run_in` (``"wall_s"`` includes the extraction, ``"exit_status"`` the host's)."""
    import zipfile

    from fmpy import read_model_description

    from .host_env import host_environment

    env, _ = host_environment(fmu, python)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = [f"s:{vr[name]}={value}" if isinstance(value, str) else f"r:{vr[name]}={float(value)!r}"
            for name, value in scenario.values.items()]
    args += [f"o:{vr[name]}" for name in COMPARED]
    with tempfile.TemporaryDirectory(prefix="sbgmesh_c_host_") as tmp:
        host = build_c_host(tmp)
        start = time.perf_counter()
        unzipdir = Path(tmp) / "fmu"
        zipfile.ZipFile(fmu).extractall(unzipdir)
        proc = subprocess.run([str(host), str(unzipdir), md.coSimulation.modelIdentifier, md.guid,
                               str(scenario.steps), repr(scenario.step), *args], capture_output=True, text=True,
                              timeout=1800, cwd=tmp, env={"PATH": "/usr/bin:/bin", **env})
        wall = time.perf_counter() - start
    try:
        rows = np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()])
        rows = rows.reshape(scenario.steps, 1 + len(COMPARED))
    except ValueError:
        raise RuntimeError(f"C host exited with {proc.returncode}: {proc.stderr[-1500:]}") from None
    outputs = {name: rows[:, 1 + i] for i, name in enumerate(COMPARED)}
    outputs.update(wall_s=wall, exit_status=proc.returncode)
    return outputs


def fresh_env(folder: str | os.PathLike, fmu: Path) -> Path:
    """A new virtual environment in ``folder`` holding only the FMU's ``resources/requirements.txt``
    and the host packages :data:`HOSTS` (at this environment's versions); its python."""
    import venv
    import zipfile
    from importlib.metadata import version

    folder = Path(folder)
    venv.EnvBuilder(with_pip=True, clear=True).create(folder)
    python = folder / "bin" / "python"
    requirements = folder / "requirements.txt"
    with zipfile.ZipFile(fmu) as z:
        requirements.write_bytes(z.read("resources/requirements.txt"))
    hosts = [f"{name}=={version(name)}" for name in HOSTS]
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r",
                    str(requirements), *hosts], check=True, capture_output=True, text=True, timeout=1800)
    return python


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
    finite = all(np.all(np.isfinite(outputs[name])) for name in COMPARED)
    wall = outputs.get("wall_s")
    timing = f"; new process, cold start: {wall:.1f} s wall in all" if wall is not None else ""
    checks = [Check(tool, "loads, initializes and runs", n == scenario.steps,
                    f"{n} of {scenario.steps} steps of {scenario.step:g} s{timing}"),
              Check(tool, "outputs finite", finite, "all compared outputs at every step")]
    if reference is not None:
        worst = _agreement(reference, outputs)
        checks.append(Check(tool, "outputs equal fmpy's", worst <= RTOL,
                            f"max deviation {worst:.1e} of the output range (limit {RTOL:g})"))
    status = outputs["exit_status"]
    checks.append(Check(tool, "exits normally", status == 0,
                        "exit status 0 after a normal exit (the exit handlers ran)" if status == 0 else
                        f"exit status {status}" + (f" (killed by signal {-status})" if status < 0 else "")))
    return checks


def run_checks(fmu: Path, scenario: Scenario = SCENARIO, python: str | os.PathLike | None = None) -> list[Check]:
    """Every check of the matrix on ``fmu``; each engine runs in its own new process of interpreter
    ``python`` (default: this one), which exits normally."""
    from fmu_build.validate import validate

    python = python or sys.executable
    runners = {tool: (lambda f, s, tool=tool: run_in(python, tool, f, s)) for tool in HOSTS}

    report = validate(fmu)
    checks = [Check("fmpy", "validate_fmu", not report.fmpy_problems,
                    f"{len(report.fmpy_problems)} problem(s)" + "".join(f"; {p}" for p in report.fmpy_problems)),
              Check("fmu-manipulation-toolbox", "fmutool -check", report.fmutool_passed,
                    "compliant with FMI-2.0, no semantic error" if report.fmutool_passed else report.fmutool_output)]
    try:
        reference = runners["fmpy"](fmu, scenario)
        checks += _engine_checks("fmpy", lambda f, s: reference, fmu, scenario, None)
    except Exception as exc:  # noqa: BLE001
        reference = None
        checks.append(Check("fmpy", "simulate_fmu runs", False, f"{type(exc).__name__}: {exc}"))
    checks += _engine_checks("ecospy", runners["ecospy"], fmu, scenario, reference)
    checks += _engine_checks("libcosimpy", runners["libcosimpy"], fmu, scenario, reference)
    checks += _engine_checks(C_HOST, lambda f, s: run_c_host(f, s, python), fmu, scenario, reference)
    return checks


def markdown(checks: list[Check], scenario: Scenario = SCENARIO, environment: str = "this process") -> str:
    """The matrix as a Markdown block between :data:`BEGIN` and :data:`END`."""
    from importlib.metadata import version

    def ver(dist):
        try:
            return version(dist)
        except Exception:  # noqa: BLE001
            return "not installed"

    lines = [BEGIN, "",
             "Generated by `python -m harness.interop.matrix --out docs/interoperability.md --fresh-env DIR`;"
             " do not edit between the markers.", "",
             f"Host environment: {environment}.", "",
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
    lines += ["", f"{passed} of {len(checks)} checks pass.", "", END]
    return "\n".join(lines)


def write_matrix(out: Path, block: str) -> None:
    """Put ``block`` between the markers of ``out`` (created with a title if missing), keeping the rest."""
    text = out.read_text() if out.exists() else f"# SBGMesh.fmu interoperability\n\n{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text = f"{text.rstrip()}\n\n{BEGIN}\n{END}\n"
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    out.write_text(head + block + tail)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m harness.interop.matrix", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="Markdown file to write")
    parser.add_argument("--fmu", help="an existing SBGMesh.fmu (default: build one)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--fresh-env", metavar="DIR", help="prepare a fresh host environment in DIR and run there")
    where.add_argument("--python", help="run the engines with this interpreter (an environment prepared before)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="sbgmesh_interop_") as tmp:
        if args.fmu:
            fmu = Path(args.fmu)
        else:
            from fmu_build.build import build
            fmu = build(tmp)
        python, environment = args.python, "the calling interpreter (the project's environment); each tool in its own process"
        if args.fresh_env:
            python = fresh_env(args.fresh_env, fmu)
        if python:
            environment = (f"a fresh virtual environment (Python {sys.version.split()[0]}) holding only the FMU's"
                           f" requirements.txt and {', '.join(HOSTS)}; the project not installed; each tool in"
                           f" its own process")
        checks = run_checks(fmu, python=python)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_matrix(out, markdown(checks, environment=environment))
    failed = [c for c in checks if not c.passed]
    print(f"wrote {out}: {len(checks) - len(failed)} of {len(checks)} checks pass")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
