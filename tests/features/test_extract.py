"""extract_features: the label cannot reach the features, stable columns, physics end to end."""
import math
import re

import numpy as np
import pytest

from faultgen.errors import InputError
from faultgen.features import FeatureConfig, extract_features, feature_names, features_report
from faultgen.signals import Signals, channel_names

FS = 10_000.0
N = 2 ** 15


class LabelTrap(dict):
    """Metadata that fails the test if anything but ``machine`` is read."""

    def _check(self, key):
        if key != "machine":
            raise AssertionError(f"feature extraction read metadata[{key!r}]")

    def __getitem__(self, key):
        self._check(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        self._check(key)
        return super().get(key, default)

    def __iter__(self):
        raise AssertionError("feature extraction iterated over the metadata")

    def items(self):
        raise AssertionError("feature extraction iterated over the metadata")

    keys = values = items


def labelled_metadata(machine, fault_type):
    return {
        "machine": machine,
        "scenario": {"fault_type": fault_type, "fault_bearing": "B1", "fault_order": 9},
        "fault_lines": {"radial_hz": [97.86], "axial_hz": []},
        "recipe": {"fault": {"type": fault_type, "bearing": "B1", "order": 9,
                             "amplitude_m": 2e-6}},
    }


def test_only_channels_fs_and_machine_are_read(machine, mk_run):
    meta = LabelTrap(labelled_metadata(machine, "inner"))
    run = mk_run(machine, n=N, metadata=meta)
    extract_features(run)            # raises through the trap if a label key is read


def test_label_cannot_change_the_features(machine, mk_run):
    rows = []
    for meta in (labelled_metadata(machine, "inner"), labelled_metadata(machine, "ball"),
                 {"machine": machine}):
        rows.append(extract_features(mk_run(machine, n=N, seed=4, metadata=meta)))
    for r in rows[1:]:
        assert list(r) == list(rows[0])
        np.testing.assert_array_equal(np.array(list(r.values())), np.array(list(rows[0].values())))


def fault_extra(kind, t_amp=1e-3):
    """A line at a fault frequency on the B1 channels (synthetic stand-ins for three runs)."""
    f = {"none": None, "inner": 97.8561, "outer": 82.1439, "ball": 106.7214}[kind]
    if f is None:
        return None
    return {n: (lambda t, f=f: t_amp * np.sin(2 * np.pi * f * t)) for n in channel_names(("B1",))}


def test_same_columns_whatever_the_fault_and_speed(mk_machine, mk_run):
    names = None
    for kind in ("none", "inner", "outer", "ball"):
        for speed in (15.0, 20.0, 33.3):
            m = mk_machine(speed)
            row = extract_features(mk_run(m, n=N, extra=fault_extra(kind)))
            if names is None:
                names = list(row)
                assert names == feature_names(channel_names(), m)
            assert list(row) == names


def test_column_names_are_sql_identifiers_and_count(machine, mk_run):
    row = extract_features(mk_run(machine, n=N))
    assert len(row) == 3380 == 20 * 169          # default subset of the 32 channels
    pat = re.compile(r"^[a-z][a-z0-9_]*$")
    assert all(pat.match(k) for k in row)
    assert len(set(row)) == len(row)
    assert all(isinstance(v, float) for v in row.values())
    assert not any(math.isnan(v) for v in row.values())          # nothing above Nyquist here
    for example in ("b1_ax_m_s2__spec__bpfi_in__amp_m_s2", "b1_ax_m_s2__env__bpfi_in__snr_db",
                    "b1_ax_m_s2__rms_m_s2", "b3_radial_force_n__spec__fc_out__amp_n",
                    "b2_ay_m_s2__sb__inner_l09_in__db_re_feng", "b4_axial_force_n__kurtosis",
                    "b1_az_m_s2__ordspec__o22p6_32__rms_m_s2", "b1_az_m_s2__envband__sk"):
        assert example in row, example


def test_duckdb_reads_the_columns_unquoted(machine, mk_run):
    duckdb = pytest.importorskip("duckdb")
    pd = pytest.importorskip("pandas")
    row = extract_features(mk_run(machine, n=N), FeatureConfig(channels=("b1_ax_m_s2",)))
    frame = pd.DataFrame([row])
    con = duckdb.connect()
    con.register("features", frame)
    got = con.execute("SELECT b1_ax_m_s2__spec__bpfi_in__snr_db, b1_ax_m_s2__rms_m_s2 "
                      "FROM features").fetchone()
    assert got == pytest.approx((row["b1_ax_m_s2__spec__bpfi_in__snr_db"], row["b1_ax_m_s2__rms_m_s2"]))


def test_nan_only_above_nyquist(machine, mk_run):
    fs = 1000.0                                   # Nyquist 500 Hz < Feng = 520 Hz
    row = extract_features(mk_run(machine, fs_hz=fs, n=2 ** 13),
                           FeatureConfig(channels=("b1_ax_m_s2",)))
    from faultgen.features.lines import channel_lines
    lines = {ln.name: abs(ln.frequency_hz) for ln in channel_lines(machine, "B1").spectrum}
    for name, f in lines.items():
        v = row[f"b1_ax_m_s2__spec__{name}__amp_m_s2"]
        assert math.isnan(v) == (f > fs / 2), name
    nan_keys = {k for k, v in row.items() if math.isnan(v)}
    assert all("__spec__" in k or "__sb__" in k or "__ordspec__" in k or "__ordenv__" in k
               for k in nan_keys)
    assert "b1_ax_m_s2__ordspec__o22p6_32__rms_m_s2" in nan_keys     # 452-640 Hz
    assert not math.isnan(row["b1_ax_m_s2__ordspec__o16_22p6__rms_m_s2"])  # 320-452 Hz


def test_a_fault_line_reads_its_amplitude_and_stands_out(machine, mk_run):
    """A sine of amplitude a at the inner l = 9 line (97.856 Hz, between bins) reads a."""
    a = 2e-3
    fs, n = FS, 2 ** 16
    extra = {"b1_ax_m_s2": lambda t: a * np.sin(2 * np.pi * 97.8561 * t)}
    row = extract_features(mk_run(machine, fs_hz=fs, n=n, sigma=1e-3, extra=extra),
                           FeatureConfig(channels=("b1_ax_m_s2", "b2_ax_m_s2")))
    assert row["b1_ax_m_s2__spec__inner_l09_r1_in__amp_m_s2"] == pytest.approx(a, rel=0.02)
    # noise floor s**2 * 3 / N: expected snr 10 log10(a**2 N / (6 s**2)) = 34.4 dB
    assert row["b1_ax_m_s2__spec__inner_l09_r1_in__snr_db"] == pytest.approx(
        10 * math.log10(a ** 2 * n / (6 * 1e-6)), abs=1.5)
    assert row["b2_ax_m_s2__spec__inner_l09_r1_in__snr_db"] < 12
    assert row["b1_ax_m_s2__spec__ball_l02_r1_in__snr_db"] < 12       # 98.51 Hz, 0.65 Hz away


def test_mesh_modulation_reaches_envelope_and_sidebands(machine, mk_run):
    """Feng carrier amplitude-modulated at the inner l = 9 line, in noise (no impulses):
    the envelope is taken around the mesh, its line reads a m; sidebands m**2 / 2."""
    a, mod, fd = 1e-2, 0.2, 97.8561
    extra = {"b1_radial_force_n": lambda t: a * (1 + mod * np.cos(2 * np.pi * fd * t))
             * np.cos(2 * np.pi * 520.0 * t)}
    row = extract_features(mk_run(machine, n=2 ** 16, sigma=1e-4, extra=extra),
                           FeatureConfig(channels=("b1_radial_force_n",)))
    p = "b1_radial_force_n"
    assert row[f"{p}__envband__lo_hz"] < 520 - fd and row[f"{p}__envband__hi_hz"] > 520 + fd
    assert row[f"{p}__env__inner_l09_r1_in__amp_n"] == pytest.approx(a * mod, rel=0.01)
    assert 10 ** (row[f"{p}__sb__inner_l09_in__db_re_feng"] / 10) == pytest.approx(mod ** 2 / 2, rel=0.02)
    assert row[f"{p}__spec__feng_p_inner_l09_r1_in__amp_n"] == pytest.approx(a * mod / 2, rel=0.01)
    assert row[f"{p}__spec__feng__amp_n"] == pytest.approx(a, rel=0.01)


def test_time_statistics_in_the_row(machine):
    a = 0.5
    n = 20_000
    t = np.arange(n) / FS
    run = Signals({"b1_ax_m_s2": a * np.sin(2 * np.pi * 250.0 * t)}, FS, {"machine": machine})
    row = extract_features(run)
    assert row["b1_ax_m_s2__rms_m_s2"] == pytest.approx(a / math.sqrt(2), rel=1e-6)
    assert row["b1_ax_m_s2__crest_factor"] == pytest.approx(math.sqrt(2), rel=1e-6)
    assert row["b1_ax_m_s2__kurtosis"] == pytest.approx(1.5, rel=1e-6)


def test_channel_selection(machine, mk_run):
    run = mk_run(machine, n=2 ** 12)
    full = extract_features(run, FeatureConfig(quantities=None))
    assert len({k.split("__")[0] for k in full}) == 32
    one = extract_features(run, FeatureConfig(channels=("b3_x_m",)))
    assert {k.split("__")[0] for k in one} == {"b3_x_m"}
    assert "b3_x_m__spec__bpfi_out__amp_m" in one
    with pytest.raises(InputError, match="b9_x_m"):
        extract_features(run, FeatureConfig(channels=("b9_x_m",)))
    only_disp = Signals({"b1_x_m": np.zeros(4096)}, FS, {"machine": machine})
    with pytest.raises(InputError, match="quantities"):
        extract_features(only_disp)
    with pytest.raises(InputError, match="machine"):
        extract_features(Signals({"b1_ax_m_s2": np.ones(4096)}, FS, {}))


def test_external_channel_without_bearing_gets_both_shafts(machine):
    x = np.random.default_rng(0).standard_normal(8192)
    row = extract_features(Signals({"Accel 1": x}, FS, {"machine": machine}),
                           FeatureConfig(channels=("Accel 1",)))
    assert "accel_1__spec__bpfi_in__amp_au" in row
    assert "accel_1__spec__bpfi_out__amp_au" in row


def test_bad_input_is_refused(machine):
    with pytest.raises(InputError):
        extract_features(Signals({"b1_ax_m_s2": np.full(4096, np.nan)}, FS, {"machine": machine}))
    with pytest.raises(InputError):
        extract_features(Signals({"b1_ax_m_s2": np.ones(10)}, FS, {"machine": machine}))
    for bad in ({"tolerance_bins": 0.1}, {"envelope_band_hz": (5.0, 1.0)}, {"ball_orders": (0,)},
                {"waviness_harmonics": 0}, {"order_band_edges": (1.0, 0.5)}):
        with pytest.raises(InputError):
            FeatureConfig(**bad)


def test_fixed_envelope_band_and_options(machine, mk_run):
    run = mk_run(machine, n=2 ** 13)
    row = extract_features(run, FeatureConfig(channels=("b1_ax_m_s2",), envelope_band_hz=(1000.0, 2000.0)))
    assert row["b1_ax_m_s2__envband__lo_hz"] == 1000.0
    assert row["b1_ax_m_s2__envband__hi_hz"] == 2000.0
    lean = extract_features(run, FeatureConfig(channels=("b1_ax_m_s2",), mesh_sidebands=False))
    assert len(row) - len(lean) == 2 * 2 * 14          # feng_p/m of 14 rate lines, amp + snr


def test_report_lists_the_strongest_line(machine, mk_run):
    extra = {"b1_ax_m_s2": lambda t: 1e-2 * np.sin(2 * np.pi * 117.8561 * t)}
    row = extract_features(mk_run(machine, n=N, extra=extra), FeatureConfig(channels=("b1_ax_m_s2",)))
    text = features_report(row, top=3, machine=machine)
    spec_part = text.split("Strongest lines in the spectrum")[1].splitlines()
    assert "bpfi_in" in spec_part[2] and "117.856" in spec_part[2]
    assert text.startswith(f"{len(row)} features, 1 channels")


def test_order_bands_transfer_across_speeds(mk_machine):
    """Lines at fixed orders of the input shaft give the same order-band levels at any speed."""
    orders_amps = ((1.2, 0.3), (5.89, 0.2), (26.0, 1.0), (52.0, 0.4))
    rows = []
    for speed in (15.0, 30.0):
        t = np.arange(2 ** 16) / FS
        x = sum(a * np.sin(2 * np.pi * o * speed * t) for o, a in orders_amps)
        x = x * (1 + 0.5 * np.cos(2 * np.pi * 2.4 * speed * t))     # envelope line, order 2.4
        run = Signals({"b1_ax_m_s2": x}, FS, {"machine": mk_machine(speed)})
        rows.append(extract_features(run, FeatureConfig(envelope_band_hz=(0.0, FS / 2))))
    for key in rows[0]:
        if "__ordspec__" in key or "__ordenv__" in key:
            # bands holding a line agree to the percent; empty ones hold only window leakage
            assert rows[1][key] == pytest.approx(rows[0][key], rel=0.03, abs=1e-4), key
    # the 26th order (the mesh) (and its sidebands at 26 +- 2.4) sit in the 22.6-32 band
    assert rows[0]["b1_ax_m_s2__ordspec__o22p6_32__rms_m_s2"] == pytest.approx(
        math.sqrt(1.0 ** 2 + 0.25 * 2 * 0.5 ** 2) / math.sqrt(2), rel=0.02)


def test_slip_tolerance(machine, mk_run):
    """A bearing line 1 % off its kinematic value (slip) is found only with tolerance_pct."""
    a, f = 2e-3, 117.8561 * 0.99
    extra = {"b1_ax_m_s2": lambda t: a * np.sin(2 * np.pi * f * t)}
    run = mk_run(machine, n=2 ** 16, extra=extra)
    exact = extract_features(run, FeatureConfig(channels=("b1_ax_m_s2",)))
    slip = extract_features(run, FeatureConfig(channels=("b1_ax_m_s2",), tolerance_pct=1.5))
    key = "b1_ax_m_s2__spec__bpfi_in__amp_m_s2"
    assert exact[key] < 0.2 * a
    assert slip[key] == pytest.approx(a, rel=0.02)
    assert list(exact) == list(slip)
