"""Transferable diagnostic features: envelope lines of every fault hypothesis over the envelope floor.

A classifier trained on simulated runs carries over to a real machine only through
quantities that do not depend on the rig's absolute levels (sensor gain, mounting,
load, background) nor on the exact speed: the ratio of an envelope-spectrum line at
the bearing's kinematic frequencies to the envelope floor around it, and dimensionless
statistics of the band-passed signal [1]_ [2]_. A lumped-model study (issue #14's sim-to-real
notes) reports that such ratios, in several fixed bands and
the spectral-kurtosis band, transferred to the CWRU records where absolute amplitudes
did not.

Everything is computed from the signal, its sampling rate and the bearing's
kinematics (``machine['bearings'][B]``: ``shaft_hz``, ``cage_hz`` (FTF),
``ball_spin_hz`` (BSF), ``ball_pass_outer_hz`` (BPFO), ``ball_pass_inner_hz`` (BPFI)),
never from a label.

Hypotheses and their lines (``h = 1, 2, 3``)
-------------------------------------------
=========  ===============================  ===============================================
inner      ``h BPFI``, ``h BPFI +- fr``     a defect turning with the shaft through the load
                                            zone: amplitude modulation at the shaft speed [1]_
outer      ``h BPFO``                       a fixed defect
ball       ``2 h BSF``, ``2 h BSF +- FTF``  the defect meets both races once per spin; the ball
                                            turns with the cage through the load zone [1]_
healthy    no line: the envelope spectrum's overall peakiness (reference)
=========  ===============================  ===============================================

The shaft harmonics ``k fr`` (``k = 1 ..``) are searched as lines too (their bins
are taken from the hypotheses' windows, below) but give no column: unbalance and
misalignment put them in every envelope spectrum, healthy or not.

Line search and slip tolerance
------------------------------
A bearing line is searched within ``+- max(TOLERANCE_BINS bins, SLIP_PCT % of its
slipping part)``: 2 bins (the Hann main lobe of an exact line) and 1.5 % (cages slip
1-2 % [1]_, section 2.2). The slipping part of ``h BPFI +- fr`` is ``h BPFI`` (the shaft
speed is known), of ``2 h BSF +- FTF`` the whole frequency; shaft harmonics do not slip
(2 bins). The line amplitude is the largest envelope-spectrum amplitude among the bins
the line owns.

Collisions. Windows of different lines can overlap; each bin then belongs to the line
whose centre is nearest in units of that line's half-width (``|f - f_j| / hw_j``
smallest): the nearer line wins the bin, each keeps its own side of an overlap; a
line always reads the bin nearest to it as well (lines closer than a bin cannot be
told apart, so both read it, rather than one of them reading nothing).
:func:`window_collisions` lists the overlaps of a machine. For the SKF 6205 (orders of
``fr``: BPFI 5.4152, BPFO 3.5848, 2 BSF 4.7135, FTF 0.3983) at 1 s / 12 kHz (1 Hz bins,
fr = 29.95 Hz) they are: ``3 BPFO`` (10.754) against ``2 BPFI`` (10.830, 0.7 % apart;
of the 7 shared bins the outer line takes 4, the inner 3); ``2 BPFI - fr`` (9.830)
against ``4 BSF + FTF`` (9.825, 0.15 Hz apart: one line for any record shorter than
~7 s, a known ambiguity of this bearing; the inner sideband, of the wider window,
takes 7 of the 9 shared bins); ``BPFI - fr`` (4.415) against ``2 BSF - FTF`` (4.315,
1 bin each); and shaft harmonics inside bearing windows (``9 fr`` in
``4 BSF - FTF`` 9.029, ``14 fr`` in ``6 BSF`` 14.141; ``10, 11, 12, 15, 16, 17 fr`` at the
edges of the inner windows, ``5 fr`` at that of ``2 BSF + FTF``), each taking the bins
nearer to it. The ``BPFO + fr`` / ``2 BSF``
collision of the notes does not arise: the outer hypothesis has no sidebands here.

Floor. The line's statistic is a maximum over ``n`` bins, so its floor is the same
statistic on line-free bins: the median, over ``+- max(FLOOR_HALFWIDTH_BINS, 6 hw)``
bins around the line (doubled until it holds ``MIN_FLOOR_BINS`` line-free bins), of
the running maximum over ``n`` bins of the envelope spectrum in which every bin inside
any line's window is set to 0, taken at line-free centres.
A Gaussian noise thus reads 0 dB in the median whatever the window width and the
correlation of neighbouring Hann bins (tested), and the ratio is exactly scale
invariant.

Bands
-----
``sk``: the band of largest spectral kurtosis of the fast kurtogram
(:func:`faultgen.features.envelope._kurtogram_rows`, bands at least 2.5 x the highest
line wide so that the envelope holds every line; the maximum is taken whether or not
it is significant); ``b1_2khz``, ``b2_4khz``: 1-2 and 2-4 kHz; ``b4khz_045fs``: 4 kHz to
0.45 fs. Every band is capped at the Nyquist frequency; a band that starts at or above
it gives NaN columns.

Columns (``<ch>__diag__`` then)
-------------------------------
``<hyp>__<band>__h<k>_db``      line over floor, dB (inner, outer, ball)
``<hyp>__<band>__h<k>_sb_db``   mean of the two sidebands' dB (inner, ball)
``<hyp>__<band>__mean_db``      mean of all the hypothesis' line dB values
``healthy__<band>__peak_db``    largest envelope-spectrum amplitude in ``fr/2 ..
                                1.25 x`` the highest line over its median there, dB
                                (Gaussian noise: about ``20 log10 sqrt(ln n / ln 2)``
                                for ``n`` bins, ~10 dB at n = 1000)
``healthy__<band>__ses_kurtosis``  Pearson kurtosis of the squared-envelope spectrum's
                                amplitudes in that range (peakiness of the SES)
``<hyp>__rule__ratio``         the expert envelope rule's linear line ratio
                                (:func:`rule_ratios`; inner, outer, ball), read by
                                :class:`faultgen.ml.envelope_rule.EnvelopeRule`; left out
                                of the ``diagnostic`` feature set (its +-2 % windows are
                                the reference's, not ours)
``stats__<band>__kurtosis``, ``__crest_factor``, ``__impulse_factor`` (peak / mean
                                ``|x|``), of the band-passed signal; ``__sk``, the band's
                                spectral kurtosis (window-corrected, 0 for Gaussian noise)

Deviation: the envelope (not the squared envelope that [1]_ recommends) gives the
lines, as elsewhere in faultgen (:mod:`faultgen.features.envelope`); the squared
envelope enters only through ``ses_kurtosis``.

References
----------
.. [1] R. B. Randall, J. Antoni, "Rolling element bearing diagnostics — a tutorial",
   Mechanical Systems and Signal Processing 25 (2011) 485-520.
.. [2] J. Antoni, "Fast computation of the kurtogram for the detection of transient
   faults", Mechanical Systems and Signal Processing 21 (2007) 108-124.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.ndimage

from ..errors import InputError
from .envelope import _band_analytic, _band_sk, _kurtogram_rows, _spectra
from .spectra import amplitude_spectrum
from .statistics import shape_factors_rows

__all__ = ["HYPOTHESES", "BANDS", "TOLERANCE_BINS", "SLIP_PCT", "DiagLine", "hypothesis_lines",
           "diagnostic_names", "diagnostic_features", "window_collisions", "bearing_rates",
           "rule_names", "rule_ratios", "RULE_BAND_HZ", "RULE_WINDOW_PCT", "RULE_HYPOTHESES"]

#: Fault hypotheses with lines, and the healthy reference.
HYPOTHESES = ("inner", "outer", "ball", "healthy")
#: Harmonics of each hypothesis' fundamental.
HARMONICS = 3
#: Search half-width: at least this many bins ...
TOLERANCE_BINS = 2.0
#: ... and at least this share of the slipping part of the line, percent.
SLIP_PCT = 1.5
#: Smallest half-width of the floor neighbourhood, bins.
FLOOR_HALFWIDTH_BINS = 50
#: Fewest line-free bins of a floor (the neighbourhood doubles until it has them).
MIN_FLOOR_BINS = 16
#: Fixed bands (lo, hi) in Hz; None for hi: 0.45 fs. Capped at the Nyquist frequency.
FIXED_BANDS = (("b1_2khz", 1000.0, 2000.0), ("b2_4khz", 2000.0, 4000.0), ("b4khz_045fs", 4000.0, None))
#: Band names, in column order.
BANDS = ("sk",) + tuple(b[0] for b in FIXED_BANDS)
#: Kurtogram's finest level and the envelope's width over the highest line.
KURTOGRAM_MAX_BANDS = 64
BAND_OVER_LINE = 2.5
_STATS = ("kurtosis", "crest_factor", "impulse_factor", "sk")


@dataclass(frozen=True)
class DiagLine:
    """A searched line: hypothesis (``'shaft'`` for shaft harmonics), name, frequency, slipping part (Hz)."""

    hypothesis: str
    name: str
    frequency_hz: float
    slip_hz: float


def bearing_rates(bearing: dict) -> tuple:
    """``(fr, FTF, BSF, BPFO, BPFI)`` in Hz (absolute values) of a bearing's kinematics dict.

    Raises
    ------
    InputError
        A key missing or not a positive finite number.
    """
    keys = ("shaft_hz", "cage_hz", "ball_spin_hz", "ball_pass_outer_hz", "ball_pass_inner_hz")
    if isinstance(bearing, tuple) and len(bearing) == 5:
        bearing = dict(zip(keys, bearing))
    out = []
    for k in keys:
        v = bearing.get(k) if isinstance(bearing, dict) else None
        try:
            v = abs(float(v))
        except (TypeError, ValueError):
            raise InputError(f"bearing kinematics {k}={v!r}: need a positive number, Hz") from None
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"bearing kinematics {k}={v!r}: need a positive number, Hz")
        out.append(v)
    return tuple(out)


def hypothesis_lines(rates) -> tuple:
    """Lines of the hypotheses (column order) then the shaft harmonics up to 1.25 x the highest.

    ``rates`` as :func:`bearing_rates` returns.
    """
    fr, ftf, bsf, bpfo, bpfi = rates
    lines = []
    for h in range(1, HARMONICS + 1):
        lines.append(DiagLine("inner", f"h{h}", h * bpfi, h * bpfi))
    for h in range(1, HARMONICS + 1):
        lines += [DiagLine("inner", f"h{h}_m", h * bpfi - fr, h * bpfi),
                  DiagLine("inner", f"h{h}_p", h * bpfi + fr, h * bpfi)]
    for h in range(1, HARMONICS + 1):
        lines.append(DiagLine("outer", f"h{h}", h * bpfo, h * bpfo))
    for h in range(1, HARMONICS + 1):
        lines.append(DiagLine("ball", f"h{h}", 2 * h * bsf, 2 * h * bsf))
    for h in range(1, HARMONICS + 1):
        lines += [DiagLine("ball", f"h{h}_m", 2 * h * bsf - ftf, 2 * h * bsf - ftf),
                  DiagLine("ball", f"h{h}_p", 2 * h * bsf + ftf, 2 * h * bsf + ftf)]
    top = _top_hz(lines)
    k = 1
    while k * fr <= top:
        lines.append(DiagLine("shaft", f"k{k}", k * fr, 0.0))
        k += 1
    return tuple(lines)


def _top_hz(lines) -> float:
    return 1.25 * max(ln.frequency_hz for ln in lines if ln.hypothesis != "shaft")


def _halfwidths_hz(lines, df: float) -> np.ndarray:
    slip = np.array([ln.slip_hz for ln in lines])
    return np.maximum(TOLERANCE_BINS * df, SLIP_PCT / 100.0 * slip)


def window_collisions(bearing: dict, df_hz: float) -> list:
    """Overlapping search windows of lines of different hypotheses (or a shaft harmonic) at bin width ``df_hz``.

    Returns
    -------
    list of dict
        ``a``, ``b`` (``'<hyp>:<line>'``), their frequencies in Hz and the bins each
        wins of the overlap (the rule of the module docstring).
    """
    lines = hypothesis_lines(bearing_rates(bearing))
    hw = _halfwidths_hz(lines, df_hz)
    owner, _ = _ownership(lines, df_hz, int(_top_hz(lines) / df_hz) + 2)
    out = []
    for i in range(len(lines)):
        for j in range(i + 1, len(lines)):
            a, b = lines[i], lines[j]
            if a.hypothesis == b.hypothesis:
                continue
            lo = max(a.frequency_hz - hw[i], b.frequency_hz - hw[j])
            hi = min(a.frequency_hz + hw[i], b.frequency_hz + hw[j])
            if lo > hi:
                continue
            k = np.arange(math.ceil(lo / df_hz), math.floor(hi / df_hz) + 1)
            k = k[(k >= 0) & (k < owner.size)]
            out.append({"a": f"{a.hypothesis}:{a.name}", "b": f"{b.hypothesis}:{b.name}",
                        "a_hz": a.frequency_hz, "b_hz": b.frequency_hz,
                        "a_wins_bins": int(np.sum(owner[k] == i)), "b_wins_bins": int(np.sum(owner[k] == j))})
    return out


def _ownership(lines, df: float, m: int):
    """Owner line of every bin ``0..m-1`` (-1: no window) and the mask of bins in any window."""
    f = np.arange(m) * df
    c = np.array([ln.frequency_hz for ln in lines])
    hw = _halfwidths_hz(lines, df)
    d = np.abs(f[None, :] - c[:, None]) / hw[:, None]          # (L, m)
    inside = d <= 1.0
    d = np.where(inside, d, np.inf)
    owner = np.where(inside.any(axis=0), np.argmin(d, axis=0), -1)
    return owner, inside.any(axis=0)


@lru_cache(maxsize=64)
def _plan(rates: tuple, df: float, m_full: int):
    """Everything of the line search that depends on the kinematics and the bin width only."""
    lines = hypothesis_lines(rates)
    hw = _halfwidths_hz(lines, df)
    top = _top_hz(lines)
    n_hyp = sum(ln.hypothesis != "shaft" for ln in lines)
    wf = [max(FLOOR_HALFWIDTH_BINS, int(math.ceil(6 * h / df))) for h in hw[:n_hyp]]
    m = min(m_full, int(top / df) + max(wf) + 4)
    owner, any_window = _ownership(lines, df, m)
    owned, hoods = [], []
    for j in range(n_hyp):
        cbin = int(round(lines[j].frequency_hz / df))
        own = np.flatnonzero(owner == j)
        if cbin < m and cbin not in own:     # lines within a bin of each other: both read it
            own = np.union1d(own, [cbin])
        owned.append(own)
        w = wf[j]
        while True:                          # at least MIN_FLOOR_BINS line-free bins, or all there are
            k = np.arange(max(1, cbin - w), min(m, cbin + w + 1))
            k = k[~any_window[k]]
            if k.size >= MIN_FLOOR_BINS or w > m:
                break
            w *= 2
        hoods.append(k)
    widths = [max(1, o.size) for o in owned]
    lo = max(1, int(math.floor(0.5 * rates[0] / df)))
    hi = min(m, int(math.ceil(top / df)) + 1)
    return lines[:n_hyp], owned, widths, hoods, any_window, m, (lo, hi)


def diagnostic_names(prefix: str) -> list:
    """Column names of :func:`diagnostic_features` for a channel whose column prefix is ``prefix``."""
    out = []
    for band in BANDS:
        for hyp in ("inner", "outer", "ball"):
            out += [f"{prefix}__diag__{hyp}__{band}__h{h}_db" for h in range(1, HARMONICS + 1)]
            if hyp != "outer":
                out += [f"{prefix}__diag__{hyp}__{band}__h{h}_sb_db" for h in range(1, HARMONICS + 1)]
            out.append(f"{prefix}__diag__{hyp}__{band}__mean_db")
        out += [f"{prefix}__diag__healthy__{band}__peak_db", f"{prefix}__diag__healthy__{band}__ses_kurtosis"]
        out += [f"{prefix}__diag__stats__{band}__{s}" for s in _STATS]
    return out + rule_names(prefix)


def _line_db(amp: np.ndarray, plan) -> np.ndarray:
    """Line-over-floor ratios (C, L_hyp), dB, of envelope amplitude spectra ``amp`` (C, M)."""
    lines, owned, widths, hoods, any_window, m, _ = plan
    a = amp[:, :m]
    free = np.where(any_window[None, :], 0.0, a)
    runmax = {}
    out = np.full((a.shape[0], len(lines)), np.nan)
    for j in range(len(lines)):
        if owned[j].size == 0 or hoods[j].size == 0:
            continue
        w = widths[j]
        if w not in runmax:
            runmax[w] = scipy.ndimage.maximum_filter1d(free, size=w, axis=-1, mode="constant", cval=0.0)
        floor = np.median(runmax[w][:, hoods[j]], axis=-1)
        line = a[:, owned[j]].max(axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[:, j] = np.where(floor > 0, 20.0 * np.log10(line / floor), np.nan)
    return out


def _summaries(db: np.ndarray, lines) -> list:
    """Per hypothesis the columns of the module docstring, from the line dB values (C, L_hyp)."""
    idx = {(ln.hypothesis, ln.name): j for j, ln in enumerate(lines)}
    cols = []
    for hyp in ("inner", "outer", "ball"):
        cols += [db[:, idx[(hyp, f"h{h}")]] for h in range(1, HARMONICS + 1)]
        if hyp != "outer":
            cols += [0.5 * (db[:, idx[(hyp, f"h{h}_m")]] + db[:, idx[(hyp, f"h{h}_p")]])
                     for h in range(1, HARMONICS + 1)]
        members = [j for j, ln in enumerate(lines) if ln.hypothesis == hyp]
        cols.append(db[:, members].mean(axis=-1))
    return cols


def _band_block(sp, bands: np.ndarray, sk: np.ndarray, fs: float, plan, lines) -> np.ndarray:
    """All columns of one band kind for the C rows, (C, columns of the band); NaN rows where no band."""
    c = bands.shape[0]
    n_cols = (len(diagnostic_names("x")) - len(RULE_HYPOTHESES)) // len(BANDS)
    out = np.full((c, n_cols), np.nan)
    ok = np.isfinite(bands[:, 0]) & (bands[:, 1] > bands[:, 0])
    if not ok.any():
        return out
    z = _band_analytic(sp if ok.all() else sp.rows(ok), bands[ok])
    env = np.abs(z)
    spec = amplitude_spectrum(env, fs).amplitude
    db = _line_db(spec, plan)
    lo, hi = plan[-1]
    seg = spec[:, lo:hi]
    with np.errstate(divide="ignore", invalid="ignore"):
        med = np.median(seg, axis=-1)
        peak_db = np.where(med > 0, 20.0 * np.log10(seg.max(axis=-1) / med), np.nan)
    ses = amplitude_spectrum(env * env, fs).amplitude[:, lo:hi]
    ses_k, _, _ = shape_factors_rows(ses)
    kurt, crest, impulse = shape_factors_rows(z.real)
    cols = _summaries(db, lines) + [peak_db, ses_k, kurt, crest, impulse, sk[ok]]
    out[ok] = np.column_stack(cols)
    return out


def diagnostic_features(x, fs_hz: float, bearing: dict, *, spectra=None) -> np.ndarray:
    """The diagnostic columns (:func:`diagnostic_names` order) of a channel or of C channels of one bearing.

    Parameters
    ----------
    x : array_like (N,) or (C, N)
        Signal(s), any unit (every value is a ratio or a dimensionless statistic).
    fs_hz : float
        Sampling rate, Hz.
    bearing : dict
        The bearing's kinematics (``machine['bearings'][B]``), Hz.
    spectra : optional
        The windowed spectra of ``x`` (:func:`faultgen.features.envelope._spectra`),
        when the caller has them already.

    Returns
    -------
    ndarray (K,) or (C, K)
        Each row what that row alone gives.
    """
    x = np.asarray(x, dtype=float)
    one = x.ndim == 1
    x2 = x[None, :] if one else x
    fs = float(fs_hz)
    rates = bearing_rates(bearing)
    sp = spectra if spectra is not None else _spectra(x2, fs)
    if sp.envelope.ndim == 1:
        sp = sp.rows(None)                      # one row: (1, M)
    m_full = sp.envelope.shape[-1]
    plan = _plan(rates, float(sp.bin_hz), m_full)
    lines = plan[0]
    c = x2.shape[0]
    nyq = 0.5 * fs
    blocks = []
    min_bw = BAND_OVER_LINE * _top_hz(lines) / 1.25
    _, _, kb, ksk = _kurtogram_rows(sp, KURTOGRAM_MAX_BANDS, min_bw, -math.inf)
    blocks.append(_band_block(sp, kb, ksk, fs, plan, lines))
    for _, lo, hi in FIXED_BANDS:
        hi = min(0.45 * fs if hi is None else hi, nyq)
        if lo >= hi:
            band = np.full((c, 2), np.nan)
            sk = np.full(c, np.nan)
        else:
            band = np.tile([lo, hi], (c, 1))
            sk = np.atleast_1d(_band_sk(sp, (lo, hi)))
        blocks.append(_band_block(sp, band, sk, fs, plan, lines))
    blocks.append(rule_ratios(x2, fs, rates, spectra=sp))
    out = np.hstack(blocks)
    return out[0] if one else out


#: The expert envelope rule's band (Hz), line window (percent) and floor range (multiples of the highest line).
RULE_BAND_HZ = (2000.0, 5500.0)
RULE_WINDOW_PCT = 2.0
RULE_FLOOR_OVER_LINE = 4.0
#: Hypotheses of the rule, in column order.
RULE_HYPOTHESES = ("inner", "outer", "ball")


def rule_names(prefix: str) -> list:
    """Columns of :func:`rule_ratios` for a channel: ``<prefix>__diag__<hyp>__rule__ratio``."""
    return [f"{prefix}__diag__{h}__rule__ratio" for h in RULE_HYPOTHESES]


def rule_ratios(x, fs_hz: float, bearing: dict, *, band_hz=RULE_BAND_HZ, window_pct: float = RULE_WINDOW_PCT,
                spectra=None) -> np.ndarray:
    """The envelope rule's line ratios at BPFI, BPFO and 2 BSF (linear amplitude ratios), (3,) or (C, 3).

    Band-pass ``band_hz`` (brick wall, its top capped at 0.95 x the Nyquist frequency),
    Hilbert envelope, Hann amplitude spectrum of the envelope; for each line the
    largest amplitude within ``+- window_pct`` % of it, over the median envelope-spectrum
    amplitude of ``0 < f <= 4 x`` the highest of the three lines (the range an analyst
    reads them in). Randall & Antoni 2011 (MSSP 25, 485-520), section 3 and the
    benchmark of section 5; issue #14's rule. NaN when the band starts above the cap.
    """
    x = np.asarray(x, dtype=float)
    one = x.ndim == 1
    x2 = x[None, :] if one else x
    fs = float(fs_hz)
    fr, ftf, bsf, bpfo, bpfi = bearing_rates(bearing)
    sp = spectra if spectra is not None else _spectra(x2, fs, need_kurtogram=False)
    lo, hi = float(band_hz[0]), min(float(band_hz[1]), 0.95 * 0.5 * fs)
    c = x2.shape[0]
    if not hi > lo:
        out = np.full((c, 3), np.nan)
        return out[0] if one else out
    if sp.envelope.ndim == 1:
        sp = sp.rows(None)                      # one row: (1, M)
    env = np.abs(_band_analytic(sp, (lo, hi)))
    a = amplitude_spectrum(env, fs).amplitude
    fe = np.arange(a.shape[-1]) * sp.bin_hz
    lines = np.array([bpfi, bpfo, 2.0 * bsf])
    rng = (fe > 0) & (fe <= RULE_FLOOR_OVER_LINE * lines.max())
    med = np.median(a[:, rng], axis=-1)
    out = np.empty((c, 3))
    for j, fl in enumerate(lines):
        w = np.abs(fe - fl) <= max(window_pct / 100.0 * fl, 0.5 * sp.bin_hz)
        out[:, j] = a[:, w].max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(med[:, None] > 0, out / med[:, None], np.nan)
    return out[0] if one else out
