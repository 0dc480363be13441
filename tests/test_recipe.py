"""Recipes: loading, defaults, overrides, and one clear line for every kind of bad value."""
import math
from pathlib import Path

import pytest

from faultgen.errors import InputError
from faultgen.recipe import load_recipe, parse_override, recipe_from_dict

RECIPES = Path(__file__).resolve().parents[1] / "recipes"  # any working directory


def test_shipped_recipes_load_and_resolve_every_key():
    for path in (RECIPES / "paper.toml", RECIPES / "unity.toml"):
        r = load_recipe(path)
        assert r["meshes.mesh.teeth"] in ((26, 157), (18, 18))
        assert r["simulation.damping_ratio"] == 0.02
        assert r["noise.snr_db"] == math.inf  # default: no noise
    assert load_recipe(RECIPES / "paper.toml")["bearings.B1.contact_angle_deg"] == 10.2


def test_recipe_is_immutable_and_overrides_make_a_new_one():
    r = load_recipe(RECIPES / "unity.toml")
    with pytest.raises((TypeError, AttributeError)):
        r.data["fault"]["type"] = "inner"
    r2 = r.with_overrides({"fault.type": "inner", "fault.order": 9})
    assert r["fault.type"] == "none" and r2["fault.type"] == "inner" and r2["fault.order"] == 9
    assert r.system_fingerprint() == r2.system_fingerprint()  # a fault does not change the System
    assert r.system_fingerprint() != r.with_overrides({"operating.input_torque_nm": 100.0}).system_fingerprint()


@pytest.mark.parametrize("text, key, value", [
    ("fault.type=inner", "fault.type", "inner"),
    ("fault.order=9", "fault.order", 9),
    ("operating.input_speed_hz=25.5", "operating.input_speed_hz", 25.5),
    ("meshes.mesh.teeth=[18, 18]", "meshes.mesh.teeth", [18, 18]),
    ('fault.bearing="B3"', "fault.bearing", "B3"),
    ("simulation.static_correction=false", "simulation.static_correction", False),
])
def test_override_syntax(text, key, value):
    assert parse_override(text) == (key, value)


@pytest.mark.parametrize("e", [-0.05, 0.0, 0.05])
def test_speed_reading_error_bounds_are_accepted(e):
    r = load_recipe(RECIPES / "unity.toml", [f"operating.speed_reading_error_fraction={e}"])
    assert r["operating.speed_reading_error_fraction"] == e


def test_machine_frequencies_at_a_read_speed_beyond_the_recipe_bound():
    """The read speed is not a recipe value: 500 Hz (the bound) read 1 % high is 505 Hz of kinematics."""
    from faultgen.model.kinematics import machine_frequencies, machine_metadata

    r = load_recipe(RECIPES / "unity.toml", ["operating.input_speed_hz=500", "operating.speed_reading_error_fraction=0.01"])
    assert machine_metadata(r)["machine"]["input_shaft_hz"] == pytest.approx(505.0, rel=1e-12)
    assert machine_frequencies(r)["input_shaft_hz"] == 500.0
    with pytest.raises(InputError, match="input_speed_hz = -1.0"):
        machine_frequencies(r, -1.0)


def test_overrides_apply():
    r = load_recipe(RECIPES / "unity.toml", ["fault.type=outer", "fault.order=11", "operating.input_speed_hz=25"])
    assert (r["fault.type"], r["fault.order"], r["operating.input_speed_hz"]) == ("outer", 11, 25.0)


