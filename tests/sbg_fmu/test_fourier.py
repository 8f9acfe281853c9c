"""Trigonometric interpolation over the mesh period (Eqs. 3, 6)."""
import numpy as np
import pytest

from sbg_fmu import fourier


@pytest.mark.parametrize("n", [5, 20, 21])
def test_series_passes_through_every_sample(n):
    rng = np.random.default_rng(3)
    samples = rng.normal(size=n)
    coef = fourier.coefficients(samples)
    assert coef.size == 2 * (n // 2) + 1
    psi = 2 * np.pi * np.arange(n) / n
    np.testing.assert_allclose(fourier.evaluate(coef, psi), samples, atol=1e-13)


def test_a_pure_harmonic_gives_its_own_coefficients():
    psi = 2 * np.pi * np.arange(20) / 20
    coef = fourier.coefficients(1.5 + 0.3 * np.cos(2 * psi) - 0.7 * np.sin(5 * psi))
    expected = np.zeros(21)
    expected[0], expected[2], expected[10 + 5] = 1.5, 0.3, -0.7
    np.testing.assert_allclose(coef, expected, atol=1e-14)


def test_derivative_matches_central_differences():
    rng = np.random.default_rng(4)
    coef = fourier.coefficients(rng.normal(size=20))
    psi = np.linspace(0, 2 * np.pi, 50)
    h = 1e-6
    numeric = (fourier.evaluate(coef, psi + h) - fourier.evaluate(coef, psi - h)) / (2 * h)
    np.testing.assert_allclose(fourier.evaluate(fourier.derivative(coef), psi), numeric, atol=1e-6)


def test_too_few_samples_is_an_error():
    with pytest.raises(ValueError, match="at least 3 samples"):
        fourier.coefficients([1.0, 2.0])
