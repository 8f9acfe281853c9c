"""The entries' object, compiled once per source version in a fresh interpreter and kept in the user cache.

numba's cache notices an edit of a function's own file only, not of the kernels it inlines from other
files, so a cached entry could hold an old kernel. The object is therefore compiled in a new
interpreter whose numba cache is a folder of its own, keyed by the sources of ``sbg_fmu`` and
``fmu_build/native`` and by numba, Python and the CPU (:func:`object_key`), and the object and its
entries' symbol names are kept in ``$XDG_CACHE_HOME/sbg-fmu/native/<key>/``: a rebuild of unchanged
sources costs nothing, a changed kernel is always compiled afresh. A lock file makes a second build
of the same key wait for the first.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import sbg_fmu

from ..kernels import kernel_key
from ..user_cache import cache_dir

NATIVE_SOURCES = Path(__file__).resolve().parent
PROJECT_ROOT = NATIVE_SOURCES.parents[1]  # the folder holding the fmu_build and sbg_fmu packages
_COMPILE = r"""
import json, sys
from pathlib import Path
from fmu_build.native import emit
from fmu_build.native.entries import ENTRIES
out = Path(sys.argv[1])
(out / "entries.o").write_bytes(emit.emit_object(ENTRIES))
(out / "symbols.json").write_text(json.dumps(emit.entry_symbols(ENTRIES)))
"""


def object_key() -> str:
    """Hash of the model's and the entries' sources and of numba, Python and the CPU (16 hex digits)."""
    parts = (kernel_key(Path(sbg_fmu.__file__).resolve().parent), kernel_key(NATIVE_SOURCES))
    return hashlib.sha256("".join(parts).encode()).hexdigest()[:16]


def compiled_object() -> tuple[bytes, dict[str, str]]:
    """(the ELF object of the entries, {entry: symbol}), from the cache or compiled now."""
    folder = cache_dir() / "native" / object_key()
    if not (folder / "symbols.json").is_file():
        folder.parent.mkdir(parents=True, exist_ok=True)
        with open(folder.parent / f".{folder.name}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
            if not (folder / "symbols.json").is_file():
                _compile(folder)
    return (folder / "entries.o").read_bytes(), json.loads((folder / "symbols.json").read_text())


def _compile(folder: Path) -> None:
    with tempfile.TemporaryDirectory(prefix=".native-", dir=folder.parent) as tmp:
        out = Path(tmp) / "out"
        out.mkdir()
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
        env["NUMBA_CACHE_DIR"] = str(Path(tmp) / "numba")
        # the new interpreter imports this very tree, installed or not (a source checkout run with -m)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(PROJECT_ROOT), env.get("PYTHONPATH"))))
        proc = subprocess.run([sys.executable, "-c", _COMPILE, str(out)], capture_output=True, text=True,
                              cwd=tmp, env=env, timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the native entries failed: {proc.stderr[-3000:]}")
        os.replace(out, folder)
