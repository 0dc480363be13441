"""Shared fixtures of the dataset tests: a tiny dataset recipe and a reference dataset.

Runs are tiny (0.2 s kept after 0.05 s settling at 10 kHz) so that a whole dataset of a
dozen scenarios takes seconds. The input speeds are chosen so that no mesh frequency
(26 x speed) of one equals a harmonic of another's (used by the label-alignment test).
"""
import shutil
import textwrap

import pytest

SPEEDS_HZ = (17.0, 23.0, 29.0)

TINY_TOML = textwrap.dedent("""\
    [simulation]
    duration_s = 0.2
    settle_s = 0.05

    [sampling]
    method = "lhs"
    scenarios = {n}
    seed = {seed}

    [sampling.space]
    "fault.type" = ["none", "inner", "outer", "ball"]
    "fault.order" = {{inner = [9, 10, 11], outer = [9, 10, 11], ball = [2, 4]}}
    "fault.amplitude_m" = {{min = 1e-6, max = 5e-6, log = true}}
    "operating.input_speed_hz" = [17.0, 23.0, 29.0]
    "noise.snr_db" = [30.0, 20.0]
    """)


def write_tiny(path, n=12, seed=3, extra=""):
    path.write_text(TINY_TOML.format(n=n, seed=seed) + extra)
    return path


@pytest.fixture(scope="session")
def tiny_writer():
    """``write_tiny(path, n=12, seed=3)``: a tiny dataset recipe of n scenarios."""
    return write_tiny


@pytest.fixture(scope="session")
def tiny_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("tiny")


@pytest.fixture(scope="session")
def tiny_recipe_path(tiny_dir):
    return write_tiny(tiny_dir / "tiny.toml")


@pytest.fixture(scope="session")
def tiny_recipe(tiny_recipe_path):
    from faultgen.recipe import load_recipe

    return load_recipe(tiny_recipe_path)


@pytest.fixture(scope="session")
def reference(tiny_dir, tiny_recipe):
    """The tiny dataset generated in this process (jobs=1): the reference of the other runs."""
    from faultgen.dataset import generate

    out = tiny_dir / "reference"
    summary = generate(tiny_recipe, out, jobs=1, quiet=True)
    return out, summary


@pytest.fixture
def copy_of(tmp_path):
    def _copy(src):
        dst = tmp_path / "copy"
        shutil.copytree(src, dst)
        return dst
    return _copy


def _assert_same_dataset(a, b):
    """Identical scenarios, features and signals (values, order, dtypes)."""
    import pandas as pd
    import pyarrow.dataset as pads

    for name in ("scenarios", "features"):
        pd.testing.assert_frame_equal(pd.read_parquet(a / f"{name}.parquet"), pd.read_parquet(b / f"{name}.parquet"),
                                      check_exact=True)
    ta = pads.dataset(a / "signals", format="parquet").to_table().sort_by("scenario_id")
    tb = pads.dataset(b / "signals", format="parquet").to_table().sort_by("scenario_id")
    assert ta.schema.equals(tb.schema)
    assert ta.num_rows == tb.num_rows > 0
    assert ta.equals(tb)


@pytest.fixture(scope="session")
def same_dataset():
    return _assert_same_dataset
