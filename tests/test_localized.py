"""Physics acceptance of localized defects on the CWRU rig (issue "Localized defects").

Independent references: the bearing kinematics (BPFI, BPFO, 2·BSF, FTF of the
6205: the CWRU data centre's published factors) and the published diagnostic
signatures of localized faults (Randall & Antoni 2011, MSSP 25, §2: an
inner-race fault modulated at the shaft speed, a ball fault at the cage speed;
an outer-race fault strongest in the load zone), read by a plain envelope
analysis written here: band-pass above 1 kHz, Hilbert envelope, FFT. The
signal is the drive-end accelerometer channel of ``recipes/cwru.toml`` (housing
motion through the transfer path, with the sensor's noise floor and the
broadband background).
"""
from functools import lru_cache

import numpy as np
import pytest
import scipy.signal as ss

import faultgen
from faultgen.model.kinematics import machine_frequencies

CHANNEL = "de_acc_g"
SHORT = {"simulation.duration_s": 2.0}


@lru_cache(maxsize=None)
def run(**sets):
    r = faultgen.load_recipe("cwru", {**SHORT, **sets})
    s = faultgen.simulate(r)
    return s.channels[CHANNEL].astype(float), s.fs_hz, machine_frequencies(r)["bearings"]["DE"]


def envelope_spectrum(x, fs, lo_hz=1000.0, segment_s=0.5):
    """Amplitude spectrum of the Hilbert envelope of the band above ``lo_hz``, averaged over
    segments (Welch, Hann, 50 % overlap) so that a noise floor does not scatter, relative to its
    median over 5–500 Hz."""
    sos = ss.butter(4, [lo_hz, 0.45 * fs], btype="band", fs=fs, output="sos")
    e = np.abs(ss.hilbert(ss.sosfiltfilt(sos, x)))
    f, p = ss.welch(e - e.mean(), fs, nperseg=int(segment_s * fs))
    a = np.sqrt(p)
    floor = np.median(a[(f > 5.0) & (f < 500.0)])
    return f, a / floor


def peak(f, a, f0, rel=0.02):
    return a[(f > f0 * (1 - rel)) & (f < f0 * (1 + rel))].max()


def kurtosis(x):
    x = x - x.mean()
    return float((x ** 4).mean() / (x ** 2).mean() ** 2)


@pytest.mark.slow
@pytest.mark.parametrize("fault, line, side", [("inner", "ball_pass_inner_hz", "shaft_hz"),
                                                ("outer", "ball_pass_outer_hz", None),
                                                ("ball", "2bsf", "cage_hz")])
def test_envelope_line_of_each_fault_and_none_in_the_healthy_run(fault, line, side):
    """A 0.021 in (0.53 mm) spall, CWRU's largest SKF size, against the healthy run of the same rig."""
    x, fs, m = run(**{"fault.type": fault, "fault.size_m": 5.334e-4})
    x0, _, _ = run(**{"fault.type": "none"})
    f0 = 2 * m["ball_spin_hz"] if line == "2bsf" else m[line]
    f, a = envelope_spectrum(x, fs)
    f_h, a_h = envelope_spectrum(x0, fs)
    assert peak(f, a, f0) >= 10.0
    assert peak(f_h, a_h, f0) < 2.0
    if side is not None:  # the modulation of the published signature: BPFI ± fr, 2 BSF ± FTF
        for sign in (-1, 1):
            assert peak(f, a, f0 + sign * m[side], rel=0.01) >= 3.0


#: the rotor located by a force on the shaft instead of the wave washer's preload through both bearings:
#: the DE bearing is then loaded radially only (4 of its 9 balls, below the shaft)
RADIAL_ONLY = {"loads.wave_spring.acts_on": "shaft", "loads.wave_spring.force_n": (0.0, 0.0, 30.0),
               "bearings.FE.housing_stiffness_n_m": (3e8, 3e8, 1e9)}


