"""The output band follows the sampling rate (issue "The sensor", item 4).

At the rates of real data sets the internal step (4 per output sample) and the
modal cut-off (max(10 kHz, fs)) follow from ``simulation.fs_hz``; the band
``min(0.4 fs, 0.1 fs_internal)`` then reaches 0.4 fs. Checked as the first
version checked its 2 kHz band: halving the internal step, and doubling the
kept modes, each change the amplitude spectrum below the band by < 2 %, here on
the CWRU rig with an inner-race spall (impacts: the hardest case for the step)
at 12 and 48 kHz output.
"""
import numpy as np
import pytest

import faultgen
from faultgen.model.system import build_system, natural_modes
from faultgen.simulation import band_limit_hz

CHANNELS = ("de_housing_ay_m_s2", "de_ay_m_s2", "de_radial_force_n", "de_acc_g")
QUIET = {"sensors.DE.noise_density_m_s2_rthz": 0.0, "sensors.DE.background_density_m_s2_rthz": 0.0,
         "sensors.DE.background_lowfreq_density_m_s2_rthz": 0.0, "fault.type": "inner", "fault.size_m": 3.556e-4}


def run(fs_hz, duration_s, **sets):
    r = faultgen.load_recipe("cwru", {**QUIET, "simulation.fs_hz": fs_hz, "simulation.duration_s": duration_s,
                                      "simulation.settle_s": 0.2, **sets})
    return faultgen.simulate(r), r


def change(a, b, band_hz):
    out = {}
    for ch in CHANNELS:
        x = np.fft.rfft(a.channels[ch] * np.hanning(a.n_samples))
        y = np.fft.rfft(b.channels[ch] * np.hanning(b.n_samples))
        f = np.fft.rfftfreq(a.n_samples, 1 / a.fs_hz)
        sel = (f > 5.0) & (f <= band_hz)
        out[ch] = float(np.linalg.norm(np.abs(x[sel]) - np.abs(y[sel])) / np.linalg.norm(np.abs(x[sel])))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("fs_hz, duration_s", [(12000.0, 0.5), (48000.0, 0.1)])
def test_the_band_reaches_0p4_fs_and_halving_the_step_changes_it_by_under_2_percent(fs_hz, duration_s):
    ref, recipe = run(fs_hz, duration_s)
    band = band_limit_hz(recipe)
    assert band == pytest.approx(0.4 * fs_hz)
    fine, _ = run(fs_hz, duration_s, **{"simulation.steps_per_sample": 8})
    c = change(ref, fine, band)
    assert max(c.values()) < 0.02, c


@pytest.mark.slow
@pytest.mark.parametrize("fs_hz, duration_s", [(12000.0, 0.5), (48000.0, 0.1)])
def test_doubling_the_modes_changes_the_band_by_under_2_percent(fs_hz, duration_s):
    ref, recipe = run(fs_hz, duration_s)
    n_ref = ref.metadata["solver"]["modes"]
    freqs = natural_modes(build_system(recipe)).frequencies_hz
    more, _ = run(fs_hz, duration_s, **{"simulation.mode_cutoff_hz": float(freqs[2 * n_ref - 1]) + 1.0})
    assert more.metadata["solver"]["modes"] >= 2 * n_ref - 1
    c = change(ref, more, band_limit_hz(recipe))
    assert max(c.values()) < 0.02, c


def test_a_sampling_rate_outside_the_supported_range_is_one_line():
    with pytest.raises(faultgen.InputError, match=r"simulation.fs_hz = 500.0: allowed"):
        faultgen.load_recipe("cwru", {"simulation.fs_hz": 500.0})


#: the discrete background of faultgen.model.background: shaft harmonics, tones, knocks
DISCRETE = {"sensors.DE.background_shaft_m_s2": 0.2, "sensors.DE.background_shaft_harmonics": 3,
            "sensors.DE.background_tones": 2, "sensors.DE.background_tone_m_s2": 0.1,
            "sensors.DE.background_knock_rate_hz": 20.0, "sensors.DE.background_knock_m_s2": 10.0}


