"""The user cache folder of every FMU-build artefact (cached FMUs, compiled kernels)."""
from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/sbg-fmu``, else ``~/.cache/sbg-fmu``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "sbg-fmu"
