"""Encoding in the workers and the parent: Arrow arrays without pandas, the compact features part,
and a parent process that imports neither the model, the solver, the features nor pandas."""
import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from faultgen.dataset import writer as w

CASES = [
    ([1, 2, None, 4], pa.int64()),
    ([0, -3, 2 ** 40], pa.int64()),
    ([1.5, None, math.inf, -0.0, 7], pa.float64()),
    ([True, None, False, True], pa.bool_()),
    (["ok", None, "failed: Newton \u00e9chec", ""], pa.string()),
    ([None, None], pa.string()),
    ([[1, 2], None, [], [3]], pa.list_(pa.int64())),
    ([[0.5, 1.5], None, [2.0, 3.0]], pa.list_(pa.float64())),
    ([], pa.string()),
    ([], pa.int64()),
]


@pytest.mark.parametrize("values,typ", CASES)
def test_arrays_are_the_ones_pyarrow_builds(values, typ):
    mine = w._to_arrow(values, typ)
    mine.validate(full=True)
    ref = pa.array(values, type=typ)
    assert mine.type == ref.type and mine.null_count == ref.null_count and mine.equals(ref)


def test_nan_stays_a_value_not_a_null():
    mine = w._to_arrow([math.nan, 1.0], pa.float64())
    assert mine.null_count == 0 and math.isnan(mine[0].as_py())


def test_to_numpy_of_slices_chunks_and_nulls():
    base = pa.array(np.arange(10.0))
    np.testing.assert_array_equal(w.to_numpy(base.slice(3, 4)), [3.0, 4.0, 5.0, 6.0])
    chunked = pa.chunked_array([pa.array([1, 2], pa.int64()), pa.array([3], pa.int64())])
    out = w.to_numpy(chunked)
    assert out.dtype == np.int64 and list(out) == [1, 2, 3]
    assert list(w.to_numpy(pa.chunked_array([], pa.int64()))) == []
    with_null = w.to_numpy(pa.array([1.0, None]))
    assert with_null[0] == 1.0 and math.isnan(with_null[1])


def _labels(i):
    return {"fault_type": ["none", "inner"][i % 2], "fault_bearing": "B1", "fault_order": 9 + i,
            "fault_amplitude_m": 1e-6 * i, "input_speed_hz": 20.0 + i, "input_torque_nm": 300.0,
            "snr_db": math.inf, "fault_kind": "waviness", "fault_size_m": 0.0, "fault_depth_m": 0.0,
            "fault_position_deg": 0.0}


def _features(i, names=("rms", "kurtosis", "bpfo_amp")):
    return {n: float(10 * i + j) + 0.25 for j, n in enumerate(names)}


def _write(path, table):
    path.write_bytes(w.table_to_ipc_bytes(table))
    return path


def test_features_part_holds_what_features_table_holds(tmp_path):
    ids = [4, 5, 7]
    labels = [_labels(i) for i in ids]
    feats = [_features(i) for i in ids]
    feats[1]["kurtosis"] = math.nan
    wide = w.features_table(ids, labels, feats)
    head, names, values = w.read_features_part(_write(tmp_path / "part.arrow", w.features_part(ids, labels, feats)))
    assert head.equals(wide.select(list(range(1 + len(w.LABEL_COLUMNS)))))
    assert names == ["rms", "kurtosis", "bpfo_amp"] and values.shape == (3, 3)
    for j, name in enumerate(names):
        np.testing.assert_array_equal(values[:, j], wide.column(name).to_numpy())
    # rows with different feature sets: the union of the names, NaN where a row has none
    other = [_features(1, ("rms", "crest")), _features(2, ("rms",))]
    part = w.features_part([1, 2], [_labels(1), _labels(2)], other)
    _, names, values = w.read_features_part(_write(tmp_path / "p2.arrow", part))
    assert names == ["rms", "crest"] and math.isnan(values[1, 1]) and values[1, 0] == other[1]["rms"]


def test_parts_of_both_layouts_consolidate_to_one_features_file(tmp_path):
    """A resumed run may hold parts written by an earlier version (a column per feature)."""
    chunks = [[0, 1, 2], [3, 4], [5]]
    paths = []
    for k, ids in enumerate(chunks):
        labels, feats = [_labels(i) for i in ids], [_features(i) for i in ids]
        table = w.features_table(ids, labels, feats) if k == 1 else w.features_part(ids, labels, feats)
        paths.append(_write(tmp_path / f"chunk-{k:05d}.arrow", table))
    target = tmp_path / "features.parquet"
    assert w.write_features_parquet(paths[::-1], target, np.arange(6))
    every = [i for ids in chunks for i in ids]
    expected = w.features_table(every, [_labels(i) for i in every], [_features(i) for i in every])
    assert pq.read_table(target).equals(expected)
    # ids that do not line up with the finished scenarios: nothing written, the caller concatenates
    assert not w.write_features_parquet(paths, tmp_path / "no.parquet", np.arange(5))
    assert not (tmp_path / "no.parquet").exists()
    assert w.read_features_parts(paths).equals(expected)


