"""Interoperability matrix: SBGMesh.fmu and the native FMUs in fmpy, fmutool, ecospy (in process and, for
the native FMUs, its out-of-process proxyfmu server), libcosimpy, C hosts and the ``ecos`` command-line
tool (FMU x tool x check x result).

``python -m harness.interop.matrix --out docs/interoperability.md --fresh-env DIR``
builds the FMUs into a temporary folder (or takes ``--fmu`` and ``--native``), prepares hosts
the way a new user would (:func:`fresh_env`: a new virtual environment with the host packages
only and, for SBGMesh.fmu, its ``requirements.txt``; the project not installed; for the native
FMUs also one with fmpy alone), runs :data:`SCENARIO` in each engine there, each in its own
process (:func:`harness.interop.engines.run_in`), then the C host of the FMU's FMI version
(:data:`C_HOST_SOURCE`, :data:`C_HOST3_SOURCE`, built with gcc and fmpy's FMI headers; they
dlopen the FMU's binary as OMSimulator or Dymola do) and ``ecos simulate``, with the environment
``sbg host-env`` prints for a pythonfmu FMU and an empty one for a native FMU
(:func:`host_process_env`), and writes the matrix as Markdown between the markers :data:`BEGIN`
and :data:`END` of ``--out`` (the rest of the file is kept). fmpy's ``simulate_fmu`` is the
reference; each co-simulation engine must reproduce its outputs at every communication point to
:data:`RTOL` (relative to each output's range), and every host process must exit normally (status
0 after its exit handlers: the abort of docs/interoperability.md). Without
``--fresh-env``/``--python`` the engines run in new processes of this interpreter.
"""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .engines import COMPARED, SCENARIO, Scenario, run_fmpy, run_in  # noqa: F401 - run_fmpy: the reference

RTOL = 1e-9
"""Agreement required with fmpy, relative to each output's range over the run."""
HOSTS = ("fmpy", "ecospy", "libcosimpy")
"""Host packages installed into a fresh environment, at this environment's versions."""
C_HOST = "C host (dlopen)"
LIBCOSIM_FMI = ("libcosimpy runs FMI 1.0 and 2.0 FMUs only (libcosim has no FMI 3.0 import; its process dies by"
                " SIGSEGV when given one), so it checks the FMI 2.0 FMUs")
ECOSPY_PROXY = "ecospy (proxyfmu, out of process)"
"""ecospy with the FMU in its ``proxyfmu`` server process; checked for FMUs without Python only (a
pythonfmu FMU needs the ``sbg host-env`` lines there, which ecospy gives no way to pass)."""
FMPY_ONLY = "fmpy alone (fresh venv)"
"""fmpy in a virtual environment that holds fmpy and nothing else (its dependencies)."""
C_HOST_SOURCE = Path(__file__).resolve().parent / "c_host" / "host.c"
"""A minimal non-Python FMI 2.0 co-simulation host (dlopen, instantiate, set, step, get, free)."""
C_HOST3_SOURCE = C_HOST_SOURCE.with_name("host3.c")
"""The same for FMI 3.0 (fmi3InstantiateCoSimulation, Float64 and String variables)."""
BEGIN, END = "<!-- interop-matrix:begin -->", "<!-- interop-matrix:end -->"
"""Markers of the generated matrix in the Markdown file; text outside them is kept."""


@dataclass(frozen=True)
class Check:
    tool: str
    check: str
    passed: bool
    detail: str
    fmu: str = ""
    """File name of the FMU checked."""


def build_c_host(folder: str | os.PathLike, fmi3: bool = False) -> Path:
    """Compile :data:`C_HOST_SOURCE` (``fmi3``: :data:`C_HOST3_SOURCE`) into ``folder`` with gcc and
    the FMI headers fmpy ships."""
    import fmpy

    source = C_HOST3_SOURCE if fmi3 else C_HOST_SOURCE
    host = Path(folder) / source.stem
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-I", str(Path(fmpy.__file__).parent / "c-code"),
                    "-o", str(host), str(source), "-ldl"], check=True, capture_output=True, text=True)
    return host


def needs_python(fmu: Path) -> bool:
    """Whether ``fmu`` is a pythonfmu FMU (its binary runs the host's Python: ``resources/slavemodule.txt``)."""
    import zipfile

    with zipfile.ZipFile(fmu) as z:
        return "resources/slavemodule.txt" in z.namelist()


