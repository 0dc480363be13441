"""Time statistics against closed forms and scipy.stats."""
import math

import numpy as np
import pytest
import scipy.stats

from faultgen.features.statistics import time_statistics


def test_sine_closed_forms():
    """a sin + c, whole periods, sampled on its peaks: RMS a/sqrt2, crest sqrt2, kurtosis 1.5."""
    a, c = 3.0, -0.4
    n = 4000
    x = c + a * np.sin(2 * np.pi * 8 * np.arange(n) / n)      # 500 samples per period
    s = time_statistics(x)
    assert s["mean"] == pytest.approx(c, abs=1e-12)
    assert s["rms"] == pytest.approx(a / math.sqrt(2), rel=1e-9)
    assert s["peak"] == pytest.approx(a, rel=1e-9)
    assert s["peak_to_peak"] == pytest.approx(2 * a, rel=1e-9)
    assert s["crest_factor"] == pytest.approx(math.sqrt(2), rel=1e-9)
    assert s["kurtosis"] == pytest.approx(1.5, rel=1e-9)
    assert s["skewness"] == pytest.approx(0.0, abs=1e-9)


def test_square_wave_closed_forms():
    x = np.where(np.arange(1000) % 100 < 50, 2.0, -2.0)
    s = time_statistics(x)
    assert s["crest_factor"] == pytest.approx(1.0)
    assert s["kurtosis"] == pytest.approx(1.0)
    assert s["rms"] == pytest.approx(2.0)


def test_random_distributions():
    rng = np.random.default_rng(7)
    n = 400_000
    g = time_statistics(2.0 * rng.standard_normal(n))
    # standard errors sqrt(24/n) = 0.008 and sqrt(6/n) = 0.004
    assert g["kurtosis"] == pytest.approx(3.0, abs=0.04)
    assert g["skewness"] == pytest.approx(0.0, abs=0.02)
    assert g["rms"] == pytest.approx(2.0, rel=0.01)
    u = time_statistics(rng.uniform(-1, 1, n))
    assert u["kurtosis"] == pytest.approx(1.8, abs=0.01)        # 9/5
    assert u["rms"] == pytest.approx(1 / math.sqrt(3), rel=0.01)


def test_matches_scipy_stats():
    x = np.random.default_rng(1).gamma(2.0, size=5000)
    s = time_statistics(x)
    assert s["skewness"] == pytest.approx(scipy.stats.skew(x), rel=1e-10)
    assert s["kurtosis"] == pytest.approx(scipy.stats.kurtosis(x, fisher=False), rel=1e-10)


def test_constant_signal_ratios_are_nan():
    s = time_statistics(np.full(100, 5.0))
    assert s["rms"] == 0.0 and s["mean"] == 5.0
    assert all(math.isnan(s[k]) for k in ("crest_factor", "skewness", "kurtosis"))
    with pytest.raises(ValueError):
        time_statistics(np.zeros(0))
