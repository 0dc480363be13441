"""The scenario sampler: grid products, random and Latin-hypercube draws, seeds, validation."""
import math
from collections import Counter

import numpy as np
import pytest

from faultgen.dataset.sampler import param_column, plan_scenarios, sample_scenarios
from faultgen.errors import InputError
from faultgen.recipe import recipe_from_dict

DEPENDENT_ORDERS = {"inner": [9, 10, 11], "outer": [9, 10, 11], "ball": [2, 4]}


def make(method="grid", space=None, scenarios=0, seed=7, **sections):
    raw = {"sampling": {"method": method, "scenarios": scenarios, "seed": seed, "space": space or {}}}
    raw.update(sections)
    return recipe_from_dict(raw)


# --------------------------------------------------------------------------- grid
def test_grid_is_the_product_with_dependent_choices_and_healthy_collapsed():
    # none: 2 speeds x 2 snr; inner/outer: 3 orders x 2 speeds x 2 snr; ball: 2 orders x ...
    r = make("grid", {"fault.type": ["none", "inner", "outer", "ball"], "fault.order": DEPENDENT_ORDERS,
                      "operating.input_speed_hz": [20.0, 30.0], "noise.snr_db": [10.0, 30.0]})
    sc = sample_scenarios(r)
    assert len(sc) == 4 * (1 + 3 + 3 + 2)
    combos = Counter((s.params["fault.type"], s.params["fault.order"]) for s in sc)
    assert combos[("none", None)] == 4
    assert all(combos[("inner", l)] == 4 for l in (9, 10, 11))
    assert all(combos[("ball", l)] == 4 for l in (2, 4)) and ("ball", 9) not in combos
    # the full product: every (type, order, speed, snr) exactly once
    keys = {(s.params["fault.type"], s.params["fault.order"], s.params["operating.input_speed_hz"],
             s.params["noise.snr_db"]) for s in sc}
    assert len(keys) == len(sc)
    assert [s.scenario_id for s in sc] == list(range(len(sc)))


def test_grid_range_points_linear_log_and_integer():
    r = make("grid", {"operating.input_speed_hz": {"min": 10.0, "max": 50.0, "num": 5},
                      "fault.amplitude_m": {"min": 1e-7, "max": 1e-5, "num": 3, "log": True},
                      "fault.type": ["inner"]})
    sc = sample_scenarios(r)
    speeds = sorted({s.params["operating.input_speed_hz"] for s in sc})
    amps = sorted({s.params["fault.amplitude_m"] for s in sc})
    assert speeds == [10.0, 20.0, 30.0, 40.0, 50.0]
    assert amps == pytest.approx([1e-7, 1e-6, 1e-5], rel=1e-12)
    assert len(sc) == 15
    # integer key: rounded points, duplicates removed
    r = make("grid", {"fault.type": ["outer"], "fault.order": {"min": 1, "max": 3, "num": 5}})
    assert [s.params["fault.order"] for s in sample_scenarios(r)] == [1, 2, 3]


def test_empty_space_grid_is_one_scenario_random_gives_replicates():
    assert len(sample_scenarios(make("grid"))) == 1
    sc = sample_scenarios(make("random", scenarios=5, fault={"type": "inner", "order": 9}))
    assert len(sc) == 5 and len({s.seed for s in sc}) == 5
    assert all(0 <= s.params["fault.phase_rad"] < 2 * math.pi for s in sc)


# --------------------------------------------------------------------------- random and lhs
SPACE = {"fault.type": ["none", "inner", "outer", "ball"], "fault.order": DEPENDENT_ORDERS,
         "fault.amplitude_m": {"min": 1e-6, "max": 5e-6, "log": True},
         "operating.input_speed_hz": {"min": 15.0, "max": 35.0},
         "noise.snr_db": [30.0, 10.0]}


def test_lhs_balances_every_key_exactly():
    n = 40
    sc = sample_scenarios(make("lhs", SPACE, scenarios=n))
    types = Counter(s.params["fault.type"] for s in sc)
    assert types == {"none": 10, "inner": 10, "outer": 10, "ball": 10}
    assert Counter(s.params["noise.snr_db"] for s in sc) == {30.0: 20, 10.0: 20}
    # Latin hypercube: exactly one speed in each of the n strata of [15, 35)
    speeds = np.array([s.params["operating.input_speed_hz"] for s in sc])
    strata = np.floor((speeds - 15.0) / 20.0 * n).astype(int)
    assert sorted(strata) == list(range(n))