def host_process_env(fmu: Path, python: str | os.PathLike = sys.executable) -> dict:
    """The whole environment of a non-Python host process: for a pythonfmu FMU ``PATH`` and the lines
    ``sbg host-env FMU --python PYTHON`` prints (:func:`harness.interop.host_env.host_environment`), for
    any other FMU nothing at all (``env -i``)."""
    if not needs_python(fmu):
        return {}
    from .host_env import host_environment
    return {"PATH": "/usr/bin:/bin", **host_environment(fmu, python)[0]}


def run_c_host(fmu: Path, scenario: Scenario = SCENARIO, python: str | os.PathLike = sys.executable) -> dict:
    """:data:`SCENARIO` in the C host of the FMU's FMI version, in :func:`host_process_env`. Outputs
    as :func:`run_in` (``"wall_s"`` includes the extraction, ``"exit_status"`` the host's)."""
    import zipfile

    from fmpy import read_model_description

    env = host_process_env(fmu, python)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = [f"s:{vr[name]}={value}" if isinstance(value, str) else f"r:{vr[name]}={float(value)!r}"
            for name, value in scenario.values.items()]
    args += [f"o:{vr[name]}" for name in COMPARED]
    with tempfile.TemporaryDirectory(prefix="sbgmesh_c_host_") as tmp:
        host = build_c_host(tmp, fmi3=md.fmiVersion.startswith("3"))
        start = time.perf_counter()
        unzipdir = Path(tmp) / "fmu"
        zipfile.ZipFile(fmu).extractall(unzipdir)
        proc = subprocess.run([str(host), str(unzipdir), md.coSimulation.modelIdentifier, md.guid,
                               str(scenario.steps), repr(scenario.step), *args], capture_output=True, text=True,
                              timeout=1800, cwd=tmp, env=env)
        wall = time.perf_counter() - start
    try:
        rows = np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()])
        rows = rows.reshape(scenario.steps, 1 + len(COMPARED))
    except ValueError:
        raise RuntimeError(f"C host exited with {proc.returncode}: {proc.stderr[-1500:]}") from None
    outputs = {name: rows[:, 1 + i] for i, name in enumerate(COMPARED)}
    outputs.update(wall_s=wall, exit_status=proc.returncode)
    return outputs


ECOS_CLI = "ecos (command line)"
ECOS_DECIMALS = 6
"""The ``ecos`` command-line tool writes its CSV with 6 decimals (``%f``)."""


def ecos_cli(folder: str | os.PathLike) -> Path:
    """The ``ecos`` command-line tool of the installed ecospy wheel, copied into ``folder`` with its
    execute bit (the wheel ships it without one); it needs Debian's ``libtbb12``."""
    import shutil

    import ecospy

    target = Path(folder) / "ecos"
    shutil.copy2(Path(ecospy.__file__).parent / "binaries" / "ecos", target)
    target.chmod(0o755)
    return target


def run_ecos_cli(fmu: Path, scenario: Scenario, python: str | os.PathLike = sys.executable) -> dict:
    """The FMU alone in ``ecos simulate`` at its own start values (the tool takes start values from an
    SSP only), :data:`COMPARED` outputs after each of ``scenario.steps`` steps, read from the CSV it
    writes, with ``"exit_status"`` and ``"wall_s"``; the environment as :func:`run_c_host`'s."""
    import csv

    env = host_process_env(fmu, python)
    with tempfile.TemporaryDirectory(prefix="sbgmesh_ecos_") as tmp:
        start = time.perf_counter()
        proc = subprocess.run([str(ecos_cli(tmp)), "simulate", "--path", str(Path(fmu).resolve()), "--stepSize",
                               repr(scenario.step), "--stopTime", repr(scenario.steps * scenario.step),
                               "--noParallel"], capture_output=True, text=True, cwd=tmp, env=env, timeout=1800)
        wall = time.perf_counter() - start
        tables = sorted(Path(tmp).glob("*.csv"))
        if not tables:
            raise RuntimeError(f"ecos exited with {proc.returncode} and wrote no CSV: {proc.stdout[-800:]}"
                               f" {proc.stderr[-800:]}")
        with tables[0].open() as f:
            rows = [[c.strip() for c in row] for row in csv.reader(f)]
    column = {h.split("::")[-1].split("[")[0]: i for i, h in enumerate(rows[0])}
    body = [r for r in rows[1:] if r and r[0]][1:scenario.steps + 1]  # row 0: the initial values
    outputs = {name: np.array([float(r[column[name]]) for r in body]) for name in COMPARED}
    outputs.update(wall_s=wall, exit_status=proc.returncode)
    return outputs


