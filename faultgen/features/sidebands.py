"""Sideband indicators: energy of ``Feng +- k fd`` relative to the mesh line, per hypothesis.

A defect that modulates the mesh force (amplitude or phase, rate ``fd``) or the
bearing compliance (rate ``Z fc``, parametric) puts sidebands at ``Feng +- k fd``
(docs/model.md §5.5–5.7). For a hypothesis with modulation frequencies ``fd_j``::

    SB = 10 log10( sum_j sum_{k=1..K} [A(Feng + k fd_j)**2 + A(|Feng - k fd_j|)**2] / A(Feng)**2 )

in dB relative to the mesh line, ``A`` the interpolated Hann line amplitudes searched
within the line tolerance. Sidebands within the tolerance of an excluded frequency
(``exclude_hz``: lines the healthy machine has anyway) are left out of the sum.
Closed forms (tested):

* amplitude modulation ``a (1 + m cos 2 pi fd t) cos 2 pi Feng t``: ``10 log10(m**2 / 2)``;
* phase modulation ``a cos(2 pi Feng t + beta sin 2 pi fd t)``:
  ``10 log10(2 sum_{k=1..K} J_k(beta)**2 / J_0(beta)**2)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spectra import AmplitudeSpectrum, measure_lines

__all__ = ["sideband_positions_hz", "sideband_indicators", "SidebandPlan", "sideband_plan", "sideband_db"]


def sideband_positions_hz(carrier_hz: float, modulation_hz, k_max: int = 3) -> np.ndarray:
    """``Feng + k fd`` and ``Feng - k fd`` for ``k = 1..k_max`` and every ``fd``, Hz (signed)."""
    fd = np.atleast_1d(np.asarray(modulation_hz, dtype=float))
    k = np.arange(1, int(k_max) + 1, dtype=float)
    kf = (k[None, :] * fd[:, None]).ravel()
    return np.concatenate([carrier_hz + kf, carrier_hz - kf])


def sideband_indicators(spectrum: AmplitudeSpectrum, carrier_hz: float, hypotheses: dict, *,
                        k_max: int = 3, tolerance_bins: float = 1.0,
                        tolerance_pct: float = 0.0, exclude_hz: dict | None = None) -> dict:
    """Sideband energy relative to the carrier line, dB, for each hypothesis.

    Parameters
    ----------
    spectrum : AmplitudeSpectrum
        Hann amplitude spectrum of the channel, or C spectra of one length (rows):
        each indicator is then an array of C values.
    carrier_hz : float
        Mesh frequency Feng, Hz.
    hypotheses : dict of str to sequence of float
        Modulation frequencies ``fd`` of each hypothesis, Hz.
    k_max : int
        Sideband orders ``k = 1..k_max``.
    tolerance_bins, tolerance_pct : float
        Search half-width: ``max(tolerance_bins * df, tolerance_pct / 100 * k fd)``.
    exclude_hz : dict of str to sequence of float, optional
        Per hypothesis, frequencies whose coinciding sidebands are left out.

    Returns
    -------
    dict of str to float
        dB re the carrier line; NaN for a hypothesis whose ``Feng + k_max fd`` lies
        above the Nyquist frequency. A hypothesis all of whose sidebands are
        excluded keeps them all (an outer race's fd is the ball pass Z fc itself).
    """
    plan = sideband_plan(spectrum.bin_hz, carrier_hz, hypotheses, k_max=k_max, tolerance_bins=tolerance_bins,
                         tolerance_pct=tolerance_pct, exclude_hz=exclude_hz)
    db = sideband_db(spectrum, plan)
    return {name: (float(db[i]) if db.ndim == 1 else db[:, i]) for i, name in enumerate(plan.names)}


@dataclass(frozen=True)
class SidebandPlan:
    """The lines :func:`sideband_indicators` measures for one carrier, hypothesis set and bin width.

    Attributes
    ----------
    names : tuple of str
        Hypotheses, in order.
    position_hz, halfwidth_hz : ndarray (L,)
        The carrier (first), then every hypothesis' ``Feng +- k fd`` (signed), and their
        search half-widths, Hz.
    members : tuple of ndarray of int
        Per hypothesis, its sidebands (indices into ``position_hz``).
    counted : tuple of ndarray of int
        Per hypothesis, the sidebands summed: the members not excluded (all of them
        when every one is excluded).
    membership : ndarray (H, L) of bool
        ``members`` as a matrix: line ``l`` is a sideband of hypothesis ``h``.
    """

    names: tuple
    position_hz: np.ndarray
    halfwidth_hz: np.ndarray
    members: tuple
    counted: tuple
    membership: np.ndarray


def sideband_plan(bin_hz: float, carrier_hz: float, hypotheses: dict, *, k_max: int = 3,
                  tolerance_bins: float = 1.0, tolerance_pct: float = 0.0,
                  exclude_hz: dict | None = None) -> SidebandPlan:
    """The :class:`SidebandPlan` of :func:`sideband_indicators` on spectra of ``bin_hz`` (Hz) bins; no data needed."""
    df = bin_hz
    exclude_hz = exclude_hz or {}
    pos, hw, members, counted = [float(carrier_hz)], [tolerance_bins * df], [], []
    k = np.arange(1, int(k_max) + 1, dtype=float)
    for name in hypotheses:
        fd = np.asarray(hypotheses[name], dtype=float)
        p = sideband_positions_hz(carrier_hz, fd, k_max)
        slip = np.tile((k[None, :] * fd[:, None]).ravel(), 2)
        width = np.maximum(tolerance_bins * df, tolerance_pct / 100.0 * slip)
        ex = np.asarray(exclude_hz.get(name, ()), dtype=float)
        idx = np.arange(len(pos), len(pos) + p.shape[0])
        keep = np.ones(p.shape[0], dtype=bool)
        if ex.size:
            keep = np.abs(np.abs(p)[:, None] - ex[None, :]).min(axis=1) > width + tolerance_bins * df
        members.append(idx)
        # all excluded (outer race: fd = Z fc): the indicator is the ball-pass one
        counted.append(idx[keep] if keep.any() else idx)
        pos.extend(p)
        hw.extend(width)
    membership = np.zeros((len(members), len(pos)), dtype=bool)
    for h, idx in enumerate(members):
        membership[h, idx] = True
    return SidebandPlan(tuple(hypotheses), np.asarray(pos), np.asarray(hw), tuple(members), tuple(counted),
                        membership)


def sideband_db(spectrum: AmplitudeSpectrum, plan: SidebandPlan) -> np.ndarray:
    """The indicators of ``plan``'s hypotheses in ``spectrum``, dB re the carrier line, (H,) or (C, H)."""
    rows = spectrum.power.shape[:-1]
    if not plan.names:
        return np.empty(rows + (0,))
    amp = measure_lines(spectrum, plan.position_hz, plan.halfwidth_hz, floor=False).amplitude  # (L,) or (C, L)
    power = amp * amp
    energy = np.stack([power[..., i].sum(axis=-1) for i in plan.counted], axis=-1)
    # NaN when any of the hypothesis' sidebands (counted or not) lies above Nyquist
    nan = (np.isnan(amp)[..., None, :] & plan.membership).any(axis=-1)
    tiny = np.finfo(float).tiny
    with np.errstate(invalid="ignore"):
        db = 10.0 * np.log10((energy + tiny) / (amp[..., :1] ** 2 + tiny))
    return np.where(nan, np.nan, db)