def test_random_draws_lie_in_their_ranges_and_follow_the_fault_type():
    sc = sample_scenarios(make("random", SPACE, scenarios=400))
    for s in sc:
        p = s.params
        assert 15.0 <= p["operating.input_speed_hz"] <= 35.0
        if p["fault.type"] == "none":
            assert p["fault.order"] is None and p["fault.amplitude_m"] is None and p["fault.phase_rad"] is None
            assert "fault.order" not in s.overrides
        else:
            assert 1e-6 <= p["fault.amplitude_m"] <= 5e-6
            assert p["fault.order"] in DEPENDENT_ORDERS[p["fault.type"]]
            assert 0.0 <= p["fault.phase_rad"] < 2 * math.pi
        assert s.overrides["simulation.seed"] == s.seed
    # log-uniform: the median amplitude is the geometric mean (sqrt(1e-6 * 5e-6) = 2.236e-6), not 3e-6
    amps = np.array([s.params["fault.amplitude_m"] for s in sc if s.params["fault.amplitude_m"]])
    assert np.median(amps) == pytest.approx(math.sqrt(5e-12), rel=0.12)
    # phases uniform on [0, 2 pi): mean near pi (sd of the mean ~ 0.1 for ~300 draws)
    phases = np.array([s.params["fault.phase_rad"] for s in sc if s.params["fault.phase_rad"] is not None])
    assert abs(phases.mean() - math.pi) < 0.4


def test_integer_range_draws_every_integer_equally_often():
    sc = sample_scenarios(make("lhs", {"fault.type": ["inner"], "fault.order": {"min": 8, "max": 11}},
                               scenarios=400))
    assert Counter(s.params["fault.order"] for s in sc) == {8: 100, 9: 100, 10: 100, 11: 100}


def test_discrete_range_in_random_draws_among_its_points():
    sc = sample_scenarios(make("random", {"operating.input_speed_hz": {"min": 15.0, "max": 35.0, "num": 5}},
                               scenarios=100))
    assert {s.params["operating.input_speed_hz"] for s in sc} == {15.0, 20.0, 25.0, 30.0, 35.0}


def test_seeds_derive_from_the_recipe_seed_and_the_index_only():
    a = sample_scenarios(make("random", SPACE, scenarios=30, seed=11))
    b = sample_scenarios(make("random", SPACE, scenarios=50, seed=11))
    c = sample_scenarios(make("random", SPACE, scenarios=30, seed=12))
    assert [s.seed for s in a] == [s.seed for s in b[:30]]
    assert [s.params for s in a] == [s.params for s in b[:30]]  # random: scenario i independent of n
    assert len({s.seed for s in b}) == 50
    assert all(0 <= s.seed < 2 ** 63 for s in b)
    assert not {s.seed for s in a} & {s.seed for s in c}
    # reference: numpy's SeedSequence(seed, spawn_key=(0, i, 1)), 64 bits shifted to 63
    ss = np.random.SeedSequence(11, spawn_key=(0, 3, 1))
    assert a[3].seed == int(ss.generate_state(1, np.uint64)[0]) >> 1


def test_space_key_order_does_not_matter():
    a = make("lhs", dict(SPACE), scenarios=20)
    b = make("lhs", dict(reversed(list(SPACE.items()))), scenarios=20)
    assert [s.overrides for s in sample_scenarios(a)] == [s.overrides for s in sample_scenarios(b)]


def test_space_can_fix_the_phase_and_axial_phase_is_drawn_with_axial_waviness():
    sc = sample_scenarios(make("random", {"fault.type": ["inner"], "fault.phase_rad": 0.5}, scenarios=3))
    assert all(s.overrides["fault.phase_rad"] == 0.5 for s in sc)
    sc = sample_scenarios(make("random", {"fault.type": ["outer"]}, scenarios=3,
                               fault={"axial_amplitude_m": 1e-6}))
    assert all(0 <= s.overrides["fault.axial_phase_rad"] < 2 * math.pi for s in sc)


