"""Compilation settings of the compiled kernels (numba), in one place.

:func:`kernel` compiles a function that allocates nothing with numba's
reference counting (NRT) switched off. With NRT on, every array a hot loop
passes to a helper or binds to a name (a tuple unpacked, a row ``cells[k]``)
costs atomic incref/decref calls that the compiler does not always prune; in
the stepper they were most of the run time (a cached force-law evaluation:
64 ns with NRT, 1.3 ns without, measured with numba 0.68). A kernel cannot
create arrays: scratch space comes in through its arguments (the workspaces).
Functions that allocate keep plain ``numba.njit``.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from numba import njit

KERNEL_RECORD = Path(__file__).resolve().parent / "__pycache__" / "kernels.json"
"""Written by the FMU build next to the bundled cache files: :func:`cache_target` of the build."""


def kernel(function=None, *, inline: str = "never"):
    """``numba.njit`` with caching, NumPy error model and no reference counting."""
    decorate = njit(cache=True, error_model="numpy", inline=inline, _nrt=False)
    return decorate if function is None else decorate(function)


class EntryPoints:
    """Direct calls of compiled kernels with arguments of fixed types.

    numba resolves the types of every argument on each call of a kernel; for
    grouped arguments (named tuples of arrays) that costs about 15 us per call
    (1 us for loose arrays), against about 1 us for the call itself through the
    compiled entry point. A model calls its kernels with arguments of the same
    types every time, so it looks the entry point up once per kernel
    (``Dispatcher.compile`` for the argument types: compiled, or loaded from
    the cache) and calls it directly. The caller guarantees fixed types (e.g.
    ``int`` step counts, ``float`` step sizes).
    """

    def __init__(self):
        self._entries = {}

    def __call__(self, dispatcher, *args):
        entry = self._entries.get(dispatcher)
        if entry is None:
            if hasattr(dispatcher, "compile"):
                entry = dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))
            else:  # NUMBA_DISABLE_JIT: the kernel is the plain Python function
                entry = dispatcher
            self._entries[dispatcher] = entry
        return entry(*args)


def cache_target() -> dict:
    """What numba (>= 0.68) keys a cache entry by, besides the source and the signature: its version,
    Python's, and the target (triple, CPU name, CPU features: ``codegen.magic_tuple()``)."""
    import numba
    from numba.core.registry import cpu_target

    return {"numba": numba.__version__, "python": "%d.%d" % sys.version_info[:2],
            "target": [str(x) for x in cpu_target.target_context.codegen().magic_tuple()]}


def bundled_kernels_problem() -> str | None:
    """Why the compiled kernels bundled with this package (an FMU's) will not be used here, or None
    (no record: the package is not an FMU's and numba's cache works as usual)."""
    try:
        built = json.loads(KERNEL_RECORD.read_text())
    except (OSError, ValueError):
        return None
    here = cache_target()
    if built == here:
        return None
    differs = ", ".join(f"{name} {built.get(name)} (here {value})" for name, value in here.items()
                        if built.get(name) != value)
    return (f"the compiled kernels bundled in {KERNEL_RECORD.parent} were built for {differs}: numba"
            f" compiles them on first use instead (about 30 s on a 2-core machine) and caches them there")
