"""Statements of the paper, checked against the simulation.

A :class:`Statement` pairs one claim of the paper with the value theory predicts
(kinematics, docs/model.md §2, and the waviness table, §5 — never the simulation)
and what the simulation shows. For a spectral line the measurement is
:func:`check_line`: the largest peak of a Hann amplitude spectrum within a
search window around the prediction, its Hann-interpolated frequency and
amplitude (:func:`faultgen.features.spectra.measure_lines`), its ratio to the
local noise floor and, for a fault line, to the healthy run at the same
frequency.

Criterion for "the line is present" (stated in the report):

* the largest bin within ±1 bin of the prediction is a local maximum of the
  spectrum (a line, not the skirt of a neighbouring one); its frequency and
  amplitude are then Hann-interpolated;
* it stands at least :data:`MIN_SNR_DB` above the local floor (median of the
  power spectrum over ±50 bins, search window excluded, chi-squared mean
  correction);
* for a fault line, it is at least :data:`MIN_HEALTHY_RATIO` times the healthy
  run's amplitude at that frequency (the defect made it).

The theoretical frequencies are exact for the model (it prescribes the same
rolling-without-slip kinematics), so a one-bin window suffices.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from ..features.spectra import AmplitudeSpectrum, measure_lines
from ..storage import json_safe

__all__ = ["Statement", "LineCheck", "check_line", "MIN_SNR_DB", "MIN_HEALTHY_RATIO", "window_hz",
           "statements_json"]

#: a line counts as present when it stands this far above the local floor, dB
MIN_SNR_DB = 10.0
#: a fault line must exceed the healthy run's amplitude at its frequency by this factor
MIN_HEALTHY_RATIO = 3.0


def window_hz(spectrum: AmplitudeSpectrum, f_hz: float) -> float:
    """Search half-width around a predicted line: one bin, Hz."""
    return spectrum.bin_hz


@dataclass(frozen=True)
class LineCheck:
    """The measurement of one predicted line.

    Attributes
    ----------
    predicted_hz : float
        Theory, Hz.
    measured_hz : float
        Interpolated frequency of the largest peak within ``±window_hz``, Hz.
    amplitude : float
        Its amplitude (signal unit).
    snr_db : float
        Its power over the local floor, dB.
    healthy_amplitude : float or None
        The reference (healthy) run's amplitude at the same line, when given.
    window_hz : float
        Search half-width, Hz.
    is_peak : bool
        The largest bin of the window is a local maximum of the spectrum.
    present : bool
        The criterion of the module docstring.
    """

    predicted_hz: float
    measured_hz: float
    amplitude: float
    snr_db: float
    healthy_amplitude: float | None
    window_hz: float
    is_peak: bool
    present: bool

    @property
    def healthy_ratio(self) -> float | None:
        """``amplitude / healthy_amplitude`` (None without a reference)."""
        if self.healthy_amplitude is None:
            return None
        return self.amplitude / self.healthy_amplitude if self.healthy_amplitude > 0 else math.inf

    def describe(self, unit: str = "", scale: float = 1.0) -> str:
        """One-line summary: measured frequency, amplitude, SNR, ratio to healthy."""
        text = f"peak {self.measured_hz:.3f} Hz, {self.amplitude * scale:.3g} {unit}, {self.snr_db:.0f} dB over floor"
        if self.healthy_amplitude is not None:
            text += f", {self.healthy_ratio:.3g}x healthy"
        if not self.is_peak:
            text += " (no local maximum within one bin)"
        return text


def check_line(spectrum: AmplitudeSpectrum, predicted_hz: float, reference: AmplitudeSpectrum | None = None,
               *, min_snr_db: float = MIN_SNR_DB, min_ratio: float = MIN_HEALTHY_RATIO) -> LineCheck:
    """Measure a predicted line in ``spectrum`` (and in a healthy ``reference``).

    Parameters
    ----------
    spectrum : AmplitudeSpectrum
        Spectrum of the run that should show the line.
    predicted_hz : float
        Theoretical frequency, Hz.
    reference : AmplitudeSpectrum, optional
        Spectrum of the healthy run (same length and rate), for fault lines.

    Returns
    -------
    LineCheck
    """
    w = window_hz(spectrum, predicted_hz)
    m = measure_lines(spectrum, [predicted_hz], w)
    f, a, snr = float(m.frequency_hz[0]), float(m.amplitude[0]), float(m.snr_db[0])
    amp = spectrum.amplitude
    k0 = int(round(abs(predicted_hz) / spectrum.bin_hz))
    ks = [k for k in range(k0 - 1, k0 + 2) if 1 <= k <= amp.size - 2
          and abs(k * spectrum.bin_hz - abs(predicted_hz)) <= w + 1e-9 * spectrum.bin_hz]
    k = max(ks, key=lambda i: amp[i]) if ks else max(1, min(k0, amp.size - 2))
    is_peak = bool(amp[k] >= amp[k - 1] and amp[k] >= amp[k + 1] and amp[k] > 0)
    ref = None
    if reference is not None:
        ref = float(measure_lines(reference, [predicted_hz], w, floor=False).amplitude[0])
    present = is_peak and snr >= min_snr_db
    if ref is not None:
        present = present and (a >= min_ratio * ref)
    return LineCheck(float(predicted_hz), f, a, snr, ref, w, is_peak, bool(present))


@dataclass
class Statement:
    """One statement of the paper and its check.

    Attributes
    ----------
    id : str
        Stable identifier, e.g. ``"fig10.l11.paper"``.
    figure : str
        Where the paper makes it ("Table 2", "Fig. 9", ...).
    statement : str
        The claim, in our words.
    predicted_hz : float or None
        Theory's frequency (None for non-spectral statements).
    measured_hz : float or None
        What the simulation gives (peak frequency, mode frequency).
    agrees : bool
        The simulation reproduces the statement.
    note : str
        The measurement, and the explanation when ``agrees`` is false.
    key : bool
        One of the key physical statements the test suite asserts.
    predicted, measured : any
        Non-frequency values (counts, RMS levels, ratios) when relevant.
    unit : str
        Unit of ``predicted`` / ``measured`` (and of ``amplitude``).
    amplitude, snr_db, healthy_ratio : float or None
        Of a measured line.
    """

    id: str
    figure: str
    statement: str
    predicted_hz: float | None
    measured_hz: float | None
    agrees: bool
    note: str
    key: bool = False
    predicted: Any = None
    measured: Any = None
    unit: str = ""
    amplitude: float | None = None
    snr_db: float | None = None
    healthy_ratio: float | None = None
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_line(cls, id: str, figure: str, statement: str, check: LineCheck, *, unit: str = "",
                  scale: float = 1.0, expect_present: bool = True, note: str = "", key: bool = False,
                  explain: str = "") -> "Statement":
        """A statement that a line is present (or, with ``expect_present=False``, absent).

        ``agrees`` is ``check.present == expect_present``; the note is the measurement,
        then ``note``, then ``explain`` when the statement does not agree.
        """
        agrees = check.present == expect_present
        text = ("present: " if check.present else "absent: ") + check.describe(unit, scale)
        parts = [text]
        if note:
            parts.append(note)
        if not agrees and explain:
            parts.append(explain)
        return cls(id=id, figure=figure, statement=statement, predicted_hz=check.predicted_hz,
                   measured_hz=check.measured_hz, agrees=bool(agrees), note="; ".join(parts), key=key,
                   unit=unit, amplitude=check.amplitude * scale, snr_db=check.snr_db,
                   healthy_ratio=check.healthy_ratio)

    def to_dict(self) -> dict:
        d = asdict(self)
        return json_safe(d)


def statements_json(statements) -> list[dict]:
    """The statement table as JSON-ready dicts (``statements.json``)."""
    return [s.to_dict() for s in statements]
