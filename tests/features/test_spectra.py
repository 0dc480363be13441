"""Amplitude spectrum, PSD, interpolated lines and noise floors against closed forms."""
import math

import numpy as np
import pytest
import scipy.signal
from scipy.special import jv

from faultgen.features.spectra import (amplitude_spectrum, band_rms, hann_response,
                                       measure_lines, power_spectral_density)

FS = 8192.0
N = 2 ** 15                      # bin 0.25 Hz


def t_s(n=N, fs=FS):
    return np.arange(n) / fs


@pytest.mark.parametrize("n", [4096, 4097])
def test_power_equals_scipy_periodogram(n):
    x = np.random.default_rng(3).standard_normal(n) + 0.3
    _, ref = scipy.signal.periodogram(x, FS, window="hann", detrend="constant", scaling="spectrum")
    spec = amplitude_spectrum(x, FS)
    np.testing.assert_allclose(spec.power, ref, rtol=1e-10, atol=1e-18)
    _, ref_d = scipy.signal.periodogram(x, FS, window="hann", detrend="constant", scaling="density")
    np.testing.assert_allclose(spec.psd, ref_d, rtol=1e-10, atol=1e-18)
    assert spec.enbw_hz == pytest.approx(1.5 * FS / n, rel=1e-3)      # Hann ENBW = 1.5 bins


def test_hann_scalloping_loss_is_1_42_db():
    # Harris (1978), Table 1: Hann window, worst-case processing loss 1.42 dB.
    assert 20 * math.log10(hann_response(0.5)) == pytest.approx(-1.42, abs=0.005)
    assert hann_response(0.0) == 1.0


@pytest.mark.parametrize("delta", [0.0, 0.1, 0.25, 0.37, 0.5, 0.73])
def test_sinusoid_amplitude_and_frequency_between_bins(delta):
    df = FS / N
    f0 = (1000 + delta) * df
    a = 2.5
    x = a * np.cos(2 * np.pi * f0 * t_s() + 0.7)
    spec = amplitude_spectrum(x, FS)
    m = measure_lines(spec, [f0], 2 * df)
    assert m.amplitude[0] == pytest.approx(a, rel=1e-3)
    assert m.frequency_hz[0] == pytest.approx(f0, abs=1e-3 * df)
    # without the interpolation the raw Hann bin would be up to 15 % low
    raw = spec.amplitude[int(round(f0 / df))]
    if abs(delta - round(delta)) >= 0.35:
        assert raw < 0.95 * a


def test_am_carrier_lines():
    """a (1 + m cos 2 pi fm t) cos 2 pi fc t: a at fc, a m / 2 at fc +- fm."""
    a, mod, fc, fm = 1.7, 0.4, 1234.56, 61.3
    t = t_s()
    x = a * (1 + mod * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)
    m = measure_lines(amplitude_spectrum(x, FS), [fc, fc - fm, fc + fm], 2 * FS / N)
    np.testing.assert_allclose(m.amplitude, [a, a * mod / 2, a * mod / 2], rtol=0.01)


def test_fm_carrier_lines_are_bessel_amplitudes():
    """a cos(2 pi fc t + beta sin 2 pi fm t): |J_n(beta)| a at fc + n fm."""
    a, beta, fc, fm = 1.0, 1.3, 2000.37, 47.9
    t = t_s()
    x = a * np.cos(2 * np.pi * fc * t + beta * np.sin(2 * np.pi * fm * t))
    n = np.arange(-4, 5)
    m = measure_lines(amplitude_spectrum(x, FS), fc + n * fm, 2 * FS / N)
    np.testing.assert_allclose(m.amplitude, a * np.abs(jv(n, beta)), rtol=0.01)


