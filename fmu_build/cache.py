"""One ``SBGMesh.fmu`` per source version in a user cache, built on first use and reused.

The cache folder is ``$XDG_CACHE_HOME/sbg-fmu`` (default ``~/.cache/sbg-fmu``);
the file is ``SBGMesh-<key>.fmu`` with ``key`` the SHA-256 (first 16 hex digits)
of every bundled source file (:func:`fmu_build.build.bundled_sources`: their
paths and contents) and the pythonfmu version, so an edit of the model, the
data, the glue or the build gives a new FMU and an unchanged tree reuses the
one built before. The build goes to a temporary folder inside the cache and is
renamed into place: two processes asking at once may both build, each rename
is atomic and both files are the same FMU, so a reader never sees a partial one.
"""
from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from importlib.metadata import version
from pathlib import Path

from .build import MODEL_IDENTIFIER, bundled_sources
from .user_cache import cache_dir


def source_key(sources: list[Path] | None = None) -> str:
    """Hash of the bundled sources (default :func:`bundled_sources`) and the pythonfmu version
    (16 hex digits)."""
    digest = hashlib.sha256(f"pythonfmu {version('pythonfmu')}\n".encode())
    root = Path(__file__).resolve().parents[1]
    for path in bundled_sources() if sources is None else sources:
        name = path.relative_to(root) if path.is_relative_to(root) else path.name
        digest.update(str(name).encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def cached_fmu(log=None) -> Path:
    """The cached ``SBGMesh.fmu`` of the current sources, built (``log`` says so) if not there yet."""
    folder = cache_dir()
    target = folder / f"{MODEL_IDENTIFIER}-{source_key()}.fmu"
    if target.is_file():
        return target
    from .build import build

    folder.mkdir(parents=True, exist_ok=True)
    (log or (lambda text: print(text, file=sys.stderr)))(f"building {target} (first use of these sources) ...")
    with tempfile.TemporaryDirectory(prefix=".build-", dir=folder) as tmp:
        os.replace(build(tmp), target)
    return target
