"""Give the memory an estimator freed back to the operating system.

numba's kernels allocate their arrays with ``malloc``; under glibc a freed
block below the (dynamic) mmap threshold, or freed in the arena of one of the
parallel worker threads, stays resident until ``malloc_trim`` returns it. In a
pipeline of estimators that is 5-25 MB per estimator at 10^6 samples, which
adds up (measured with ``benchmarks/bench_analysis_1m.py``). ``malloc_trim(0)``
releases the free pages of every arena; elsewhere (another C library) this is a
no-op.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools


@functools.cache
def _trim():
    """glibc's ``malloc_trim``, or None where the C library has none."""
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name).malloc_trim if name else None
    except (OSError, AttributeError):
        return None


def release_free_memory() -> bool:
    """Return free heap pages to the OS; True if any were released (glibc only)."""
    trim = _trim()
    return bool(trim(0)) if trim is not None else False
