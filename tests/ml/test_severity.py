"""Severity: the defect-size regressor (faultgen.ml.severity) trained on simulated spalls, its CLI and refusals.

The data set is ``recipes/cwru.toml`` (the 6205 rig of the sim-to-real study) on a grid: healthy, inner and outer
spalls of 0.15, 0.25, 0.40 and 0.70 mm at 28.5, 29.2 and 29.9 Hz, records of 0.5 s (27 scenarios, ~7 s on 2
cores). The default split holds the 29.2 Hz runs out. No real data: the recordings are simulated runs written in
the recordings schema.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import spearmanr

from faultgen.errors import InputError
from faultgen.ml import load_model, predict, train
from faultgen.ml.severity import severity_mask, severity_metrics

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
SIZES_M = [1.5e-4, 2.5e-4, 4.0e-4, 7.0e-4]
SPEEDS_HZ = [28.5, 29.2, 29.9]
CHANNEL = "de_acc_g"
GRID = {"simulation.duration_s": 0.5, "sampling.method": "grid", "sampling.seed": 5,
        "sampling.space": {"fault.type": ["none", "inner", "outer"],
                           "fault.size_m": {"inner": SIZES_M, "outer": SIZES_M},
                           "operating.input_speed_hz": SPEEDS_HZ}}


def _cli(*args):
    """The faultgen command in a fresh interpreter (the exit code and streams a user sees)."""
    return subprocess.run([sys.executable, "-m", "faultgen.cli", *map(str, args)], capture_output=True, text=True)


def _main(capsys, *args):
    """The faultgen command in this process (faster): (exit code, stdout, stderr)."""
    from faultgen.cli import main

    capsys.readouterr()
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def spalls(tmp_path_factory):
    from faultgen.dataset import generate
    from faultgen.recipe import load_recipe

    out = tmp_path_factory.mktemp("severity") / "spalls"
    summary = generate(load_recipe(RECIPES / "cwru.toml", GRID), out, jobs=2, quiet=True)
    assert summary["ok"] == 27, summary["report"]
    return out


@pytest.fixture(scope="module")
def severity_model(spalls, tmp_path_factory):
    out = tmp_path_factory.mktemp("models") / "size-rf"
    return train(spalls, target="fault_size_m", channels=[CHANNEL], out=out), out


def test_bigger_spalls_are_predicted_bigger_at_a_held_out_speed(severity_model):
    """Physics: a larger spall gives a deeper drop and a harder impact, so larger features; the regressor trained
    at 28.5 and 29.9 Hz must rank the sizes of the 29.2 Hz runs it never saw."""
    res, _ = severity_model
    assert res["split"] == "speed" and res["split_detail"]["test_speeds_hz"] == [29.2]
    assert res["n_test"] == 8 and res["n_train"] == 16            # faulty rows only: 2 types x 4 sizes x speeds
    assert res["rows"] == {"faulty": 24, "healthy_left_out": 3, "faulty_without_size_left_out": 0,
                           "size_range_m": [1.5e-4, 7.0e-4]}
    assert res["spearman"] >= 0.8
    for t in ("inner", "outer"):
        assert res["per_fault_type"][t]["n"] == 4 and res["per_fault_type"][t]["spearman"] >= 0.8
    assert res["mae_m"] < res["constant"]["mae_m"]                 # better than the training median everywhere
    assert set(res["models"]) == {"rf", "hgb"} and res["log_target"] is True
    assert "Spearman" in res["report"] and "healthy rows left out" in res["report"]


def test_model_directory(severity_model, spalls):
    res, out = severity_model
    meta = json.loads((out / "model.json").read_text())
    assert meta["task"] == "regression" and meta["target"] == "fault_size_m" and meta["model_name"] == "rf"
    assert "classes" not in meta and "labels" not in meta
    assert meta["channels"] == [CHANNEL] and meta["feature_set"] == "diagnostic" and meta["log_target"] is True
    assert meta["provenance"]["rows"] == 24 and "none" not in meta["provenance"]["rows_by_fault_type"]
    assert meta["evaluation"]["spearman"] == pytest.approx(res["spearman"])
    assert (out / "report.md").is_file() and (out / "severity.png").is_file()
    model = load_model(out)
    assert model.is_regressor and model.classes == [] and model.target == "fault_size_m"
    # on its own dataset: in-sample, healthy rows excluded from the metrics and said so
    pred = predict(out, spalls)
    assert pred["scored"] == 24 and pred["excluded"]["healthy"] == 3
    assert any("excluded from the severity metrics" in w for w in pred["warnings"])
    assert pred["spearman"] > 0.9


def test_severity_metrics_against_scipy():
    t = np.array([1.778e-4, 1.778e-4, 3.556e-4, 5.334e-4, 5.334e-4, 7.112e-4])
    p = np.array([2.0e-4, 1.0e-4, 3.0e-4, 6.0e-4, 4.0e-4, 9.0e-4])
    m = severity_metrics(t, p, ["inner", "outer", "inner", "inner", "outer", "ball"], per_size=True)
    assert m["spearman"] == pytest.approx(spearmanr(t, p).statistic)
    assert m["mae_m"] == pytest.approx(np.mean(np.abs(p - t)))
    assert m["median_relative_error"] == pytest.approx(np.median(np.abs(p - t) / t))
    assert [r["n"] for r in m["per_size"]] == [2, 1, 2, 1]
    assert m["per_size"][0]["size_m"] == pytest.approx(1.778e-4)
    assert m["per_size"][0]["mean_pred_m"] == pytest.approx(1.5e-4)
    assert m["per_size"][3]["mae_m"] == pytest.approx(1.888e-4)
    assert list(m["per_fault_type"]) == ["inner", "outer", "ball"] and m["per_fault_type"]["ball"]["spearman"] is None
    assert list(severity_mask(["none", "inner", None, "outer", "ball"], [0.0, 2e-4, 3e-4, None, np.nan])) == \
        [False, True, True, False, False]


def test_predict_recordings_cli(severity_model, tmp_path, capsys):
    """Recordings in the recordings schema: one row per record with the median size and the segments' spread;
    --json gives the rank correlation and the error per true size; healthy and size-less records excluded."""
    from faultgen.recordings import recordings_table
    from faultgen.recipe import load_recipe
    from faultgen.simulation import simulate

    _, model_dir = severity_model
    runs = {s: simulate(load_recipe(RECIPES / "cwru.toml", {"fault.type": "inner", "fault.size_m": s,
                                                             "simulation.duration_s": 1.0, "simulation.seed": 7,
                                                             "operating.input_speed_hz": 29.5}))
            for s in (1.8e-4, 6.5e-4)}
    x = {s: r.channels[CHANNEL] for s, r in runs.items()}
    rows = [{"recording_id": f"r/{k}", "signal": sig, "fs_hz": 12000.0, "shaft_speed_hz": 29.5, "unit": "g",
             "fault_type": ft, "fault_size_m": size}
            for k, (sig, ft, size) in enumerate([(x[1.8e-4], "inner", 1.8e-4), (x[6.5e-4], "inner", 6.5e-4),
                                                 (x[6.5e-4], "outer", 6.5e-4), (x[1.8e-4], "none", 0.0),
                                                 (x[1.8e-4], "inner", None)])]
    rec = tmp_path / "rec.parquet"
    pq.write_table(recordings_table(rows), rec)
    out = tmp_path / "pred.parquet"
    done = _cli("predict", model_dir, rec, "--json", "--out", out)
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    assert doc["task"] == "regression" and doc["input_kind"] == "recordings"
    preds = {r["recording_id"]: r for r in doc["predictions"]}
    assert preds["r/0"]["segments"] == 2 and preds["r/0"]["q25_m"] <= preds["r/0"]["predicted"] <= preds["r/0"]["q75_m"]
    assert preds["r/1"]["predicted"] > preds["r/0"]["predicted"]      # the bigger spall, bigger
    assert doc["scored"] == 3 and doc["excluded"]["n"] == 2
    assert doc["excluded"]["healthy"] == 1 and doc["excluded"]["without_size"] == 1
    assert sorted(doc["excluded"]["ids"]) == ["r/3", "r/4"]
    assert any("excluded from the severity metrics" in w for w in doc["warnings"])
    assert doc["spearman"] == pytest.approx(spearmanr([1.8e-4, 6.5e-4, 6.5e-4],
                                                      [preds[f"r/{k}"]["predicted"] for k in range(3)]).statistic)
    sizes = [(r["size_m"], r["n"]) for r in doc["per_size"]]
    assert sizes == [(pytest.approx(1.8e-4), 1), (pytest.approx(6.5e-4), 2)]
    assert doc["per_size"][1]["mean_pred_m"] == pytest.approx((preds["r/1"]["predicted"] + preds["r/2"]["predicted"])
                                                             / 2)
    table = pq.read_table(out).to_pandas()
    assert list(table.columns) == ["recording_id", "fault_size_m", "fault_size_q25_m", "fault_size_q75_m", "segments",
                                   "fault_size_m_true", "fault_type_true"]
    assert table["fault_size_m"].tolist() == pytest.approx([preds[f"r/{k}"]["predicted"] for k in range(5)])
    code, text, _ = _main(capsys, "predict", model_dir, rec)
    assert code == 0 and "excluded from the metrics: 2" in text and "true 0.650 mm (2)" in text
    # a simulated run file: one size, the median of its two segments, equal to its record's
    run = runs[6.5e-4].to_parquet(tmp_path / "run.parquet")
    (row,) = predict(model_dir, run)["predictions"]
    assert row["segments"] == 2 and row["predicted"] == pytest.approx(preds["r/1"]["predicted"], rel=1e-3)


def test_train_cli_json_and_refusals(spalls, tmp_path, capsys):
    code, out, err = _main(capsys, "train", spalls, "--target", "fault_size_m", "--model", "hgb", "--split", "random",
                           "--channel", CHANNEL, "--out", tmp_path / "hgb", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["model"] == "hgb" and doc["target"] == "fault_size_m" and doc["optimistic"] is True
    assert {"spearman", "mae_m", "median_relative_error", "per_fault_type", "constant"} <= set(doc)
    bad = _cli("train", spalls, "--target", "fault_size_m", "--model", "envelope-rule", "--out", tmp_path / "rule")
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr == "error: --model envelope-rule: --target fault_size_m takes a regressor; allowed rf | hgb\n"
    code, out, err = _main(capsys, "train", spalls, "--target", "fault_size_m", "--model", "logreg", "--out",
                           tmp_path / "logreg")
    assert (code, out) == (2, "")
    assert err == "error: --model logreg: --target fault_size_m takes a regressor; allowed rf | hgb\n"
    assert not (tmp_path / "rule").exists() and not (tmp_path / "logreg").exists()


def test_a_dataset_without_faulty_rows_is_refused(tmp_path, capsys):
    from faultgen.dataset import generate
    from faultgen.recipe import load_recipe

    ds = tmp_path / "healthy"
    generate(load_recipe(RECIPES / "cwru.toml", {"simulation.duration_s": 0.25, "sampling.method": "grid",
                                                 "sampling.space": {"fault.type": ["none"],
                                                                    "operating.input_speed_hz": [28.5, 29.5]}}),
             ds, jobs=1, quiet=True)
    out = tmp_path / "m"
    code, text, err = _main(capsys, "train", ds, "--target", "fault_size_m", "--out", out)
    assert code == 2 and text == "" and "Traceback" not in err
    assert err.count("\n") == 1 and "--target fault_size_m" in err and "no faulty row" in err
    assert "allowed" in err and not out.exists() and not (ds / "models").exists()
    with pytest.raises(InputError, match="no faulty row"):
        train(ds, target="fault_size_m", out=out)
