"""Amplitude spectra in mesh orders, peaks, line spacing and sidebands (analytic)."""
import numpy as np
import pytest

from harness.analysis import Window, find_peaks, line_spacing, sidebands, spectrum

FM = 250.0  # mesh frequency [Hz]
SPM = 64    # samples per mesh period


def tone(orders_amps, n_periods=400, phase=0.4):
    t = np.arange(SPM * n_periods) / (FM * SPM)
    return t[1] - t[0], sum(a * np.sin(2 * np.pi * o * FM * t + phase) for o, a in orders_amps)


@pytest.mark.parametrize("window", list(Window))
def test_on_bin_sinusoid_shows_its_amplitude_at_its_order(window):
    dt, x = tone([(1.0, 2.5), (0.25, 0.4)])
    s = spectrum(x, dt=dt, mesh_frequency=FM, window=window)
    p = find_peaks(s, max_peaks=2)
    np.testing.assert_allclose(p.order, [1.0, 0.25], atol=1e-12)
    np.testing.assert_allclose(p.amplitude, [2.5, 0.4], rtol=1e-6)
    assert s.frequency[p.index[0]] == pytest.approx(FM)


def test_8t_orbit_lines_are_spaced_by_one_eighth_of_the_mesh_frequency():
    # An 8T-periodic response has lines at multiples of f_m / 8 (paper, case II).
    dt, x = tone([(1.0, 1.0), (0.125, 0.3), (0.375, 0.2), (0.75, 0.1), (2.0, 0.05)],
                 n_periods=800)
    s = spectrum(x, dt=dt, mesh_frequency=FM)
    beta = line_spacing(find_peaks(s, max_peaks=5), resolution=s.order[1])
    assert beta == pytest.approx(0.125)


def test_sidebands_around_the_mesh_line_are_found_at_constant_shift():
    # Eq. (20): Omega_n = Omega_0 + n beta. Carrier 1, beta = 0.25 orders, n = -2..2.
    comps = [(1.0, 1.0), (0.75, 0.3), (1.25, 0.3), (0.5, 0.1), (1.5, 0.1)]
    dt, x = tone(comps, n_periods=800)
    s = spectrum(x, dt=dt, mesh_frequency=FM)
    sb = sidebands(s, carrier=1.0, spacing=0.25, n_side=3)
    np.testing.assert_allclose(sb.order[1:6], [0.5, 0.75, 1.0, 1.25, 1.5], atol=1e-12)
    np.testing.assert_allclose(sb.amplitude[1:6], [0.1, 0.3, 1.0, 0.3, 0.1], rtol=1e-4)
    assert np.isnan(sb.amplitude[0]) and np.isnan(sb.amplitude[-1])  # n = +-3 absent
    assert sb.torus_period == pytest.approx(1.0 / (0.25 * FM))  # Eq. (22): 2 pi / beta


def test_spectrum_rejects_a_non_positive_sampling_interval():
    with pytest.raises(ValueError, match="dt"):
        spectrum(np.ones(16), dt=0.0, mesh_frequency=FM)
