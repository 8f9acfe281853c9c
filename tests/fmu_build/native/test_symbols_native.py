"""The native FMUs' binaries hold no Python: their dynamic section needs libc and libm only, and no
symbol of Python, numba's run time (NRT) or numba's helpers is left undefined."""
from __future__ import annotations

import re
import subprocess
import zipfile

import pytest

from fmu_build.native import emit
from fmu_build.native.compiled import compiled_object
from native_fmus import built

BINARIES = {2: "binaries/linux64/SBGMeshNative.so", 3: "binaries/x86_64-linux/SBGMeshNative3.so"}
OBJECT_UNDEFINED = {"fmod", "memset", "memcpy", "memmove", "sincos", "sin", "cos", "exp", "log", "pow",
                    "numba_nextafter"}
"""What the emitted object may leave to the C layer and libm/libc (numba_nextafter: np.spacing)."""
FORBIDDEN = re.compile(r"^(_?Py|NRT_|numba_|_ZN\d+numba)")


def _binary(tmp_path, version: int):
    with zipfile.ZipFile(built()[version]) as archive:
        path = tmp_path / f"lib{version}.so"
        path.write_bytes(archive.read(BINARIES[version]))
    return path


def _undefined(path) -> set[str]:
    out = subprocess.run(["nm", "-D", "--undefined-only", str(path)], capture_output=True, text=True, check=True)
    return {line.split()[-1].split("@")[0] for line in out.stdout.splitlines() if line.strip()}


@pytest.mark.parametrize("version", [2, 3])
def test_the_binary_needs_libc_and_libm_only_and_leaves_no_python_or_numba_symbol_undefined(tmp_path, version):
    path = _binary(tmp_path, version)
    dynamic = subprocess.run(["readelf", "-d", str(path)], capture_output=True, text=True, check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dynamic))
    assert needed <= {"libc.so.6", "libm.so.6"} and "libc.so.6" in needed, needed
    undefined = _undefined(path)
    assert not [s for s in undefined if FORBIDDEN.match(s)], undefined
    exported = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True,
                              check=True).stdout
    names = {line.split()[-1] for line in exported.splitlines() if line.strip()}
    assert names and all(n.startswith(f"fmi{version}") for n in names), names  # the FMI functions only
    assert f"fmi{version}DoStep" in names


def test_the_emitted_object_leaves_only_libm_libc_and_nextafter_undefined(tmp_path):
    obj = tmp_path / "entries.o"
    obj.write_bytes(compiled_object()[0])
    out = subprocess.run(["nm", "--undefined-only", str(obj)], capture_output=True, text=True, check=True).stdout
    undefined = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert undefined <= OBJECT_UNDEFINED, undefined - OBJECT_UNDEFINED
    header = subprocess.run(["readelf", "-h", str(obj)], capture_output=True, text=True, check=True).stdout
    assert "REL (Relocatable file)" in header and "X86-64" in header


def test_the_object_targets_the_baseline_cpu_without_host_instructions(tmp_path):
    """No AVX (VEX-encoded) instruction: x86-64-v2 is SSE4.2 at most, whatever CPU built it."""
    obj = tmp_path / "entries.o"
    obj.write_bytes(compiled_object()[0])
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(obj)], capture_output=True, text=True,
                          check=True).stdout
    assert re.search(r"\tmulsd|\taddsd", text)  # the object has floating-point code at all
    assert not re.search(r"\t(v[a-z0-9]+)\s+%[xyz]mm", text)  # no VEX/EVEX register instruction


def test_the_build_refuses_a_numba_it_is_not_tested_with(monkeypatch):
    import numba

    monkeypatch.setattr(numba, "__version__", "0.99.0")
    with pytest.raises(RuntimeError, match=r"tested with numba==0\.68\.1 llvmlite==.*pip install numba==0\.68\.1"):
        emit.check_versions()