def test_white_noise_psd_level():
    """White noise of variance s**2: one-sided PSD s**2 / (fs / 2)."""
    sigma = 0.7
    x = sigma * np.random.default_rng(11).standard_normal(2 ** 18)
    level = sigma ** 2 / (FS / 2)
    f, p = power_spectral_density(x, FS, method="welch", nperseg=1024)
    assert np.mean(p[5:-5]) == pytest.approx(level, rel=0.01)
    f, p = power_spectral_density(x, FS, method="periodogram")
    assert np.mean(p[5:-5]) == pytest.approx(level, rel=0.01)
    spec = amplitude_spectrum(x, FS)
    assert np.mean(spec.psd[5:-5]) == pytest.approx(level, rel=0.01)
    with pytest.raises(ValueError):
        power_spectral_density(x, FS, method="bartlett")


def test_noise_floor_estimate_and_snr():
    """Floor = noise PSD x ENBW = 3 s**2 / N for the Hann window; SNR of a line in noise."""
    sigma, n = 1.0, 2 ** 18
    rng = np.random.default_rng(5)
    fs = FS
    t = np.arange(n) / fs
    lines = np.array([500.3, 1500.7, 2500.1])
    amps = np.array([0.1, 0.2, 0.3])
    x = sigma * rng.standard_normal(n) + (amps[:, None] * np.sin(2 * np.pi * lines[:, None] * t)).sum(0)
    spec = amplitude_spectrum(x, fs)
    m = measure_lines(spec, lines, 2 * spec.bin_hz, floor_halfwidth_bins=4000)
    expected_floor = 3 * sigma ** 2 / n
    np.testing.assert_allclose(m.floor_power, expected_floor, rtol=0.05)
    # line power a**2/2 over the noise power of one bin 3 s**2/N (26 to 36 dB; the noise
    # in the line's own bins moves the reading by ~0.2 dB)
    expected_snr = 10 * np.log10(amps ** 2 * n / (6 * sigma ** 2))
    np.testing.assert_allclose(m.snr_db, expected_snr, atol=0.5)


def test_line_above_nyquist_is_nan_and_negative_frequency_folds():
    x = np.cos(2 * np.pi * 100.25 * t_s())
    m = measure_lines(amplitude_spectrum(x, FS), [FS / 2 + 10, -100.25, 100.25], 1.0)
    assert np.isnan(m.amplitude[0]) and np.isnan(m.snr_db[0])
    assert m.amplitude[1] == pytest.approx(1.0, rel=1e-3)
    assert m.amplitude[2] == pytest.approx(1.0, rel=1e-3)
    assert np.all(np.isfinite(m.snr_db[1:]))


def test_absent_line_reads_the_floor_not_a_neighbour():
    """A search window on the skirt of a strong line returns the bin, not the neighbour's peak."""
    df = FS / N
    x = np.cos(2 * np.pi * 1000.5 * df * t_s())
    m = measure_lines(amplitude_spectrum(x, FS), [1000.5 * df + 6 * df], 2 * df)
    # the Hann skirt 4.5 bins off a unit line is sinc(4.5) / (4.5**2 - 1) = 0.0037
    assert m.amplitude[0] == pytest.approx(1 / (4.5 * math.pi) / (4.5 ** 2 - 1), rel=0.05)


def test_band_rms():
    a, f0 = 3.0, 777.7
    x = a * np.sin(2 * np.pi * f0 * t_s())
    spec = amplitude_spectrum(x, FS)
    r = band_rms(spec, [700.0, 0.0, 1000.0], [850.0, 500.0, FS])
    assert r[0] == pytest.approx(a / math.sqrt(2), rel=0.01)
    assert r[1] < 1e-3 * a
    assert np.isnan(r[2])                                  # above Nyquist
    # a partition of 0..fs/2 gives back the variance (Parseval)
    y = np.random.default_rng(2).standard_normal(N)
    edges = np.linspace(0, FS / 2, 17)
    parts = band_rms(amplitude_spectrum(y, FS), edges[:-1], edges[1:])
    assert np.sum(parts ** 2) == pytest.approx(np.var(y), rel=0.01)
