"""What ``simulate`` keeps between the runs of one System, and its fused noise: the same results as
computing everything afresh, bit for bit."""
import math
from pathlib import Path

import numpy as np
import pytest

from faultgen import simulation
from faultgen._numba import single_threaded_blas
from faultgen.model.faults import fault_inputs
from faultgen.model.system import build_system
from faultgen.recipe import load_recipe
from faultgen.solver import modal

UNITY = Path(__file__).resolve().parents[1] / "recipes" / "unity.toml"
SHORT = {"simulation.duration_s": 0.05, "simulation.settle_s": 0.02, "fault.type": "inner", "fault.order": 9}


def _assert_same_model(a, b):
    for name, x, y in zip(a._fields, a, b):
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y), name
        else:
            assert x == y, name


def _prepare(system, recipe, faults):
    with single_threaded_blas():     # as simulate runs it
        return modal.prepare(system, recipe, faults)


def _prepared(recipe):
    system = build_system(recipe)
    seeds = np.random.SeedSequence(recipe["simulation.seed"]).spawn(4)
    settle = modal.settle_time_s(system, recipe)
    faults = fault_inputs(system, recipe, np.random.default_rng(seeds[0]), seeds[2], settle)
    return system, faults, settle


def test_kernel_inputs_from_the_cache_are_those_computed_afresh():
    recipe = load_recipe(UNITY, SHORT)
    system, faults, settle = _prepared(recipe)
    first, layout = _prepare(system, recipe, faults)
    again, layout2 = _prepare(system, recipe, faults)
    assert again.p is first.p and layout2 is layout          # shared between the runs of the System
    system._cache.pop(modal._CACHE_KEY)                      # afresh
    assert modal.settle_time_s(system, recipe) == settle
    fresh, fresh_layout = _prepare(system, recipe, faults)
    assert fresh.p is not first.p
    _assert_same_model(first, fresh)
    assert fresh_layout.bearings == layout.bearings and np.array_equal(fresh_layout.static_xyz, layout.static_xyz)
    # another speed shares every System constant and changes the speed-dependent inputs only
    faster = recipe.with_overrides({"operating.input_speed_hz": 2 * recipe["operating.input_speed_hz"]})
    other, _ = _prepare(system, faster, faults)
    assert other.u is fresh.u and not np.array_equal(other.cage_rate, fresh.cage_rate)


def test_step_constants_follow_the_damping_ratio_and_stay_bounded():
    recipe = load_recipe(UNITY, SHORT)
    system, faults, _ = _prepared(recipe)
    system._cache.pop(modal._CACHE_KEY, None)
    ratios = np.linspace(0.01, 0.05, modal.MAX_STEP_SETS + 3)
    models = [_prepare(system, recipe.with_overrides({"simulation.damping_ratio": float(z)}), faults)[0]
              for z in ratios]
    store = system._cache[modal._CACHE_KEY]
    assert sum(k[0] == "steps" for k in store) == modal.MAX_STEP_SETS
    assert sum(k[0] == "system" for k in store) == 1
    assert not np.array_equal(models[0].damping, models[-1].damping)
    system._cache.pop(modal._CACHE_KEY)
    fresh, _ = _prepare(system, recipe.with_overrides({"simulation.damping_ratio": float(ratios[0])}), faults)
    _assert_same_model(models[0], fresh)


def _channels(n=997):
    """Record-like channels: strided float64 views, a static part, the three quantities of the floors."""
    rng = np.random.default_rng(3)
    block = rng.standard_normal((n, 3)) * [1e-6, 10.0, 50.0] + [2e-5, 0.0, 2150.0]
    return {"b1_x_m": block[:, 0], "b1_ax_m_s2": block[:, 1], "b1_radial_force_n": block[:, 2]}


@pytest.mark.parametrize("noise", [
    {"snr_db": math.inf, "acceleration_density_m_s2_rthz": 1e-3, "displacement_density_m_rthz": 1e-9,
     "force_density_n_rthz": 1e-2},
    {"snr_db": math.inf, "acceleration_density_m_s2_rthz": 1e-3, "displacement_density_m_rthz": 0.0,
     "force_density_n_rthz": 0.0},
    {"snr_db": 20.0, "acceleration_density_m_s2_rthz": 0.0, "displacement_density_m_rthz": 0.0,
     "force_density_n_rthz": 0.0},
    {"snr_db": math.inf, "acceleration_density_m_s2_rthz": 0.0, "displacement_density_m_rthz": 0.0,
     "force_density_n_rthz": 0.0},
])
def test_fused_noise_is_add_noise_then_float32(noise):
    channels = _channels()
    expected = {k: v.astype(np.float32) for k, v in
                simulation.add_noise(channels, noise, 1e4, np.random.default_rng(11)).items()}
    got = simulation._noisy_float32(channels, noise, 1e4, np.random.default_rng(11))
    assert list(got) == list(expected)
    for k in expected:
        assert got[k].dtype == np.float32 and np.array_equal(got[k], expected[k]), k
        assert not np.shares_memory(got[k], channels[k])


def test_single_threaded_blas_limits_and_restores():
    from threadpoolctl import threadpool_info

    def blas():
        return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]

    before = blas()
    with single_threaded_blas():
        assert set(blas()) <= {1}
        with single_threaded_blas():     # nested, and from the kept controller
            assert set(blas()) <= {1}
    assert blas() == before


def test_modal_names_are_re_exported():
    assert simulation.band_limit_hz is modal.band_limit_hz and simulation.settle_time_s is modal.settle_time_s
    with pytest.raises(AttributeError):
        simulation.no_such_name  # noqa: B018
