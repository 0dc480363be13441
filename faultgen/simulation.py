"""One run: recipe (or System + scenario) → :class:`~faultgen.signals.Signals`.

This is the "simulation" object of the model / parameter set / solver /
simulation split: it takes the System (model + parameters, shared between
scenarios) and the scenario's own recipe (speed, fault, solver settings), asks
the model for the fault's form terms (:mod:`faultgen.model.faults`), the solver
for the record (:mod:`faultgen.solver.modal`: prewarped modes, static
feedthrough, in-kernel decimation to ``simulation.fs_hz``), names the channels
and adds sensor noise.

Band limit: see :func:`band_limit_hz` — 2 kHz at the default settings
(output 10 kHz, internal 20 kHz).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Mapping, NamedTuple

import numpy as np

from . import __version__
from ._numba import single_threaded_blas
from .errors import InputError
from .recipe import Recipe
from .signals import SCHEMA_VERSION, Signals, channel_names

# The model (scipy.linalg, scipy.signal, scipy.optimize) and the solver (numba) are imported when
# a run needs them: the channel names and labels of a recipe, all that a dataset's writer takes
# from here, need neither (importing them costs a second or two).
if TYPE_CHECKING:  # pragma: no cover
    from .model import system as sysmod
    from .model.accelerometer import Accelerometer
    from .model.transfer_path import TransferPath
    from .solver import modal

__all__ = ["simulate", "band_limit_hz", "settle_time_s", "scenario_labels", "add_noise", "simulated_channels"]

#: names re-exported from :mod:`faultgen.solver.modal`, imported on first use
_FROM_MODAL = ("band_limit_hz", "settle_time_s")


def __getattr__(name):
    if name in _FROM_MODAL:
        from .solver import modal

        return getattr(modal, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def simulated_channels(recipe: Recipe) -> list[str]:
    """The channels :func:`simulate` returns for ``recipe``, in order, without simulating: those of
    :func:`faultgen.signals.channel_names` for the recipe's bearings and housed bearings
    (``housing_mass_kg > 0``), then ``<sensor>_acc_<unit>`` per ``[sensors.NAME]``."""
    bearings = recipe.section("bearings")
    housed = [name for name, b in bearings.items() if b["housing_mass_kg"] > 0]
    sensors = [f"{name.lower()}_acc_{sn['unit']}" for name, sn in recipe.section("sensors").items()]
    return channel_names(list(bearings), housed) + sensors


def scenario_labels(recipe: Recipe) -> dict:
    """The label columns of a run (README.md, "Datasets"): the fault (its kind, waviness order and
    amplitude or spall size, depth and position; zeros and "none" for a healthy run), the bearing,
    the operating point and the noise setting."""
    healthy = recipe["fault.type"] == "none"
    spall = recipe["fault.kind"] == "spall"
    return {
        "fault_type": recipe["fault.type"],
        "fault_bearing": "none" if healthy else recipe["fault.bearing"],
        "fault_kind": "none" if healthy else recipe["fault.kind"],
        "fault_order": 0 if healthy or spall else int(recipe["fault.order"]),
        "fault_amplitude_m": 0.0 if healthy or spall else float(recipe["fault.amplitude_m"]),
        "fault_size_m": float(recipe["fault.size_m"]) if spall and not healthy else 0.0,
        "fault_depth_m": float(recipe["fault.depth_m"]) if spall and not healthy else 0.0,
        "fault_position_deg": float(recipe["fault.position_deg"])
        if spall and recipe["fault.type"] == "outer" else 0.0,
        "input_speed_hz": float(recipe["operating.input_speed_hz"]),
        "input_torque_nm": float(recipe["operating.input_torque_nm"]),
        "snr_db": float(recipe["noise.snr_db"]),
        # the absolute noise floors (0: none)
        "noise_acceleration_density_m_s2_rthz": float(recipe["noise.acceleration_density_m_s2_rthz"]),
        "noise_displacement_density_m_rthz": float(recipe["noise.displacement_density_m_rthz"]),
        "noise_force_density_n_rthz": float(recipe["noise.force_density_n_rthz"]),
    }


def _resolve(recipe_or_system, scenario) -> tuple[sysmod.System, Recipe]:
    from .model import system as sysmod

    if isinstance(recipe_or_system, sysmod.System):
        system = recipe_or_system
        recipe = system.recipe
    elif isinstance(recipe_or_system, Recipe):
        recipe = recipe_or_system
        system = None
    else:
        raise InputError(f"simulate: expected a Recipe or a System, got {type(recipe_or_system).__name__}")
    if scenario:
        if isinstance(scenario, Recipe):
            recipe = scenario
        else:
            recipe = recipe.with_overrides(dict(scenario))
    if system is None:
        system = sysmod.build_system(recipe)
    elif recipe.system_fingerprint() != _own_fingerprint(system):
        raise InputError("simulate: the scenario changes the geometry, load or modal settings of the "
                         "System; build a System for it with faultgen.build_system")
    return system, recipe


def _own_fingerprint(system: sysmod.System) -> str:
    """``system.recipe.system_fingerprint()``, computed once per System."""
    key = ("faultgen.simulation", "fingerprint")
    fp = system._cache.get(key)
    if fp is None:
        fp = system._cache[key] = system.recipe.system_fingerprint()
    return fp


class _SensorChain(NamedTuple):
    name: str
    bearing: str
    direction_rad: float
    path: TransferPath
    accelerometer: Accelerometer
    background: Any  # faultgen.model.background.Background at the housing
    shaft_hz: float  # speed of the shaft carrying the bearing (the background's shaft harmonics), Hz
    pre_roll: int  # output samples of warm-up before the kept window


#: longest warm-up of a sensor chain taken from the settling time, s
_MAX_PRE_ROLL_S = 0.25


def _sensor_chains(recipe: Recipe, settle_s: float) -> list[_SensorChain]:
    """The measurement chain of every ``[sensors.NAME]`` (docs/sensor.md): transfer path and accelerometer."""
    from .model.accelerometer import Accelerometer, common_oversampling
    from .model.background import Background
    from .model.transfer_path import TransferPath
    from .recipe import shaft_speed_ratios

    fs = recipe["simulation.fs_hz"]
    ratios = shaft_speed_ratios(recipe)
    bearings = recipe.section("bearings")
    chains = []
    for name, sn in recipe.section("sensors").items():
        key = f"sensors.{name}"
        res = [{"frequency_hz": f * sn["resonance_scale"], "damping_ratio": z * sn["damping_scale"], "gain": g}
               for f, z, g in zip(sn["resonances_hz"], sn["damping_ratios"], sn["gains"])]
        optional = {k: (sn[k] or None) for k in ("mounted_resonance_hz", "highpass_hz", "lowpass_hz")}
        factor = common_oversampling(fs, max((r["frequency_hz"] for r in res), default=0.0),
                                     mounted_resonance_hz=optional["mounted_resonance_hz"],
                                     lowpass_hz=optional["lowpass_hz"])
        path = TransferPath(res, fs, key=f"{key}.resonances", oversample=factor)
        acc = Accelerometer(fs, key=key, sensitivity_mv_per_g=sn["sensitivity_mv_per_g"], unit=sn["unit"],
                            mounted_resonance_hz=optional["mounted_resonance_hz"],
                            mounted_damping_ratio=sn["mounted_damping_ratio"], highpass_hz=optional["highpass_hz"],
                            lowpass_hz=optional["lowpass_hz"], lowpass_order=sn["lowpass_order"],
                            noise_density_m_s2_rthz=sn["noise_density_m_s2_rthz"], oversample=factor)
        warm = min(path.settling_time_s(), _MAX_PRE_ROLL_S, settle_s)
        background = Background.from_keys(sn)
        shaft_hz = recipe["operating.input_speed_hz"] * ratios[bearings[sn["bearing"]]["shaft"]]
        chains.append(_SensorChain(name, sn["bearing"], math.radians(sn["direction_deg"]), path, acc,
                                   background, float(shaft_hz), int(math.ceil(warm * fs))))
    return chains


def _sensor_signals(chains: list[_SensorChain], record: modal.Record, layout: modal.OutputLayout, pre: int,
                    seed: np.random.SeedSequence) -> dict:
    """``<sensor>_acc_m_s2`` (or ``_acc_g``): the housing acceleration along the sensor axis, plus the
    optional background at the housing (:mod:`faultgen.model.background`: broadband, low-frequency, shaft harmonics,
    tones, knocks), through the transfer path and the accelerometer, plus its noise floor. The noise
    streams are children of ``seed`` (three per sensor, in recipe order: sensor noise, broadband
    background, discrete background): they never depend on the signal or the label."""
    from .model.accelerometer import sensor_channel
    from .model.background import background_acceleration

    out = {}
    nb = len(layout.bearings)
    for chain, child in zip(chains, seed.spawn(len(chains))):
        rng_noise, rng_background, rng_discrete = (np.random.default_rng(c) for c in child.spawn(3))
        h = layout.housings.index(chain.bearing)
        acc = record.acceleration[:, nb + h, :]
        a = math.cos(chain.direction_rad) * acc[:, 0] + math.sin(chain.direction_rad) * acc[:, 1]
        if chain.background.present:
            a = a + background_acceleration(a.size, chain.path.fs_hz, chain.shaft_hz, chain.background,
                                            rng_background, rng_discrete)
        y = sensor_channel(a, chain.path, chain.accelerometer, rng_noise)
        out[f"{chain.name.lower()}_acc_{chain.accelerometer.unit}"] = y[pre:]
    return out


def _channels(record: modal.Record, layout: modal.OutputLayout, pre: int = 0) -> dict:
    """The record as named channels (:func:`faultgen.signals.channel_names`), the pre-roll cut."""
    record = type(record)(*(a[pre:] for a in record))
    out = {}
    for b, name in enumerate(layout.bearings):
        p = name.lower()
        for c, axis in enumerate("xyz"):
            out[f"{p}_{axis}_m"] = record.bearing[:, b, c]
        for c, axis in enumerate("xyz"):
            out[f"{p}_a{axis}_m_s2"] = record.acceleration[:, b, c]
        out[f"{p}_radial_force_n"] = record.bearing[:, b, 3]
        out[f"{p}_axial_force_n"] = record.bearing[:, b, 4]
    nb = len(layout.bearings)
    for h, name in enumerate(layout.housings):
        p = f"{name.lower()}_housing"
        for c, axis in enumerate("xyz"):
            out[f"{p}_{axis}_m"] = record.housing_displacement[:, h, c]
        for c, axis in enumerate("xyz"):
            out[f"{p}_a{axis}_m_s2"] = record.acceleration[:, nb + h, c]
    return out


NOISE_DENSITY_OF_UNIT = (("_m_s2", "noise.acceleration_density_m_s2_rthz"),
                         ("_m", "noise.displacement_density_m_rthz"),
                         ("_n", "noise.force_density_n_rthz"))


def _density_key(channel: str) -> str:
    for suffix, key in NOISE_DENSITY_OF_UNIT:
        if channel.endswith(suffix):
            return key
    raise ValueError(f"add_noise: channel {channel!r} has no noise density (units: "
                     f"{', '.join(s for s, _ in NOISE_DENSITY_OF_UNIT)})")


def add_noise(channels: dict, noise: Mapping[str, Any], fs_hz: float, rng: np.random.Generator) -> dict:
    """Add white Gaussian sensor noise to every channel.

    Two modes (the recipe refuses both at once):

    * **absolute floor** (the default mode): a one-sided spectral density per
      channel quantity, ``noise.acceleration_density_m_s2_rthz`` ((m/s²)/√Hz,
      ``_m_s2`` channels), ``noise.displacement_density_m_rthz`` (m/√Hz,
      ``_m``) and ``noise.force_density_n_rthz`` (N/√Hz, ``_n``); white over
      0 … fs/2, so the variance is ``density² · fs/2``. The noise does not
      depend on the signal: a healthy and a faulty run with the same seed get
      the same noise, sample for sample. Typical floors of the sensors:

      - acceleration, an industrial ICP accelerometer of 100 mV/g: about
        5e-5 (m/s²)/√Hz (a few µg/√Hz). Ono Sokki give 0.004 m/s² rms of
        detector noise for their accelerometers with built-in preamplifier
        [1]_, 5.7e-5 (m/s²)/√Hz if spread over 0–5 kHz (fs = 10 kHz). A MEMS
        vibration sensor is ten times noisier: 60–75 µg/√Hz =
        5.9e-4–7.4e-4 (m/s²)/√Hz for the ST IIS3DWB [2]_.
      - displacement, an eddy-current proximity probe: about 1e-8 m/√Hz
        (0.7 µm rms over 5 kHz); an order-of-magnitude estimate, no
        datasheet density found.
      - force, a piezoelectric force sensor rated for the kN loads of these
        bearings: about 1e-2 N/√Hz (0.7 N rms over 5 kHz); an estimate too.

      The floors of a real measurement also hold unmodelled machine
      vibration; sample the densities over a range (recipes/quick.toml).
    * ``noise.snr_db`` (explicit option): variance = channel variance (the
      DC part, the static deflection and load, does not count) / 10^(snr/10),
      per run and channel. It scales with the run's own signal, so a faulty
      run gets more noise than its healthy twin: the noise level can carry
      the label. ``inf`` (the default) is no noise.

    With all densities 0 and ``snr_db = inf`` the channels are returned
    unchanged. Otherwise one float32 standard normal draw per channel, in
    channel order, from ``rng`` (the same bits for the same seed).

    Parameters
    ----------
    channels : dict of str to ndarray
        Noise-free channels, SI units as their names say.
    noise : mapping
        The recipe's ``noise`` section.
    fs_hz : float
        Sampling rate of the channels, Hz.
    rng : numpy.random.Generator

    References
    ----------
    .. [1] Ono Sokki, "Detector noise of accelerometer", Easy Measurement
       Maintenance column no. 46, https://www.onosokki.co.jp/English/emm_back/emm46.htm
       (NP-3574: 0.004 m/s² rms).
    .. [2] STMicroelectronics, IIS3DWB datasheet DS12569 rev. 6, 2021
       (noise density 75 µg/√Hz 3-axis, 60 µg/√Hz 1-axis).
    """
    sigmas = _noise_sigmas(channels, noise, fs_hz)
    if sigmas is None:
        return channels
    return {name: x + sigmas[name] * rng.standard_normal(x.shape, dtype=np.float32) for name, x in channels.items()}


def _noise_sigmas(channels: Mapping[str, np.ndarray], noise: Mapping[str, Any], fs_hz: float) -> dict | None:
    """The standard deviation of :func:`add_noise`'s noise per channel (Python floats), or None: no noise."""
    snr_db = float(noise["snr_db"])
    if math.isfinite(snr_db):
        return {name: math.sqrt(float(np.var(x)) / 10 ** (snr_db / 10)) for name, x in channels.items()}
    sigmas = {name: float(noise[_density_key(name).partition(".")[2]]) * math.sqrt(fs_hz / 2)
              for name in channels}
    return sigmas if any(sigmas.values()) else None


