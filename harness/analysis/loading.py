"""Reading one scalar series for ``sbg analyze``: ``.npy``, ``.csv`` or a harness ``.h5`` trace.

Every failure is a :class:`ValueError` whose message names the file and what
is wrong with it (missing, a directory, empty, not an array, NaN at given
samples), never a traceback from numpy or h5py. ``h5py`` is imported only for
``.h5`` files.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._validation import describe_non_finite

SUFFIXES = (".npy", ".csv", ".h5", ".hdf5")
NPY_MAGIC = b"\x93NUMPY"


@dataclass(frozen=True)
class Trace:
    """A scalar series ``x`` (n_samples,), its sampling interval ``dt`` [s] (or
    None) and samples per mesh period (or None)."""

    x: np.ndarray
    dt: float | None
    samples_per_mesh_period: float | None


def load_trace(path: Path) -> Trace:
    """Read ``.npy`` (first column of a 2-D array), ``.csv`` (first column, an
    optional header line) or a harness ``.h5`` trace (dataset ``dte_bar``,
    attribute ``dt`` [s], optional ``samples_per_mesh_period``).

    The series is returned as float64 and must be finite: NaN or inf are
    reported with their count and sample indices.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"FILE '{path}' is a directory, not a file.")
    if not path.is_file():
        raise ValueError(f"FILE '{path}' does not exist.")
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"FILE must be .npy, .csv or .h5, got '{suffix}'.")
    if path.stat().st_size == 0:
        raise ValueError(f"FILE '{path}' is empty (0 bytes).")
    if suffix == ".npy":
        trace = Trace(_first_column(_read_npy(path), path), None, None)
    elif suffix == ".csv":
        trace = Trace(_read_csv(path), None, None)
    else:
        trace = _read_h5(path)
    if not np.all(np.isfinite(trace.x)):
        raise ValueError(f"the series in '{path}' has {describe_non_finite(trace.x)}.")
    return trace


def _read_npy(path: Path) -> np.ndarray:
    with open(path, "rb") as f:
        if f.read(len(NPY_MAGIC)) != NPY_MAGIC:
            raise ValueError(f"FILE '{path}' is not a .npy file (it does not start with the "
                             "NumPy format header).")
    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, EOFError, OSError) as exc:  # a pickle, a bad header, a truncated file
        raise ValueError(f"FILE '{path}' is not a readable .npy array ({_first_line(exc)}).") \
            from None
    if not np.issubdtype(data.dtype, np.number):
        raise ValueError(f"FILE '{path}' holds {data.dtype} data, not numbers.")
    return data


def _read_csv(path: Path) -> np.ndarray:
    with open(path, encoding="utf-8", errors="replace") as f:
        first = f.readline().split(",")[0].strip()
    try:
        float(first)
        skip = 0
    except ValueError:
        skip = 1  # a header line
    try:
        data = np.loadtxt(path, delimiter=",", usecols=0, skiprows=skip, ndmin=1)
    except ValueError as exc:
        raise ValueError(f"FILE '{path}': {_first_line(exc)}.") from None
    return np.asarray(data, dtype=float)


def _read_h5(path: Path) -> Trace:
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"FILE '{path}' is not a readable HDF5 file ({_first_line(exc)}).") \
            from None
    with f:
        if "dte_bar" not in f:
            raise ValueError(f"'{path}' has no dataset 'dte_bar'.")
        x = np.asarray(f["dte_bar"][...], dtype=float)
        if x.ndim != 1:
            raise ValueError(f"dataset 'dte_bar' must be 1-D, got shape {x.shape}.")
        if "dt" not in f.attrs:
            raise ValueError(f"'{path}' has no attribute 'dt' (sampling interval in s).")
        spm = f.attrs.get("samples_per_mesh_period")
        return Trace(x, float(f.attrs["dt"]), None if spm is None else float(spm))


def _first_column(data: np.ndarray, path: Path) -> np.ndarray:
    data = np.asarray(data, dtype=float)
    if data.ndim == 0 or data.ndim > 2:
        raise ValueError(f"FILE '{path}' must hold a 1-D or 2-D array, got shape {data.shape}.")
    return data if data.ndim == 1 else data[:, 0]


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
