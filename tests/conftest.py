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
