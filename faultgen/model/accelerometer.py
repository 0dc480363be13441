"""The accelerometer and its ICP (IEPE) chain: mounted resonance, high-pass, low-pass, noise floor.

The chain, from the acceleration ``a(t)`` of the surface under the sensor
(m/s²; :class:`faultgen.model.transfer_path.TransferPath` gives it from the
housing acceleration) to the recorded value:

1. **Mounted resonance** (optional). A piezoelectric accelerometer is a seismic
   mass on the piezo element; its charge is proportional to the element's
   compression, the relative displacement ``z`` of the mass, and the output is
   scaled so that it reads ``a`` at low frequency:

       M(s) = ω_m² / (s² + 2 ζ_m ω_m s + ω_m²)

   (ω_m = 2π f_m, the *mounted* resonance: it depends on the mount's
   stiffness). Typical values: stud-mounted industrial sensors have mounted
   resonances above 20 kHz, specified as a minimum [1]_ — 25–30 kHz for the
   100 mV/g class [M: datasheet-level, model-specific figures not
   re-verified]; magnetic, adhesive and hand-held mounts lower it and with it
   the usable range (usable to ≈ 5 kHz magnet, 6 kHz adhesive, 7 kHz screw on
   industrial machinery [2]_; stiffness of the joint matters above 2 kHz
   [3]_). Piezo sensors are lightly damped: ζ_m ≈ 0.01–0.05 (amplification
   10–30 dB at resonance [2]_, [4]_) — default 0.03 [E].
2. **High-pass** of the ICP coupling (the sensor's discharge time constant and
   the conditioner's AC coupling), first order: ``s / (s + ω_c)``, typically
   0.5 Hz (−3 dB) for industrial sensors [M].
3. **Low-pass** (optional): an analog Butterworth of order n at ``f_lp``
   (a conditioner or acquisition anti-alias filter).
4. **Noise floor**: white Gaussian noise of one-sided spectral density
   ``n_a`` ((m/s²)/√Hz, referred to the input acceleration), variance
   ``n_a² fs / 2`` at the output rate ``fs``, drawn from a
   :class:`numpy.random.Generator` that the caller passes and that serves
   nothing else — the noise depends neither on the signal nor on the label.
   Industrial 100 mV/g ICP accelerometers specify spectral noise of a few
   µg/√Hz (≈ 10–100 (µm/s²)/√Hz) at 100 Hz–1 kHz, rising roughly as 1/f below
   ≈ 10 Hz [M: typical datasheet values, not re-verified]; definitions of
   spectral vs broadband noise in [4]_, [5]_. Default 5 µg/√Hz
   = 4.9e-5 (m/s²)/√Hz. The 1/f rise is not modelled (it lies below the bands
   that bearing diagnostics use). On the public rigs the sensor is not the
   floor: CWRU drive-end records show 37–46 µg/√Hz at their quietest, MFPT
   2.4–3.6 mg/√Hz [D: measured on the real records, docs/model.md §15].
5. **Units**: m/s², g (``g0 = 9.80665 m/s²``, the standard acceleration of
   gravity [6]_) or volts (``sensitivity [mV/g] × 1e-3 × a / g0``).

Noise is added after the filters: a datasheet's spectral noise is the output
noise referred to the input, measured on the chain's flat band.

Background machine vibration that does not depend on the fault (broadband, shaft
harmonics, foreign tones, knocks) is added at the housing, before the transfer path
(:mod:`faultgen.model.background`). Not modelled (for later): the sensor's
transverse sensitivity, amplitude non-linearity, clipping, the conditioner's
slew limit, the ADC's quantisation, a mismatch between the nominal sensitivity
and the one the acquisition converts with.

Discretisation: every stage is split into its direct part and a strictly
proper part, the latter discretised with the first-order hold and the hold
compensation of :mod:`faultgen.model.transfer_path` at the internal rate
``L·fs`` (the same interpolation, accuracy and rule for ``L``, with
``L·fs ≥ 3 f_m`` and ``≥ 3 f_lp`` as well).

References
----------
.. [1] "Mounted resonant frequency of an accelerometer", Zimbio (calibration
   systems articles): typical accelerometers above 20 kHz, some to 90 kHz;
   specified as a minimum. http://www.zimbio.com/Calibration+Systems+and+Services/articles/17/Mounted+resonant+frequency+accelerometer
.. [2] Power-MI, "Sensor mounting techniques", Table 3.2 (highest usable
   frequency: hand held 2 kHz, magnet 5 kHz, adhesive 6 kHz, screw 7 kHz).
   https://power-mi.com/content/sensor-mounting-techniques
.. [3] J. Mathews, "Guide to accelerometer installation", Endevco technical
   paper TP 319.
.. [4] Wilcoxon Research, "Reading accelerometer specifications" (sensitivity,
   electronic noise: broadband and spectral).
   https://studylib.net/doc/18249155/reading-accelerometer-specifications
.. [5] Endevco (2007), "Understanding noise specifications".
   http://www.endevco.com/news/archivednews/2007/2007_04/f5.html
.. [6] BIPM, *The International System of Units (SI)*, 9th ed., 2019
   (standard acceleration of gravity g_n = 9.80665 m/s², 3rd CGPM 1901).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.signal

from ..recipe import _err as input_error
from .transfer_path import (
    BAND_FRACTION,
    finite_number,
    foh_section,
    hold_compensate,
    hold_compensation_response,
    interpolation_filter,
    oversampling_factor,
    run_oversampled,
)

__all__ = ["Accelerometer", "STANDARD_GRAVITY_M_S2", "UNITS", "noise_floor", "butterworth_sections",
           "sensor_channel", "common_oversampling"]

#: standard acceleration of gravity, m/s² (BIPM SI brochure, 3rd CGPM 1901)
STANDARD_GRAVITY_M_S2 = 9.80665
#: output units of the sensor channel
UNITS = ("m_s2", "g", "V")
#: default noise floor: 5 µg/√Hz, (m/s²)/√Hz
DEFAULT_NOISE_DENSITY_M_S2_RTHZ = 5e-6 * STANDARD_GRAVITY_M_S2


def noise_floor(n_samples: int, fs_hz: float, density_m_s2_rthz: float, rng: np.random.Generator) -> np.ndarray:
    """White Gaussian noise of one-sided density ``density`` ((m/s²)/√Hz) at ``fs_hz``: σ² = density² fs / 2.

    Draws exactly ``n_samples`` standard normals from ``rng`` (nothing when the
    density is 0), so the same Generator state gives the same bits.
    """
    if density_m_s2_rthz == 0.0:
        return np.zeros(n_samples)
    sigma = density_m_s2_rthz * math.sqrt(0.5 * fs_hz)
    return sigma * rng.standard_normal(n_samples)


def butterworth_sections(order: int, cutoff_hz: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Analog Butterworth low-pass (unit DC gain) as first/second-order ``(num, den)`` in ``s``."""
    wc = 2.0 * np.pi * cutoff_hz
    _, poles, _ = scipy.signal.butter(order, wc, analog=True, output="zpk")
    sections = []
    upper = sorted((p for p in poles if p.imag > 1e-9 * wc), key=lambda p: p.imag)
    for p in upper:
        den = np.array([1.0, -2.0 * p.real, abs(p) ** 2])
        sections.append((np.array([abs(p) ** 2]), den))
    if order % 2:
        sections.append((np.array([wc]), np.array([1.0, wc])))
    return sections


