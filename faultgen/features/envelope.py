"""Envelope analysis: spectral-kurtosis band selection (fast kurtogram), envelope, its spectrum.

A localised or periodically modulated excitation (a bearing defect, a mesh modulated by
a defect) shows as a periodic modulation of a carrier (a resonance, the mesh line). The
envelope of a band around the carrier, demodulated with the Hilbert transform, turns
the modulation into lines at the defect rate and its harmonics (Randall & Antoni 2011,
*Mech. Syst. Signal Process.* 25, 485-520, section 3).

Band choice: the band of largest spectral kurtosis (Antoni 2006, *MSSP* 20, 282-307)
over the 1/3-binary tree of band widths of the fast kurtogram (Antoni 2007, *MSSP* 21,
108-124): ``fs/2 / n`` for ``n = 1, 2, 3, 4, 6, 8, 12, ...`` bands. The spectral
kurtosis of a band is that of its complex envelope ``c``,
``SK = E|c|^4 / (E|c|^2)^2 - 2``: 0 for Gaussian noise, -1 for a pure tone, large for
impulsive content.

Deviations from Antoni (2007). (i) The bands are cut in the FFT domain (a brick-wall
partition of the spectrum, each band's complex envelope being the inverse FFT of its
bins) instead of by the quasi-analytic FIR filter tree. The partition is exact (no
overlap, no ripple), costs one FFT per level, and the envelope is then taken from
exactly the band that was rated, with unit pass-band gain so that envelope line
amplitudes are exact (a(1 + m cos) reads a m at the modulation frequency).
(ii) A band is only taken when its SK is significant (above ``threshold_sigma``
standard deviations of the SK of Gaussian noise, ``2 / sqrt(samples)``); otherwise the
signal holds no impulsive content (the waviness faults of this model are
deterministic modulations, not impacts) and the maximum of the kurtogram would pick a
noise band at random. Feature extraction then demodulates a band around the mesh
frequency, the carrier the defects modulate (``Feng +- fd``, PHYSICS.md section 4.4).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.fft
import scipy.signal

from .spectra import AmplitudeSpectrum, amplitude_spectrum

__all__ = [
    "kurtogram_band_counts",
    "Kurtogram",
    "fast_kurtogram",
    "band_envelope",
    "choose_band",
    "envelope_spectrum",
]

#: Fewest complex-envelope samples for which a band's spectral kurtosis is estimated.
MIN_BAND_SAMPLES = 32


def kurtogram_band_counts(max_bands: int) -> tuple[int, ...]:
    """Band counts of the fast kurtogram's 1/3-binary tree: 1, 2, 3, 4, 6, 8, 12, ... <= max_bands."""
    counts = [1]
    k = 1
    while True:
        new = [c for c in (2 ** k, 3 * 2 ** (k - 1)) if c <= max_bands]
        if not new:
            break
        counts.extend(new)
        k += 1
    return tuple(sorted(set(counts)))


def _prev_fast_len(m: int) -> int:
    while m > 1 and scipy.fft.next_fast_len(m, real=False) != m:
        m -= 1
    return m


#: Fraction of the record tapered (cosine, half at each end) before band filtering.
TAPER_FRACTION = 0.02
#: Fraction of each band's complex envelope left out at each end of the record when
#: its spectral kurtosis is estimated.
SK_EDGE_FRACTION = 0.02


@lru_cache(maxsize=16)
def _taper(n: int) -> np.ndarray:
    w = scipy.signal.windows.tukey(n, TAPER_FRACTION)
    w.setflags(write=False)
    return w


def _tapered_rfft(x: np.ndarray) -> np.ndarray:
    """rfft of the mean-removed signal under a 2 % Tukey taper.

    The FFT-domain filters treat the record as periodic: the jump between its last and
    first samples, and the leakage of strong off-bin lines next to a band, become
    bursts at the record ends, artefacts of high kurtosis. The taper smooths the jump;
    the spectral kurtosis is estimated on the central 96 % of each band's envelope
    where the taper is 1 (so it needs no correction), and the Hann window of the
    envelope spectrum is ~0 where the taper acts (so the line amplitudes need none).
    """
    return scipy.fft.rfft((x - x.mean()) * _taper(x.shape[0]))


