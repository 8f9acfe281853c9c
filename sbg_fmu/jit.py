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
            entry = dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))
            self._entries[dispatcher] = entry
        return entry(*args)
