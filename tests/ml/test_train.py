"""Training and evaluation on a simulated dataset: honest scores, no label among the features."""
import hashlib
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from faultgen.errors import InputError
from faultgen.ml import LABEL_COLUMNS, evaluate, feature_columns, load_model, train

SPEEDS_HZ = [14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0]  # the dataset of conftest.py
FAULT_TYPES = ["none", "inner", "outer", "ball"]


def test_held_out_speeds_are_recognised(trained, table):
    result, _ = trained
    # the rule of faultgen.ml.splits: speeds ascending, every third from the second, not the last
    test_speeds = sorted(SPEEDS_HZ[i] for i in range(1, len(SPEEDS_HZ) - 1) if i % 3 == 1)
    assert test_speeds == [16.0, 22.0, 28.0]
    assert result["split_detail"]["test_speeds_hz"] == test_speeds
    assert not set(result["split_detail"]["train_speeds_hz"]) & set(test_speeds)
    assert result["n_test"] == int(table["input_speed_hz"].isin(test_speeds).sum())
    assert result["n_train"] + result["n_test"] == len(table)
    assert result["labels"] == FAULT_TYPES
    cm = np.array(result["confusion_matrix"])
    assert cm.shape == (4, 4) and cm.sum() == result["n_test"]
    # per-class supports are the test rows of each class (rows of the confusion matrix)
    truth = table.loc[table["input_speed_hz"].isin(test_speeds), "fault_type"]
    assert list(cm.sum(axis=1)) == [int((truth == c).sum()) for c in FAULT_TYPES]
    # the scores are those of the confusion matrix (sklearn's definitions, recomputed here)
    from sklearn.metrics import balanced_accuracy_score, f1_score

    true = np.repeat(np.arange(4), cm.sum(axis=1))
    pred = np.concatenate([np.repeat(np.arange(4), row) for row in cm])
    assert result["macro_f1"] == pytest.approx(f1_score(true, pred, average="macro"), abs=1e-9)
    assert result["balanced_accuracy"] == pytest.approx(balanced_accuracy_score(true, pred), abs=1e-9)
    # the physics is learnable across speeds: lines scale with the speed, the features follow them
    assert result["macro_f1"] >= 0.9, result["report"]
    assert result["balanced_accuracy"] >= 0.9
    assert result["optimistic"] is False


def test_permuted_labels_score_at_chance(table):
    """With labels shuffled, held-out macro-F1 falls to chance: the evaluation cannot peek."""
    scores = []
    y = table["fault_type"].to_numpy()
    for seed in range(3):
        shuffled = table.copy()
        shuffled["fault_type"] = np.random.default_rng(seed).permutation(y)
        scores.append(evaluate(shuffled, "fault_type", "speed", "hgb", importance=False)["macro_f1"])
    chance = 1.0 / 4
    assert np.mean(scores) <= chance + 0.15, scores
    # the same pipeline on the true labels is far above it
    assert evaluate(table, "fault_type", "speed", "hgb", importance=False)["macro_f1"] >= 0.9


def test_label_columns_are_never_features(table, trained):
    feats = feature_columns(table)
    assert feats and not set(feats) & set(LABEL_COLUMNS)
    assert "scenario_id" not in feats
    assert len(feats) == table.shape[1] - 1 - len(LABEL_COLUMNS)
    model = load_model(trained[1])
    assert not set(model.features) & set(LABEL_COLUMNS)
    # parameters and metadata a dataset table may carry are excluded too
    extra = table.head(3).assign(param__fault__order=[9, 10, 11], seed=[1, 2, 3], fs_hz=1e4,
                                 status="ok", error=None)
    assert feature_columns(extra) == feats
    with pytest.raises(InputError, match="never features"):
        evaluate(table, features=feats[:5] + ["fault_order"], importance=False)