def _ecos_cli_checks(fmu: Path, scenario: Scenario, python) -> list[Check]:
    """``ecos simulate`` runs the FMU at its start values and reproduces fmpy's outputs at those values
    to the CSV's :data:`ECOS_DECIMALS` decimals."""
    at_start = Scenario(values={}, step_ns=scenario.step_ns, steps=scenario.steps)
    try:
        reference = run_in(python, "fmpy", fmu, at_start)
        outputs = run_ecos_cli(fmu, at_start, python)
    except Exception as exc:  # noqa: BLE001 - the matrix reports any failure of a tool
        return [Check(ECOS_CLI, "loads, initializes and runs", False, f"{type(exc).__name__}: {exc}")]
    n = len(outputs[COMPARED[0]])
    limit = 10.0 ** -ECOS_DECIMALS
    worst = max(float(np.max(np.abs(outputs[name] - np.round(reference[name], ECOS_DECIMALS))))
                for name in COMPARED) if n == scenario.steps else math.inf
    return [Check(ECOS_CLI, "loads, initializes and runs", n == scenario.steps,
                  f"{n} of {scenario.steps} steps of {scenario.step:g} s at the FMU's start values; new process,"
                  f" {'empty environment' if not needs_python(fmu) else 'the sbg host-env lines'}:"
                  f" {outputs['wall_s']:.1f} s wall in all"),
            Check(ECOS_CLI, "outputs equal fmpy's", worst <= limit,
                  f"max deviation {worst:.1e} from fmpy's outputs rounded to the CSV's {ECOS_DECIMALS} decimals"
                  f" (limit {limit:g})"),
            _exit_check(ECOS_CLI, outputs["exit_status"])]


def fresh_env(folder: str | os.PathLike, fmu: Path | None, hosts: tuple = HOSTS) -> Path:
    """A new virtual environment in ``folder`` holding only the host packages ``hosts`` (at this
    environment's versions) and, for a pythonfmu FMU (:func:`needs_python`), its
    ``resources/requirements.txt``; its python. A native FMU needs nothing: ``fmu`` None or native."""
    import venv
    import zipfile
    from importlib.metadata import version

    folder = Path(folder)
    venv.EnvBuilder(with_pip=True, clear=True).create(folder)
    python = folder / "bin" / "python"
    packages = [f"{name}=={version(name)}" for name in hosts]
    if fmu is not None and needs_python(fmu):
        requirements = folder / "requirements.txt"
        with zipfile.ZipFile(fmu) as z:
            requirements.write_bytes(z.read("resources/requirements.txt"))
        packages = ["-r", str(requirements), *packages]
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", *packages],
                   check=True, capture_output=True, text=True, timeout=1800)
    return python


def agreement(reference: dict, other: dict) -> float:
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
        worst = agreement(reference, outputs)
        checks.append(Check(tool, "outputs equal fmpy's", worst <= RTOL,
                            f"max deviation {worst:.1e} of the output range (limit {RTOL:g})"))
    checks.append(_exit_check(tool, outputs["exit_status"]))
    return checks


def _exit_check(tool: str, status: int) -> Check:
    return Check(tool, "exits normally", status == 0,
                 "exit status 0 after a normal exit (the exit handlers ran)" if status == 0 else
                 f"exit status {status}" + (f" (killed by signal {-status})" if status < 0 else ""))


def run_checks(fmu: Path, scenario: Scenario = SCENARIO, python: str | os.PathLike | None = None,
               fmpy_only: str | os.PathLike | None = None) -> list[Check]:
    """Every check of the matrix on ``fmu``; each engine runs in its own new process of interpreter
    ``python`` (default: this one), which exits normally; with ``fmpy_only`` (the python of an
    environment holding fmpy alone) also fmpy there, which must give the same outputs."""
    from dataclasses import replace

    return [replace(c, fmu=Path(fmu).name) for c in _all_checks(fmu, scenario, python, fmpy_only)]


