"""Characteristic lines of the machine: values against closed-form kinematics and the waviness
table (docs/model.md §2, §5), stable names."""
import math

import pytest

from faultgen.errors import InputError
from faultgen.features.lines import bearing_of_channel, channel_lines


def by_name(lines):
    return {ln.name: ln.frequency_hz for ln in lines}


def test_input_bearing_lines_match_physics_tables(machine):
    cl = channel_lines(machine, "B1")
    f = by_name(cl.rate)
    # docs/model.md §2 table (fi = 20 Hz) and §5.3
    expected = {
        "f1x_in": 20.0, "f1x_out": 20 * 26 / 157, "fc_in": 8.2144, "fb_in": 53.361,
        "fb2x_in": 106.72, "bpfo_in": 82.144, "bpfi_in": 117.856,
        "inner_l09_r1_in": 97.86, "inner_l11_r1_in": 137.86,      # Z(fi - fc) -+ fi
        "ball_l02_r1_in": 98.51, "ball_l02_r3_in": 114.94,         # 2 fb -+ fc
        "ball_l04_r1_in": 205.23, "ball_l04_r2_in": 213.44, "ball_l04_r3_in": 221.66,
    }
    assert set(f) == set(expected)
    for name, hz in expected.items():
        assert f[name] == pytest.approx(hz, abs=0.006), name
    h = cl.hypotheses
    assert h["inner_l09_in"] == pytest.approx((97.86,), abs=0.006)
    assert h["inner_l10_in"] == pytest.approx((117.856,), abs=0.006)     # axial, = BPFI
    for l in ("09", "10", "11"):
        assert h[f"outer_l{l}_in"] == pytest.approx((82.144,), abs=0.006)  # Z fc
    assert h["ball_l02_in"] == pytest.approx((98.51, 106.72, 114.94), abs=0.006)
    assert h["bpfo_in"] == pytest.approx((82.144,), abs=0.006)
    spec = by_name(cl.spectrum)
    assert spec["feng"] == 520.0 and spec["feng2x"] == 1040.0
    assert spec["feng_p_bpfi_in"] == pytest.approx(520 + 117.856, abs=0.006)
    assert spec["feng_m_inner_l09_r1_in"] == pytest.approx(520 - 97.86, abs=0.006)
    assert len(cl.spectrum) == 2 + 3 * len(cl.rate)


def test_output_bearing_lines(machine):
    f = by_name(channel_lines(machine, "B3").rate)
    # docs/model.md §2 table, output shaft 3.3121 Hz
    for name, hz in {"fc_out": 1.3603, "fb_out": 8.8368, "fb2x_out": 17.674,
                     "bpfo_out": 13.603, "bpfi_out": 19.518}.items():
        assert f[name] == pytest.approx(hz, abs=0.001), name
    assert not any(n.endswith("_in") and n != "f1x_in" for n in f)


def test_waviness_lines_are_not_repeated_and_names_are_unique(machine):
    for b in ("B1", "B3"):
        cl = channel_lines(machine, b)
        names = [ln.name for ln in cl.spectrum]
        assert len(names) == len(set(names))
        bearing = [ln.frequency_hz for ln in cl.rate if not ln.name.startswith("f1x")]
        for i, x in enumerate(bearing):
            for y in bearing[i + 1:]:
                assert not math.isclose(x, y, rel_tol=1e-6)


def test_names_do_not_depend_on_speed_or_gear_ratio(mk_machine):
    ref = [ln.name for ln in channel_lines(mk_machine(20.0), "B2").spectrum]
    for m in (mk_machine(13.7), mk_machine(35.0), mk_machine(20.0, teeth=(18, 18))):
        assert [ln.name for ln in channel_lines(m, "B2").spectrum] == ref
        assert list(channel_lines(m, "B2").hypotheses) == list(channel_lines(mk_machine(), "B2").hypotheses)


def test_lines_scale_with_speed(mk_machine):
    a = by_name(channel_lines(mk_machine(20.0), "B1").spectrum)
    b = by_name(channel_lines(mk_machine(30.0), "B1").spectrum)
    for name in a:
        assert b[name] == pytest.approx(1.5 * a[name], rel=1e-9)


def test_options(machine):
    both = channel_lines(machine, "B1", other_shaft=True)
    names = {ln.name for ln in both.rate}
    assert {"bpfi_in", "bpfi_out", "fc_out"} <= names
    unknown = channel_lines(machine, None)
    assert {ln.name for ln in unknown.rate} == names
    harm = by_name(channel_lines(machine, "B1", harmonics=2).rate)
    assert any(v == pytest.approx(2 * 97.8561, abs=0.01) for v in harm.values())
    few = channel_lines(machine, "B1", inner_orders=(5,), outer_orders=(), ball_orders=(3,))
    assert set(few.hypotheses) == {"bpfo_in"}          # l = 5 and odd ball orders excite nothing


def test_bearing_of_channel():
    assert bearing_of_channel("b3_radial_force_n") == "B3"
    assert bearing_of_channel("acc_1") is None


def test_missing_machine_entries_are_input_errors(machine):
    with pytest.raises(InputError):
        channel_lines({}, "B1")
    bad = dict(machine, bearings={"B1": {"shaft_hz": 20.0}})
    with pytest.raises(InputError, match="cage_hz"):
        channel_lines(bad, "B1")