def test_features_file_of_several_row_groups_holds_every_part(tmp_path, monkeypatch):
    """Parts streamed into row groups of a few parts each (the memory of one row group): the same
    table as the parts concatenated, one names list decoded for parts of equal names."""
    chunks = [[0, 1], [2, 3, 4], [5], [6, 7], [8]]
    paths = []
    for k, ids in enumerate(chunks):
        paths.append(_write(tmp_path / f"chunk-{k:05d}.arrow",
                            w.features_part(ids, [_labels(i) for i in ids], [_features(i) for i in ids])))
    n_columns = 1 + len(w.LABEL_COLUMNS) + 3
    monkeypatch.setattr(w, "FEATURES_ROW_GROUP_BYTES", 4 * n_columns * 8)     # 4 rows a group
    assert w._row_groups([len(c) for c in chunks], n_columns) == [[0, 1], [2, 3, 4]]
    target = tmp_path / "features.parquet"
    assert w.write_features_parquet(paths[::-1], target, np.arange(9))
    every = [i for ids in chunks for i in ids]
    expected = w.features_table(every, [_labels(i) for i in every], [_features(i) for i in every])
    assert pq.read_table(target).equals(expected)
    assert pq.read_metadata(target).num_row_groups == 2
    # a part with other feature names: not streamed
    odd = _write(tmp_path / "chunk-00009.arrow", w.features_part([9], [_labels(9)], [_features(9, ("rms",))]))
    assert not w.write_features_parquet(paths + [odd], tmp_path / "no.parquet", np.arange(10))


def test_the_generating_process_imports_neither_model_nor_features_nor_pandas(tiny_dir, tiny_writer):
    """generate runs in a process that only plans, writes and consolidates: importing the model, the
    solver, the features or pandas there costs seconds of the run's start and end. A worker's chunk
    encodes its tables without pandas too."""
    recipe = tiny_writer(tiny_dir / "imports.toml", n=4, seed=5)   # two chunks of 2: two workers (one would run here)
    code = textwrap.dedent(f"""
        import json, sys
        from faultgen.dataset import generate
        heavy = ("numba", "scipy.signal", "pandas", "faultgen.model.system")
        after_import = {{m: m in sys.modules for m in heavy}}
        from faultgen.recipe import load_recipe
        recipe = load_recipe({str(recipe)!r})
        summary = generate(recipe, {str(tiny_dir / "imports_ds")!r}, jobs=2, quiet=True, chunk_size=2)
        assert summary["ok"] == 4
        parent = {{m: m in sys.modules for m in ("pandas", "scipy.signal", "faultgen.features",
                                                 "faultgen.solver.newmark", "faultgen.model.system")}}
        from faultgen.dataset import runner
        from faultgen.dataset.sampler import plan_scenarios
        base, pairs = plan_scenarios(recipe)
        res = runner.run_chunk(base.to_dict(), 0, [(s.scenario_id, dict(s.overrides)) for s, _ in pairs[:1]])
        print(json.dumps({{"after_import": after_import, "parent": parent, "chunk": res["status"][0][1],
                          "chunk_pandas": "pandas" in sys.modules}}))
        """)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not any(out["after_import"].values()), out
    assert not any(out["parent"].values()), out
    assert out["chunk"] == "ok" and out["chunk_pandas"] is False


def test_runs_and_joblib_keep_their_own_worker_pools(tiny_recipe, tmp_path):
    """The runner's loky workers are its own: joblib's Parallel (faultgen.reproduce) still has its
    pool after a run, and a run after joblib's."""
    from joblib import Parallel, delayed

    from faultgen.dataset import generate

    assert generate(tiny_recipe, tmp_path / "a", jobs=2, quiet=True)["ok"] == 12
    assert Parallel(n_jobs=2, backend="loky")(delayed(abs)(-i) for i in range(4)) == [0, 1, 2, 3]
    assert generate(tiny_recipe, tmp_path / "b", jobs=2, quiet=True)["ok"] == 12


def test_a_worker_writes_its_signals_part_and_the_parent_renames_it(tiny_recipe, tmp_path):
    """With a spill directory (loky workers) the signals part is a temporary file of the
    dataset's signals directory, the same bytes as the part sent back; write_chunk renames it."""
    from faultgen.dataset import runner
    from faultgen.dataset.sampler import plan_scenarios
    from faultgen.storage import is_temporary

    base, pairs = plan_scenarios(tiny_recipe)
    items = [(s.scenario_id, dict(s.overrides)) for s, _ in pairs[:2]]
    sent = runner.run_chunk(base.to_dict(), 3, items)
    dd = w.DatasetDir(tmp_path / "ds")
    dd.signals.mkdir(parents=True)
    spilled = runner.run_chunk(base.to_dict(), 3, items, str(dd.signals))
    assert sent["signals_file"] is None and spilled["signals"] is None
    path = spilled["signals_file"]
    assert os.path.dirname(path) == str(dd.signals) and is_temporary(os.path.basename(path))
    with open(path, "rb") as fh:
        assert fh.read() == sent["signals"]
    dd.scen_parts.mkdir(parents=True)
    dd.feat_parts.mkdir(parents=True)
    dd.write_chunk(3, b"scenarios", spilled["features"], None, signals_file=path)
    assert not os.path.exists(path) and dd.chunk_signals(3).read_bytes() == sent["signals"]
    assert dd.done_chunks() == {3}


def test_list_lengths_without_pyarrow_compute():
    """The signals row-group size counts a list column's values from its offsets, as flatten() does."""
    whole = pa.array([[1.0, 2.0], [3.0], [], [4.0, 5.0, 6.0]], pa.list_(pa.float32()))
    for arr in (whole, whole.slice(1, 3), whole.slice(4), pa.array([[1.0], None, [2.0, 3.0]], pa.list_(pa.float32()))):
        assert w._list_values(arr) == len(arr.flatten())
