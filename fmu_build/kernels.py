"""The compiled kernels travel in the FMU: numba's cache files, built once per source version and CPU.

numba (>= 0.68, ``numba/core/caching.py``) stamps a cache index with the SHA-256
of the source file's *content* (not its path or mtime), keeps it in the
``__pycache__`` folder next to the source, and keys each entry by the signature,
the function's bytecode and the CPU (target triple, CPU name and features,
``codegen.magic_tuple()``). So cache files made from the very files the FMU
bundles stay valid after the FMU is extracted to any folder, on a machine with
the same CPU, numba and Python; elsewhere numba ignores them and compiles (the
FMU logs that once: :func:`sbg_fmu.jit.bundled_kernels_problem`).

:func:`kernel_files` compiles the staged ``sbg_fmu`` in a fresh interpreter
(:data:`_WARM_UP`: :func:`sbg_fmu.model.compile_kernels` and a free-mode step)
and returns its ``.nbi``/``.nbc`` files, kept in
``$XDG_CACHE_HOME/sbg-fmu/kernels/<key>/`` (key: the sources, numba, Python and
the CPU) so a rebuild of unchanged sources costs nothing. A lock file makes a
second build of the same key wait for the first instead of compiling twice.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from sbg_fmu.jit import KERNEL_RECORD, cache_target

from .user_cache import cache_dir

RECORD = KERNEL_RECORD.name
"""The record of what the kernels were built for (:func:`sbg_fmu.jit.cache_target`), bundled with them."""
_SUFFIXES = (".nbi", ".nbc")
_WARM_UP = r"""
import json
from sbg_fmu import parameters
from sbg_fmu.model import Model, compile_kernels
compile_kernels()
model = Model(parameters.ModelConfig(mode="free", stiffness_model="average"))
model.advance(model.mesh_period())
model.outputs()
from sbg_fmu.jit import cache_target
print(json.dumps(cache_target()))
"""


def kernel_key(package: Path) -> str:
    """Hash of the package's sources and of this process's numba, Python and CPU (16 hex digits)."""
    digest = hashlib.sha256(json.dumps(cache_target(), sort_keys=True).encode())
    for path in sorted(package.rglob("*.py")):
        digest.update(str(path.relative_to(package)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def kernel_files(stage: Path, package: str = "sbg_fmu") -> dict[str, bytes]:
    """{file name: bytes} of numba's cache files for ``stage/package`` (the staged copy the FMU
    bundles; ``stage`` also holds what it imports, e.g. ``data``), plus :data:`RECORD`."""
    source = stage / package
    folder = cache_dir() / "kernels" / kernel_key(source)
    if not (folder / RECORD).is_file():
        folder.parent.mkdir(parents=True, exist_ok=True)
        with open(folder.parent / f".{folder.name}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
            if not (folder / RECORD).is_file():
                _compile(stage, package, folder)
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _compile(stage: Path, package: str, folder: Path) -> None:
    """Compile in a fresh interpreter on a copy of the stage; move the cache files to ``folder``."""
    with tempfile.TemporaryDirectory(prefix=".kernels-", dir=folder.parent) as tmp:
        work = Path(tmp) / "stage"
        shutil.copytree(stage, work, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc"))
        env = {k: v for k, v in os.environ.items()
               if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
        env.update(PYTHONPATH=str(work), PYTHONNOUSERSITE="1")
        proc = subprocess.run([sys.executable, "-c", _WARM_UP], capture_output=True, text=True, cwd=tmp, env=env,
                              timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the kernels of {package} failed: {proc.stderr[-2000:]}")
        out = Path(tmp) / "out"
        out.mkdir()
        for path in (work / package / "__pycache__").iterdir():
            if path.suffix in _SUFFIXES:
                shutil.copy2(path, out / path.name)
        (out / RECORD).write_text(proc.stdout.strip().splitlines()[-1] + "\n")
        os.replace(out, folder)
