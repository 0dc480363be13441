"""Prediction on runs, datasets and external signals; refusal of inputs the model cannot read."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from scipy.signal import resample_poly

from faultgen.errors import InputError
from faultgen.ml import predict, train

B1_ACC = ["b1_ax_m_s2", "b1_ay_m_s2", "b1_az_m_s2"]


@pytest.fixture(scope="session")
def b1_model(ml_dataset, tmp_path_factory):
    """A model of B1's three accelerations only: the kind an accelerometer on B1 can feed."""
    out = tmp_path_factory.mktemp("models") / "b1-acc"
    result = train(ml_dataset[0], channels=B1_ACC, out=out, importance=False)
    return result, out


def only(result):
    (row,) = result["predictions"]
    return row


def test_csv_gives_the_class_of_the_parquet_run(trained, run_files, tmp_path):
    model_dir = trained[1]
    res = predict(model_dir, run_files["parquet"])
    assert res["input_kind"] == "run" and not res["warnings"]
    on_parquet = only(res)
    res = predict(model_dir, run_files["csv"], fs_hz=10000.0, speed_hz=21.0)
    on_csv = only(res)
    assert res["input_kind"] == "external csv"
    plain = tmp_path / "plain.parquet"           # samples without faultgen metadata
    run_files["signals"].to_frame().to_parquet(plain)
    res = predict(model_dir, plain, fs_hz=10000.0, speed_hz=21.0)
    assert res["input_kind"] == "external parquet"
    for row in (on_csv, only(res)):
        assert row["predicted"] == on_parquet["predicted"]
        for c, p in on_parquet["probabilities"].items():
            assert row["probabilities"][c] == pytest.approx(p, abs=1e-3)
    assert sum(on_parquet["probabilities"].values()) == pytest.approx(1.0)
    # a run the dataset does not hold (21 Hz lies between its speeds): outer-race waviness
    assert on_parquet["predicted"] == "outer"


def test_dataset_input(trained, ml_dataset, table):
    res = predict(trained[1], ml_dataset[0])
    assert res["input_kind"] == "dataset"
    assert [r["scenario_id"] for r in res["predictions"]] == table["scenario_id"].tolist()
    assert [r["true"] for r in res["predictions"]] == table["fault_type"].tolist()
    assert any("in-sample" in w for w in res["warnings"])
    right = sum(r["true"] == r["predicted"] for r in res["predictions"])
    assert res["accuracy"] == pytest.approx(right / len(res["predictions"]))
    assert res["accuracy"] >= 0.95  # in-sample: the refit model has seen these rows


def test_external_array_of_one_accelerometer(b1_model, run_files, tmp_path):
    model_dir = b1_model[1]
    sig = run_files["signals"]
    ref = only(predict(model_dir, run_files["parquet"]))
    a = np.column_stack([sig.channels[c] for c in B1_ACC])
    npy = tmp_path / "acc.npy"
    np.save(npy, a)
    positional = only(predict(model_dir, npy, fs_hz=10000.0, speed_hz=21.0, channels=B1_ACC))
    indexed = only(predict(model_dir, npy, fs_hz=10000.0, speed_hz=21.0,
                           channels=[f"{j}={c}" for j, c in enumerate(B1_ACC)]))
    csv = tmp_path / "acc.csv"
    pd.DataFrame(a, columns=["accx", "accy", "accz"]).to_csv(csv, index=False)
    mapped = only(predict(model_dir, csv, fs_hz=10000.0, speed_hz=21.0,
                          channels=[f"acc{q}={c}" for q, c in zip("xyz", B1_ACC)]))
    for row in (positional, indexed, mapped):
        assert row["predicted"] == ref["predicted"]
        for c, p in ref["probabilities"].items():
            assert row["probabilities"][c] == pytest.approx(p, abs=1e-3)