@dataclass(frozen=True)
class Kurtogram:
    """Spectral kurtosis of the fast kurtogram's bands and the selected band.

    Attributes
    ----------
    band_counts : tuple of int
        Number of bands of each level.
    bandwidth_hz : tuple of float
        Band width of each level, Hz.
    spectral_kurtosis : tuple of ndarray
        SK of each band of each level (dimensionless; NaN for a silent band).
    samples : tuple of int
        Complex-envelope samples per band of each level: the SK of Gaussian noise has
        standard deviation ``2 / sqrt(samples)`` (delta method on
        ``|c|**2 ~ Exp``).
    band_hz : tuple of (float, float) or None
        Band of largest SK among the significant ones (SK above
        ``threshold_sigma`` standard deviations of Gaussian noise), Hz; None when
        no band is significant.
    kurtosis : float
        SK of that band (NaN when None).
    max_band_hz : tuple of (float, float)
        Band of largest SK, significant or not, Hz.
    max_kurtosis : float
        Its SK.
    """

    band_counts: tuple
    bandwidth_hz: tuple
    spectral_kurtosis: tuple
    samples: tuple
    band_hz: tuple | None
    kurtosis: float
    max_band_hz: tuple
    max_kurtosis: float


def _complex_sk(bands: np.ndarray) -> np.ndarray:
    """SK of the complex envelopes (inverse FFT of each row of band bins), central part."""
    c = scipy.fft.ifft(bands, axis=-1)
    edge = int(math.ceil(SK_EDGE_FRACTION * c.shape[-1]))
    c = c[..., edge:c.shape[-1] - edge]
    p = c.real ** 2 + c.imag ** 2
    m = p.shape[-1]
    p2 = np.einsum("...j,...j->...", p, p) / m
    p1 = p.mean(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p1 > 0, p2 / (p1 * p1) - 2.0, np.nan)


def _kurtogram_from_rfft(spec: np.ndarray, fs_hz: float, n: int, max_bands: int,
                         min_bandwidth_hz: float, threshold_sigma: float) -> Kurtogram:
    df = fs_hz / n
    n_bins = spec.shape[0]
    counts, widths, sks, samples = [], [], [], []
    full = (0.5 * df, (n_bins - 0.5) * df)
    best, best_any = (-np.inf, None), (-np.inf, full)
    for nb in kurtogram_band_counts(max_bands):
        m = (n_bins - 1) // nb
        if m < MIN_BAND_SAMPLES or (nb > 1 and m * df < min_bandwidth_hz):
            continue
        mf = _prev_fast_len(m)
        sk = _complex_sk(spec[1:1 + m * nb].reshape(nb, m)[:, :mf])
        counts.append(nb)
        widths.append(m * df)
        sks.append(sk)
        samples.append(mf - 2 * int(math.ceil(SK_EDGE_FRACTION * mf)))
        if not np.any(np.isfinite(sk)):
            continue
        limit = threshold_sigma * 2.0 / math.sqrt(samples[-1])
        i = int(np.nanargmax(sk))
        lo = (0.5 + i * m) * df
        if sk[i] > best_any[0]:
            best_any = (float(sk[i]), (lo, lo + m * df))
        if sk[i] > limit and sk[i] > best[0]:
            best = (float(sk[i]), (lo, lo + m * df))
    return Kurtogram(
        band_counts=tuple(counts), bandwidth_hz=tuple(widths), spectral_kurtosis=tuple(sks),
        samples=tuple(samples), band_hz=best[1],
        kurtosis=best[0] if best[1] is not None else math.nan,
        max_band_hz=best_any[1],
        max_kurtosis=best_any[0] if np.isfinite(best_any[0]) else math.nan)


def fast_kurtogram(x, fs_hz: float, max_bands: int = 64, min_bandwidth_hz: float = 0.0,
                   threshold_sigma: float = 5.0) -> Kurtogram:
    """Fast kurtogram (Antoni 2007) by an FFT-domain band partition; the band of largest SK.

    Parameters
    ----------
    x : array_like (N,)
        Signal, any unit.
    fs_hz : float
        Sampling rate, Hz.
    max_bands : int
        Finest level: number of bands over ``[0, fs/2]``.
    min_bandwidth_hz : float
        Narrowest admissible band, Hz. The envelope of a band of width B holds
        modulation frequencies up to about B/2 around a carrier in its middle, so B
        should be at least twice the highest envelope line of interest.
    threshold_sigma : float
        A band is significant (impulsive) when its SK exceeds this many standard
        deviations ``2 / sqrt(samples)`` of the SK of Gaussian noise.

    Returns
    -------
    Kurtogram
    """
    x = np.asarray(x, dtype=float)
    spec = _tapered_rfft(x)
    return _kurtogram_from_rfft(spec, float(fs_hz), x.shape[0], int(max_bands),
                                float(min_bandwidth_hz), float(threshold_sigma))


def _band_mask(n_bins: int, df: float, band_hz) -> np.ndarray:
    f = np.arange(n_bins) * df
    mask = (f >= band_hz[0]) & (f <= band_hz[1])
    mask[0] = False
    return mask