@pytest.mark.slow
def test_outer_race_fault_is_stronger_in_the_load_zone():
    """Harris & Kotzalas: under a radial load only the balls of the load zone carry load, so a defect
    at 12 o'clock (180 deg from the load) is barely struck; an axial preload loads every ball, so the
    same defect is struck on every pass and the load-zone contrast shrinks."""
    def bpfo_line(position_deg, **sets):
        x, fs, m = run(**{"fault.type": "outer", "fault.position_deg": position_deg, **sets})
        return peak(*envelope_spectrum(x, fs), m["ball_pass_outer_hz"])

    radial6, radial12 = bpfo_line(0.0, **RADIAL_ONLY), bpfo_line(180.0, **RADIAL_ONLY)
    pre6, pre12 = bpfo_line(0.0), bpfo_line(180.0)
    assert radial6 > 2.0 * radial12
    assert pre12 >= 10.0                         # the preloaded ball at 12 o'clock strikes the defect
    assert pre6 / pre12 < radial6 / radial12


@pytest.mark.slow
def test_impact_interval_is_one_over_bpfo_within_the_slip():
    """Autocorrelation of the squared envelope: its first peak after zero lag sits at 1/BPFO·(1 + s)."""
    x, fs, m = run(**{"fault.type": "outer", "bearings.DE.ball_jitter_fraction": 0.0})
    sos = ss.butter(4, [1000.0, 0.45 * fs], btype="band", fs=fs, output="sos")
    e = np.abs(ss.hilbert(ss.sosfiltfilt(sos, x))) ** 2
    e -= e.mean()
    ac = ss.correlate(e, e, mode="full", method="fft")[len(e) - 1:]
    expected = 1.0 / (m["ball_pass_outer_hz"] * (1 - 0.01))  # cwru.toml: 1 % cage slip
    lo, hi = int(0.5 * expected * fs), int(1.5 * expected * fs)
    lag = (lo + np.argmax(ac[lo:hi])) / fs
    assert lag == pytest.approx(expected, abs=1.5 / fs)
    assert abs(lag - 1.0 / m["ball_pass_outer_hz"]) > 0.5 / fs  # the slip is seen: not the no-slip interval


def test_a_speed_reading_error_moves_the_searched_kinematics_not_the_dynamics():
    """The features search the lines of the speed a user reads; the machine turns at its own speed.

    Reference: the CWRU data centre's 6205 factor BPFO = 3.5848 fr (Z/2 (1 - d/D), d = 0.3126 in,
    D = 1.537 in); a reading error e gives 3.5848 fr (1 + e) in the metadata the features read,
    while the simulated signal, the physics, is that of fr.
    """
    sets = {"fault.type": "outer", "simulation.duration_s": 0.1}
    exact = faultgen.simulate(faultgen.load_recipe("cwru", sets))
    read = faultgen.simulate(faultgen.load_recipe("cwru", {**sets, "operating.speed_reading_error_fraction": 0.004}))
    for name, x in exact.channels.items():
        np.testing.assert_array_equal(read.channels[name], x, err_msg=name)
    fr = faultgen.load_recipe("cwru")["operating.input_speed_hz"]
    de_exact, de_read = exact.metadata["machine"]["bearings"]["DE"], read.metadata["machine"]["bearings"]["DE"]
    assert de_exact["ball_pass_outer_hz"] == pytest.approx(3.5848 * fr, rel=1e-4)
    assert de_read["ball_pass_outer_hz"] == pytest.approx(3.5848 * fr * 1.004, rel=1e-4)
    assert read.metadata["machine"]["input_shaft_hz"] == pytest.approx(fr * 1.004, rel=1e-12)
    f_exact, f_read = faultgen.extract_features(exact), faultgen.extract_features(read)
    assert f_exact.keys() == f_read.keys()
    assert any(f_exact[k] != f_read[k] for k in f_exact if "__diag__outer" in k)


@pytest.mark.slow
def test_kurtosis_and_line_grow_with_the_spall_size():
    healthy = kurtosis(run(**{"fault.type": "none"})[0])
    assert healthy == pytest.approx(3.0, abs=0.3)
    small, fs, m = run(**{"fault.type": "inner", "fault.size_m": 1.778e-4})
    large, _, _ = run(**{"fault.type": "inner", "fault.size_m": 5.334e-4})
    assert kurtosis(large) > kurtosis(small) > healthy + 1.0  # impacts rise out of the machine's background
    bpfi = m["ball_pass_inner_hz"]
    assert peak(*envelope_spectrum(large, fs), bpfi) > peak(*envelope_spectrum(small, fs), bpfi)