def _all_checks(fmu: Path, scenario: Scenario, python, fmpy_only) -> list[Check]:
    from fmu_build.validate import validate

    python = python or sys.executable
    runners = {tool: (lambda f, s, tool=tool: run_in(python, tool, f, s)) for tool in HOSTS}

    from fmpy import read_model_description

    fmi_version = read_model_description(str(fmu), validate=False).fmiVersion
    report = validate(fmu)
    checks = [Check("fmpy", "validate_fmu", not report.fmpy_problems,
                    f"{len(report.fmpy_problems)} problem(s)" + "".join(f"; {p}" for p in report.fmpy_problems)),
              Check("fmu-manipulation-toolbox", "fmutool -check", report.fmutool_passed,
                    f"compliant with FMI-{fmi_version}, no semantic error" if report.fmutool_passed
                    else report.fmutool_output)]
    try:
        reference = runners["fmpy"](fmu, scenario)
        checks += _engine_checks("fmpy", lambda f, s: reference, fmu, scenario, None)
    except Exception as exc:  # noqa: BLE001
        reference = None
        checks.append(Check("fmpy", "simulate_fmu runs", False, f"{type(exc).__name__}: {exc}"))
    checks += _engine_checks("ecospy", runners["ecospy"], fmu, scenario, reference)
    if not fmi_version.startswith("3"):  # libcosim reads FMI 1.0 and 2.0 only (LIBCOSIM_FMI)
        checks += _engine_checks("libcosimpy", runners["libcosimpy"], fmu, scenario, reference)
    if not needs_python(fmu):
        checks += _engine_checks(ECOSPY_PROXY, lambda f, s: run_in(python, "ecospy_proxy", f, s), fmu, scenario,
                                 reference)
    if fmpy_only is not None:
        checks += _engine_checks(FMPY_ONLY, lambda f, s: run_in(fmpy_only, "fmpy", f, s), fmu, scenario, reference)
    checks += _engine_checks(C_HOST, lambda f, s: run_c_host(f, s, python), fmu, scenario, reference)
    checks += _ecos_cli_checks(fmu, scenario, python)
    return checks


def markdown(checks: list[Check], scenario: Scenario = SCENARIO, environments: dict | None = None) -> str:
    """The matrix as a Markdown block between :data:`BEGIN` and :data:`END`; ``environments`` maps an
    FMU's file name to a sentence on the host environment its tools ran in."""
    from importlib.metadata import version

    def ver(dist):
        try:
            return version(dist)
        except Exception:  # noqa: BLE001
            return "not installed"

    lines = [BEGIN, "",
             "Generated by `python -m harness.interop.matrix --out docs/interoperability.md --fresh-env DIR`;"
             " do not edit between the markers.", ""]
    lines += [f"Host environment of {name}: {text}." for name, text in (environments or {}).items()]
    lines += ["",
              f"Scenario: start values {scenario.values}, {scenario.steps} fixed steps of {scenario.step:g} s. "
              f"Reference: fmpy `simulate_fmu`; an engine passes when every compared output "
              f"({', '.join(COMPARED)}) matches it at every step to {RTOL:g} of that output's range. "
              f"{ECOS_CLI} takes start values from an SSP only: it runs the FMU at its own start values, "
              f"against fmpy at the same. {LIBCOSIM_FMI}.", "",
              "Versions: " + ", ".join(f"{d} {ver(d)}" for d in
                                       ("fmpy", "pythonfmu", "ecospy", "libcosimpy", "fmu-manipulation-toolbox")),
              "", "| FMU | tool | check | result | detail |", "|---|---|---|---|---|"]
    for c in checks:
        detail = c.detail.replace("|", "\\|").replace("\n", " ")
        lines.append(f"| {c.fmu} | {c.tool} | {c.check} | {'pass' if c.passed else 'FAIL'} | {detail} |")
    passed = sum(c.passed for c in checks)
    lines += ["", f"{passed} of {len(checks)} checks pass.", "", END]
    return "\n".join(lines)