def _band_sk(spec: np.ndarray, df: float, band_hz) -> float:
    """SK of the complex envelope of one band (NaN for a band of too few bins)."""
    sel = spec[_band_mask(spec.shape[0], df, band_hz)]
    if sel.shape[0] < MIN_BAND_SAMPLES:
        return math.nan
    return float(_complex_sk(sel[:_prev_fast_len(sel.shape[0])]))


def _envelope_from_rfft(spec: np.ndarray, n: int, fs_hz: float, band_hz) -> np.ndarray:
    mask = _band_mask(spec.shape[0], fs_hz / n, band_hz)
    band_signal = scipy.fft.irfft(np.where(mask, spec, 0.0), n)
    return np.abs(scipy.signal.hilbert(band_signal))


def band_envelope(x, fs_hz: float, band_hz) -> np.ndarray:
    """Envelope of the band ``[lo, hi]`` of ``x``: ideal band-pass, then Hilbert transform.

    The band-pass keeps the FFT bins of ``[lo, hi]`` of the mean-removed, 2 %-tapered
    signal (brick wall, unit gain); the envelope is
    ``|scipy.signal.hilbert(band_signal)|``, the magnitude of the analytic signal.
    Unit: that of ``x``.
    """
    x = np.asarray(x, dtype=float)
    if not band_hz[1] > band_hz[0]:
        raise ValueError(f"envelope band must have hi > lo, got {tuple(band_hz)}")
    spec = _tapered_rfft(x)
    return _envelope_from_rfft(spec, x.shape[0], float(fs_hz), band_hz)


def choose_band(spec: np.ndarray, fs_hz: float, n: int, *, band_hz=None,
                fallback_band_hz=None, max_bands: int = 64, min_bandwidth_hz: float = 0.0,
                threshold_sigma: float = 5.0):
    """Envelope band: given, else the kurtogram's significant band, else the fallback.

    Returns ``(band_hz, sk)``, the band and the SK of its complex envelope. Without a
    significant band and without a fallback, the band of largest SK is used.
    """
    df = fs_hz / n
    if band_hz is None:
        kg = _kurtogram_from_rfft(spec, fs_hz, n, int(max_bands), float(min_bandwidth_hz),
                                  float(threshold_sigma))
        if kg.band_hz is not None:
            return kg.band_hz, kg.kurtosis
        if fallback_band_hz is None:
            return kg.max_band_hz, kg.max_kurtosis
        band_hz = fallback_band_hz
    nyq = 0.5 * fs_hz
    band = (max(0.0, float(band_hz[0])), min(nyq, float(band_hz[1])))
    if not band[1] > band[0]:
        raise ValueError(f"envelope band {tuple(band_hz)} lies outside 0..{nyq} Hz")
    return band, _band_sk(spec, df, band)


def envelope_spectrum(x, fs_hz: float, band_hz=None, *, fallback_band_hz=None,
                      max_bands: int = 64, min_bandwidth_hz: float = 0.0,
                      threshold_sigma: float = 5.0):
    """Amplitude spectrum of the envelope of one band.

    Parameters
    ----------
    x : array_like (N,)
        Signal, any unit.
    fs_hz : float
        Sampling rate, Hz.
    band_hz : (float, float), optional
        Band to demodulate, Hz. Default: the significant band of largest spectral
        kurtosis (:func:`fast_kurtogram` with ``max_bands``, ``min_bandwidth_hz``,
        ``threshold_sigma``); if there is none (no impulsive content),
        ``fallback_band_hz`` (e.g. around the mesh frequency, the carrier that a
        defect modulates), or else the band of largest SK.

    Returns
    -------
    spectrum : AmplitudeSpectrum
        Hann amplitude spectrum of the envelope (mean removed), unit of ``x``: the
        envelope ``a (1 + m cos 2 pi fm t)`` reads ``a m`` at ``fm``.
    band_hz : (float, float)
        The band used, Hz.
    kurtosis : float
        Spectral kurtosis of that band.
    """
    x = np.asarray(x, dtype=float)
    fs_hz = float(fs_hz)
    spec = _tapered_rfft(x)
    band, sk = choose_band(spec, fs_hz, x.shape[0], band_hz=band_hz,
                           fallback_band_hz=fallback_band_hz, max_bands=max_bands,
                           min_bandwidth_hz=min_bandwidth_hz, threshold_sigma=threshold_sigma)
    env = _envelope_from_rfft(spec, x.shape[0], fs_hz, band)
    return amplitude_spectrum(env, fs_hz), band, sk