BAD = [
    ({"fault": {"order": 0}}, "fault.order = 0"),
    ({"fault": {"order": 9.5}}, "fault.order = 9.5"),
    ({"fault": {"type": "crack"}}, 'fault.type = "crack"'),
    ({"fault": {"bearing": "B5"}}, 'fault.bearing = "B5"'),
    ({"fault": {"amplitude_m": -1e-6}}, "fault.amplitude_m = -1e-06"),
    ({"fault": {"amplitude_m": 1e-4}}, "clearance"),  # not small against d0 = 0.444 mm
    ({"operating": {"input_speed_hz": 0.0}}, "operating.input_speed_hz = 0.0"),
    ({"operating": {"input_speed_hz": -20.0}}, "operating.input_speed_hz = -20.0"),
    ({"operating": {"input_speed_hz": "fast"}}, 'operating.input_speed_hz = "fast"'),
    ({"operating": {"speed_reading_error_fraction": 0.1}}, "operating.speed_reading_error_fraction = 0.1"),
    ({"operating": {"speed_reading_error_fraction": -0.06}}, "operating.speed_reading_error_fraction = -0.06"),
    ({"shafts": {"length_m": -0.85}}, "shafts.length_m = -0.85"),
    ({"shafts": {"input_diameter_m": 0.0}}, "shafts.input_diameter_m = 0.0"),
    ({"shafts": {"gear_position_m": 1.2}}, "shafts.gear_position_m = 1.2"),
    ({"shafts": {"input_bearing_positions_m": [0.5, 0.2]}}, "shafts.input_bearing_positions_m"),
    ({"bearing": {"ball_count": 2}}, "bearing.ball_count = 2"),
    ({"bearing": {"inner_groove_radius_m": 5e-3}}, "bearing.inner_groove_radius_m"),  # < Db/2
    ({"bearing": {"arrangement": "tandem"}}, 'bearing.arrangement = "tandem"'),
    ({"gear": {"teeth": [26]}}, "gear.teeth = [26]"),
    ({"gear": {"teeth": [3, 157]}}, "gear.teeth = [3, 157]"),
    ({"gear": {"mesh_stiffness_n_m": "guess"}}, 'gear.mesh_stiffness_n_m = "guess"'),
    ({"simulation": {"fs_hz": 10.0}}, "simulation.fs_hz = 10.0"),
    ({"simulation": {"bearing_model": "rigid"}}, 'simulation.bearing_model = "rigid"'),
    ({"simulation": {"damping_ratio": float("nan")}}, "simulation.damping_ratio"),
    ({"simulation": {"mode_cutoff_hz": 1000.0}}, "simulation.mode_cutoff_hz = 1000.0"),
    ({"noise": {"snr_db": -50.0}}, "noise.snr_db = -50.0"),
    ({"noise": {"acceleration_density_m_s2_rthz": -1e-4}}, "noise.acceleration_density_m_s2_rthz = -0.0001"),
    ({"noise": {"force_density_n_rthz": "high"}}, 'noise.force_density_n_rthz = "high"'),
    ({"noise": {"snr_db": 30.0, "displacement_density_m_rthz": 1e-8}}, "noise.snr_db = 30.0"),  # two modes
    ({"simulation": {"settle_s": "long"}}, 'simulation.settle_s = "long"'),
    ({"simulation": {"settle_s": -0.1}}, "simulation.settle_s = -0.1"),
    ({"simulation": {"bearing_model": "spring"}, "fault": {"type": "outer"}}, 'fault.type = "outer"'),
]


@pytest.mark.parametrize("raw, needle", BAD, ids=[b[1] for b in BAD])
def test_bad_values_are_refused_with_one_line_naming_key_value_and_allowed(raw, needle):
    with pytest.raises(InputError) as exc:
        recipe_from_dict(raw)
    msg = str(exc.value)
    assert "\n" not in msg
    assert needle in msg
    assert "allowed" in msg


def test_unknown_keys_and_sections_suggest_the_closest():
    with pytest.raises(InputError, match=r"unknown key fault\.ordr \(did you mean 'order'\?\)"):
        recipe_from_dict({"fault": {"ordr": 9}})
    with pytest.raises(InputError, match=r"unknown section \[faults\] \(did you mean 'fault'\?\)"):
        recipe_from_dict({"faults": {"order": 9}})


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_recipe(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[fault\ntype = 'inner'\n")
    with pytest.raises(InputError, match="invalid TOML"):
        load_recipe(bad)


def test_override_of_unknown_key_is_refused():
    with pytest.raises(InputError, match="unknown key operating.speed_hz"):
        load_recipe(RECIPES / "unity.toml", ["operating.speed_hz=20"])
    with pytest.raises(InputError, match="section.key=value"):
        load_recipe(RECIPES / "unity.toml", ["fault"])


def test_explicit_wheel_body_properties():
    from faultgen.model.disk import solid_disk_inertia
    from faultgen.model.system import assemble

    base = load_recipe(RECIPES / "unity.toml")
    m, ip, id_ = solid_disk_inertia(base["meshes.mesh.teeth"][1] * 4e-3 / 2 / math.cos(math.radians(32.1467)), 0.04)
    explicit = base.with_overrides({"meshes.mesh.gear_mass_kg": 2 * m, "meshes.mesh.gear_polar_inertia_kg_m2": 2 * ip,
                                    "meshes.mesh.gear_diametral_inertia_kg_m2": 2 * id_})
    a, b = assemble(base), assemble(explicit)
    node = a.gear_node
    assert b.mass[6 * node, 6 * node] - a.mass[6 * node, 6 * node] == pytest.approx(m, rel=1e-3)
    with pytest.raises(InputError, match="give all of"):
        base.with_overrides({"meshes.mesh.gear_mass_kg": 3.0})
    with pytest.raises(InputError, match="Ip <= 2 Id"):
        base.with_overrides({"meshes.mesh.gear_mass_kg": 3.0, "meshes.mesh.gear_polar_inertia_kg_m2": 1.0,
                             "meshes.mesh.gear_diametral_inertia_kg_m2": 0.1})
