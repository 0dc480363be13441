"""Envelope analysis and spectral kurtosis against closed forms."""
import math

import numpy as np
import pytest

from faultgen.features.envelope import (band_envelope, envelope_spectrum, fast_kurtogram,
                                        kurtogram_band_counts)
from faultgen.features.spectra import measure_lines

FS = 20_000.0
N = 2 ** 17


def t_s(n=N, fs=FS):
    return np.arange(n) / fs


def test_band_counts_are_the_one_third_binary_tree():
    assert kurtogram_band_counts(64) == (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)
    assert kurtogram_band_counts(1) == (1,)


def test_am_envelope_line_is_a_times_m():
    """Envelope of a (1 + m cos 2 pi fm t) cos 2 pi fc t is a (1 + m cos): a m at fm."""
    a, mod, fc, fm = 2.0, 0.3, 3000.3, 97.86
    t = t_s()
    x = a * (1 + mod * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)
    spec, band, _ = envelope_spectrum(x, FS, band_hz=(2500.0, 3500.0))
    m = measure_lines(spec, [fm, 2 * fm], 2 * spec.bin_hz)
    assert m.amplitude[0] == pytest.approx(a * mod, rel=0.01)
    assert m.amplitude[1] < 1e-3 * a                    # no 2nd harmonic in a(1 + m cos)
    env = band_envelope(x, FS, (2500.0, 3500.0))
    core = slice(N // 10, -N // 10)
    np.testing.assert_allclose(env[core], a * (1 + mod * np.cos(2 * np.pi * fm * t[core])),
                               rtol=2e-3)


def test_phase_modulation_has_a_flat_envelope():
    """a cos(2 pi fc t + beta sin 2 pi fm t) has the constant envelope a: no line at fm."""
    a, beta, fc, fm = 1.0, 1.2, 3000.3, 61.0
    t = t_s()
    x = a * np.cos(2 * np.pi * fc * t + beta * np.sin(2 * np.pi * fm * t))
    spec, _, _ = envelope_spectrum(x, FS, band_hz=(1500.0, 4500.0))
    m = measure_lines(spec, [fm], 2 * spec.bin_hz)
    assert m.amplitude[0] < 2e-3 * a


def test_spectral_kurtosis_of_noise_and_tone():
    """SK = 0 for Gaussian noise, -1 for a pure tone (|c| constant)."""
    noise = np.random.default_rng(0).standard_normal(N)
    kg = fast_kurtogram(noise, FS, max_bands=64)
    for sk, sigma in zip(kg.spectral_kurtosis, kg.sigma):
        assert np.all(np.abs(sk) < 5 * sigma)
    assert kg.band_hz is None                                  # nothing significant
    tone = np.cos(2 * np.pi * 1234.5 * t_s())
    spec, band, sk = envelope_spectrum(tone, FS, band_hz=(1000.0, 1500.0))
    assert sk == pytest.approx(-1.0, abs=0.01)


def test_strong_line_next_to_a_band_edge_is_not_taken_for_impulsiveness():
    """The leakage of a strong mesh line into the neighbouring band is not 'impulsive'."""
    fs, n = 10_000.0, 2 ** 16
    t = np.arange(n) / fs
    x = (0.1 * np.random.default_rng(3).standard_normal(n) + np.cos(2 * np.pi * 520.03 * t)
         + 0.3 * np.cos(2 * np.pi * 1040.06 * t))
    kg = fast_kurtogram(x, fs, max_bands=64, min_bandwidth_hz=92)
    assert kg.band_hz is None
    assert kg.max_kurtosis < 5 * max(kg.sigma)


def test_sk_of_noise_is_unbiased_with_the_stated_spread():
    """Monte Carlo: the window-corrected SK of Gaussian noise has mean 0 and std ``sigma``."""
    rng = np.random.default_rng(42)
    n = 2 ** 15
    vals = []
    for _ in range(12):
        kg = fast_kurtogram(rng.standard_normal(n), FS, max_bands=64)
        i = kg.band_counts.index(64)
        vals.append(kg.spectral_kurtosis[i])
        sigma = kg.sigma[i]
    vals = np.concatenate(vals)                              # 768 bands of 256 samples
    assert abs(vals.mean()) < 4 * sigma / math.sqrt(vals.size) + 0.01
    assert vals.std() == pytest.approx(sigma, rel=0.12)
    # the no-window value would be 2 / sqrt(M); the Tukey window widens it
    assert sigma > 2 / math.sqrt((n // 2) // 64)


def _impulse_train(fd, fr, tau, sigma, seed=1):
    t = t_s()
    tm = np.mod(t, 1 / fd)
    x = np.exp(-tm / tau) * np.sin(2 * np.pi * fr * tm)
    return x + sigma * np.random.default_rng(seed).standard_normal(N)


def test_kurtogram_finds_the_resonance_of_an_impulse_train_and_envelope_lines_at_fd():
    fd, fr, tau = 97.0, 3000.0, 1e-3
    x = _impulse_train(fd, fr, tau, sigma=0.3)
    kg = fast_kurtogram(x, FS, max_bands=64, min_bandwidth_hz=500)
    assert kg.band_hz is not None
    assert kg.band_hz[0] < fr < kg.band_hz[1]
    assert kg.kurtosis > 1.0
    spec, band, sk = envelope_spectrum(x, FS, max_bands=64, min_bandwidth_hz=500)
    assert band == kg.band_hz
    m = measure_lines(spec, [fd, 2 * fd, 3 * fd, 1.37 * fd, 2.61 * fd], 2 * spec.bin_hz)
    assert np.all(m.snr_db[:3] > 25)            # the rate and its harmonics
    assert np.all(m.snr_db[3:] < 10)            # not elsewhere


def test_impulse_train_envelope_lines_match_the_fourier_series_of_the_decay():
    """Envelope of periodic e^(-t/tau) sin(2 pi fr t), period T: the lines of e^(-t/tau) on [0, T),

    2 |c_k| = (2/T)(1 - e^(-T/tau)) / sqrt(1/tau**2 + (2 pi k / T)**2). Approximate (the
    Hilbert envelope of a damped sine is e^(-t/tau) up to O(1/(2 pi fr tau))): 5 %.
    """
    fd, fr, tau = 50.0, 5000.0, 2e-3
    x = _impulse_train(fd, fr, tau, sigma=0.0)
    spec, _, _ = envelope_spectrum(x, FS, band_hz=(0.0, FS / 2))
    k = np.arange(1, 4)
    T = 1 / fd
    expected = (2 / T) * (1 - math.exp(-T / tau)) / np.sqrt(1 / tau ** 2 + (2 * np.pi * k / T) ** 2)
    m = measure_lines(spec, k * fd, 2 * spec.bin_hz)
    np.testing.assert_allclose(m.amplitude, expected, rtol=0.05)


def test_invalid_band_is_refused():
    with pytest.raises(ValueError):
        band_envelope(np.ones(1000), FS, (500.0, 100.0))