def test_plan_gives_valid_scenario_recipes_and_param_columns():
    base, pairs = plan_scenarios(make("lhs", SPACE, scenarios=8))
    assert base["sampling.space"] == {}
    for s, r in pairs:
        assert r["simulation.seed"] == s.seed
        for k, v in s.params.items():
            if v is not None:
                assert r[k] == v
    assert param_column("fault.phase_rad") == "param__fault__phase_rad"


def test_a_combination_the_recipe_refuses_names_the_scenario():
    # an amplitude allowed against the default clearance but not against the sampled one
    space = {"fault.type": ["inner"], "fault.amplitude_m": [4e-5],
             "bearings.B1.inner_groove_radius_m": [6.4e-3]}
    with pytest.raises(InputError, match=r"scenario 0 .*fault.amplitude_m"):
        plan_scenarios(make("grid", space))


# --------------------------------------------------------------------------- validation
BAD = [
    ({"fault.oder": [9]}, "grid", 0, r"fault\.oder.*did you mean 'fault\.order'"),
    ({"fault.order": ["nine"]}, "grid", 0, r"fault\.order.*\"nine\".*integer"),
    ({"fault.order": [0]}, "grid", 0, r"fault\.order = 0: allowed an integer >= 1"),
    ({"noise.snr_db": []}, "grid", 0, r"noise\.snr_db.*non-empty list"),
    ({"operating.input_speed_hz": {"min": 35.0, "max": 15.0}}, "random", 5, r"input_speed_hz.*min <= max"),
    ({"fault.amplitude_m": {"min": 0.0, "max": 1e-6, "log": True}}, "random", 5, r"amplitude_m.*min > 0"),
    ({"operating.input_speed_hz": {"min": 15.0, "max": 35.0}}, "grid", 0, r"input_speed_hz.*num"),
    ({"operating.input_speed_hz": [20.0]}, "random", 0, r"sampling\.scenarios = 0.*>= 1"),
    ({"operating.input_speed_hz": [20.0]}, "lhs", 0, r"sampling\.scenarios = 0"),
    ({"fault.order": {"inner": [9], "outr": [9]}}, "grid", 0, r"'outr' is not a fault type.*'outer'"),
    ({"fault.order": {"bogus": [9]}}, "grid", 0, r"fault\.order.*neither"),
    ({"operating.input_speed_hz": {"min": 1.0, "max": 2.0, "step": 1}}, "grid", 0, r"unknown key 'step'"),
    ({"operating.input_speed_hz": [-5.0]}, "grid", 0, r"input_speed_hz = -5\.0: allowed a number in \(0, 500\]"),
    ({"fault.type": {"min": 1, "max": 2}}, "random", 3, r"fault\.type.*list of choices"),
    ({"simulation.seed": [1, 2]}, "grid", 0, r"simulation\.seed.*derived from sampling\.seed"),
    ({"sampling.seed": [1, 2]}, "grid", 0, r"cannot be sampled"),
    ({"fault.amplitude_m": {"min": 1e-6, "max": 1e-3}}, "random", 3, r"fault\.amplitude_m = 0\.001"),
    ({"fault.type": ["inner"], "fault.order": {"ball": [2]}}, "grid", 0, r"fault types that the scenarios take"),
]


@pytest.mark.parametrize("space, method, n, pattern", BAD)
def test_bad_spaces_are_refused_in_one_line(space, method, n, pattern):
    with pytest.raises(InputError, match=pattern) as info:
        make(method, space, scenarios=n)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith("sampling error:")


@pytest.mark.parametrize("d,n,seed", [(1, 1, 0), (5, 480, 2024), (3, 7, 11), (8, 1000, 2 ** 40)])
def test_latin_hypercube_is_scipys(d, n, seed):
    """The plan's hypercube is scipy.stats.qmc.LatinHypercube's, bit for bit (without importing
    scipy.stats in the generating process), and leaves its seed sequence as it was."""
    from scipy.stats import qmc

    from faultgen.dataset.sampler import latin_hypercube

    ss = np.random.SeedSequence(seed, spawn_key=(1,))
    mine = latin_hypercube(ss, d, n)
    assert ss.n_children_spawned == 0
    ref = qmc.LatinHypercube(d=d, rng=np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))).random(n)
    assert mine.shape == (n, d) and np.array_equal(mine, ref)
