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

from numba import njit


def kernel(function=None, *, inline: str = "never"):
    """``numba.njit`` with caching, NumPy error model and no reference counting."""
    decorate = njit(cache=True, error_model="numpy", inline=inline, _nrt=False)
    return decorate if function is None else decorate(function)
