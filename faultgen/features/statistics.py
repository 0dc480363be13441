"""Time-domain statistics of one channel: mean, RMS, peak, peak-to-peak, crest factor, skewness, kurtosis.

All but the mean and peak-to-peak are taken about the mean (the vibration about the
static equilibrium): ``d = x - mean(x)``, central moments ``m_k = mean(d**k)``.

=============  ==========================  ==============  ========================
statistic      definition                  sine ``a sin``  Gaussian noise
=============  ==========================  ==============  ========================
rms            ``sqrt(m_2)``               ``a / sqrt 2``  ``sigma``
peak           ``max |d|``                 ``a``
peak_to_peak   ``max x - min x``           ``2 a``
crest_factor   ``peak / rms``              ``sqrt 2``
skewness       ``m_3 / m_2**1.5``          0               0
kurtosis       ``m_4 / m_2**2`` (Pearson)  1.5             3
=============  ==========================  ==============  ========================

Skewness and kurtosis are the biased (population) moment ratios, as
``scipy.stats.skew`` / ``scipy.stats.kurtosis(fisher=False)`` with ``bias=True``.
For a constant channel (``m_2 = 0``) crest factor, skewness and kurtosis are
undefined and returned as NaN.
"""
from __future__ import annotations

import numpy as np

__all__ = ["time_statistics", "time_statistics_rows", "shape_factors_rows", "STATISTICS"]

#: Names of the statistics, in output order; ``True`` when they carry the signal's unit.
STATISTICS = (
    ("mean", True),
    ("rms", True),
    ("peak", True),
    ("peak_to_peak", True),
    ("crest_factor", False),
    ("skewness", False),
    ("kurtosis", False),
)


def time_statistics(x) -> dict:
    """Time statistics of a signal (see the module docstring for definitions).

    Parameters
    ----------
    x : array_like (N,)
        Signal, any unit.

    Returns
    -------
    dict
        ``mean, rms, peak, peak_to_peak`` in the unit of ``x``; ``crest_factor,
        skewness, kurtosis`` dimensionless.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.shape[0] == 0:
        raise ValueError(f"cannot take statistics of an empty or not 1-D signal (shape {x.shape})")
    row = time_statistics_rows(x[None, :])[0]
    return {name: float(v) for (name, _), v in zip(STATISTICS, row)}


def _central_moments(d: np.ndarray):
    """``(d**2, m_2, m_4)`` of the rows (last axis) of ``d``, the deviations from the row means.

    The moments are numpy sums along the last axis divided by N, so each row's values
    are, bit for bit, those of the row alone.
    """
    n = d.shape[-1]
    d2 = d * d
    return d2, d2.sum(axis=-1) / n, (d2 * d2).sum(axis=-1) / n


def _statistics_of_centred(x: np.ndarray, mean: np.ndarray, d: np.ndarray) -> np.ndarray:
    """:func:`time_statistics_rows` of ``x`` (C, N) given its row means (C,) and ``d = x - mean``."""
    n = x.shape[1]
    d2, m2, m4 = _central_moments(d)
    m3 = (d2 * d).sum(axis=1) / n
    x_max, x_min = x.max(axis=1), x.min(axis=1)
    # max |d|: x -> x - mean is monotone in floating point too, so the extreme deviations
    # are those of the extreme samples (equal to np.abs(d).max(axis=1), bit for bit)
    peak = np.maximum(x_max - mean, mean - x_min)
    rms = np.sqrt(m2)
    pos = m2 > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        crest = np.where(pos, peak / rms, np.nan)
        skew = np.where(pos, m3 / m2 ** 1.5, np.nan)
        kurt = np.where(pos, m4 / (m2 * m2), np.nan)
    return np.column_stack([mean, rms, peak, x_max - x_min, crest, skew, kurt])


def time_statistics_rows(x) -> np.ndarray:
    """The statistics of :func:`time_statistics` for every row of ``x`` (C, N), shape (C, 7).

    Columns in the order of :data:`STATISTICS` (:func:`time_statistics` is this function
    on one row); each row's values are, bit for bit, those of the row alone (numpy
    reductions along the contiguous axis; numpy sums, not np.dot: BLAS would sum in a
    thread-count dependent order).
    """
    x = np.ascontiguousarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] == 0:
        raise ValueError(f"need a non-empty 2-D array (channels, samples), got shape {x.shape}")
    mean = x.mean(axis=1)
    return _statistics_of_centred(x, mean, x - mean[:, None])


def shape_factors_rows(x):
    """Kurtosis (Pearson), crest factor and impulse factor of the rows (last axis) of ``x``.

    About the row mean ``d = x - mean``: ``m_4 / m_2**2``, ``max |d| / sqrt(m_2)`` and
    ``max |d| / mean |d|``, dimensionless; NaN for a constant row. ``x`` may be a
    strided view (the real part of a complex array, a slice of a spectrum).

    Returns
    -------
    kurtosis, crest_factor, impulse_factor : ndarray
        Shape ``x.shape[:-1]``.
    """
    d = x - x.mean(axis=-1)[..., None]
    _, m2, m4 = _central_moments(d)
    ad = np.abs(d)
    peak = ad.max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = m2 > 0
        return (np.where(pos, m4 / (m2 * m2), np.nan), np.where(pos, peak / np.sqrt(m2), np.nan),
                np.where(pos, peak / ad.mean(axis=-1), np.nan))
