"""Amplitude spectrum, power spectral density, interpolated line amplitudes and noise floors.

Scaling conventions (Heinzel, Rüdiger & Schilling 2002, *Spectrum and spectral density
estimation by the Discrete Fourier Transform (DFT)*, sections 9-11):

* **amplitude spectrum**: one-sided, peak scaling, so that a sinusoid ``a cos(2 pi f t)``
  reads ``a`` when ``f`` falls on a bin; unit = the signal's unit;
* **power spectrum** (``scaling='spectrum'`` of :func:`scipy.signal.periodogram`):
  ``a**2 / 2`` for that sinusoid, unit**2;
* **power spectral density**: power spectrum / ENBW, unit**2/Hz, so that white noise of
  variance ``sigma**2`` reads ``sigma**2 / (fs / 2)`` one-sided.

Line amplitudes between bins
----------------------------
A Hann window with the exact two-bin interpolation of Grandke (1983, *IEEE Trans.
Instrum. Meas.* 32(2), 350-355) is used rather than a flat-top window. For the Hann
window the ratio ``r`` of the larger neighbour to the peak bin gives the offset of the
true frequency, ``delta = (2 r - 1) / (1 + r)`` bins, and the amplitude is the peak bin
divided by the window response ``sinc(delta) / (1 - delta**2)``; both are exact for an
isolated line (up to O(1/N**2) and the leakage of other lines). Why not a flat-top
window: its main lobe is 10 bins wide against 4 for the Hann window, and this machine
has lines a few bins apart in records of a few seconds (e.g. the inner-race l = Z-1
line at 97.86 Hz and the ball line 2 fb - fc at 98.51 Hz are 0.65 Hz apart, the output
shaft's 2 fb +- fc lines 1.36 Hz apart); the Hann window separates them and the
interpolation removes its 1.42 dB (15 %) scalloping loss.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import scipy.fft
import scipy.signal

__all__ = [
    "AmplitudeSpectrum",
    "amplitude_spectrum",
    "power_spectral_density",
    "hann_response",
    "interpolate_hann_peak",
    "LineMeasurement",
    "measure_lines",
    "band_rms",
]

#: Mean / median of an exponential (chi-squared, 2 degrees of freedom) variable.
MEAN_OVER_MEDIAN_CHI2_2DOF = 1.0 / math.log(2.0)


@lru_cache(maxsize=16)
def _hann(n: int) -> np.ndarray:
    """Periodic (DFT-even) Hann window of length ``n``, as scipy.signal.get_window gives."""
    w = scipy.signal.get_window("hann", n, fftbins=True)
    w.setflags(write=False)
    return w


@lru_cache(maxsize=16)
def _hann_sums(n: int) -> tuple[float, float]:
    """``(sum w, sum w**2)`` of the periodic Hann window of length ``n``."""
    w = _hann(n)
    return float(w.sum()), float((w * w).sum())


@lru_cache(maxsize=16)
def _bin_frequencies(m: int, bin_hz: float) -> np.ndarray:
    f = np.arange(m) * bin_hz
    f.setflags(write=False)
    return f


@dataclass(frozen=True)
class AmplitudeSpectrum:
    """One-sided Hann spectrum of a real signal.

    Attributes
    ----------
    frequency_hz : ndarray
        Bin frequencies ``k fs / N``, Hz, ``k = 0 .. N//2``.
    power : ndarray
        Power per bin, unit**2 (``scaling='spectrum'`` of scipy.signal.periodogram).
    bin_hz : float
        Bin spacing ``fs / N``, Hz.
    enbw_hz : float
        Equivalent noise bandwidth of the window, Hz (1.5 bins for the Hann window).
    fs_hz : float
        Sampling rate, Hz.
    amplitude : ndarray
        Peak amplitude per bin, signal unit (a sinusoid on a bin reads its amplitude):
        ``sqrt(2 power)``, ``sqrt(power)`` at DC and (even N) at Nyquist. Computed on
        first access (the line searches read it at their bins only, :func:`_amplitude_at`).
    """

    frequency_hz: np.ndarray
    power: np.ndarray
    bin_hz: float
    enbw_hz: float
    fs_hz: float

    @property
    def n_samples(self) -> int:
        """Record length N, samples."""
        return int(round(self.fs_hz / self.bin_hz))

    def rows(self, which) -> "AmplitudeSpectrum":
        """The spectra of rows ``which`` (an index, a slice or a mask) of C spectra."""
        return AmplitudeSpectrum(self.frequency_hz, self.power[which], self.bin_hz, self.enbw_hz, self.fs_hz)

    @cached_property
    def amplitude(self) -> np.ndarray:
        m = self.power.shape[-1]
        return _amplitude_at(self.power, np.arange(m), m, self.n_samples)

    @property
    def psd(self) -> np.ndarray:
        """Power spectral density, unit**2/Hz (power / ENBW)."""
        return self.power / self.enbw_hz

    @property
    def nyquist_hz(self) -> float:
        """Nyquist frequency fs/2, Hz."""
        return 0.5 * self.fs_hz


def amplitude_spectrum(x, fs_hz: float) -> AmplitudeSpectrum:
    """One-sided amplitude and power spectrum with a periodic Hann window.

    The mean is removed first. The power equals
    ``scipy.signal.periodogram(x, fs_hz, window='hann', detrend='constant',
    scaling='spectrum')`` (tested); it is computed here with one real FFT because the
    periodogram's generic machinery costs ten times as much on 1e5 samples.

    Parameters
    ----------
    x : array_like (N,) or (C, N)
        Signal, any unit; a 2-D array is C signals (rows) transformed at once, each
        row's spectrum the same, bit for bit, as that of the row alone.
    fs_hz : float
        Sampling rate, Hz.

    Returns
    -------
    AmplitudeSpectrum
        ``amplitude`` and ``power`` of shape ``(N//2 + 1,)`` or ``(C, N//2 + 1)``.
    """
    x = np.asarray(x, dtype=float)
    if x.shape[-1] < 8:
        raise ValueError(f"need at least 8 samples for a spectrum, got {x.shape[-1]}")
    return _spectrum_of_centred(x - x.mean(axis=-1, keepdims=True), fs_hz)


def _spectrum_of_centred(d: np.ndarray, fs_hz: float) -> AmplitudeSpectrum:
    """:func:`amplitude_spectrum` of rows ``d`` whose mean is already removed (last axis, >= 8 samples)."""
    n = d.shape[-1]
    w = _hann(n)
    s1, s2 = _hann_sums(n)
    spec = scipy.fft.rfft(d * w, axis=-1)
    power = spec.real ** 2
    power += spec.imag ** 2
    power *= 2.0 / (s1 * s1)
    power[..., 0] *= 0.5
    if n % 2 == 0:
        power[..., -1] *= 0.5
    bin_hz = fs_hz / n
    return AmplitudeSpectrum(
        frequency_hz=_bin_frequencies(power.shape[-1], bin_hz),
        power=power,
        bin_hz=bin_hz,
        enbw_hz=fs_hz * s2 / (s1 * s1),
        fs_hz=float(fs_hz),
    )


def _amplitude_at(power: np.ndarray, bins: np.ndarray, m: int, n: int) -> np.ndarray:
    """Amplitude ``sqrt(2 P)`` (``sqrt(P)`` at DC and, for even ``n``, at Nyquist) of ``power[..., bins]``.

    ``m`` bins of a record of ``n`` samples; ``bins`` any shape of indices in ``0..m-1``.
    """
    p = power[..., bins]
    once = bins == 0
    if n % 2 == 0:
        once = once | (bins == m - 1)
    a = np.multiply(p, 2.0)
    if once.any():
        a = np.where(once, p, a)
    return np.sqrt(a, out=a)


def power_spectral_density(x, fs_hz: float, method: str = "welch", nperseg: int | None = None,
                           window: str = "hann"):
    """Power spectral density, one-sided, unit**2/Hz (scipy.signal.welch / periodogram).

    Parameters
    ----------
    x : array_like
        Signal, any unit.
    fs_hz : float
        Sampling rate, Hz.
    method : {'welch', 'periodogram'}
        Welch's averaged periodogram (50 % overlap) or a single periodogram.
    nperseg : int, optional
        Welch segment length (default: ``min(N, 4096)``).
    window : str
        Window name understood by :func:`scipy.signal.get_window`.

    Returns
    -------
    frequency_hz, psd : ndarray
        White noise of variance ``sigma**2`` gives ``psd = 2 sigma**2 / fs``.
    """
    x = np.asarray(x, dtype=float)
    if method == "welch":
        nperseg = min(x.shape[0], 4096) if nperseg is None else int(nperseg)
        return scipy.signal.welch(x, fs_hz, window=window, nperseg=nperseg,
                                  detrend="constant", scaling="density")
    if method == "periodogram":
        return scipy.signal.periodogram(x, fs_hz, window=window, detrend="constant",
                                        scaling="density")
    raise ValueError(f"method must be 'welch' or 'periodogram', got {method!r}")


def hann_response(delta_bins):
    """Magnitude of the Hann window's spectrum ``delta`` bins off a line, normalised to 1.

    ``W(delta) = sinc(delta) / (1 - delta**2)`` (large-N limit of the periodic Hann
    window's Dirichlet-kernel sum; Harris 1978, *Proc. IEEE* 66(1), eq. for the Hann
    window). ``W(0.5) = 0.8488`` is the 1.42 dB scalloping loss.
    """
    d = np.asarray(delta_bins, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.sinc(d) / (1.0 - d * d)
    # |d| within numpy.isclose's default tolerance of 1 (atol 1e-8 + rtol 1e-5): the limit 1/2
    return np.where(np.abs(np.abs(d) - 1.0) <= 1e-8 + 1e-5, 0.5, out)


def _hann_peak(a0, al, ar):
    """:func:`interpolate_hann_peak` from the amplitudes of the peak bins and of their left and right neighbours."""
    local_max = (a0 >= al) & (a0 >= ar) & (a0 > 0.0)
    right = ar >= al
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(local_max, np.where(right, ar, al) / a0, 0.0)
        delta = np.clip((2.0 * r - 1.0) / (1.0 + r), 0.0, 0.5)
        corrected = a0 / (np.sinc(delta) / (1.0 - delta * delta))    # a0 / hann_response(delta), |delta| <= 1/2
    return np.where(local_max, np.where(right, delta, -delta), 0.0), np.where(local_max, corrected, a0)


def interpolate_hann_peak(amplitude, k):
    """True frequency offset and amplitude of lines whose peak bins are ``k`` (Grandke 1983).

    Parameters
    ----------
    amplitude : ndarray (M,) or (C, M)
        Hann amplitude spectrum (or C of them, rows).
    k : int or ndarray of int
        Peak bins, ``1 <= k <= M - 2``; for a 2-D ``amplitude``, shape ``(C, L)``
        (the peak bins of each row) or ``(L,)`` (the same bins in every row).

    Returns
    -------
    delta_bins, corrected_amplitude : ndarray
        Offset of the line from bin ``k`` (in [-0.5, 0.5] for a local maximum) and its
        amplitude. Where ``k`` is not a local maximum (no line there, only the skirt of
        a neighbouring one) the bin's own amplitude is returned with ``delta = 0``.
    """
    amplitude = np.asarray(amplitude)
    k = np.asarray(k)
    if amplitude.ndim == 1:
        a0, al, ar = amplitude[k], amplitude[k - 1], amplitude[k + 1]
    else:
        kk = np.broadcast_to(k, amplitude.shape[:-1] + k.shape[-1:])
        a0 = np.take_along_axis(amplitude, kk, axis=-1)
        al = np.take_along_axis(amplitude, kk - 1, axis=-1)
        ar = np.take_along_axis(amplitude, kk + 1, axis=-1)
    return _hann_peak(a0, al, ar)


@dataclass(frozen=True)
class LineMeasurement:
    """Lines measured in a spectrum (arrays, one entry per requested line).

    Attributes
    ----------
    amplitude : ndarray
        Interpolated peak amplitude within the search window, signal unit; NaN above
        Nyquist.
    frequency_hz : ndarray
        Frequency of that peak, Hz; NaN above Nyquist.
    floor_power : ndarray
        Local mean noise power of one bin (noise PSD x ENBW), unit**2; NaN when not
        computed or above Nyquist.
    snr_db : ndarray
        ``10 log10((amplitude**2 / 2) / floor_power)``, dB; NaN likewise.
    """

    amplitude: np.ndarray
    frequency_hz: np.ndarray
    floor_power: np.ndarray
    snr_db: np.ndarray


def measure_lines(spectrum: AmplitudeSpectrum, line_hz, halfwidth_hz, *, floor: bool = True,
                  floor_halfwidth_bins: int = 50, floor_guard_bins: int = 2) -> LineMeasurement:
    """Amplitude of lines searched within ``+-halfwidth_hz``, and their ratio to the local floor.

    For each line the largest bin of ``[f - h, f + h]`` is taken and its amplitude
    corrected by Hann interpolation (:func:`interpolate_hann_peak`). A line at a
    negative frequency (e.g. ``Feng - x`` with ``x > Feng``) is searched at ``|f|``,
    where it appears in a real signal.

    The noise floor is the median of the power spectrum over ``+-floor_halfwidth_bins``
    around the line, leaving out the search window widened by ``floor_guard_bins`` (the
    Hann main lobe is +-2 bins), times ``1/ln 2``: the bins of a Gaussian noise
    periodogram are exponentially distributed (chi-squared with 2 degrees of freedom),
    whose mean is the median / ln 2, and the median is robust to the other lines in the
    neighbourhood.

    Parameters
    ----------
    spectrum : AmplitudeSpectrum
        One spectrum, or C spectra of one length (``amplitude`` of shape ``(C, M)``);
        the results then have shape ``(C, L)``, each row what the row alone gives.
    line_hz : array_like
        Nominal line frequencies, Hz.
    halfwidth_hz : array_like or float
        Search half-width per line, Hz (at least half a bin is searched).
    floor : bool
        Compute the floor and SNR (else they are NaN).
    floor_halfwidth_bins, floor_guard_bins : int
        Neighbourhood of the floor estimate and guard around the search window, bins.

    Returns
    -------
    LineMeasurement
        NaN where ``|f|`` is above the Nyquist frequency; the floor is NaN where the
        neighbourhood holds no admissible bin.
    """
    power = spectrum.power
    m = power.shape[-1]
    rows = power.shape[:-1]               # () for one spectrum, (C,) for C rows
    df = spectrum.bin_hz
    f = np.abs(np.asarray(line_hz, dtype=float))
    hw = np.maximum(np.broadcast_to(np.asarray(halfwidth_hz, dtype=float), f.shape), 0.5 * df)
    nan = np.full(rows + f.shape, np.nan)
    if f.size == 0:
        return LineMeasurement(nan, nan, nan, nan)
    if f.ndim != 1:
        raise ValueError(f"line_hz must be 1-D, got shape {f.shape}")
    plan = _line_search(f, hw, m, df, spectrum.nyquist_hz,
                        int(floor_halfwidth_bins) if floor else None, int(floor_guard_bins))
    lines = np.arange(f.shape[0])
    # the amplitudes of each window and of the bin either side of it: the peak and its neighbours
    window = _amplitude_at(power, plan.window_index, m, spectrum.n_samples)
    pick = np.argmax(np.where(plan.inside, window, -np.inf), axis=-1)
    k = plan.window_bins[lines, pick]
    peak = np.take_along_axis(window, pick[..., None] + np.arange(-1, 2), axis=-1)
    delta, a = _hann_peak(peak[..., 1], peak[..., 0], peak[..., 2])
    amplitude = np.where(plan.valid, a, np.nan)
    freq = np.where(plan.valid, (k + delta) * df, np.nan)
    if not floor:
        return LineMeasurement(amplitude, freq, nan, nan)
    # median of the admissible bins of each window (numpy.nanmedian's value, bit for bit:
    # the mean of the two middle order statistics, (lo + hi) / 2), by one sort with the
    # other bins pushed to the end as +inf
    vals = np.where(plan.floor_ok, power[..., plan.floor_index], np.inf)
    vals.sort(axis=-1)
    lo = vals[..., lines, plan.lo_rank]
    hi = vals[..., lines, plan.hi_rank]
    med = np.where(plan.floor_count > 0, (lo + hi) / 2.0, np.nan)
    floor_power = np.where(plan.valid, med * MEAN_OVER_MEDIAN_CHI2_2DOF, np.nan)
    tiny = np.finfo(float).tiny
    with np.errstate(invalid="ignore"):
        snr = 10.0 * np.log10((0.5 * amplitude ** 2 + tiny) / (floor_power + tiny))
    return LineMeasurement(amplitude, freq, floor_power, snr)


@dataclass(frozen=True)
class _LineSearch:
    """The bins :func:`measure_lines` reads for one line set and spectrum grid (no data).

    Attributes
    ----------
    valid : ndarray (L,) of bool
        ``|f| <= Nyquist``.
    window_bins, window_index : ndarray (L, W) of int
        Candidate bins of each search window and one more either side (the neighbours
        of a peak at its edge), and the same clipped to ``0..M-1`` (for indexing).
    inside : ndarray (L, W) of bool
        The candidates inside the window (or the nearest admissible bin of an empty
        one); never the first or the last column.
    floor_index, floor_ok : ndarray (L, F) or None
        Bins of the floor neighbourhood (clipped) and the admissible ones; None without a floor.
    floor_count, lo_rank, hi_rank : ndarray (L,) of int or None
        Admissible bins per line and the ranks of its two middle order statistics.
    """

    valid: np.ndarray
    window_bins: np.ndarray
    window_index: np.ndarray
    inside: np.ndarray
    floor_index: np.ndarray | None = None
    floor_ok: np.ndarray | None = None
    floor_count: np.ndarray | None = None
    lo_rank: np.ndarray | None = None
    hi_rank: np.ndarray | None = None


#: line-search plans of recent (lines, half-widths, grid): the runs of a data set share a few
_LINE_SEARCH_CACHE: dict = {}
_LINE_SEARCH_CACHE_SIZE = 128


def _line_search(f: np.ndarray, hw: np.ndarray, m: int, df: float, nyquist_hz: float,
                 floor_halfwidth_bins: int | None, floor_guard_bins: int) -> _LineSearch:
    """The :class:`_LineSearch` of lines ``|f|``, half-widths ``hw`` (Hz, >= df/2), ``m`` bins of ``df`` Hz; cached."""
    key = (f.tobytes(), hw.tobytes(), m, df, nyquist_hz, floor_halfwidth_bins, floor_guard_bins)
    hit = _LINE_SEARCH_CACHE.get(key)
    if hit is not None:
        return hit
    valid = f <= nyquist_hz
    centre = np.rint(np.where(valid, f, 0.0) / df).astype(np.int64)
    reach = int(np.ceil(hw.max() / df)) + 2         # the window's reach, and the neighbours of its edges
    idx = centre[:, None] + np.arange(-reach, reach + 1)[None, :]
    fidx = idx * df
    inside = (np.abs(fidx - f[:, None]) <= hw[:, None] + 1e-9 * df) & (idx >= 1) & (idx <= m - 2)
    inside[:, [0, -1]] = False
    # a window that holds no admissible bin (line at DC or at Nyquist): the nearest one
    empty = ~inside.any(axis=1)
    if empty.any():
        near = np.clip(centre, 1, m - 2)
        inside[empty] = idx[empty] == near[empty, None]
    floor = {}
    if floor_halfwidth_bins is not None:
        offs = np.arange(-floor_halfwidth_bins, floor_halfwidth_bins + 1)
        nidx = centre[:, None] + offs[None, :]
        guard = (np.ceil(hw / df).astype(np.int64) + floor_guard_bins)[:, None]
        ok = (np.abs(offs)[None, :] > guard) & (nidx >= 1) & (nidx <= m - 2)
        count = ok.sum(axis=1)
        hi_i = count // 2
        lo_i = np.where(count % 2 == 1, hi_i, hi_i - 1)
        lo_i, hi_i = np.maximum(lo_i, 0), np.minimum(hi_i, offs.size - 1)
        floor = dict(floor_index=np.clip(nidx, 0, m - 1), floor_ok=ok, floor_count=count, lo_rank=lo_i, hi_rank=hi_i)
    hit = _LineSearch(valid, idx, np.clip(idx, 0, m - 1), inside, **floor)
    if len(_LINE_SEARCH_CACHE) >= _LINE_SEARCH_CACHE_SIZE:
        _LINE_SEARCH_CACHE.clear()
    _LINE_SEARCH_CACHE[key] = hit
    return hit


def band_rms(spectrum: AmplitudeSpectrum, lo_hz, hi_hz):
    """RMS of the signal in frequency bands ``[lo, hi]`` from the power spectrum, signal unit.

    The band power is the integral of the PSD, taken from the cumulative sum of the
    bin powers divided by the ENBW (so a band narrower than a bin still gets its
    share); a band's RMS is the square root. The bands of a full partition of
    ``[0, fs/2]`` add up to the variance (Parseval, Hann-weighted). NaN where ``hi``
    is above the Nyquist frequency.
    """
    lo = np.asarray(lo_hz, dtype=float)
    hi = np.asarray(hi_hz, dtype=float)
    power = spectrum.power
    plan = _band_plan(lo, hi, power.shape[-1], spectrum.bin_hz, spectrum.nyquist_hz)
    cum = np.zeros(power.shape[:-1] + (plan.edges.shape[0],))
    np.cumsum(power[..., :plan.edges.shape[0] - 1] / spectrum.enbw_hz * spectrum.bin_hz, axis=-1, out=cum[..., 1:])
    at = _interp_rows(plan.edge_interp, cum)                 # (..., hi then lo)
    rows = cum.shape[:-1]
    p = at[..., :hi.size].reshape(rows + hi.shape) - at[..., hi.size:].reshape(rows + lo.shape)
    out = np.sqrt(np.maximum(p, 0.0))
    return np.where(plan.below_nyquist, out, np.nan)


@dataclass(frozen=True)
class _BandPlan:
    """What :func:`band_rms` needs of its bands and the spectrum grid (no data).

    ``edges``: the bin edges ``(k - 1/2) df`` (Hz) as far as the highest band edge reaches
    (the cumulative power is summed that far only: the same running sums);
    ``edge_interp``: the interpolation at the band edges, ``hi`` then ``lo``;
    ``below_nyquist``: the bands whose ``hi`` is below the Nyquist frequency.
    """

    edges: np.ndarray
    edge_interp: "_Interpolation"
    below_nyquist: np.ndarray


@dataclass(frozen=True)
class _Interpolation:
    """:func:`numpy.interp` at points ``x`` on increasing nodes ``xp``, set up once (see :func:`_interp_rows`)."""

    x: np.ndarray
    lower: np.ndarray          # segment j of each point (0 outside the nodes)
    offset: np.ndarray         # x - xp[j]
    left: np.ndarray           # xp[j]
    right: np.ndarray          # xp[j + 1]
    at_node: np.ndarray        # x == xp[j]: numpy returns fp[j]
    below: np.ndarray          # x < xp[0]: fp[0]
    above: np.ndarray          # x >= xp[-1]: fp[-1]
    nan: np.ndarray            # x is NaN


_BAND_PLAN_CACHE: dict = {}
_BAND_PLAN_CACHE_SIZE = 64


def _band_plan(lo: np.ndarray, hi: np.ndarray, m: int, df: float, nyquist_hz: float) -> _BandPlan:
    """The :class:`_BandPlan` of bands ``[lo, hi]`` (Hz) on ``m`` bins of ``df`` Hz, cached."""
    key = (lo.tobytes(), lo.shape, hi.tobytes(), hi.shape, m, df, nyquist_hz)
    hit = _BAND_PLAN_CACHE.get(key)
    if hit is None:
        edges = (np.arange(m + 1) - 0.5) * df
        reach = np.nanmax(np.concatenate([np.ravel(lo), np.ravel(hi), [edges[0]]]))
        used = min(edges.shape[0], int(np.searchsorted(edges, reach, side="right")) + 1)
        edges = edges[:used]
        hit = _BandPlan(edges, _interpolation(np.concatenate([np.ravel(hi), np.ravel(lo)]), edges),
                        hi <= nyquist_hz + 1e-9 * df)
        if len(_BAND_PLAN_CACHE) >= _BAND_PLAN_CACHE_SIZE:
            _BAND_PLAN_CACHE.clear()
        _BAND_PLAN_CACHE[key] = hit
    return hit


def _interpolation(x, xp: np.ndarray) -> _Interpolation:
    """The :class:`_Interpolation` at points ``x`` on nodes ``xp`` (increasing, at least 2)."""
    x = np.asarray(x, dtype=float)
    last = xp.shape[0] - 1
    j = np.searchsorted(xp, x, side="right") - 1           # -1 below xp[0], last at and above xp[-1]
    js = np.where((j >= 0) & (j < last), j, 0)
    return _Interpolation(x, js, x - xp[js], xp[js], xp[js + 1], x == xp[js], j < 0, j >= last, np.isnan(x))


def _interp_rows(plan: _Interpolation, fp: np.ndarray) -> np.ndarray:
    """``numpy.interp(plan.x, xp, row)`` for every row of ``fp`` (last axis), shape ``fp.shape[:-1] + x.shape``.

    The same arithmetic as numpy's (``compiled_base.c``: the segment ``xp[j] <= x <
    xp[j+1]``, ``slope (x - xp[j]) + fp[j]``, ``fp[j]`` where ``x == xp[j]``, the end values
    outside ``xp``), so each value equals numpy.interp's bit for bit (tested); the
    segments found once (:func:`_interpolation`) for all rows and calls.
    """
    y0, y1 = fp[..., plan.lower], fp[..., plan.lower + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = (y1 - y0) / (plan.right - plan.left)
        y = slope * plan.offset + y0
        retry = np.isnan(y)
        if retry.any():                                     # numpy's second try from the right end
            y = np.where(retry, slope * (plan.x - plan.right) + y1, y)
            y = np.where(np.isnan(y) & (y0 == y1), y0, y)
    if plan.at_node.any():
        y = np.where(plan.at_node, y0, y)
    if plan.below.any() or plan.above.any():
        ends = fp[..., np.where(plan.below, 0, fp.shape[-1] - 1)]
        y = np.where(plan.below | plan.above, ends, y)
    if plan.nan.any():
        y = np.where(plan.nan, plan.x, y)
    return y
