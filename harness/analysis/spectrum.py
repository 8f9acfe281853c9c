"""FFT amplitude spectra in units of the mesh frequency, peaks and sidebands.

The paper (Section 4.5, Eqs. 20-22) reads quasi-periodic spectra as families
of lines at constant frequency shifts: ``Omega_n = Omega_0 + n beta_2``
(Eq. 20) and ``Omega_{n,m} = Omega_n + m beta_1`` (Eq. 21), with the torus
period ``T ~ 2 pi / beta`` (Eq. 22). :func:`sidebands` measures the lines of
such a family; :func:`line_spacing` estimates ``beta`` from detected peaks.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ._validation import as_series, check_int, check_positive


class Window(enum.Enum):
    """Taper applied before the FFT."""

    RECTANGULAR = "rectangular"
    HANN = "hann"


@dataclass(frozen=True)
class Spectrum:
    """Single-sided amplitude spectrum.

    frequency : (n_bins,) [Hz]; order : (n_bins,) frequency / mesh frequency
    [-]; amplitude : (n_bins,) peak amplitude of a sinusoid at that bin [unit
    of x] (window coherent gain removed); mesh_frequency [Hz].
    """

    frequency: np.ndarray
    order: np.ndarray
    amplitude: np.ndarray
    mesh_frequency: float


def spectrum(x, *, dt: float, mesh_frequency: float, window: Window = Window.HANN,
             detrend: bool = True) -> Spectrum:
    """Amplitude spectrum ``A_k = c_k |X_k| / sum(w)``, c = 1 at DC and Nyquist, else 2.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    dt : float
        Sampling interval [s].
    mesh_frequency : float
        Mesh frequency f_m [Hz] (the paper's ``omega_m / (2 pi)``); orders are f / f_m.
    window : Window, default Window.HANN
    detrend : bool, default True
        Remove the mean first (the DC line otherwise leaks into low orders).

    Returns
    -------
    Spectrum
        A sinusoid of amplitude a on a bin shows as a (a line between bins
        loses up to 15 % with Hann, 36 % rectangular: scalloping).
    """
    x = as_series(x, min_length=4)
    dt = check_positive(dt, "dt")
    fm = check_positive(mesh_frequency, "mesh_frequency")
    if detrend:
        x = x - x.mean()
    w = np.hanning(x.shape[0]) if window is Window.HANN else np.ones(x.shape[0])
    amp = np.abs(np.fft.rfft(x * w)) / w.sum()
    amp[1:] *= 2.0
    if x.shape[0] % 2 == 0:
        amp[-1] /= 2.0
    f = np.fft.rfftfreq(x.shape[0], dt)
    return Spectrum(f, f / fm, amp, fm)


@dataclass(frozen=True)
class Peaks:
    """Spectral peaks, strongest first: order [-], frequency [Hz], amplitude, bin index."""

    order: np.ndarray
    frequency: np.ndarray
    amplitude: np.ndarray
    index: np.ndarray


def find_peaks(spec: Spectrum, *, max_peaks: int = 20, min_relative: float = 1e-3) -> Peaks:
    """Local maxima with amplitude >= ``min_relative`` x the largest, strongest first."""
    max_peaks = check_int(max_peaks, "max_peaks", 1)
    check_positive(min_relative, "min_relative")
    from scipy.signal import find_peaks as scipy_find_peaks  # 80 MB: imported when used

    a = spec.amplitude
    idx, _ = scipy_find_peaks(a, height=min_relative * a.max())
    idx = idx[np.argsort(a[idx])[::-1][:max_peaks]]
    return Peaks(spec.order[idx], spec.frequency[idx], a[idx], idx)


def line_spacing(peaks: Peaks, *, resolution: float) -> float:
    """Fundamental constant shift beta [order units] of a set of lines.

    The largest beta such that every peak order is within ``resolution`` of
    an integer multiple of beta is searched among the candidates
    ``order_i / k`` (k = 1..64) and pairwise differences. For an nT orbit the
    answer is 1/n (lines at multiples of f_m / n). Returns NaN for < 2 peaks.
    """
    check_positive(resolution, "resolution")
    o = np.sort(peaks.order[peaks.order > resolution])
    if o.size < 2:
        return float("nan")
    cands = np.concatenate([o[:, None] / np.arange(1, 65)[None, :], np.abs(np.diff(o))[:, None]],
                           axis=None)
    for beta in np.sort(cands[cands > 2 * resolution])[::-1]:
        if np.all(np.abs(o / beta - np.round(o / beta)) * beta <= resolution):
            return float(beta)
    return float("nan")


@dataclass(frozen=True)
class Sidebands:
    """Lines ``carrier + n * spacing`` (Eq. 20), n = offsets.

    carrier, spacing : [orders]; offsets : (k,) int; order : (k,) order found
    (NaN if no peak within tolerance); amplitude : (k,) (NaN if absent);
    torus_period : 1 / (spacing f_m) [s] = 2 pi / beta (Eq. 22).
    """

    carrier: float
    spacing: float
    offsets: np.ndarray
    order: np.ndarray
    amplitude: np.ndarray
    torus_period: float


def sidebands(spec: Spectrum, *, carrier: float, spacing: float, n_side: int = 3,
              tolerance: float | None = None, peaks: Peaks | None = None) -> Sidebands:
    """Measure the family ``carrier + n spacing``, n = -n_side..n_side (Eqs. 20-22).

    Each line is the strongest detected peak (``peaks``, default
    :func:`find_peaks` with 200 peaks) within ``tolerance`` orders of its
    nominal position (default: two frequency bins).
    """
    check_positive(spacing, "spacing")
    n_side = check_int(n_side, "n_side", 1)
    bin_w = spec.order[1] - spec.order[0]
    tol = 2 * bin_w if tolerance is None else check_positive(tolerance, "tolerance")
    pk = find_peaks(spec, max_peaks=200) if peaks is None else peaks
    offsets = np.arange(-n_side, n_side + 1)
    found_o = np.full(offsets.shape, np.nan)
    found_a = np.full(offsets.shape, np.nan)
    for t, n in enumerate(offsets):
        near = np.nonzero(np.abs(pk.order - (carrier + n * spacing)) <= tol)[0]
        if near.size:
            best = near[np.argmax(pk.amplitude[near])]
            found_o[t], found_a[t] = pk.order[best], pk.amplitude[best]
    return Sidebands(float(carrier), float(spacing), offsets, found_o, found_a,
                     float(1.0 / (spacing * spec.mesh_frequency)))
