"""Benchmark: evaluation and prediction cost of the baseline classifiers.

Run as ``python benchmarks/bench_train.py [DATASET_DIR]`` (default ``data/quick``, made
by ``make demo`` / ``faultgen generate recipes/quick.toml --out data/quick``); without a
dataset, a synthetic features table of the same shape (480 rows x 3380 columns, four
classes whose means differ in a few columns) is timed instead. ``main()`` returns the
numbers. For every model: the held-out-speed evaluation (one fit on the training
speeds, scoring, no importances) and the prediction of all rows, in seconds and rows
per second, on one thread (what :func:`faultgen.ml.train` uses below 5000 rows).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):                     # python benchmarks/bench_train.py
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from faultgen.ml import MODELS, evaluate, feature_columns, make_model  # noqa: E402
from faultgen.ml.evaluation import encode_labels, thread_limit  # noqa: E402

LABELS = ["none", "inner", "outer", "ball"]


def synthetic_table(rows: int = 480, features: int = 3380, seed: int = 0):
    """A features table of dataset shape: labels, 11 speeds, 4 classes, Gaussian features."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    y = np.array(LABELS)[np.arange(rows) % 4]
    X = rng.standard_normal((rows, features))
    for k in range(4):                             # a few informative columns per class
        X[y == LABELS[k], 10 * k:10 * k + 10] += 1.5
    table = pd.DataFrame(X, columns=[f"b1_ax_m_s2__f{j:04d}" for j in range(features)])
    table.insert(0, "fault_type", y)
    table.insert(1, "input_speed_hz", 15.0 + 2.0 * (rng.permutation(rows) % 11))
    table.insert(2, "input_torque_nm", 300.0)
    table.insert(3, "snr_db", 30.0)
    return table


def main(argv=None) -> dict:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else Path("data/quick")
    if (path / "features.parquet").is_file():
        from faultgen.dataset import load_dataset

        table, source = load_dataset(path).features, str(path)
    else:
        table, source = synthetic_table(), "synthetic table (no dataset at " + str(path) + ")"
    feats = feature_columns(table)
    print(f"baseline classifiers on {source}: {len(table)} rows x {len(feats)} features")
    out = {"source": source, "rows": len(table), "features": len(feats), "models": {}}
    X = table[feats].to_numpy(dtype=np.float64)
    for name in MODELS:
        t0 = time.perf_counter()
        ev = evaluate(table, "fault_type", "speed", name, importance=False)
        t_eval = time.perf_counter() - t0
        with thread_limit(len(table)):
            pipe = make_model(name).fit(X, encode_labels(table["fault_type"], ev["labels"]))
            t0 = time.perf_counter()
            pipe.predict_proba(X)
            t_pred = time.perf_counter() - t0
        out["models"][name] = {"evaluate_s": t_eval, "predict_s": t_pred, "rows_per_s": len(table) / t_pred,
                               "macro_f1": ev["macro_f1"]}
        print(f"  {name:>6}: evaluate (speed split) {t_eval:7.2f} s, macro-F1 {ev['macro_f1']:.3f}; "
              f"predict {t_pred * 1e3:7.1f} ms ({len(table) / t_pred:,.0f} rows/s)")
    return out


if __name__ == "__main__":
    main()