class _Stage:
    """One continuous section ``d + F_sp(s)``: direct part exact, ``F_sp`` by compensated FOH at ``fs_run``."""

    def __init__(self, num, den, fs_run_hz: float):
        num = np.atleast_1d(np.asarray(num, dtype=float))
        den = np.atleast_1d(np.asarray(den, dtype=float))
        num, den = num / den[0], den / den[0]
        if num.size == den.size:  # proper: split off the direct term
            self.direct = float(num[0])
            rem = num - self.direct * den
            num = rem[1:]
        else:
            self.direct = 0.0
        self.num, self.den = num, den
        self.fs_run_hz = fs_run_hz
        self.b, self.a = foh_section(num, den, fs_run_hz)

    def response(self, f: np.ndarray) -> np.ndarray:
        s = 2j * np.pi * f
        return self.direct + np.polyval(self.num, s) / np.polyval(self.den, s)

    def digital_response(self, f: np.ndarray) -> np.ndarray:
        h = scipy.signal.freqz(self.b, self.a, worN=f, fs=self.fs_run_hz)[1]
        return self.direct + hold_compensation_response(f, self.fs_run_hz) * h

    def apply(self, u: np.ndarray) -> np.ndarray:
        y = scipy.signal.lfilter(self.b, self.a, hold_compensate(u))
        if self.direct != 0.0:
            y += self.direct * u
        return y


