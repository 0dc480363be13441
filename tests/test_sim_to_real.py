"""benchmarks/sim_to_real.py: the bookkeeping of several training draws (no real data here)."""
import pytest


@pytest.fixture(scope="module")
def s2r(benchmark_module):
    return benchmark_module("sim_to_real")


def _draw(f1, acc, healthy, rule_f1=0.72, with_mfpt=True):
    r = {"cwru all": {"rf": {"macro_f1": f1}, "envelope-rule": {"macro_f1": rule_f1}},
         "cwru diagnosable": {"rf": {"accuracy": acc}, "envelope-rule": {"accuracy": 1.0}},
         "cwru healthy record": {"rf": {"accuracy": healthy}, "envelope-rule": {"accuracy": 1.0}}}
    if with_mfpt:
        r["mfpt all"] = {"rf": {"accuracy": 1.0}, "envelope-rule": {"accuracy": 1.0}}
    return r


def test_summary_gives_mean_min_max_per_target_and_model_in_seed_order(s2r):
    by_seed = {14: _draw(0.57, 32 / 33, 0.0), 15: _draw(0.57, 1.0, 1.0), 16: _draw(0.60, 31 / 33, 1.0)}
    out = s2r.summarise_seeds(by_seed)
    f1 = out["cwru all: macro_f1"]["rf"]
    assert f1["values"] == [0.57, 0.57, 0.60]
    assert f1["mean"] == pytest.approx(0.58) and f1["min"] == 0.57 and f1["max"] == 0.60
    assert out["cwru healthy record: accuracy"]["rf"]["mean"] == pytest.approx(2 / 3)
    rule = out["cwru all: macro_f1"]["envelope-rule"]
    assert rule["min"] == rule["max"] == 0.72          # trains on nothing: the same in every draw
    assert set(out) == {"cwru all: macro_f1", "cwru diagnosable: accuracy", "mfpt all: accuracy",
                        "cwru healthy record: accuracy"}


def test_summary_leaves_out_what_a_draw_lacks(s2r):
    out = s2r.summarise_seeds({1: _draw(0.5, 1.0, 1.0), 2: _draw(0.6, 1.0, 1.0, with_mfpt=False)})
    assert "mfpt all: accuracy" not in out and "cwru all: macro_f1" in out


def test_a_training_draw_is_generated_with_its_seed(s2r, tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(s2r, "faultgen", lambda *args: calls.append(args) or "")
    out = s2r.training_set("cwru_train", tmp_path / "seed-16", 2, None, seed=16)
    assert out == tmp_path / "seed-16" / "cwru_train"
    args = calls[0]
    assert args[0] == "generate" and ("--set", "sampling.seed=16") == args[args.index("--set"):args.index("--set") + 2]
    calls.clear()
    s2r.training_set("cwru_train", tmp_path, 2, None)
    assert "--set" not in calls[0]                      # the recipe's own seed


def test_several_seeds_run_the_protocol_per_draw_in_its_own_cache(s2r, tmp_path, monkeypatch, capsys):
    calls = []

    def fake_run(recordings, cache, jobs, scenarios, reuse, seed=None):
        calls.append((cache, seed))
        return _draw(0.5 + seed / 100, 1.0, float(seed % 2))

    monkeypatch.setattr(s2r, "run", fake_run)
    monkeypatch.setattr(s2r, "print_results", lambda results, cache: None)
    out = s2r.main(["--recordings", "x.parquet", "--cache", str(tmp_path), "--seeds", "3", "4",
                    "--json", str(tmp_path / "r.json")])
    assert calls == [(tmp_path / "seed-3", 3), (tmp_path / "seed-4", 4)]
    assert set(out) == {"seeds", "summary"} and list(out["seeds"]) == ["3", "4"]
    assert out["summary"]["cwru healthy record: accuracy"]["rf"]["values"] == [1.0, 0.0]
    assert (tmp_path / "r.json").is_file()
    assert "Over 2 draws" in capsys.readouterr().out


def test_a_repeated_seed_is_refused(s2r, capsys):
    with pytest.raises(SystemExit) as e:
        s2r.main(["--recordings", "x.parquet", "--seeds", "14", "14"])
    assert e.value.code == 2 and "each seed once" in capsys.readouterr().err