def _noisy_float32(channels: Mapping[str, np.ndarray], noise: Mapping[str, Any], fs_hz: float,
                   rng: np.random.Generator) -> dict:
    """``{k: v.astype(np.float32) for k, v in add_noise(channels, ...).items()}``, the same bits, in one
    pass per channel: the draws of all channels at once (one Generator call gives the draws of
    the per-channel calls in sequence), scaled in place (float32, as ``sigma * z``), added in
    float64 and rounded once into the float32 channel."""
    sigmas = _noise_sigmas(channels, noise, fs_hz)
    if sigmas is None:
        return {name: x.astype(np.float32) for name, x in channels.items()}
    sizes = {x.size for x in channels.values()}
    if len(sizes) != 1 or any(x.ndim != 1 for x in channels.values()):   # pragma: no cover - one length here
        return {k: v.astype(np.float32) for k, v in add_noise(channels, noise, fs_hz, rng).items()}
    z = rng.standard_normal((len(channels), sizes.pop()), dtype=np.float32)
    out = {}
    for (name, x), zi in zip(channels.items(), z):
        np.multiply(zi, sigmas[name], out=zi)        # a Python float times float32: float32, as sigma * z
        out[name] = np.add(x, zi, out=np.empty(x.shape, np.float32))
    return out