def test_model_directory(trained, ml_dataset):
    result, out = trained
    for name in ("model.joblib", "model.json", "report.md", "confusion_matrix.png", "importance.png"):
        assert (out / name).is_file(), name
    assert (out / "confusion_matrix.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = json.loads((out / "model.json").read_text())
    info_bytes = (ml_dataset[0] / "dataset.json").read_bytes()
    info = json.loads(info_bytes)
    assert meta["provenance"]["dataset_json_sha256"] == hashlib.sha256(info_bytes).hexdigest()
    assert meta["provenance"]["created"] == info["created"]
    assert meta["provenance"]["rows"] == 96
    assert meta["geometry"]["meshes"]["mesh"]["teeth"] == [18, 18] and meta["geometry"]["bearings"]["B1"]["ball_count"] == 10
    assert meta["signals"]["fs_hz"] == 10000.0 and meta["signals"]["duration_s"] == 1.0
    assert meta["feature_config_verified"] is True
    assert meta["feature_config"]["quantities"] == ["ax_m_s2", "ay_m_s2", "az_m_s2", "radial_force_n",
                                                    "axial_force_n", "acc_m_s2", "acc_g"]
    assert len(meta["channels"]) == 20 and len(meta["features"]) == result["n_features"]
    report = (out / "report.md").read_text()
    assert "held-out operating speeds" in report and "![confusion matrix](confusion_matrix.png)" in report
    imp = result["importance"]["by_channel"]
    # the defect is on B1: the most informative channel is one of B1's
    assert imp[0]["name"].startswith("b1_"), imp[:3]


def test_cli_train_json_contract(ml_dataset, table, tmp_path):
    out = tmp_path / "m"
    proc = subprocess.run([sys.executable, "-m", "faultgen.cli", "train", str(ml_dataset[0]), "--split", "random",
                           "--model", "logreg", "--out", str(out), "--json"], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    for key in ("target", "split", "macro_f1", "balanced_accuracy", "n_train", "n_test", "confusion_matrix",
                "labels"):
        assert key in doc, key
    assert doc["target"] == "fault_type" and doc["split"] == "random" and doc["model"] == "logreg"
    assert doc["optimistic"] is True and "optimistic" in doc["split_detail"]["warning"]
    assert doc["n_train"] + doc["n_test"] == 96 and doc["n_test"] == 24
    assert np.array(doc["confusion_matrix"]).sum() == doc["n_test"]
    assert (out / "model.joblib").is_file()
    # the held-out score of every shipped model type, on the same split and columns
    from faultgen.ml import MODELS

    assert doc["feature_set"] == "diagnostic"
    assert set(doc["models"]) == set(MODELS)
    assert doc["models"]["logreg"]["macro_f1"] == doc["macro_f1"]
    for name, row in doc["models"].items():
        assert row["n_test"] == doc["n_test"] and row["n_train"] == doc["n_train"], name
        again = evaluate(table, "fault_type", "random", name, importance=False)
        assert row["macro_f1"] == pytest.approx(again["macro_f1"], abs=1e-12), name


@pytest.mark.parametrize("target, labels", [("fault_order", [0, 2, 4, 9, 10, 11]),
                                            ("fault_bearing", ["none", "B1"])])
def test_other_targets_and_models(table, target, labels):
    for model, margin in (("rf", 0.3), ("logreg", 0.1)):   # the linear baseline is the weaker
        ev = evaluate(table, target, "group", model, importance=False)
        assert ev["labels"] == labels
        assert ev["n_test"] == len(table)   # GroupKFold: every row predicted out of fold once
        assert ev["macro_f1"] > ev["chance_macro_f1"] + margin, (target, model, ev["macro_f1"])


def test_cli_train_on_a_held_out_domain(ml_dataset, tmp_path):
    """--split domain:KEY from the CLI: the rows above the 2/3 quantile of the sampled waviness amplitude
    held out, then those below the 1/3 quantile; every one of them predicted once, out of fold."""
    import pandas as pd

    proc = subprocess.run([sys.executable, "-m", "faultgen.cli", "train", str(ml_dataset[0]), "--split",
                           "domain:fault.amplitude_m", "--model", "logreg", "--out", str(tmp_path / "m"), "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    d = doc["split_detail"]
    amplitude = pd.read_parquet(ml_dataset[0] / "scenarios.parquet")["param__fault__amplitude_m"].astype(float)
    lo, hi = np.quantile(amplitude.dropna(), [1 / 3, 2 / 3])
    assert doc["split"] == "domain:fault.amplitude_m" and d["column"] == "param__fault__amplitude_m"
    assert d["quantiles"] == pytest.approx([lo, hi], rel=1e-12)
    assert doc["n_test"] == int((amplitude > hi).sum() + (amplitude < lo).sum())
    assert d["not_drawn"] == int(amplitude.isna().sum()) > 0      # the healthy runs: trained on, never tested
    assert doc["optimistic"] is False and doc["macro_f1"] > doc["chance_macro_f1"]
    assert "param__fault__amplitude_m" not in json.loads((tmp_path / "m" / "model.json").read_text())["features"]


def test_bad_train_inputs(ml_dataset, tmp_path):
    d = ml_dataset[0]
    with pytest.raises(InputError, match="--target"):
        train(d, target="fault_amplitude_m", out=tmp_path / "a")
    with pytest.raises(InputError, match="--split"):
        train(d, split="kfold", out=tmp_path / "a")
    with pytest.raises(InputError, match="does not sample sensors.DE.resonance_scale"):
        train(d, split="domain:sensors.DE.resonance_scale", out=tmp_path / "a")
    with pytest.raises(InputError, match="--model"):
        train(d, model="svm", out=tmp_path / "a")
    with pytest.raises(InputError, match="dataset"):
        train(tmp_path, out=tmp_path / "a")
    with pytest.raises(InputError, match="channels"):
        train(d, channels=["b9_ax_m_s2"], out=tmp_path / "a")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a faultgen model directory"):
        train(d, out=busy)
    assert sorted(p.name for p in busy.iterdir()) == ["notes.txt"]
    assert not (tmp_path / "a").exists()
    # a dataset of one speed cannot be split by held-out speeds
    one = pd.DataFrame({"fault_type": ["none", "inner"] * 4, "input_speed_hz": 20.0, "input_torque_nm": 300.0,
                        "snr_db": 30.0, "x__kurtosis": np.arange(8.0)})
    with pytest.raises(InputError, match="speed"):
        evaluate(one, importance=False)
    # the default (diagnostic) feature set of a table without such columns is refused, not emptied
    with pytest.raises(InputError, match="feature_set 'diagnostic'"):
        evaluate(one.rename(columns={"x__kurtosis": "x__rms_m"}), importance=False)
