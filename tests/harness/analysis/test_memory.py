"""Freed heap memory goes back to the OS between estimators (glibc's malloc_trim)."""
from pathlib import Path

import numpy as np

from harness.analysis._memory import release_free_memory


def resident_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return float(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS")


def test_freed_small_blocks_leave_the_resident_set_after_release():
    # 4000 blocks of 64 KiB come from the heap (below the mmap threshold); keeping the last
    # one pins the heap's top, so free() alone returns none of the 250 MB below it.
    blocks = [np.ones(8192) for _ in range(4000)]
    last = blocks.pop()
    held = resident_mb()
    del blocks
    freed_only = resident_mb()
    assert release_free_memory()
    released = resident_mb()
    assert freed_only > held - 50   # free() alone kept them resident
    assert released < held - 200    # the release gave the 250 MB back
    assert last.sum() == 8192