class Accelerometer:
    """An ICP accelerometer on the structure: mounted resonance, high-pass, low-pass, noise, units.

    Parameters
    ----------
    fs_hz : float
        Sampling rate of the signals passed to :meth:`response` / :meth:`measure`, Hz.
    key : str
        Recipe table of the sensor, for error messages (``"sensors.DE"`` →
        ``sensors.DE.highpass_hz = ...``).
    sensitivity_mv_per_g : float, default 100.0
        Voltage sensitivity, mV/g, > 0 (100 mV/g: the industrial ICP class).
        Used for ``unit = "V"``.
    unit : {"m_s2", "g", "V"}, default "m_s2"
        Unit of the output.
    mounted_resonance_hz : float, optional
        The sensor's mounted resonance ``f_m``, Hz (None: ideal sensor).
        Typical 25–30 kHz stud-mounted, a few kHz to ~10 kHz on a magnet.
    mounted_damping_ratio : float, default 0.03
        ``ζ_m`` of the mounted resonance, in (0, 1).
    highpass_hz : float or None, default 0.5
        −3 dB frequency of the first-order ICP high-pass, Hz (None: DC coupled).
    lowpass_hz : float, optional
        −3 dB frequency of an analog Butterworth low-pass, Hz (None: none).
    lowpass_order : int, default 2
        Its order, 1–8.
    noise_density_m_s2_rthz : float, default 4.9e-5 (5 µg/√Hz)
        One-sided spectral density of the white noise floor, (m/s²)/√Hz, ≥ 0,
        referred to the input.
    band_hz, oversample
        As in :class:`~faultgen.model.transfer_path.TransferPath`.

    Raises
    ------
    InputError
        One line naming ``<key>.<parameter>``, the value and what is allowed.
    """

    def __init__(self, fs_hz: float, *, key: str = "sensor", sensitivity_mv_per_g: float = 100.0,
                 unit: str = "m_s2", mounted_resonance_hz: float | None = None,
                 mounted_damping_ratio: float = 0.03, highpass_hz: float | None = 0.5,
                 lowpass_hz: float | None = None, lowpass_order: int = 2,
                 noise_density_m_s2_rthz: float = DEFAULT_NOISE_DENSITY_M_S2_RTHZ,
                 band_hz: float | None = None, oversample: int | None = None,
                 fs_key: str = "simulation.fs_hz"):
        fs = finite_number(fs_key, fs_hz, "a finite sampling rate > 0 Hz")
        if fs <= 0.0:
            raise input_error(fs_key, fs, "a finite sampling rate > 0 Hz")
        self.fs_hz = fs
        self.key = key

        def positive(name, value, allowed="a finite number > 0"):
            x = finite_number(f"{key}.{name}", value, allowed)
            if x <= 0.0:
                raise input_error(f"{key}.{name}", x, allowed)
            return x

        self.sensitivity_mv_per_g = positive("sensitivity_mv_per_g", sensitivity_mv_per_g,
                                             "a finite sensitivity > 0 mV/g (industrial ICP: 10-500)")
        if unit not in UNITS:
            raise input_error(f"{key}.unit", unit, "one of " + ", ".join(f'"{u}"' for u in UNITS))
        self.unit = unit
        self.mounted_resonance_hz = None if mounted_resonance_hz is None else positive(
            "mounted_resonance_hz", mounted_resonance_hz, "a finite frequency > 0 Hz (stud-mounted 25-30 kHz)")
        z = finite_number(f"{key}.mounted_damping_ratio", mounted_damping_ratio, "0 < mounted_damping_ratio < 1")
        if not 0.0 < z < 1.0:
            raise input_error(f"{key}.mounted_damping_ratio", z, "0 < mounted_damping_ratio < 1")
        self.mounted_damping_ratio = z
        self.highpass_hz = None if highpass_hz is None else positive(
            "highpass_hz", highpass_hz, "a finite frequency > 0 Hz (ICP typ. 0.5) or none")
        if lowpass_hz is not None:
            lo = 0.0 if self.highpass_hz is None else self.highpass_hz
            allowed = f"a finite frequency > highpass_hz = {lo!r} Hz, or none"
            lp = finite_number(f"{key}.lowpass_hz", lowpass_hz, allowed)
            if lp <= lo:
                raise input_error(f"{key}.lowpass_hz", lp, allowed)
            lowpass_hz = lp
        self.lowpass_hz = lowpass_hz
        if isinstance(lowpass_order, bool) or not isinstance(lowpass_order, (int, np.integer)) \
                or not 1 <= lowpass_order <= 8:
            raise input_error(f"{key}.lowpass_order", lowpass_order, "an integer 1-8")
        self.lowpass_order = int(lowpass_order)
        nd = finite_number(f"{key}.noise_density_m_s2_rthz", noise_density_m_s2_rthz,
                           "a finite density >= 0 (m/s^2)/sqrt(Hz) (industrial ICP: 1e-5 to 1e-4)")
        if nd < 0.0:
            raise input_error(f"{key}.noise_density_m_s2_rthz", nd,
                              "a finite density >= 0 (m/s^2)/sqrt(Hz) (industrial ICP: 1e-5 to 1e-4)")
        self.noise_density_m_s2_rthz = nd

        self.band_hz = BAND_FRACTION * fs if band_hz is None else float(band_hz)
        highest = max(self.mounted_resonance_hz or 0.0, self.lowpass_hz or 0.0)
        self.factor = oversampling_factor(fs, self.band_hz, highest) if oversample is None else int(oversample)
        if self.factor < 1:
            raise ValueError(f"oversample = {oversample!r}: allowed an integer >= 1")
        fs_run = self.factor * fs
        for name, f_hz in (("mounted_resonance_hz", self.mounted_resonance_hz), ("lowpass_hz", self.lowpass_hz)):
            if f_hz is not None and f_hz >= 0.5 * fs_run:
                raise input_error(f"{key}.{name}", f_hz, f"< {0.5 * fs_run!r} Hz, the Nyquist frequency of the "
                                                        f"internal rate {fs_run!r} Hz (oversample = {self.factor})")
        self.stages: list[_Stage] = []
        if self.mounted_resonance_hz is not None:
            w = 2.0 * np.pi * self.mounted_resonance_hz
            self.stages.append(_Stage([w * w], [1.0, 2.0 * z * w, w * w], fs_run))
        if self.highpass_hz is not None:
            wc = 2.0 * np.pi * self.highpass_hz
            self.stages.append(_Stage([1.0, 0.0], [1.0, wc], fs_run))
        if self.lowpass_hz is not None:
            for num, den in butterworth_sections(self.lowpass_order, self.lowpass_hz):
                self.stages.append(_Stage(num, den, fs_run))

    @property
    def fs_run_hz(self) -> float:
        """Internal rate ``L·fs`` of the filters, Hz."""
        return self.factor * self.fs_hz

    @property
    def unit_scale(self) -> float:
        """Output units per m/s²."""
        if self.unit == "g":
            return 1.0 / STANDARD_GRAVITY_M_S2
        if self.unit == "V":
            return self.sensitivity_mv_per_g * 1e-3 / STANDARD_GRAVITY_M_S2
        return 1.0

    def frequency_response(self, frequency_hz) -> np.ndarray:
        """Continuous response of the filters, (m/s²)/(m/s²), complex (multiply by :attr:`unit_scale`)."""
        f = np.asarray(frequency_hz, dtype=float)
        h = np.ones(f.shape, dtype=complex)
        for st in self.stages:
            h = h * st.response(f)
        return h

    def digital_response(self, frequency_hz) -> np.ndarray:
        """Response of what :meth:`response` does to a band-limited input, (m/s²)/(m/s²), complex."""
        f = np.asarray(frequency_hz, dtype=float)
        h = np.ones(f.shape, dtype=complex)
        for st in self.stages:
            h = h * st.digital_response(f)
        if self.factor > 1 and self.stages:
            taps = interpolation_filter(self.factor)
            h = h * np.abs(scipy.signal.freqz(taps, 1.0, worN=f, fs=self.fs_run_hz)[1])
        return h

    def response(self, acc_m_s2: np.ndarray) -> np.ndarray:
        """The noiseless sensor output in :attr:`unit` (float64, same length and rate).

        The filters start at rest: run over a warm-up (≥ 1/(2π f_hp) × ln(1e4),
        2.9 s at 0.5 Hz, for the high-pass; or accept its start transient) and
        discard it.
        """
        x = np.asarray(acc_m_s2, dtype=float)
        if x.ndim != 1:
            raise ValueError("acc_m_s2 must be one-dimensional")
        if self.stages:
            x = run_oversampled(x, self.factor, self.filter_high_rate)
        return x * self.unit_scale

    def filter_high_rate(self, u: np.ndarray) -> np.ndarray:
        """The filters (no unit, no noise) on a signal already at :attr:`fs_run_hz`, m/s² (float64)."""
        for st in self.stages:
            u = st.apply(u)
        return u

    def noise(self, n_samples: int, rng: np.random.Generator) -> np.ndarray:
        """The noise floor in :attr:`unit`: :func:`noise_floor` × :attr:`unit_scale` (``n_samples`` draws)."""
        return noise_floor(n_samples, self.fs_hz, self.noise_density_m_s2_rthz, rng) * self.unit_scale

    def measure(self, acc_m_s2: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """:meth:`response` + :meth:`noise`: what the acquisition records, in :attr:`unit`."""
        y = self.response(acc_m_s2)
        return y + self.noise(y.size, rng)


def common_oversampling(fs_hz: float, resonances_highest_hz: float = 0.0, mounted_resonance_hz: float | None = None,
                        lowpass_hz: float | None = None, band_hz: float | None = None) -> int:
    """One ``L`` for a path and a sensor at ``fs_hz`` (pass it as ``oversample=`` to both), so that
    :func:`sensor_channel` interpolates once."""
    highest = max(resonances_highest_hz, mounted_resonance_hz or 0.0, lowpass_hz or 0.0)
    return oversampling_factor(fs_hz, band_hz, highest)


def sensor_channel(housing_acc_m_s2: np.ndarray, path, accelerometer: Accelerometer,
                   rng: np.random.Generator) -> np.ndarray:
    """Housing acceleration along the sensor axis → recorded sensor channel in the accelerometer's unit.

    ``accelerometer.measure(path.apply(a_h), rng)``, with a single interpolation
    when both run at the same internal rate (same ``oversample``; see
    :func:`common_oversampling`). Same rate ``fs`` in and out.
    """
    if path.fs_hz != accelerometer.fs_hz:
        raise ValueError(f"path at {path.fs_hz} Hz, accelerometer at {accelerometer.fs_hz} Hz")
    x = np.asarray(housing_acc_m_s2, dtype=float)
    if path.factor == accelerometer.factor and accelerometer.stages and not path.is_identity:
        y = run_oversampled(x, path.factor, lambda u: accelerometer.filter_high_rate(path.apply_high_rate(u)))
        y = y * accelerometer.unit_scale
    else:
        y = accelerometer.response(path.apply(x))
    return y + accelerometer.noise(y.size, rng)