def matrix_rows(text: str, fmu: str) -> list[list[str]]:
    """The rows (FMU, tool, check, result, detail) of ``fmu`` in the matrix between the markers of ``text``."""
    block = text.split(BEGIN, 1)[1].split(END, 1)[0]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in block.splitlines()
            if line.startswith("| ") and not line.startswith("| FMU")]
    return [r for r in rows if r[0] == fmu]


def write_matrix(out: Path, block: str) -> None:
    """Put ``block`` between the markers of ``out`` (created with a title if missing), keeping the rest."""
    text = out.read_text() if out.exists() else f"# SBGMesh.fmu interoperability\n\n{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text = f"{text.rstrip()}\n\n{BEGIN}\n{END}\n"
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    out.write_text(head + block + tail)


KINDS = ("pythonfmu", "native")
"""FMU kinds of the matrix: SBGMesh.fmu (``sbg build``) and the native FMUs (``sbg build --native``)."""


def _fmus(kinds, fmu: str | None, native: str | None, tmp: str) -> dict:
    """{kind: [FMU path, ...]}: the given files, else built into ``tmp``."""
    fmus = {}
    if "pythonfmu" in kinds:
        if fmu is None:
            from fmu_build.build import build
            fmu = build(Path(tmp) / "pythonfmu")
        fmus["pythonfmu"] = [Path(fmu)]
    if "native" in kinds:
        if native is None:
            native = Path(tmp) / "native"
            subprocess.run([sys.executable, "-m", "sbg", "build", "--native", "--out", str(native)], check=True,
                           capture_output=True, text=True, timeout=1800)
        fmus["native"] = [Path(native) / "SBGMeshNative.fmu", Path(native) / "SBGMeshNative3.fmu"]
    return fmus


def _environments(kinds, fmus: dict, fresh: str | None, python: str | None) -> dict:
    """{kind: (python, fmpy-only python or None, description)}: a fresh environment per kind (and one
    holding fmpy alone for the native FMUs) in ``fresh``, else ``python``, else this interpreter."""
    here = "the calling interpreter (the project's environment); each tool in its own process"
    if fresh is None:
        return {kind: (python, None, here if python is None else f"the interpreter {python}") for kind in kinds}
    version = sys.version.split()[0]
    out = {}
    if "pythonfmu" in kinds:
        out["pythonfmu"] = (fresh_env(Path(fresh) / "pythonfmu", fmus["pythonfmu"][0]), None,
                            f"a fresh virtual environment (Python {version}) holding only the FMU's requirements.txt"
                            f" and {', '.join(HOSTS)}; the project not installed; each tool in its own process")
    if "native" in kinds:
        out["native"] = (fresh_env(Path(fresh) / "native", None),
                         fresh_env(Path(fresh) / "fmpy_only", None, hosts=("fmpy",)),
                         f"a fresh virtual environment (Python {version}) holding {', '.join(HOSTS)} and nothing"
                         f" else (no numpy beyond theirs, no scipy, no numba); `{FMPY_ONLY}` one holding fmpy alone;"
                         " the C hosts and the ecos tool with an empty environment; each tool in its own process")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m harness.interop.matrix", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="Markdown file to write")
    parser.add_argument("--kind", choices=KINDS, action="append", help="FMU kinds to check (default: both)")
    parser.add_argument("--fmu", help="an existing SBGMesh.fmu (default: build one)")
    parser.add_argument("--native", metavar="DIR",
                        help="a folder holding SBGMeshNative.fmu and SBGMeshNative3.fmu (default: build them)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--fresh-env", metavar="DIR", help="prepare fresh host environments in DIR and run there")
    where.add_argument("--python", help="run the engines with this interpreter (an environment prepared before)")
    args = parser.parse_args(argv)
    kinds = tuple(args.kind or KINDS)
    checks, environments = [], {}
    with tempfile.TemporaryDirectory(prefix="sbgmesh_interop_") as tmp:
        fmus = _fmus(kinds, args.fmu, args.native, tmp)
        for kind, (python, fmpy_only, text) in _environments(kinds, fmus, args.fresh_env, args.python).items():
            for fmu in fmus[kind]:
                environments[fmu.name] = text
                checks += run_checks(fmu, python=python, fmpy_only=fmpy_only)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_matrix(out, markdown(checks, environments=environments))
    failed = [c for c in checks if not c.passed]
    print(f"wrote {out}: {len(checks) - len(failed)} of {len(checks)} checks pass")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
