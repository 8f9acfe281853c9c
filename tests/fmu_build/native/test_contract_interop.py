"""The native FMUs in every tool of the interoperability matrix: fmpy (validate_fmu, simulate_fmu),
fmutool -check, ecospy and libcosimpy in process, the C hosts and the ``ecos`` command-line tool with an
empty environment, ecospy's out-of-process proxyfmu server; every check passes and the committed
matrix has the same rows (but those of fmpy in a fresh environment holding fmpy alone:
``test_contract_hosts``, slow)."""
from pathlib import Path

import pytest

from harness.interop import matrix as interop

COMMITTED = Path(__file__).resolve().parents[3] / "docs" / "interoperability.md"


@pytest.fixture(scope="module")
def regenerated(native_fmus, tmp_path_factory):
    if set(native_fmus) != {"fmi2", "fmi3"} or native_fmus["fmi2"].parent != native_fmus["fmi3"].parent:
        pytest.fail("the interop matrix runs on one native build: unset SBG_CONTRACT_FMU2/3 for this test")
    out = tmp_path_factory.mktemp("interop") / "interoperability.md"
    status = interop.main(["--out", str(out), "--kind", "native", "--native", str(native_fmus["fmi2"].parent)])
    return status, out.read_text()


@pytest.mark.parametrize("fmu", ["SBGMeshNative.fmu", "SBGMeshNative3.fmu"])
def test_every_tool_of_the_matrix_runs_the_native_fmu_and_every_check_passes(regenerated, fmu):
    rows = interop.matrix_rows(regenerated[1], fmu)
    failed = [r for r in rows if r[3] != "pass"]
    assert rows and not failed, failed
    committed = [r[:3] for r in interop.matrix_rows(COMMITTED.read_text(), fmu)
                 if r[1] != interop.FMPY_ONLY]  # fresh-environment rows (--fresh-env; here the slow test's)
    assert [r[:3] for r in rows] == committed
