"""One feature row per run: :func:`extract_features` and its :class:`FeatureConfig`.

Inputs are the channels, the sampling rate and the machine's characteristic
frequencies of a :class:`faultgen.signals.Signals` (``signals.machine``) and nothing
else: the scenario, the fault lines and the recipe in ``signals.metadata`` are never
read, so the label cannot reach the features, and every run of the same channel set and
machine gets the same columns whatever its fault.

Column names
------------
Lower case ``[a-z0-9_]`` (SQL identifiers without quoting), ``__`` between fields,
the unit (or ``db``) last. ``<ch>`` is the channel name, ``<u>`` its unit
(``m``, ``m_s2``, ``n``; ``au`` when the name carries none)::

    <ch>__mean_<u> | __rms_<u> | __peak_<u> | __peak_to_peak_<u>   time statistics
    <ch>__crest_factor | __skewness | __kurtosis                    (about the mean)
    <ch>__spec__<line>__amp_<u>       line amplitude, Hann spectrum, interpolated
    <ch>__spec__<line>__snr_db        line power / local noise power of one bin, dB
    <ch>__sb__<hyp>__db_re_feng       sideband energy Feng +- k fd re the Feng line, dB
    <ch>__ordspec__o<lo>_<hi>__rms_<u>   RMS in the band lo..hi orders of the input shaft
    <ch>__envband__lo_hz | __hi_hz | __sk   envelope band (fast kurtogram) and its SK
    <ch>__env__<line>__amp_<u>        line amplitude in the envelope spectrum
    <ch>__env__<line>__snr_db         envelope line / local floor, dB
    <ch>__ordenv__o<lo>_<hi>__rms_<u>    envelope-spectrum RMS per order band
    <ch>__diag__<hyp>__<band>__...    transferable envelope-line ratios and band statistics
                                      (faultgen.features.diagnostic; acceleration channels, FeatureConfig.diagnostic)

``<line>`` and ``<hyp>`` are listed in :mod:`faultgen.features.lines`; order-band edges
are written with 3 significant digits, ``.`` as ``p`` (``o0p25_0p354``). Examples:
``b1_ax_m_s2__spec__bpfi_in__amp_m_s2``, ``b3_radial_force_n__env__fc_out__snr_db``,
``b1_ay_m_s2__sb__inner_l09_in__db_re_feng``.

NaN appears only (i) for a line, sideband set or order band that lies above the
Nyquist frequency, (ii) for the crest factor, skewness and kurtosis of a constant
channel (undefined), (iii) for ``envband__sk`` of a band of fewer than 32 bins and
(iv) for the ``diag`` columns of a fixed band that starts at or above the Nyquist
frequency (and the envelope rule's ratios when 2 kHz is above 0.95 x Nyquist).

Column count (paper machine, Z = 10, defaults): 169 per channel = 7 statistics
+ 2 x 44 spectrum lines (``feng, feng2x``, 14 rate lines, 28 ``Feng +- x``) + 9
sideband sets + 18 order bands + 3 envelope-band values + 2 x 14 envelope lines + 16
envelope order bands; 3380 for the default subset (accelerations and bearing forces,
20 of the 32 channels). Change it with :class:`FeatureConfig`, e.g.
``FeatureConfig(quantities=None)`` (all 32 channels, 5408 columns),
``FeatureConfig(channels=('b1_ax_m_s2',))``, ``FeatureConfig(mesh_sidebands=False)``
(drops the 28 ``Feng +- x`` lines, 56 columns per channel),
``FeatureConfig(ball_orders=(2,), inner_orders=(9, 11))``,
``FeatureConfig(waviness_harmonics=2)`` (adds the 2nd harmonics of the waviness lines).

Computation
-----------
The records of a run are computed together (:func:`_record_features`, in calls of at
most :data:`_SAMPLES_PER_CALL` samples): one call for all of them for each operation
that does not depend on the lines (time statistics, the Hann spectrum, the two
windowed spectra of the kurtogram and the envelope, each kurtogram level for the rows
that admit it, the envelope's analytic signal and its spectrum), and one call per line
group (channels with equal lines, minimum band and diagnostic kinematics: the channels
of a bearing, and of bearings of one design on one shaft) for each line search,
sideband set and order-band set. What does not depend on the data is cached: the
per-channel plan and column names per (channel names, machine, config), and per line
group and record grid the line frequencies and search windows (:class:`_Grid`, and the
index plans of :func:`faultgen.features.spectra.measure_lines` and
:func:`~faultgen.features.spectra.band_rms`). Each row's values are what the
single-channel path (:func:`_channel_features`) gives for that channel alone (tested to
1e-12 of each feature family).

Against the code before issue #15 the columns are the same and every spectrum, line,
sideband, statistic and kurtogram band is unchanged; the envelope's analytic signal
is taken from the band's one-sided spectrum in one inverse FFT
(:func:`faultgen.features.envelope._band_analytic`) instead of ``hilbert(irfft(...))``,
which agrees to 1e-15 of the envelope, so the envelope line amplitudes agree to 1e-13
of the channel's largest, their SNR to 1e-10 dB, and the envelope order-band RMS to
1e-8 of the channel's largest band (the smallest bands are at the rounding level of
the envelope spectrum, where both are noise). The second round of issue #15 (one call
per run instead of per bearing, cached search plans, the kurtogram screened in single
precision, :func:`faultgen.features.envelope._kurtogram_rows`) changes no value beyond
rounding: against the first, on quick.toml, cwru, mfpt and paper runs under nine
configurations, every value agrees to 1e-13 (most bit for bit; the band SKs to 1e-15,
and the diagnostic ``ses_kurtosis`` of groups of several channels to 1e-13, which
already depended at that level on which channels share a call). The envelope
order-band RMS at the rounding level stays bit for bit: it needs the envelope spectrum
unchanged to the last bit (a relative change of 2e-16 of the envelope moves it by up
to 1e-4), which the FFTs give whatever rows share a call.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..signals import BEARINGS, CHANNEL_QUANTITIES
from .diagnostic import diagnostic_features, diagnostic_names
from .envelope import _band_sk, _envelope, _kurtogram_rows, _spectra, _spectra_of_centred, choose_band
from .lines import ChannelLines, bearing_of_channel, channel_lines, max_rate_hz
from .sidebands import SidebandPlan, sideband_db, sideband_indicators, sideband_plan
from .spectra import AmplitudeSpectrum, _spectrum_of_centred, amplitude_spectrum, band_rms, measure_lines
from .statistics import STATISTICS, _statistics_of_centred, time_statistics

__all__ = [
    "DEFAULT_QUANTITIES",
    "ORDER_BAND_EDGES",
    "ENVELOPE_ORDER_BAND_EDGES",
    "FeatureConfig",
    "ChannelPlan",
    "plan_features",
    "feature_names",
    "extract_features",
    "channel_unit",
]

#: Default channel subset: the accelerations (what a sensor measures), the bearing
#: forces of every bearing and the sensor channels. Displacements are left out: their spectra are those of the
#: accelerations divided by (2 pi f)**2 and add no line the accelerations lack.
DEFAULT_QUANTITIES = ("ax_m_s2", "ay_m_s2", "az_m_s2", "radial_force_n", "axial_force_n", "acc_m_s2", "acc_g")

#: Half-octave order bands 0.25 .. 128 orders of the input shaft (18 bands): shaft
#: harmonics, bearing lines (4-6 orders), the mesh (teeth of the pinion, 26) and 2 x mesh.
ORDER_BAND_EDGES = tuple(2.0 ** (k / 2.0) for k in range(-4, 15))

#: Half-octave order bands of the envelope spectrum, 0.0625 .. 16 orders (16 bands):
#: cage and ball-pass rates of both shafts and their harmonics.
ENVELOPE_ORDER_BAND_EDGES = tuple(2.0 ** (k / 2.0) for k in range(-8, 9))

DIAGNOSTIC_CHOICES = ("sensor", "acceleration", "all", "none")

_UNIT_SUFFIXES = ("rad_s2", "m_s2", "rad_s", "n_m", "m_s", "rad", "pa", "m", "n", "v", "g")


@dataclass(frozen=True)
class FeatureConfig:
    """What :func:`extract_features` computes (immutable; defaults keep ~3400 columns).

    Attributes
    ----------
    quantities : tuple of str or None
        Channel quantities to use (``'ax_m_s2'`` ...) of every bearing present; None:
        every channel of the run. Default :data:`DEFAULT_QUANTITIES`.
    channels : tuple of str or None
        Explicit channel names (overrides ``quantities``); each must be in the run.
        Channels not named ``b1_..b4_`` get the lines of both shafts.
    other_shaft_lines : bool
        Also search each channel for the other shaft's bearing lines.
    inner_orders, outer_orders : tuple of int or None
        Waviness orders of the inner/outer-race hypotheses; None: ``Z-1, Z, Z+1``.
    ball_orders : tuple of int
        Ball waviness orders of the ball hypotheses.
    waviness_harmonics : int
        Harmonics of the waviness lines searched (1: the lines of the linear table;
        the Hertz nonlinearity under combined load adds harmonics, docs/model.md §5.4).
    mesh_sidebands : bool
        Search ``Feng +- x`` for every rate line ``x``.
    sideband_orders : int
        ``k = 1..sideband_orders`` in the sideband indicators.
    tolerance_bins : float
        Line search half-width in bins (>= 0.5). 1 finds the peak bin of an exact
        line (within half a bin of it) and keeps neighbouring lines out: lines
        0.65 Hz apart (inner l = Z-1 and ball 2 fb - fc at 20 Hz) need records of
        >= 4 s to be told apart at all.
    tolerance_pct : float
        Extra half-width for slip, percent of the slipping part of a line (bearing
        lines); 0 for simulated runs (no slip), ~1-2 for measured data.
    floor_halfwidth_bins : int
        Half-width of the neighbourhood of the noise-floor median, bins.
    envelope_band_hz : (float, float) or None
        Fixed envelope band for every channel, Hz; None: per channel, the band of
        largest significant spectral kurtosis (fast kurtogram), or, when no band is
        significantly impulsive, the band of width ``envelope_min_band_hz`` centred
        on the mesh frequency (the carrier the defects modulate).
    kurtogram_max_bands : int
        Finest kurtogram level (number of bands over 0..fs/2).
    kurtogram_threshold_sigma : float
        Significance of a band's SK, in standard deviations ``2/sqrt(samples)`` of
        the SK of Gaussian noise; ``-inf`` always takes the kurtogram's maximum.
    envelope_min_band_hz : float or None
        Narrowest kurtogram band, and width of the mesh band, Hz; None: 2.5 x the
        channel's highest rate line (so that the envelope holds every rate line).
    order_band_edges, envelope_order_band_edges : tuple of float
        Edges of the order bands of the spectrum and the envelope spectrum, orders of
        the input shaft speed.
    diagnostic : {"sensor", "acceleration", "all", "none"}
        Which selected channels of a bearing also get the transferable diagnostic columns
        ``<ch>__diag__...`` (:mod:`faultgen.features.diagnostic`: envelope lines of every
        fault hypothesis over the envelope floor, several bands, dimensionless
        statistics, and the expert envelope rule's ratios; 99 per channel): the sensor
        channels (``<sensor>_acc_g``, ``<sensor>_acc_m_s2``: the accelerometer a real
        recording maps onto; default), every acceleration (unit ``m_s2`` or ``g``), every
        channel, or none. Cost, measured (:func:`extract_features` of one run, best of 3,
        one core): the 1 s, 12 kHz CWRU run 0.014 s -> 0.023 s with its sensor channel
        (0.047 s on all 7 of its accelerations; simulating it takes ~0.15 s); the 10 s
        paper run (no sensor: unchanged) 0.28 s -> 0.71 s on its 12 accelerations.
    """

    quantities: tuple | None = DEFAULT_QUANTITIES
    channels: tuple | None = None
    other_shaft_lines: bool = False
    inner_orders: tuple | None = None
    outer_orders: tuple | None = None
    ball_orders: tuple = (2, 4)
    waviness_harmonics: int = 1
    mesh_sidebands: bool = True
    sideband_orders: int = 3
    tolerance_bins: float = 1.0
    tolerance_pct: float = 0.0
    floor_halfwidth_bins: int = 50
    envelope_band_hz: tuple | None = None
    kurtogram_max_bands: int = 64
    kurtogram_threshold_sigma: float = 5.0
    envelope_min_band_hz: float | None = None
    order_band_edges: tuple = ORDER_BAND_EDGES
    envelope_order_band_edges: tuple = ENVELOPE_ORDER_BAND_EDGES
    diagnostic: str = "sensor"

    def __post_init__(self) -> None:
        def bad(key, allowed):
            raise InputError(f"FeatureConfig.{key}={getattr(self, key)!r}: {allowed}")

        if not self.tolerance_bins >= 0.5:
            bad("tolerance_bins", "must be >= 0.5")
        if not self.tolerance_pct >= 0.0:
            bad("tolerance_pct", "must be >= 0")
        if int(self.floor_halfwidth_bins) != self.floor_halfwidth_bins or self.floor_halfwidth_bins < 8:
            bad("floor_halfwidth_bins", "must be an integer >= 8")
        if int(self.sideband_orders) != self.sideband_orders or self.sideband_orders < 1:
            bad("sideband_orders", "must be an integer >= 1")
        if int(self.waviness_harmonics) != self.waviness_harmonics or self.waviness_harmonics < 1:
            bad("waviness_harmonics", "must be an integer >= 1")
        if int(self.kurtogram_max_bands) != self.kurtogram_max_bands or self.kurtogram_max_bands < 1:
            bad("kurtogram_max_bands", "must be an integer >= 1")
        if self.envelope_band_hz is not None and not (
                len(self.envelope_band_hz) == 2 and 0 <= self.envelope_band_hz[0] < self.envelope_band_hz[1]):
            bad("envelope_band_hz", "must be (lo, hi) with 0 <= lo < hi, Hz")
        for key in ("inner_orders", "outer_orders", "ball_orders"):
            v = getattr(self, key)
            if v is not None and any(int(o) != o or o < 1 for o in v):
                bad(key, "must be integers >= 1")
        for key in ("order_band_edges", "envelope_order_band_edges"):
            e = np.asarray(getattr(self, key), dtype=float)
            if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0) or e[0] < 0:
                bad(key, "must be >= 2 increasing non-negative edges")
        if self.quantities is not None and isinstance(self.quantities, str):
            bad("quantities", "must be a tuple of str or None")
        if self.channels is not None and isinstance(self.channels, str):
            bad("channels", "must be a tuple of str or None")
        if self.diagnostic not in DIAGNOSTIC_CHOICES:
            bad("diagnostic", f"allowed {' | '.join(DIAGNOSTIC_CHOICES)}")


@dataclass(frozen=True)
class ChannelPlan:
    """What is computed for one channel: its column prefix, unit, bearing and lines."""

    channel: str
    prefix: str
    unit: str
    bearing: str | None
    lines: ChannelLines
    min_band_hz: float
    diagnostic: dict | None = None     # the bearing's kinematics when the channel gets diag columns


def _sanitize(name: str) -> str:
    s = re.sub(r"[^a-z0-9_]", "_", name.lower())
    return s if re.match(r"[a-z]", s) else "c_" + s


def channel_unit(channel: str) -> str:
    """Unit suffix of a channel name (``'m_s2'`` for ``'b1_ax_m_s2'``); ``'au'`` if none."""
    name = channel.lower()
    for u in _UNIT_SUFFIXES:
        if name.endswith("_" + u):
            return u
    return "au"


def _band_label(lo: float, hi: float) -> str:
    def fmt(v):
        s = np.format_float_positional(float(v), precision=3, unique=False, fractional=False,
                                       trim="-")
        return s.replace(".", "p")
    return f"o{fmt(lo)}_{fmt(hi)}"


def _canonical_key(name: str, machine: dict | None = None):
    b = bearing_of_channel(name, machine)
    if b is None:
        return (1, 0, 0, name)
    order = list((machine or {}).get("bearings") or BEARINGS)
    q = name[len(b) + 1:] if name.lower().startswith(b.lower() + "_") else ""
    qi = CHANNEL_QUANTITIES.index(q) if q in CHANNEL_QUANTITIES else len(CHANNEL_QUANTITIES)
    return (0, order.index(b) if b in order else len(order), qi, name)


def _select_channels(names, cfg: FeatureConfig, machine: dict | None = None) -> list:
    names = list(names)
    if cfg.channels is not None:
        missing = [c for c in cfg.channels if c not in names]
        if missing:
            raise InputError(f"FeatureConfig.channels: {missing} not in the run "
                             f"(it has {sorted(names)})")
        return list(dict.fromkeys(cfg.channels))
    if cfg.quantities is None:
        chosen = names
    else:
        chosen = [n for n in names if (b := bearing_of_channel(n, machine)) is not None
                  and n[len(b) + 1:] in cfg.quantities]
    if not chosen:
        raise InputError(f"no channel of the run {sorted(names)} matches FeatureConfig.quantities="
                         f"{cfg.quantities}; use FeatureConfig(quantities=None) for all channels "
                         "or FeatureConfig(channels=(...))")
    return sorted(chosen, key=lambda n: _canonical_key(n, machine))


#: plans of recent (channel names, machine, config), most runs of a data set share one
_PLAN_CACHE: dict = {}
_PLAN_CACHE_SIZE = 256


def _plan_key(channel_names, machine: dict, cfg: FeatureConfig):
    try:
        return (tuple(channel_names), json.dumps(machine, sort_keys=True, default=repr), cfg)
    except TypeError:        # an unhashable config value (a list given for a tuple): no caching
        return None


def _cached_plan(channel_names, machine: dict, cfg: FeatureConfig):
    """``(plans, names, groups)``: :func:`plan_features`, the column names of each plan, and
    the groups of plans computed together (:func:`_line_groups`), cached.

    The plan depends only on the channel names, the machine frequencies and the config
    (never on the data), so the runs of a data set at one speed share it.
    """
    key = _plan_key(channel_names, machine, cfg)
    hit = None if key is None else _PLAN_CACHE.get(key)
    if hit is not None:
        return hit
    plans = plan_features(channel_names, machine, cfg)
    hit = (plans, [_channel_names_of(plan, cfg) for plan in plans], _line_groups(plans))
    if key is not None:
        if len(_PLAN_CACHE) >= _PLAN_CACHE_SIZE:
            _PLAN_CACHE.clear()
        _PLAN_CACHE[key] = hit
    return hit


@dataclass
class _LineGroup:
    """Plans whose lines are searched together (:func:`_record_features`) and their :class:`_Grid` per record grid."""

    members: list
    grids: dict = field(default_factory=dict)


@dataclass(frozen=True)
class _Grid:
    """What a line group's features need on one record grid (N samples at fs) besides the data.

    Line frequencies and search half-widths (Hz) of the spectrum and the envelope
    spectrum, the sideband plan (None without a mesh) and the order-band edges (Hz).
    """

    spectrum_hz: np.ndarray
    spectrum_halfwidth_hz: np.ndarray
    rate_hz: np.ndarray
    rate_halfwidth_hz: np.ndarray
    sidebands: SidebandPlan | None
    order_edges_hz: np.ndarray
    envelope_order_edges_hz: np.ndarray


def _line_groups(plans) -> list:
    """:class:`_LineGroup` of the plans sharing lines, minimum band and diagnostic kinematics (first appearance first).

    Such channels get the same computation (their own data aside), so their lines are
    searched together (:func:`_record_features`): the channels of one bearing, and those
    of bearings with equal kinematics (B1 and B2 of one shaft and one design).
    """
    groups: list = []
    for i, plan in enumerate(plans):
        for g in groups:
            head = plans[g.members[0]]
            if (head.lines == plan.lines and head.min_band_hz == plan.min_band_hz
                    and head.diagnostic == plan.diagnostic):
                g.members.append(i)
                break
        else:
            groups.append(_LineGroup([i]))
    return groups


def _grid(group: _LineGroup, plan: ChannelPlan, cfg: FeatureConfig, n: int, fs: float,
          shaft_hz: float) -> _Grid:
    """The :class:`_Grid` of ``group`` (lines of ``plan``) for records of ``n`` samples at ``fs`` Hz, cached."""
    key = (n, fs, shaft_hz)
    hit = group.grids.get(key)
    if hit is None:
        df = fs / n
        lines = plan.lines
        sidebands = None
        if lines.mesh_hz is not None:
            sidebands = sideband_plan(df, lines.mesh_hz, lines.hypotheses, k_max=cfg.sideband_orders,
                                      tolerance_bins=cfg.tolerance_bins, tolerance_pct=cfg.tolerance_pct,
                                      exclude_hz=lines.sideband_exclusions)
        hit = group.grids[key] = _Grid(
            *_line_arrays(lines.spectrum, df, cfg), *_line_arrays(lines.rate, df, cfg), sidebands,
            np.asarray(cfg.order_band_edges) * shaft_hz, np.asarray(cfg.envelope_order_band_edges) * shaft_hz)
    return hit


def plan_features(channel_names, machine: dict, config: FeatureConfig | None = None) -> list:
    """The per-channel plan of :func:`extract_features` (channels, units, lines), no data needed.

    Raises
    ------
    InputError
        No channel selected, a requested channel missing, or machine frequencies
        missing.
    """
    cfg = config or FeatureConfig()
    if not machine:
        raise InputError("signals carry no machine frequencies (metadata['machine']); "
                         "features need them (see faultgen.frequencies)")
    plans, cache = [], {}
    prefixes = set()
    for ch in _select_channels(channel_names, cfg, machine):
        bearing = bearing_of_channel(ch, machine)
        if bearing not in cache:
            cache[bearing] = channel_lines(
                machine, bearing, other_shaft=cfg.other_shaft_lines,
                inner_orders=cfg.inner_orders, outer_orders=cfg.outer_orders,
                ball_orders=cfg.ball_orders, harmonics=cfg.waviness_harmonics,
                mesh_sidebands=cfg.mesh_sidebands)
        lines = cache[bearing]
        prefix = _sanitize(ch)
        if prefix in prefixes:
            raise InputError(f"channel names collide after lower-casing/sanitising: {ch!r}")
        prefixes.add(prefix)
        min_band = cfg.envelope_min_band_hz
        if min_band is None:
            min_band = 2.5 * max_rate_hz(lines)
        unit = channel_unit(ch)
        diag = None
        if cfg.diagnostic == "all" or (cfg.diagnostic == "acceleration" and unit in ("m_s2", "g")) or (
                cfg.diagnostic == "sensor" and ch.lower().endswith(("_acc_g", "_acc_m_s2"))):
            diag = ((machine.get("bearings") or {}).get(bearing) if bearing is not None else None) or None
        plans.append(ChannelPlan(ch, prefix, unit, bearing, lines, float(min_band), diag))
    return plans


def _channel_names_of(plan: ChannelPlan, cfg: FeatureConfig) -> list:
    p, u = plan.prefix, plan.unit
    names = [f"{p}__{s}_{u}" if unit else f"{p}__{s}" for s, unit in STATISTICS]
    for ln in plan.lines.spectrum:
        names += [f"{p}__spec__{ln.name}__amp_{u}", f"{p}__spec__{ln.name}__snr_db"]
    if plan.lines.mesh_hz is not None:
        names += [f"{p}__sb__{h}__db_re_feng" for h in plan.lines.hypotheses]
    e = cfg.order_band_edges
    names += [f"{p}__ordspec__{_band_label(lo, hi)}__rms_{u}" for lo, hi in zip(e[:-1], e[1:])]
    names += [f"{p}__envband__lo_hz", f"{p}__envband__hi_hz", f"{p}__envband__sk"]
    for ln in plan.lines.rate:
        names += [f"{p}__env__{ln.name}__amp_{u}", f"{p}__env__{ln.name}__snr_db"]
    e = cfg.envelope_order_band_edges
    names += [f"{p}__ordenv__{_band_label(lo, hi)}__rms_{u}" for lo, hi in zip(e[:-1], e[1:])]
    if plan.diagnostic is not None:
        names += diagnostic_names(p)
    return names


def feature_names(channel_names, machine: dict, config: FeatureConfig | None = None) -> list:
    """Column names :func:`extract_features` returns for these channels and machine, in order."""
    cfg = config or FeatureConfig()
    out = []
    for plan in plan_features(channel_names, machine, cfg):
        out += _channel_names_of(plan, cfg)
    return out


def _line_arrays(lines, df: float, cfg: FeatureConfig):
    """Frequencies (Hz, signed) and search half-widths (Hz) of ``lines`` on a grid of ``df`` Hz bins."""
    f = np.array([ln.frequency_hz for ln in lines], dtype=float)
    slip = np.array([abs(ln.slip_hz) for ln in lines], dtype=float)
    return f, np.maximum(cfg.tolerance_bins * df, cfg.tolerance_pct / 100.0 * slip)


def _line_values(spec: AmplitudeSpectrum, f: np.ndarray, hw: np.ndarray, cfg: FeatureConfig):
    m = measure_lines(spec, f, hw, floor_halfwidth_bins=cfg.floor_halfwidth_bins)
    return m.amplitude, m.snr_db


def _channel_features(x: np.ndarray, fs: float, plan: ChannelPlan, cfg: FeatureConfig,
                      shaft_hz: float) -> list:
    values = list(time_statistics(x).values())

    spec = amplitude_spectrum(x, fs)
    amp, snr = _line_values(spec, *_line_arrays(plan.lines.spectrum, spec.bin_hz, cfg), cfg)
    values += np.column_stack([amp, snr]).ravel().tolist()
    if plan.lines.mesh_hz is not None:
        sb = sideband_indicators(spec, plan.lines.mesh_hz, plan.lines.hypotheses,
                                 k_max=cfg.sideband_orders, tolerance_bins=cfg.tolerance_bins,
                                 tolerance_pct=cfg.tolerance_pct, exclude_hz=plan.lines.sideband_exclusions)
        values += [sb[h] for h in plan.lines.hypotheses]
    e = np.asarray(cfg.order_band_edges) * shaft_hz
    values += band_rms(spec, e[:-1], e[1:]).tolist()

    sp = _spectra(x, fs)
    feng = plan.lines.mesh_hz
    fallback = None if feng is None else (feng - 0.5 * plan.min_band_hz, feng + 0.5 * plan.min_band_hz)
    band, sk = choose_band(sp, band_hz=cfg.envelope_band_hz,
                           fallback_band_hz=fallback, max_bands=cfg.kurtogram_max_bands,
                           min_bandwidth_hz=plan.min_band_hz,
                           threshold_sigma=cfg.kurtogram_threshold_sigma)
    env = amplitude_spectrum(_envelope(sp, band), fs)
    values += [float(band[0]), float(band[1]), float(sk)]
    amp, snr = _line_values(env, *_line_arrays(plan.lines.rate, env.bin_hz, cfg), cfg)
    values += np.column_stack([amp, snr]).ravel().tolist()
    e = np.asarray(cfg.envelope_order_band_edges) * shaft_hz
    values += band_rms(env, e[:-1], e[1:]).tolist()
    if plan.diagnostic is not None:
        values += diagnostic_features(x, fs, plan.diagnostic).tolist()
    return values


def _pairs(amp: np.ndarray, snr: np.ndarray) -> np.ndarray:
    """``[amp_1, snr_1, amp_2, snr_2, ...]`` per row."""
    return np.stack([amp, snr], axis=-1).reshape(amp.shape[0], -1)


def _record_features(x: np.ndarray, fs: float, cfg: FeatureConfig, units: list) -> list:
    """The feature rows of the C records ``x`` (C, N), as :func:`_channel_features` gives each alone.

    ``units`` are ``(plan, count, grid)``: the consecutive rows of one line group (a
    plan of theirs and its :class:`_Grid`), in decreasing minimum band. What does not
    depend on the lines is computed for all C rows in one call each (statistics, the Hann
    spectrum, the kurtogram and envelope windowed spectra, every kurtogram level for
    the rows that admit it, the envelope and its spectrum); the line searches, sidebands
    and order bands once per unit. Returns one ``(count, columns)`` array per unit
    (tested equal to the channel-by-channel path to 1e-12 of each feature family).
    """
    mean = x.mean(axis=1)
    d = x - mean[:, None]
    stats = _statistics_of_centred(x, mean, d)
    spec = _spectrum_of_centred(d, fs)
    sp = _spectra_of_centred(d, fs)
    del d
    slices, start = [], 0
    for _, count, _ in units:
        slices.append(slice(start, start + count))
        start += count
    bands, sks = _envelope_bands(sp, fs, cfg, units, slices)
    env = amplitude_spectrum(_envelope(sp, bands), fs)
    out = []
    for (plan, _, grid), rows in zip(units, slices):
        unit_spec, unit_env = spec.rows(rows), env.rows(rows)
        amp, snr = _line_values(unit_spec, grid.spectrum_hz, grid.spectrum_halfwidth_hz, cfg)
        parts = [stats[rows], _pairs(amp, snr)]
        if grid.sidebands is not None:
            parts.append(sideband_db(unit_spec, grid.sidebands))
        e = grid.order_edges_hz
        parts.append(band_rms(unit_spec, e[:-1], e[1:]))
        parts.append(np.column_stack([bands[rows], sks[rows]]))
        amp, snr = _line_values(unit_env, grid.rate_hz, grid.rate_halfwidth_hz, cfg)
        parts.append(_pairs(amp, snr))
        e = grid.envelope_order_edges_hz
        parts.append(band_rms(unit_env, e[:-1], e[1:]))
        if plan.diagnostic is not None:
            parts.append(diagnostic_features(x[rows], fs, plan.diagnostic, spectra=sp.rows(rows)))
        out.append(np.hstack([p.reshape(rows.stop - rows.start, -1) for p in parts]))
    return out


#: Most samples (rows x record length) per call of :func:`_record_features`: fewer calls share
#: the per-call cost of the line searches and kurtogram levels, and up to about 12 records of
#: 10^4 samples (2 MB per complex spectrum of the call) the arrays stay near the core's cache;
#: with 20 rows the 1 s quick.toml runs took 15 % longer after a simulation, with 5 rows 30 %.
_SAMPLES_PER_CALL = 120_000


def _calls(found: list, most_rows: int) -> list:
    """``found`` (line groups and their member rows, in order) packed into calls of at most ``most_rows`` rows.

    A group larger than that is cut into pieces; consecutive pieces share a call while
    they fit. Returns lists of ``(group, members)``.
    """
    calls, current, size = [], [], 0
    for group, members in found:
        for start in range(0, len(members), most_rows):
            piece = members[start:start + most_rows]
            if current and size + len(piece) > most_rows:
                calls.append(current)
                current, size = [], 0
            current.append((group, piece))
            size += len(piece)
    if current:
        calls.append(current)
    return calls


def _envelope_bands(sp, fs: float, cfg: FeatureConfig, units: list, slices: list):
    """Envelope band (C, 2), Hz, and its SK (C,) of every row: :func:`choose_band` of each row alone.

    The configured band, else the kurtogram's significant band (all rows at once, each
    with its unit's minimum band), else the unit's fallback around the mesh frequency,
    else the band of largest SK.
    """
    c = sp.envelope.shape[0]
    if cfg.envelope_band_hz is not None:
        band, _ = choose_band(sp.rows(0), band_hz=cfg.envelope_band_hz)
        return np.tile(band, (c, 1)), _band_sk(sp, band)
    nyq = 0.5 * fs
    fallbacks = []
    for plan, _, _ in units:
        feng = plan.lines.mesh_hz
        half = 0.5 * plan.min_band_hz
        fb = None if feng is None else (max(0.0, feng - half), min(nyq, feng + half))
        fallbacks.append(fb if fb is not None and fb[1] > fb[0] else None)
    min_band = np.concatenate([np.full(count, plan.min_band_hz) for plan, count, _ in units])
    bands, sks, any_band, any_sk = _kurtogram_rows(sp, cfg.kurtogram_max_bands, min_band,
                                                   cfg.kurtogram_threshold_sigma,
                                                   with_max=any(fb is None for fb in fallbacks))
    for fb, rows in zip(fallbacks, slices):
        none = np.isnan(bands[rows, 0])
        if not none.any():
            continue
        unit_bands, unit_sks = bands[rows], sks[rows]            # views: filled in place
        if fb is None:
            unit_bands[none], unit_sks[none] = any_band[rows][none], any_sk[rows][none]
        else:
            unit_sp = sp.rows(rows)
            unit_bands[none] = fb
            unit_sks[none] = _band_sk(unit_sp if none.all() else unit_sp.rows(none), fb)
    return bands, sks


def extract_features(signals, config: FeatureConfig | None = None) -> dict:
    """Feature row of one run: time statistics, lines, sidebands, order bands, envelope.

    Reads ``signals.channels``, ``signals.fs_hz`` and ``signals.machine`` only (never
    the scenario, the fault lines or the recipe), so the label cannot leak into the
    features.

    Parameters
    ----------
    signals : faultgen.signals.Signals
        The run (simulated or measured); channels in SI units as their names say.
    config : FeatureConfig, optional
        Channel subset, line set, tolerances, envelope band (defaults: see
        :class:`FeatureConfig`).

    Returns
    -------
    dict of str to float
        Flat, ordered; names and NaN policy in the module docstring. The keys depend
        only on the selected channel names, the machine's structure and ``config``
        (:func:`feature_names`).

    Raises
    ------
    InputError
        Missing machine frequencies, no channel selected, a channel that is not 1-D,
        shorter than 64 samples or not finite.
    """
    cfg = config or FeatureConfig()
    machine = signals.machine
    fs = float(signals.fs_hz)
    plans, plan_names, line_groups = _cached_plan(list(signals.channels), machine, cfg)
    if cfg.envelope_band_hz is not None and not cfg.envelope_band_hz[0] < 0.5 * fs:
        raise InputError(f"FeatureConfig.envelope_band_hz={cfg.envelope_band_hz}: must start "
                         f"below the Nyquist frequency {0.5 * fs} Hz")
    shaft_hz = abs(float(machine["input_shaft_hz"]))
    data = []
    for plan in plans:
        x = np.asarray(signals.channels[plan.channel])
        if x.dtype != np.float32:           # float32 (simulated runs) is widened with its group
            x = np.asarray(x, dtype=float)
        if x.ndim != 1 or x.shape[0] < 64:
            raise InputError(f"channel {plan.channel!r}: need a 1-D signal of at least 64 "
                             f"samples, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise InputError(f"channel {plan.channel!r} holds non-finite values")
        data.append(x)
    # records of one length are computed together, in calls of at most _SAMPLES_PER_CALL
    # samples: the rows of each line group consecutive, the groups in decreasing minimum band
    # (so that the rows needing a kurtogram level are consecutive: one call per level)
    by_length: dict = {}
    for group in line_groups:
        for i in group.members:
            by_length.setdefault(data[i].shape[0], {}).setdefault(id(group), (group, []))[1].append(i)
    rows: list = [None] * len(plans)
    for n, found in by_length.items():
        found = sorted(found.values(), key=lambda gm: -plans[gm[1][0]].min_band_hz)
        for call in _calls(found, max(1, _SAMPLES_PER_CALL // n)):
            order = [i for _, members in call for i in members]
            units = [(plans[members[0]], len(members), _grid(group, plans[members[0]], cfg, n, fs, shaft_hz))
                     for group, members in call]
            blocks = _record_features(np.array([data[i] for i in order], dtype=float), fs, cfg, units)
            for i, values in zip(order, (row for block in blocks for row in block)):
                rows[i] = values
    out: dict = {}
    for plan, names, values in zip(plans, plan_names, rows):
        if len(names) != len(values):   # guards the one-to-one naming
            raise AssertionError(f"{plan.channel}: {len(names)} names for {len(values)} values")
        out.update(zip(names, values.tolist()))
    return out