def simulate(recipe_or_system, scenario: Mapping[str, Any] | Recipe | None = None, *,
             progress=None) -> Signals:
    """Simulate one run and return its signals.

    Parameters
    ----------
    recipe_or_system : Recipe or System
        A recipe (its System is built, or taken from the cache), or a System
        built by :func:`faultgen.build_system`.
    scenario : mapping or Recipe, optional
        Overrides ``{"fault.type": "inner", "operating.input_speed_hz": 25.0, ...}``
        applied to the recipe (or the System's recipe), or the full recipe of
        the scenario. It must not change geometry, load or modal settings of a
        given System.
    progress : callable, optional
        Called with the fraction done (0–1) after every chunk.

    Returns
    -------
    Signals
        32 float32 channels (``b1_x_m`` ... ``b4_axial_force_n``) at
        ``simulation.fs_hz``, ``simulation.duration_s`` long, starting after
        ``simulation.settle_s``; metadata with the recipe, the labels, the
        machine frequencies at the speed a user reads for the run
        (``machine``: ``operating.speed_reading_error_fraction``, docs/model.md
        §15.7; what the features search) and at the simulated speed
        (``machine_simulated``), the fault's expected lines and solver statistics.

    Raises
    ------
    SimulationError
        Newton failure or divergence (step, time and residual in the message).
    """
    from .model import kinematics
    from .model.faults import fault_inputs
    from .solver import modal

    system, recipe = _resolve(recipe_or_system, scenario)
    # children 0, 1 as in the first version (ball phases, noise); 2 the cage jitter; 3 the sensors
    seeds = np.random.SeedSequence(recipe["simulation.seed"]).spawn(4)
    with single_threaded_blas():  # the same bits in every process, whatever its thread count
        settle = modal.settle_time_s(system, recipe)
        sensors = _sensor_chains(recipe, settle)
        pre = max((s.pre_roll for s in sensors), default=0)
        faults = fault_inputs(system, recipe, np.random.default_rng(seeds[0]), seeds[2], settle)
        model, layout = modal.prepare(system, recipe, faults)
        record, info = modal.integrate_record(recipe, model, layout, settle, progress, pre_roll_samples=pre)
    # the channel noise of the recipe's [noise] (the sensors carry their own floor), float32
    channels = _noisy_float32(_channels(record, layout, pre), recipe.section("noise"),
                              float(recipe["simulation.fs_hz"]), np.random.default_rng(seeds[1]))
    channels.update({k: v.astype(np.float32)
                     for k, v in _sensor_signals(sensors, record, layout, pre, seeds[3]).items()})
    metadata = {
        "recipe": recipe.to_dict(),
        "scenario": scenario_labels(recipe),
        **kinematics.machine_metadata(recipe),
        "fault_lines": kinematics.fault_lines(recipe),
        "solver": {**info, "settle_s": settle},
        "faultgen_version": __version__,
        "schema_version": SCHEMA_VERSION,
    }
    return Signals(channels=channels, fs_hz=float(recipe["simulation.fs_hz"]), metadata=metadata)


