"""Shared fixtures of the ML tests: one small simulated dataset, one trained model, one fresh run.

The dataset is the unity-ratio machine of ``recipes/unity.toml`` (18/18 teeth, both shafts
at the input speed) with the defect on B1: 96 scenarios of a Latin hypercube over the
fault types none/inner/outer/ball (inner orders 9, 11; outer 10, 11; ball 2, 4),
amplitudes 1-5 um, 9 input speeds 14, 16, .., 30 Hz and noise at 20, 25 or 30 dB SNR;
records of 1 s (1 Hz resolution) after 0.3 s of settling. Generating it takes ~25 s
on 2 idle cores (plus ~10 s of numba compilation on a cold cache).
"""
import time
from pathlib import Path

import pytest

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
SPEEDS_HZ = [14.0 + 2.0 * k for k in range(9)]
N_SCENARIOS = 96

DATASET_OVERRIDES = {
    "simulation.duration_s": 1.0,
    "simulation.settle_s": 0.3,
    "sampling.method": "lhs",
    "sampling.scenarios": N_SCENARIOS,
    "sampling.seed": 11,
    "sampling.space": {
        "fault.type": ["none", "inner", "outer", "ball"],
        "fault.order": {"inner": [9, 11], "outer": [10, 11], "ball": [2, 4]},
        "fault.amplitude_m": {"min": 1e-6, "max": 5e-6, "log": True},
        "operating.input_speed_hz": {"min": 14.0, "max": 30.0, "num": 9},
        "noise.snr_db": [20.0, 25.0, 30.0],
    },
}

#: A run the dataset does not hold: outer-race waviness l = 10 at 21 Hz (between the
#: dataset's speeds), 3 um, 25 dB.
RUN_OVERRIDES = {
    "simulation.duration_s": 1.0, "simulation.settle_s": 0.3, "fault.type": "outer", "fault.bearing": "B1",
    "fault.order": 10, "fault.amplitude_m": 3e-6, "operating.input_speed_hz": 21.0, "noise.snr_db": 25.0,
    "simulation.seed": 12345,
}


@pytest.fixture(scope="session")
def ml_dataset(tmp_path_factory):
    """(path, generation summary, wall seconds) of the dataset, generated with 2 workers."""
    from faultgen.dataset import generate
    from faultgen.recipe import load_recipe

    recipe = load_recipe(RECIPES / "unity.toml", DATASET_OVERRIDES)
    out = tmp_path_factory.mktemp("ml") / "unity96"
    t0 = time.perf_counter()
    summary = generate(recipe, out, jobs=2, quiet=True)
    wall = time.perf_counter() - t0
    assert summary["ok"] == N_SCENARIOS, summary["report"]
    return out, summary, wall


@pytest.fixture(scope="session")
def table(ml_dataset):
    from faultgen.dataset import load_dataset

    return load_dataset(ml_dataset[0]).features


@pytest.fixture(scope="session")
def trained(ml_dataset, tmp_path_factory):
    """The default model (fault_type, hgb, held-out speeds): (train result, model dir)."""
    from faultgen.ml import train

    out = tmp_path_factory.mktemp("models") / "fault_type-hgb"
    result = train(ml_dataset[0], out=out)
    return result, out


@pytest.fixture(scope="session")
def run_files(tmp_path_factory):
    """A freshly simulated run as a one-run Parquet file and as a plain CSV of its channels."""
    from faultgen.recipe import load_recipe
    from faultgen.simulation import simulate

    recipe = load_recipe(RECIPES / "unity.toml", RUN_OVERRIDES)
    signals = simulate(recipe)
    d = tmp_path_factory.mktemp("run")
    parquet = signals.to_parquet(d / "run.parquet")
    csv = d / "run.csv"
    signals.to_frame().to_csv(csv, index=False)
    return {"signals": signals, "parquet": parquet, "csv": csv, "dir": d}
