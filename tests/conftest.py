"""Shared fixtures."""
import json
import shutil
from pathlib import Path

import pytest

from sbg_fmu import datasets


@pytest.fixture
def dataset_copy(tmp_path):
    """Copy a bundled data set into tmp_path; optional parameter overrides."""

    def make(name: str = "paper_tables_gte", **overrides) -> Path:
        target = tmp_path / f"{name}_copy"
        shutil.copytree(datasets.DATA_ROOT / name, target)
        if overrides:
            path = target / "parameters.json"
            meta = json.loads(path.read_text())
            for key, value in overrides.items():
                meta["parameters"][key]["value"] = value
            path.write_text(json.dumps(meta, indent=1))
        return target

    return make



def _native_builds():
    """``tests/fmu_build/native/native_fmus.py``, the native FMU tests' one build per process, as the
    module those tests import (so that a session builds once, whichever tests ask first)."""
    import importlib.util
    import sys

    if "native_fmus" not in sys.modules:
        path = Path(__file__).resolve().parent / "fmu_build" / "native" / "native_fmus.py"
        spec = importlib.util.spec_from_file_location("native_fmus", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules["native_fmus"] = module
        spec.loader.exec_module(module)
    return sys.modules["native_fmus"]


@pytest.fixture(scope="session")
def native_fmus() -> dict:
    """{"fmi2": SBGMeshNative.fmu, "fmi3": SBGMeshNative3.fmu}, built once per process, or the files
    that ``SBG_CONTRACT_FMU2`` / ``SBG_CONTRACT_FMU3`` name (other FMUs with SBGMesh's variables, e.g.
    SBGMesh.fmu, to see which of the native FMUs' guarantees it lacks)."""
    import os

    override = {kind: os.environ.get(f"SBG_CONTRACT_FMU{kind[-1]}") for kind in ("fmi2", "fmi3")}
    if any(override.values()):
        return {kind: Path(path) for kind, path in override.items() if path}
    built = _native_builds().built()
    return {"fmi2": built[2], "fmi3": built[3]}
