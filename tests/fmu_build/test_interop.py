"""SBGMesh.fmu in two independent co-simulation engines (ecospy, libcosimpy) gives fmpy's outputs;
the interoperability matrix regenerates with every check passing."""
from pathlib import Path

import pytest

from harness.interop import matrix as interop

COMMITTED = Path(__file__).resolve().parents[2] / "docs" / "interoperability.md"


def _rows(text, fmu="SBGMesh.fmu"):
    return interop.matrix_rows(text, fmu)


def test_the_generator_replaces_only_the_matrix_between_its_markers(tmp_path):
    out = tmp_path / "doc.md"
    out.write_text(f"# title\n\nintro\n\n{interop.BEGIN}\nold\n{interop.END}\n\n## kept section\n")
    interop.write_matrix(out, f"{interop.BEGIN}\nnew\n{interop.END}")
    assert out.read_text() == f"# title\n\nintro\n\n{interop.BEGIN}\nnew\n{interop.END}\n\n## kept section\n"


@pytest.fixture(scope="module")
def regenerated(fmu_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("interop") / "interoperability.md"
    status = interop.main(["--out", str(out), "--kind", "pythonfmu", "--fmu", str(fmu_file)])
    return status, _rows(out.read_text())


@pytest.mark.parametrize("tool", ["ecospy", "libcosimpy"])
def test_engine_runs_the_fmu_and_reproduces_fmpys_outputs(regenerated, tool):
    rows = {check: (result, detail) for _, t, check, result, detail in regenerated[1] if t == tool}
    assert rows["loads, initializes and runs"][0] == "pass", rows
    assert rows["outputs equal fmpy's"][0] == "pass", rows


def test_regenerated_matrix_passes_every_check_and_has_the_committed_rows(regenerated):
    status, rows = regenerated
    assert status == 0
    assert rows and all(r[3] == "pass" for r in rows), rows
    assert [r[:3] for r in rows] == [r[:3] for r in _rows(COMMITTED.read_text())]


@pytest.mark.parametrize("status, passed, detail", [(0, True, "exit status 0"), (-6, False, "killed by signal 6"),
                                                    (139, False, "exit status 139")])
def test_exits_normally_check_fails_for_a_host_that_dies_at_exit(status, passed, detail):
    import numpy as np

    outputs = {name: np.zeros(interop.SCENARIO.steps) for name in interop.COMPARED}
    outputs.update(wall_s=1.0, exit_status=status)
    checks = interop._engine_checks("fmpy", lambda f, s: outputs, Path("SBGMesh.fmu"), interop.SCENARIO, None)
    row = next(c for c in checks if c.check == "exits normally")
    assert row.passed is passed and detail in row.detail


def test_the_engines_scenario_runs_at_the_papers_low_torque_and_imports_nothing_of_the_project():
    """engines.py runs as a plain script in fresh environments: its torque is written out, and must stay
    harness.regimes.LOW_TORQUE; the file must not import the project's packages."""
    import ast

    from harness.interop import engines
    from harness.regimes import LOW_TORQUE

    assert engines.SCENARIO.values["T_m"] == LOW_TORQUE
    tree = ast.parse(open(engines.__file__).read())
    relative = [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level > 0]
    project = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
               if a.name.split(".")[0] in ("harness", "sbg", "sbg_fmu", "sbg_fmi", "fmu_build", "fmiglue")]
    assert not relative and not project