def test_a_deeper_spall_than_the_ball_can_drop_changes_nothing():
    """The ball drops at most R − √(R² − L²/4) into a pit of length L (CWRU's 0.18 mm pit: ~1 µm), far
    less than its 0.28 mm depth: a 1.27 mm deep pit gives the same signal to the last bit."""
    a = run(**{"fault.type": "inner", "simulation.duration_s": 0.1})[0]
    b = run(**{"fault.type": "inner", "fault.depth_m": 1.27e-3, "simulation.duration_s": 0.1})[0]
    assert np.array_equal(a, b)
    c = run(**{"fault.type": "inner", "fault.depth_m": 2e-7, "simulation.duration_s": 0.1})[0]
    assert not np.array_equal(a, c)  # a depth below the drop limit does change the signal


@pytest.mark.parametrize("sets, message", [
    ({"fault.type": "inner", "fault.size_m": 0.2}, "fault.size_m = 0.2"),
    ({"fault.type": "ball", "fault.size_m": 0.03}, "fault.size_m = 0.03"),
    ({"fault.type": "inner", "fault.depth_m": -1e-5}, "fault.depth_m = -1e-05"),
    ({"fault.type": "ball", "fault.ball_index": 9}, "fault.ball_index = 9"),
    ({"fault.type": "outer", "fault.position_deg": 360.0}, "fault.position_deg = 360.0"),
    ({"fault.type": "inner", "fault.order": 9}, "fault.order = 9"),
    ({"fault.type": "inner", "fault.kind": "waviness"}, "fault.size_m = 0.0001778"),
])
def test_bad_spall_input_is_one_line(sets, message):
    with pytest.raises(faultgen.InputError) as info:
        faultgen.load_recipe("cwru", sets)
    text = str(info.value)
    assert message in text and "\n" not in text


def test_a_step_newton_cannot_finish_is_retried_as_sub_steps():
    """With 2 Newton iterations allowed, the steps of a 0.53 mm outer-race spall that need more are
    retried as sub-steps (counted in the solver statistics) instead of failing the run, and the
    signal agrees with the fully converged one; without the retry the run fails, naming the step."""
    sets = {"fault.type": "outer", "fault.size_m": 5.334e-4, "simulation.duration_s": 0.3}
    ref = faultgen.simulate(faultgen.load_recipe("cwru", sets))
    hard = faultgen.simulate(faultgen.load_recipe("cwru", {**sets, "simulation.max_newton_iterations": 2}))
    info = hard.metadata["solver"]
    assert info["retried_steps"] > 0 and info["substeps"] == 8 * info["retried_steps"]
    assert ref.metadata["solver"]["retried_steps"] == 0
    a, b = ref.channels[CHANNEL].astype(float), hard.channels[CHANNEL].astype(float)
    assert np.std(a - b) < 0.02 * np.std(a)
    with pytest.raises(faultgen.SimulationError, match="Newton did not converge at step"):
        faultgen.simulate(faultgen.load_recipe("cwru", {**sets, "simulation.max_newton_iterations": 2,
                                                         "simulation.retry_substeps": 0}))


def test_the_data_card_reports_failures_and_retries_by_label(tmp_path):
    from faultgen.dataset import generate, load_dataset

    path = tmp_path / "r.toml"
    path.write_text('base = "cwru"\n[simulation]\nduration_s = 0.05\nmax_newton_iterations = 2\n'
                    '[sampling]\nmethod = "grid"\n[sampling.space]\n"fault.type" = ["none", "outer"]\n'
                    '"fault.size_m" = {outer = [5.334e-4]}\n')
    generate(faultgen.load_recipe(path), tmp_path / "ds", jobs=1, quiet=True)
    ds = load_dataset(tmp_path / "ds")
    scen = ds.scenarios.set_index("fault_type")
    assert scen.loc["outer", "retried_steps"] > 0
    card = (tmp_path / "ds" / "README.md").read_text()
    assert "integrated with sub-steps (Newton retried a\n  step, column `retried_steps`) outer 1" in card
