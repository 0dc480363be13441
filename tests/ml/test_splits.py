"""Splits keep operating conditions apart; the rules of faultgen.ml.splits on synthetic tables."""
import numpy as np
import pandas as pd
import pytest

from faultgen.errors import InputError
from faultgen.ml.splits import levels, make_split, operating_groups


def frame(speeds, torques=None, snrs=None):
    n = len(speeds)
    return pd.DataFrame({"input_speed_hz": np.asarray(speeds, float),
                         "input_torque_nm": np.full(n, 300.0) if torques is None else np.asarray(torques, float),
                         "snr_db": np.full(n, 30.0) if snrs is None else np.asarray(snrs, float)})


def test_speed_split_on_a_grid_holds_out_every_third_interior_speed():
    speeds = np.repeat(np.arange(15.0, 35.1, 2.0), 4)  # recipes/quick.toml: 11 speeds 15..35 Hz
    sp = make_split(frame(speeds), "speed")
    (fold,) = sp.folds
    assert sorted(set(speeds[fold.test])) == [17.0, 23.0, 29.0]
    assert not set(speeds[fold.test]) & set(speeds[fold.train])
    assert len(fold.train) + len(fold.test) == len(speeds)
    assert not sp.optimistic
    assert sp.detail["test_speeds_hz"] == [17.0, 23.0, 29.0]


def test_speed_split_of_continuous_speeds_uses_equal_width_bins():
    rng = np.random.default_rng(0)
    speeds = np.concatenate([[10.0, 34.0], rng.uniform(10.0, 34.0, 500)])  # 12 bins of 2 Hz: [10,12), ...
    (fold,) = make_split(frame(speeds), "speed").folds
    bins = np.minimum(np.floor((speeds - 10.0) / 2.0).astype(int), 11)
    assert set(bins[fold.test]) == {1, 4, 7, 10}
    assert not set(bins[fold.test]) & set(bins[fold.train])


def test_speed_split_is_deterministic_and_refuses_too_few_speeds():
    speeds = np.repeat([14.0, 16.0, 18.0, 20.0], 3)
    a = make_split(frame(speeds), "speed").folds[0]
    b = make_split(frame(speeds[::-1].copy()), "speed").folds[0]
    assert np.array_equal(a.test, np.flatnonzero(speeds == 16.0))
    assert np.array_equal(b.test, np.flatnonzero(speeds[::-1] == 16.0))
    with pytest.raises(InputError, match="at least 3"):
        make_split(frame([20.0, 20.0, 25.0, 25.0]), "speed")


def test_group_split_never_shares_an_operating_condition():
    rng = np.random.default_rng(1)
    speeds = rng.choice([14.0, 18.0, 22.0, 26.0, 30.0], 200)
    torques = rng.choice([100.0, 300.0], 200)
    snrs = rng.choice([20.0, 30.0, np.inf], 200)
    sp = make_split(frame(speeds, torques, snrs), "group")
    assert len(sp.folds) == 5
    cond = [tuple(r) for r in np.stack([speeds, torques, snrs], axis=1)]
    seen = np.concatenate([f.test for f in sp.folds])
    assert sorted(seen) == list(range(200))           # every row tested exactly once
    for f in sp.folds:
        assert not {cond[i] for i in f.test} & {cond[i] for i in f.train}
    assert sp.detail["groups"] == 5 * 2 * 3
    assert len(set(operating_groups(speeds, torques, snrs))) == 30


def test_random_split_is_flagged_optimistic():
    y = np.array(["none", "inner", "outer", "ball"] * 10)
    sp = make_split(frame(np.linspace(14, 30, 40)), "random", y)
    assert sp.optimistic and "optimistic" in sp.detail["warning"]
    (fold,) = sp.folds
    assert len(fold.test) == 10 and sorted(set(y[fold.test])) == ["ball", "inner", "none", "outer"]


def test_levels_keeps_inf_apart_and_rejects_unknown_split():
    codes, ranges = levels([20.0, 30.0, np.inf, 20.0])
    assert list(codes) == [0, 1, 2, 0] and ranges[-1] == (np.inf, np.inf)
    with pytest.raises(InputError, match="allowed speed"):
        make_split(frame([1.0, 2.0, 3.0]), "kfold")


# --------------------------------------------------------------------------- domain splits
def test_domain_split_holds_out_the_top_and_the_bottom_third_of_a_log_uniform_draw():
    """Quantiles, not the value range: a log-uniform draw over a decade and a half holds out a third of
    the rows each way (the top third of its *range* would hold out ~13 %), and no test value of a fold lies
    inside the training values' range on its side."""
    from faultgen.ml.splits import with_split_column

    rng = np.random.default_rng(1)
    n = 300
    values = np.exp(rng.uniform(np.log(3e-4), np.log(6e-3), n))
    scenarios = pd.DataFrame({"scenario_id": np.arange(n)[::-1],
                              "param__sensors__DE__background_density_m_s2_rthz": values[::-1]})
    features = pd.DataFrame({"scenario_id": np.arange(n), "x": np.zeros(n)})
    table = with_split_column(features, scenarios, "domain:sensors.DE.background_density_m_s2_rthz")
    np.testing.assert_array_equal(table["param__sensors__DE__background_density_m_s2_rthz"], values)
    sp = make_split(table, "domain:sensors.DE.background_density_m_s2_rthz")
    top, bottom = sp.folds
    assert len(top.test) == len(bottom.test) == n // 3
    assert values[top.test].min() > values[top.train].max()
    assert values[bottom.test].max() < values[bottom.train].min()
    assert not set(top.test) & set(bottom.test) and not sp.optimistic
    assert sp.detail["test_ranges"] == [[values[top.test].min(), values[top.test].max()],
                                        [values[bottom.test].min(), values[bottom.test].max()]]


def test_domain_split_refusals_are_one_line():
    from faultgen.ml.splits import check_split, with_split_column

    scenarios = pd.DataFrame({"scenario_id": [0, 1, 2], "param__fault__type": ["none", "inner", "ball"],
                              "param__operating__gravity_m_s2": [9.81, 9.81, 9.81]})
    features = pd.DataFrame({"scenario_id": [0, 1, 2]})
    with pytest.raises(InputError, match=r"does not sample sensors\.DE\.x; allowed one of fault\.type, "
                                         r"operating\.gravity_m_s2"):
        with_split_column(features, scenarios, "domain:sensors.DE.x")
    with pytest.raises(InputError, match="not finite numbers"):
        make_split(with_split_column(features, scenarios, "domain:fault.type"), "domain:fault.type")
    with pytest.raises(InputError, match="more distinct values"):
        make_split(with_split_column(features, scenarios, "domain:operating.gravity_m_s2"),
                   "domain:operating.gravity_m_s2")
    for bad in ("domain:", "domain: ", "bogus", None):
        with pytest.raises(InputError, match="allowed speed"):
            check_split(bad)
    assert check_split("domain:fault.size_m") == "domain:fault.size_m"
    assert with_split_column(features, scenarios, "speed") is features
