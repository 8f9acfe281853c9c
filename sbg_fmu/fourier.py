"""Trigonometric interpolation over one mesh period (Eqs. 3 and 6).

A mesh quantity sampled at ``n`` equally spaced mesh phases
``psi_i = 2 pi i / n`` (the distinct TCA steps) is represented by the real
Fourier series

    q(psi) = c0 + sum_{j=1}^{s} a_j cos(j psi) + b_j sin(j psi),

with ``s = n // 2`` harmonics (``s = (N_1 - 1)/2 = 10`` for the paper's 21 steps,
of which 20 are distinct). For even ``n`` the Nyquist harmonic ``j = n/2`` has
only a cosine term, carrying half the usual weight, so the series passes
exactly through every sample. Coefficients are stored as one flat array
``[c0, a_1..a_s, b_1..b_s]`` of length ``2 s + 1``; this is the layout the
compiled kernel reads.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .jit import kernel


def coefficients(samples: np.ndarray) -> np.ndarray:
    """Fourier coefficients of equally spaced samples along the last axis.

    Parameters
    ----------
    samples : array_like, shape (..., n)
        Values at mesh phases ``2 pi i / n``, ``i = 0..n-1``.

    Returns
    -------
    numpy.ndarray, shape (..., 2 s + 1)
        ``[c0, a_1..a_s, b_1..b_s]`` with ``s = n // 2`` (Eq. 3).
    """
    samples = np.asarray(samples, dtype=float)
    n = samples.shape[-1]
    if n < 3:
        raise ValueError(f"need at least 3 samples per mesh period, got {n}")
    s = n // 2
    spectrum = np.fft.rfft(samples, axis=-1) / n
    a = 2.0 * spectrum[..., 1:s + 1].real
    b = -2.0 * spectrum[..., 1:s + 1].imag
    if n % 2 == 0:
        a[..., -1] *= 0.5
        b[..., -1] = 0.0
    return np.concatenate([spectrum[..., :1].real, a, b], axis=-1)


def derivative(coef: np.ndarray) -> np.ndarray:
    """Coefficients of ``dq/dpsi`` (same layout)."""
    coef = np.asarray(coef, dtype=float)
    s = (coef.shape[-1] - 1) // 2
    j = np.arange(1, s + 1)
    out = np.zeros_like(coef)
    out[..., 1:s + 1] = j * coef[..., s + 1:]
    out[..., s + 1:] = -j * coef[..., 1:s + 1]
    return out


@kernel(inline="always")
def harmonics(psi, n_harm, w):
    """Fill the harmonic weights ``w = [1, cos psi .. cos s psi, sin psi .. sin s psi]`` at phase
    ``psi`` [rad] (recurrence), shape ``(2 s + 1,)``: the layout of a series, so a series is
    ``sum_q coef[q] w[q]`` and a force table's cell is summed with the same weights."""
    c1 = np.cos(psi)
    s1 = np.sin(psi)
    c = c1
    s = s1
    w[0] = 1.0
    for k in range(n_harm):
        w[1 + k] = c
        w[1 + n_harm + k] = s
        c, s = c * c1 - s * s1, s * c1 + c * s1


@kernel(inline="always")
def slope_weights(w, n_harm, dw):
    """Fill ``dw = dw/dpsi`` from the harmonic weights ``w`` (:func:`harmonics`): with these a
    series gives its phase derivative, ``sum_q coef[q] dw[q] = dq/dpsi``."""
    dw[0] = 0.0
    for k in range(n_harm):
        dw[1 + k] = -(k + 1) * w[1 + n_harm + k]
        dw[1 + n_harm + k] = (k + 1) * w[1 + k]


@kernel(inline="always")
def series(coef, w):
    """Evaluate a series ``[c0, a.., b..]`` with the harmonic weights ``w`` (:func:`harmonics`,
    or :func:`slope_weights` for the phase derivative)."""
    n_harm = (coef.shape[0] - 1) // 2
    value = coef[0] * w[0]
    for k in range(n_harm):
        value += coef[1 + k] * w[1 + k] + coef[1 + n_harm + k] * w[1 + n_harm + k]
    return value


def weights_array(n_harm: int) -> np.ndarray:
    """An array for the harmonic weights of ``n_harm`` harmonics, shape ``(2 n_harm + 1,)``."""
    return np.zeros(2 * n_harm + 1)


@njit(cache=True, error_model="numpy", inline="always")
def _evaluate(coef, psi):
    n_harm = (coef.shape[0] - 1) // 2
    w = np.empty(2 * n_harm + 1)
    out = np.empty(psi.shape[0])
    for i in range(psi.shape[0]):
        harmonics(psi[i], n_harm, w)
        out[i] = series(coef, w)
    return out


def evaluate(coef: np.ndarray, psi) -> np.ndarray:
    """Evaluate a series at mesh phases ``psi`` [rad] (the kernel's own code, vectorised)."""
    psi = np.asarray(psi, dtype=float)
    flat = _evaluate(np.ascontiguousarray(coef, dtype=float), np.ascontiguousarray(psi.ravel()))
    return flat.reshape(psi.shape)


def evaluate_many(coefs: np.ndarray, psi) -> np.ndarray:
    """Evaluate several series (rows of ``coefs``) at phases ``psi``: shape (n_series, n_psi)."""
    coefs = np.atleast_2d(np.asarray(coefs, dtype=float))
    return np.stack([evaluate(c, psi) for c in coefs])
