"""Fixtures shared by several test packages."""
from pathlib import Path

import pytest

RECIPES = Path(__file__).resolve().parents[1] / "recipes"


@pytest.fixture(scope="session")
def cwru_runs():
    """``recipes/cwru.toml`` healthy and with a 0.021 in (0.533 mm) inner, outer and ball spall, simulated
    once for the session (features and envelope-rule tests read the same four runs)."""
    from faultgen.recipe import load_recipe
    from faultgen.simulation import simulate

    recipe = load_recipe(RECIPES / "cwru.toml")
    return {t: simulate(recipe, {"fault.type": t, "fault.size_m": 5.334e-4}) for t in ("none", "inner", "outer", "ball")}


@pytest.fixture(scope="session")
def benchmark_module():
    """``benchmark_module(name)``: ``benchmarks/<name>.py`` imported as a module (the benchmarks are
    scripts, not a package)."""
    import importlib.util

    def load(name: str):
        path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load