def test_higher_rate_is_resampled_and_longer_records_are_segmented(b1_model, run_files, tmp_path):
    model_dir = b1_model[1]
    sig = run_files["signals"]
    a = np.column_stack([sig.channels[c] for c in B1_ACC]).astype(np.float64)
    ref = only(predict(model_dir, run_files["parquet"]))
    # 12.8 kHz = 10 kHz x 32/25; the run is band-limited to 4 kHz, so resampling is lossless there
    up = tmp_path / "up.npy"
    np.save(up, resample_poly(a, 32, 25, axis=0))
    res = predict(model_dir, up, fs_hz=12800.0, speed_hz=21.0, channels=B1_ACC)
    assert only(res)["predicted"] == ref["predicted"]
    assert any("resampled" in w for w in res["warnings"])
    # the same record twice: two identical segments, so the mean probabilities are those of one
    twice = tmp_path / "twice.npy"
    np.save(twice, np.concatenate([a, a]))
    row = only(predict(model_dir, twice, fs_hz=10000.0, speed_hz=21.0, channels=B1_ACC))
    assert row["segments"] == 2
    for c, p in ref["probabilities"].items():
        assert row["probabilities"][c] == pytest.approx(p, abs=1e-6)


def _refusal(model_dir, path, **kw):
    with pytest.raises(InputError) as exc:
        predict(model_dir, path, **kw)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_refusals(trained, b1_model, run_files, tmp_path):
    model_dir, b1_dir = trained[1], b1_model[1]
    sig = run_files["signals"]
    frame = sig.to_frame()
    ext = {"fs_hz": 10000.0, "speed_hz": 21.0}
    # a channel the model uses is missing
    no_b3 = tmp_path / "no_b3.csv"
    frame.drop(columns=["b3_ax_m_s2"]).to_csv(no_b3, index=False)
    assert "b3_ax_m_s2" in _refusal(model_dir, no_b3, **ext)
    # fs too low for the lines and order bands the model uses (2 kHz: Nyquist 1 kHz < 128 x 21 Hz)
    a = np.column_stack([sig.channels[c] for c in B1_ACC]).astype(np.float64)
    low = tmp_path / "low.npy"
    np.save(low, resample_poly(a, 1, 5, axis=0))
    assert "too low" in _refusal(b1_dir, low, fs_hz=2000.0, speed_hz=21.0, channels=B1_ACC)
    # shorter than the 1 s records the model was trained on
    short = tmp_path / "short.npy"
    np.save(short, a[: len(a) // 2])
    assert "too short" in _refusal(b1_dir, short, channels=B1_ACC, **ext)
    # external samples need the sampling rate and the speed
    assert "--fs-hz" in _refusal(model_dir, run_files["csv"], speed_hz=21.0)
    assert "--speed-hz" in _refusal(model_dir, run_files["csv"], fs_hz=10000.0)
    # no such model, not a model directory
    assert "no such model directory" in _refusal(tmp_path / "nothing", run_files["csv"], **ext)
    assert "not a faultgen model directory" in _refusal(tmp_path, run_files["csv"], **ext)
    # a mapping to a name that is not a channel, an unknown column, an unknown file type
    assert "not a faultgen channel" in _refusal(b1_dir, short, channels=["0=acc_x"], **ext)
    assert "no column" in _refusal(model_dir, run_files["csv"], channels=["accz=b1_az_m_s2"], **ext)
    txt = tmp_path / "x.txt"
    txt.write_text("1,2,3\n")
    assert "allowed" in _refusal(model_dir, txt, **ext)
    # a run's metadata wins: a contradicting --speed-hz is refused
    assert "gives 21 Hz as its speed" in _refusal(model_dir, run_files["parquet"], speed_hz=25.0)


def test_cli_predict(trained, run_files, tmp_path):
    model_dir = trained[1]
    cli = [sys.executable, "-m", "faultgen.cli", "predict", str(model_dir)]
    ok = subprocess.run(cli + [str(run_files["csv"]), "--fs-hz", "10000", "--input-speed-hz", "21", "--json"],
                        capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    doc = json.loads(ok.stdout)
    assert doc["predictions"][0]["predicted"] == "outer" and "report" not in doc
    no_b1 = tmp_path / "no_b1.csv"
    run_files["signals"].to_frame().drop(columns=["b1_ax_m_s2"]).to_csv(no_b1, index=False)
    bad = subprocess.run(cli + [str(no_b1), "--fs-hz", "10000", "--input-speed-hz", "21"], capture_output=True,
                         text=True, timeout=300)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.startswith("error: ") and bad.stderr.count("\n") == 1 and "b1_ax_m_s2" in bad.stderr
