"""The SSP package and the three engines: fmpy master (from the .ssd), ecospy, libcosimpy agree."""
import zipfile

import numpy as np
import pytest

from harness.cosim import master

ENGINE_RTOL = 1e-9
"""Agreement of the engines, relative to each signal's largest magnitude. All three run the same
fixed-step Jacobi scheme on the same FMUs; measured over the 0.03 s run: ecospy = fmpy master bit for
bit, libcosim within about 1e-10 (docs/drivetrain.md; its time is integer nanoseconds, so its FMUs see slightly different
communication points; the largest relative difference is in the small damper power)."""


def test_ssp_package_holds_ssd_fmus_and_parameter_sets(steady_ssp, steady_system):
    names = set(zipfile.ZipFile(steady_ssp).namelist())
    assert "SystemStructure.ssd" in names
    assert {f"resources/{c.fmu}.fmu" for c in steady_system.components} <= names
    assert {f"resources/{c.name}.ssv" for c in steady_system.components} <= names


def test_ssd_reads_back_to_the_same_system(steady_from_ssd, steady_system):
    assert steady_from_ssd == steady_system


@pytest.mark.parametrize("engine", ["ecospy", "libcosim"])
def test_engine_matches_the_fmpy_jacobi_master_on_every_signal(steady_runs, engine):
    ref, other = steady_runs["fmpy"], steady_runs[engine]
    assert np.array_equal(ref.t, other.t)
    for name in ref.signals:
        a, b = ref[name][1:], other[name][1:]  # sample 0: ecospy reports outputs only after a step
        scale = max(np.max(np.abs(a)), 1e-300)
        assert np.max(np.abs(a - b)) <= ENGINE_RTOL * scale, name


def test_gauss_seidel_agrees_with_jacobi_to_the_coupling_error(steady_from_ssd, unzipdirs, steady_runs):
    gs = master.run(steady_from_ssd, unzipdirs, "gauss-seidel", stop_time=0.01)
    ja = steady_runs["fmpy"]
    n = len(gs.t)
    for name in ("gear.pinion_speed", "load.w", "gear.DTE_bar"):
        a, b = gs[name], ja[name][:n]
        assert np.max(np.abs(a - b)) <= 2e-2 * np.max(np.abs(b)), name


def test_ssd_connections_join_an_output_to_an_input_of_the_same_type_and_unit(steady_ssp):
    import xml.etree.ElementTree as ET

    from harness.cosim.ssp import NS

    root = ET.fromstring(zipfile.ZipFile(steady_ssp).read("SystemStructure.ssd"))
    assert root.tag == f"{{{NS['ssd']}}}SystemStructureDescription" and root.get("version") == "1.0"
    assert [child.tag.split("}")[1] for child in root] == ["System", "Units", "DefaultExperiment", "Annotations"]
    units = {u.get("name") for u in root.iter(f"{{{NS['ssc']}}}Unit")}
    connectors = {}
    for comp in root.iter(f"{{{NS['ssd']}}}Component"):
        assert [c.tag.split("}")[1] for c in comp] == ["Connectors", "ParameterBindings"]
        for con in comp.find("ssd:Connectors", NS):
            (kind,) = list(con)
            connectors[comp.get("name"), con.get("name")] = (con.get("kind"), kind.tag, kind.get("unit"))
            if kind.get("unit") is not None:
                assert kind.get("unit") in units
    connections = list(root.iter(f"{{{NS['ssd']}}}Connection"))
    assert len(connections) == 12
    for c in connections:
        start = connectors[c.get("startElement"), c.get("startConnector")]
        end = connectors[c.get("endElement"), c.get("endConnector")]
        assert start[0] == "output" and end[0] == "input"
        assert start[1:] == end[1:], (c.attrib, start, end)