@pytest.mark.parametrize("extra", [{}, DISCRETE], ids=["broadband", "with shaft harmonics, tones, knocks"])
def test_the_sensor_noise_floor_does_not_depend_on_the_fault(extra):
    """Healthy and faulty runs of one scenario (same seed) get the same sensor noise and background,
    sample for sample: the noise is drawn from the seed alone, in physical units."""
    def noise_of(fault):
        sets = {"fault.type": fault, "simulation.duration_s": 0.2, **extra}
        noisy = faultgen.simulate(faultgen.load_recipe("cwru", sets)).channels["de_acc_g"].astype(float)
        quiet = faultgen.simulate(faultgen.load_recipe("cwru", {**sets, **{
            "sensors.DE.noise_density_m_s2_rthz": 0.0, "sensors.DE.background_density_m_s2_rthz": 0.0,
            "sensors.DE.background_lowfreq_density_m_s2_rthz": 0.0, "sensors.DE.background_shaft_m_s2": 0.0, "sensors.DE.background_tone_m_s2": 0.0,
            "sensors.DE.background_knock_m_s2": 0.0}}))
        return noisy - quiet.channels["de_acc_g"].astype(float)

    healthy, faulty = noise_of("none"), noise_of("outer")
    assert np.std(healthy) > 0
    # the background goes through the (linear) transfer path, the sensor noise is added after it
    np.testing.assert_allclose(faulty, healthy, atol=1e-6 * np.abs(healthy).max() + 2e-7)


def test_the_cwru_sensor_channel_is_read_in_a_resonance_band_as_envelope_analysis_assumes():
    """Issue "The sensor", done-when: on recipes/cwru.toml with an inner-race pit of 0.007 in at 12 kHz, the
    fast kurtogram (Antoni 2007) of the sensor channel picks a band above the machine's low-frequency
    background that holds one of the configured path resonances, the envelope spectrum of that band shows
    BPFI (textbook kinematics, within the 2 % slip window) at >= 10x its median level, and 2-5.5 kHz holds
    a share of the power of the order of the real drive-end records' 82-94 %."""
    import scipy.signal

    from faultgen.features.envelope import envelope_spectrum, fast_kurtogram
    from faultgen.model.kinematics import machine_frequencies

    r = faultgen.load_recipe("cwru", {"fault.type": "inner", "fault.size_m": 0.007 * 0.0254,
                                      "simulation.duration_s": 2.0})
    s = faultgen.simulate(r)
    x = s.channels["de_acc_g"].astype(float)
    band = fast_kurtogram(x, s.fs_hz).band_hz
    resonances = r["sensors.DE.resonances_hz"]
    assert band[0] >= r["sensors.DE.background_lowfreq_corner_hz"], band
    assert band[1] - band[0] <= 0.5 * s.fs_hz / 2 + 1.0, band
    assert any(band[0] <= f <= band[1] for f in resonances), (band, resonances)
    bpfi = machine_frequencies(r)["bearings"]["DE"]["ball_pass_inner_hz"]
    es, _, _ = envelope_spectrum(x, s.fs_hz, band)
    f, a = es.frequency_hz, es.amplitude
    line = a[np.abs(f - bpfi) <= 0.02 * bpfi].max()
    assert line >= 10.0 * np.median(a[(f > 0) & (f <= 4 * bpfi)])
    fw, p = scipy.signal.welch(x, s.fs_hz, nperseg=1024)
    share = p[(fw >= 2000.0) & (fw <= 5500.0)].sum() / p.sum()
    assert 0.7 <= share <= 0.97, share


@pytest.mark.parametrize("sets, message", [
    ({"sensors.DE.resonances_hz": [7000.0, 4500.0]}, "sensors.DE.resonances_hz = [7000.0, 4500.0]: allowed"),
    ({"sensors.DE.damping_ratios": [-0.01, 0.03]}, "sensors.DE.damping_ratios = [-0.01, 0.03]: allowed"),
    ({"sensors.DE.bearing": "FE", "bearings.FE.housing_mass_kg": 0.0, "loads.wave_spring.acts_on": "shaft"},
     'sensors.DE.bearing = "FE": allowed a bearing'),
    ({"bearings.FE.housing_mass_kg": 0.0}, 'loads.wave_spring.acts_on = "housing": allowed "shaft": bearings.FE has no'),
    ({"loads.unbalance.acts_on": "housing"}, 'loads.unbalance.acts_on = "housing": allowed "shaft" unless kind'),
    ({"sensors.DE.gains": [1.0]}, "sensors.DE.gains = [1.0]: allowed 2 values"),
])
def test_bad_sensor_input_is_one_line(sets, message):
    with pytest.raises(faultgen.InputError) as info:
        faultgen.load_recipe("cwru", sets)
    assert message in str(info.value) and "\n" not in str(info.value)
