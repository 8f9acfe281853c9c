"""Input checks for the public entry points of :mod:`harness.analysis`.

Every helper raises :class:`ValueError` naming the argument and the limit it
violates, so a caller sees what to change rather than a traceback from deep
inside a numba kernel.
"""
from __future__ import annotations

import numpy as np


def as_series(x, name: str = "x", min_length: int = 2) -> np.ndarray:
    """Return ``x`` as a finite 1-D float64 array of length >= ``min_length``."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"`{name}` must be 1-D (n_samples,), got shape {arr.shape}.")
    if arr.shape[0] < min_length:
        raise ValueError(f"`{name}` must have at least {min_length} samples, got {arr.shape[0]}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite: {describe_non_finite(arr)}.")
    return np.ascontiguousarray(arr)


def describe_non_finite(arr: np.ndarray, shown: int = 5) -> str:
    """``"3 NaN and 1 inf at samples 10, 20, 30, 3999"``: what is not finite, and where."""
    flat = np.asarray(arr).reshape(arr.shape[0], -1)
    bad = np.nonzero(~np.all(np.isfinite(flat), axis=1))[0]
    n_nan, n_inf = int(np.isnan(flat).sum()), int(np.isinf(flat).sum())
    what = " and ".join(f"{n} {kind}" for n, kind in ((n_nan, "NaN"), (n_inf, "inf")) if n)
    where = ", ".join(str(i) for i in bad[:shown]) + (", ..." if bad.shape[0] > shown else "")
    return f"{what} at sample{'s' if bad.shape[0] > 1 else ''} {where}"


def as_points(points, name: str = "points", min_length: int = 2) -> np.ndarray:
    """Return ``points`` as a finite (n_points, dim) float64 array, without copying.

    A 1-D input is read as a scalar series, i.e. shape (n, 1). A float64 input
    comes back as it is, strided views included (the delay embedding of
    :func:`~harness.analysis.embedding.embed` stays a view of its series).
    """
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"`{name}` must have shape (n_points, dim), got {arr.shape}.")
    if arr.shape[0] < min_length:
        raise ValueError(f"`{name}` must have at least {min_length} points, got {arr.shape[0]}.")
    if arr.shape[1] < 1:
        raise ValueError(f"`{name}` must have dim >= 1, got {arr.shape[1]}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite: {describe_non_finite(arr)}.")
    return arr


def check_int(value, name: str, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"`{name}` must be an integer, got {value!r}.")
    value = int(value)
    if value < minimum:
        raise ValueError(f"`{name}` must be >= {minimum}, got {value}.")
    if maximum is not None and value > maximum:
        raise ValueError(f"`{name}` must be <= {maximum}, got {value}.")
    return value


def check_positive(value, name: str, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float > 0 (or >= 0 with ``allow_zero``)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a number, got {value!r}.") from None
    if not np.isfinite(value):
        raise ValueError(f"`{name}` must be finite, got {value}.")
    if value < 0 or (value == 0 and not allow_zero):
        limit = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"`{name}` must be {limit}, got {value}.")
    return value


def check_rng(rng, name: str = "rng") -> np.random.Generator:
    """Require an explicit :class:`numpy.random.Generator`."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"`{name}` must be a numpy.random.Generator, got {type(rng).__name__}.")
    return rng
