"""Sideband indicators against the closed forms of amplitude and phase modulation."""
import math

import numpy as np
import pytest
from scipy.special import jv

from faultgen.features.sidebands import sideband_indicators, sideband_positions_hz
from faultgen.features.spectra import amplitude_spectrum

FS, N = 10_000.0, 2 ** 16
FENG = 520.0


def t_s():
    return np.arange(N) / FS


def test_positions():
    p = sideband_positions_hz(100.0, [7.0], 3)
    assert sorted(p) == [79.0, 86.0, 93.0, 107.0, 114.0, 121.0]


def test_amplitude_modulation_sidebands():
    """a (1 + m cos 2 pi fd t) cos 2 pi Feng t: energy ratio (2 (a m/2)**2) / a**2 = m**2 / 2."""
    mod, fd = 0.3, 97.8561
    x = 2.0 * (1 + mod * np.cos(2 * np.pi * fd * t_s())) * np.cos(2 * np.pi * FENG * t_s())
    sb = sideband_indicators(amplitude_spectrum(x, FS), FENG,
                             {"inner": (fd,), "outer": (82.1439,)})
    assert 10 ** (sb["inner"] / 10) == pytest.approx(mod ** 2 / 2, rel=0.01)
    assert sb["outer"] < -80                   # no sideband at Feng +- k Z fc


def test_phase_modulation_sidebands_are_bessel():
    """a cos(2 pi Feng t + beta sin 2 pi fd t): 2 sum_k J_k(beta)**2 / J_0(beta)**2, k = 1..3."""
    beta, fd = 0.8, 61.3
    x = np.cos(2 * np.pi * FENG * t_s() + beta * np.sin(2 * np.pi * fd * t_s()))
    sb = sideband_indicators(amplitude_spectrum(x, FS), FENG, {"h": (fd,)}, k_max=3)
    k = np.arange(1, 4)
    expected = 2 * np.sum(jv(k, beta) ** 2) / jv(0, beta) ** 2
    assert 10 ** (sb["h"] / 10) == pytest.approx(expected, rel=0.01)
    one = sideband_indicators(amplitude_spectrum(x, FS), FENG, {"h": (fd,)}, k_max=1)
    assert 10 ** (one["h"] / 10) == pytest.approx(2 * jv(1, beta) ** 2 / jv(0, beta) ** 2, rel=0.01)


def test_several_modulation_frequencies_add():
    fds, mods = (98.507, 114.936), (0.2, 0.1)
    env = 1 + sum(m * np.cos(2 * np.pi * f * t_s()) for m, f in zip(mods, fds))
    x = env * np.cos(2 * np.pi * FENG * t_s())
    sb = sideband_indicators(amplitude_spectrum(x, FS), FENG, {"ball": fds})
    assert 10 ** (sb["ball"] / 10) == pytest.approx(sum(m ** 2 / 2 for m in mods), rel=0.01)


def test_sidebands_above_nyquist_are_nan():
    x = np.cos(2 * np.pi * FENG * t_s())
    sb = sideband_indicators(amplitude_spectrum(x, FS), FENG, {"far": (1600.0,), "near": (10.0,)})
    assert math.isnan(sb["far"]) and np.isfinite(sb["near"])


def test_sidebands_on_healthy_lines_are_excluded():
    """A line of the healthy machine at Feng - 2 fd (with Z = 10, 18 teeth: 2 Z fc) must not
    count as a sideband: with it excluded, the AM closed form m²/2 comes back."""
    feng, fd, m = 360.0, 97.856, 0.1
    healthy_line = feng - 2 * fd
    t = t_s()
    x = (1 + m * np.cos(2 * np.pi * fd * t)) * np.cos(2 * np.pi * feng * t) \
        + 0.5 * np.cos(2 * np.pi * healthy_line * t)
    spec = amplitude_spectrum(x, FS)
    polluted = sideband_indicators(spec, feng, {"h": (fd,)})["h"]
    clean = sideband_indicators(spec, feng, {"h": (fd,)}, exclude_hz={"h": (healthy_line,)})["h"]
    assert clean == pytest.approx(10 * math.log10(m ** 2 / 2), abs=0.05)
    assert polluted > clean + 10
