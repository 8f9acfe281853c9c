"""The native FMUs in C hosts with an empty environment (``env -i``: no Python, no LD_PRELOAD, no
PYTHONHOME): the project's FMI 2.0 C host and a small FMI 3.0 one print sbg_fmu.Model's outputs bit
for bit (``%.17g`` round-trips a double)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import fmpy
import pytest
from fmpy import read_model_description

from harness.interop.matrix import build_c_host
from native_fmus import twin, twin_outputs, unzipped

HOST3_SOURCE = Path(__file__).resolve().parent / "fmi3_host.c"
COMPARED = ("DTE", "DTE_dot", "DMT", "mesh_stiffness", "pinion_angle", "step_rms_DTE_bar", "step_max_DTE_bar")
VALUES = {"stiffness_model": "average", "damping_ratio": 0.03, "n_s": 15688.0 * 2.1, "T_m": 120.0}
STEPS, STEP = 40, 60.0 / (12 * 15688.0 * 2.1) / 2


def _fmi3_host(folder: Path) -> Path:
    host = folder / "fmi3_host"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-I", str(Path(fmpy.__file__).parent / "c-code"),
                    "-o", str(host), str(HOST3_SOURCE), "-ldl"], check=True, capture_output=True, text=True)
    return host


@pytest.mark.parametrize("version", [2, 3])
def test_a_c_host_with_an_empty_environment_prints_the_model_outputs_bit_for_bit(tmp_path, version):
    unzipdir = unzipped(version)
    md = read_model_description(str(unzipdir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    host = build_c_host(tmp_path) if version == 2 else _fmi3_host(tmp_path)
    args = [f"s:{vr[k]}={v}" if isinstance(v, str) else f"r:{vr[k]}={v!r}" for k, v in VALUES.items()]
    args += [f"o:{vr[name]}" for name in COMPARED]
    proc = subprocess.run(["env", "-i", str(host), str(unzipdir), md.coSimulation.modelIdentifier, md.guid,
                           str(STEPS), repr(STEP), *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    rows = [[float(x) for x in line.split()[1:]] for line in proc.stdout.splitlines()]
    model = twin(VALUES)
    expected = []
    for _ in range(STEPS):
        model.advance(STEP)
        expected.append(list(twin_outputs(model, COMPARED).values()))
    assert rows == expected
