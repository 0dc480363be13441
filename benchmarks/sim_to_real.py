"""Sim-to-real: classifiers trained only on faultgen simulations, scored on real recordings.

Protocol (README, "Sim-to-real"):

1. generate each rig's training set from its recipe (``recipes/cwru_train.toml``,
   ``recipes/mfpt_train.toml``: the rig with domain randomisation) — simulated data only;
2. train the default model (``rf``, the dimensionless ``diagnostic`` feature set) on the
   rig's sensor channel (``de_acc_g``, ``test_acc_g``), with a random split for the
   simulated score; save the training-free envelope rule beside it
   (``--model envelope-rule``: band-pass 2-5.5 kHz, Hilbert envelope, the largest line at
   BPFI/BPFO/2 BSF within 2 % over the median envelope level, threshold 5 fixed in advance);
3. ``faultgen predict`` both on the real recordings given by path (the recordings schema of
   README, "Real recordings": one row per record; the model in segments of its training
   length, classifying the mean of their features, the rule on each record whole), which are
   never used for anything else: no
   training, no threshold, no feature choice and no hyperparameter depends on them;
4. print accuracy, macro-F1 and per-class recall of both (and of the model with the segments'
   majority vote instead of their mean features, ``rf-vote``), over all records and over the
   diagnosable subset (CWRU: the healthy record and the inner/outer faults of 0.007 and
   0.021 in), and plot the confusion matrices;
5. severity, where the recordings state defect sizes (CWRU: 0.007/0.014/0.021/0.028 in =
   0.178/0.356/0.533/0.711 mm): train the defect-size regressor on the faulty rows of the
   same training set (``faultgen train DIR --target fault_size_m --model rf --split random``,
   log(size), :mod:`faultgen.ml.severity`), ``faultgen predict`` it on the recordings, and
   print Spearman's rank correlation and the mean prediction and MAE per true size over the
   faulty records of known size (the healthy record is excluded: it has no size); and the
   same over two subsets chosen without the regressor's results: the records whose *true*
   type is inner or outer (the types whose envelope lines the features read best), and the
   records the trained classifier (``rf`` above) *calls* inner or outer (what a user without
   labels would do).

Run: ``python benchmarks/sim_to_real.py --recordings PATH [PATH ...] [--cache DIR]`` or
``make sim2real REAL=DIR`` (every ``*.parquet`` of DIR). The training sets are cached in
``--cache`` (default ``data/sim2real``) and reused while they are of the same recipe and
faultgen code; one that ``faultgen generate --resume`` refuses (made from another state of
the recipe, its schema, the sampler or the code) is moved to ``<name>.stale`` and generated
afresh.
``--reuse`` takes a complete cached training set as it is, without asking ``faultgen
generate``, and records its fingerprint in the results.

``--seeds N [N ...]`` repeats steps 1-5 for each ``sampling.seed`` of the training recipes
(another draw of the same randomised rigs, cached in ``CACHE/seed-N``) and prints the mean,
min and max of the target scores over the draws: how much of a score is the draw of the
training set rather than the simulation. The seeds are a protocol choice made before any
draw is scored, and no draw is picked by its real score.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: rig of a recordings file (its ``dataset`` column): training recipe and sensor channel
RIGS = {"cwru_12k_drive_end": ("cwru_train", "de_acc_g"), "mfpt": ("mfpt_train", "test_acc_g")}
#: CWRU's diagnosable subset, after Smith & Randall 2015 (MSSP 64-65), whose benchmark finds most 0.007 in
#: and 0.021 in drive-end inner/outer records diagnosable by envelope analysis, the 0.014 in and ball records
#: mostly not: the healthy record and inner/outer faults of these sizes
DIAGNOSABLE_SIZES_M = (0.007 * 0.0254, 0.021 * 0.0254)
CLASSES = ["none", "inner", "outer", "ball"]
#: targets of issue #14 (trained only on simulated data)
TARGETS = {"cwru all": ("macro_f1", 0.80), "cwru diagnosable": ("accuracy", 0.97), "mfpt all": ("accuracy", 0.93)}


#: what ``generate --resume`` says of a cached training set of another recipe, code or scenario plan
STALE_CACHE_MESSAGES = ("was made from another recipe", "was made by other faultgen code", "has another scenario plan")


def faultgen(*args: str) -> str:
    """Run the faultgen CLI of this checkout; its stdout."""
    out = subprocess.run([sys.executable, "-m", "faultgen.cli", *args], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"faultgen {' '.join(args)} failed ({out.returncode}): {out.stderr.strip()}")
    return out.stdout


def training_set(recipe: str, cache: Path, jobs: int, scenarios: int | None, reuse: bool = False,
                 seed: int | None = None) -> Path:
    """The rig's training set in ``cache``: generated (or resumed) from ``recipe``, with
    ``sampling.seed = seed`` where given (another draw of the same randomised rig)."""
    out = cache / recipe
    if reuse and (out / "dataset.json").is_file():
        info = json.loads((out / "dataset.json").read_text())
        if info.get("completed"):
            return out
    args = ["generate", recipe, "--out", str(out), "--jobs", str(jobs), "--resume", "--quiet"]
    if scenarios:
        args += ["--set", f"sampling.scenarios={scenarios}"]
    if seed is not None:
        args += ["--set", f"sampling.seed={seed}"]
    try:
        faultgen(*args)
    except SystemExit as e:
        # a cache of an older recipe or faultgen (generate --resume refuses it): moved aside, never
        # deleted, and generated afresh
        if not any(m in str(e) for m in STALE_CACHE_MESSAGES):
            raise
        stale = out.with_name(out.name + ".stale")
        if stale.exists():
            shutil.rmtree(stale)
        out.rename(stale)
        print(f"{out}: made from another recipe or faultgen version; moved to {stale}, generating afresh",
              file=sys.stderr)
        faultgen(*args)
    return out


def models(data: Path, channel: str, cache: Path) -> dict:
    """The trained model and the envelope rule of a rig, saved under ``cache/models``."""
    out = {}
    for name, extra in (("rf", ["--model", "rf", "--split", "random"]), ("envelope-rule", ["--model", "envelope-rule"])):
        path = cache / "models" / f"{data.name}-{name}"
        doc = json.loads(faultgen("train", str(data), "--channel", channel, "--out", str(path), "--no-importance",
                                  "--json", *extra))
        out[name] = (path, doc)
    return out


def dataset_facts(data: Path) -> dict:
    """What a training set was made from (its dataset.json)."""
    info = json.loads((data / "dataset.json").read_text())
    return {k: info.get(k) for k in ("recipe_fingerprint", "code_fingerprint", "plan_hash", "created", "completed",
                                     "faultgen_version")}


def severity(data: Path, channel: str, cache: Path, rec: str, truth: pd.DataFrame, short: str) -> dict | None:
    """The defect-size regressor of a rig: trained on the simulated faulty rows, scored on the real records.

    None when the recordings state fewer than 3 distinct defect sizes (MFPT states none).
    """
    from faultgen.ml.severity import severity_mask, severity_metrics

    sizes = truth["fault_size_m"].to_numpy(float)
    if np.unique(sizes[np.isfinite(sizes) & (sizes > 0)]).size < 3:
        return None
    path = cache / "models" / f"{data.name}-size-rf"
    sim = json.loads(faultgen("train", str(data), "--target", "fault_size_m", "--model", "rf", "--split", "random",
                              "--channel", channel, "--out", str(path), "--json"))
    pred_path = cache / f"pred-{short}-size-rf.parquet"
    doc = json.loads(faultgen("predict", str(path), rec, "--out", str(pred_path), "--json"))
    pred = pd.DataFrame(doc["predictions"]).set_index("recording_id")
    called = pd.read_parquet(cache / f"pred-{short}-rf.parquet").set_index("recording_id")["fault_type"]
    t = truth.set_index("recording_id")
    ok = severity_mask(t["fault_type"].tolist(), t["fault_size_m"].tolist())
    t = t[ok]
    subsets = {"true inner/outer": t["fault_type"].isin(["inner", "outer"]),
               "classifier calls inner/outer": called.reindex(t.index).isin(["inner", "outer"])}
    out = {"simulated": {k: sim[k] for k in ("split", "n_train", "n_test", "spearman", "mae_m",
                                             "median_relative_error", "per_fault_type", "constant", "rows")},
           "all faulty": {k: doc[k] for k in ("scored", "spearman", "mae_m", "median_relative_error", "per_size",
                                              "per_fault_type", "excluded")}}
    for name, sel in subsets.items():
        sel = sel.to_numpy(bool)
        ids = t.index[sel]
        m = severity_metrics(t.loc[ids, "fault_size_m"], pred.loc[ids, "predicted"], t.loc[ids, "fault_type"],
                             per_size=True)
        out[name] = {"scored": m.pop("n"), **m}
    # the reference: the median size of the simulated faulty rows, predicted for every record
    table = pd.read_parquet(data / "features.parquet", columns=["fault_type", "fault_size_m"])
    median = float(np.median(table["fault_size_m"][severity_mask(table["fault_type"].tolist(),
                                                                 table["fault_size_m"].tolist())]))
    for name in ("all faulty", *subsets):
        ids = t.index if name == "all faulty" else t.index[subsets[name].to_numpy(bool)]
        true = t.loc[ids, "fault_size_m"].to_numpy(float)
        if not len(true):
            continue
        out[name]["constant"] = {"size_m": median, "mae_m": float(np.mean(np.abs(median - true))),
                                 "median_relative_error": float(np.median(np.abs(median - true) / true))}
    out["model_dir"] = str(path)
    return out


def print_severity(key: str, res: dict) -> None:
    sim = res["simulated"]
    print(f"\nSeverity, {key}: rf regressor of log(fault_size_m) trained on {sim['rows']['faulty']} simulated faulty "
          f"rows; simulated held-out ({sim['split']}, {sim['n_test']} rows): Spearman {sim['spearman']:.2f}, MAE "
          f"{1e3 * sim['mae_m']:.3f} mm, median relative error {sim['median_relative_error']:.2f}")
    for name in ("all faulty", "true inner/outer", "classifier calls inner/outer"):
        m = res[name]
        if not m["scored"]:
            print(f"  real, {name}: no record")
            continue
        rho = "n/a" if m["spearman"] is None else f"{m['spearman']:.2f}"
        c = m["constant"]
        print(f"  real, {name} ({m['scored']} records): Spearman {rho}, MAE {1e3 * m['mae_m']:.3f} mm, median "
              f"relative error {m['median_relative_error']:.2f} (the simulated median {1e3 * c['size_m']:.3f} mm "
              f"everywhere: MAE {1e3 * c['mae_m']:.3f} mm, median relative error {c['median_relative_error']:.2f})")
        for r in m.get("per_size", []):
            print(f"    true {1e3 * r['size_m']:.3f} mm ({r['n']:2d}): mean predicted {1e3 * r['mean_pred_m']:.3f} mm, "
                  f"MAE {1e3 * r['mae_m']:.3f} mm")
    print(f"  excluded: {res['all faulty']['excluded']['reason']}")


def scores(table: pd.DataFrame) -> dict:
    from sklearn.metrics import accuracy_score, confusion_matrix, f1_score, recall_score

    y, p = table["fault_type_true"].astype(str), table["fault_type"].astype(str)
    labels = [c for c in CLASSES if c in set(y) | set(p)]
    return {"n": int(len(table)), "accuracy": float(accuracy_score(y, p)),
            "macro_f1": float(f1_score(y, p, labels=sorted(set(y)), average="macro", zero_division=0)),
            "recall": dict(zip(labels, (float(v) for v in recall_score(y, p, labels=labels, average=None,
                                                                        zero_division=0)))),
            "correct": int((y == p).sum()), "labels": labels,
            "confusion": confusion_matrix(y, p, labels=labels).tolist()}


def subsets(truth: pd.DataFrame, rig: str) -> dict:
    all_ = np.ones(len(truth), bool)
    if rig != "cwru_12k_drive_end":
        return {"all": all_}
    size = truth["fault_size_m"].to_numpy(float)
    diag = (truth["fault_type"] == "none").to_numpy() | (
        truth["fault_type"].isin(["inner", "outer"]).to_numpy()
        & np.any([np.isclose(size, s, rtol=0.02) for s in DIAGNOSABLE_SIZES_M], axis=0))
    return {"all": all_, "diagnosable": diag, "healthy record": (truth["fault_type"] == "none").to_numpy()}


def plot(results: dict, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    keys = [k for k in results if k.endswith(" all")]
    fig = Figure(figsize=(4.2 * len(keys), 7.6), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, len(keys), squeeze=False)
    for col, key in enumerate(keys):
        for row, model in enumerate(("rf", "envelope-rule")):
            s = results[key][model]
            ax = axes[row][col]
            cm = np.asarray(s["confusion"])
            ax.imshow(cm, cmap="Blues")
            ax.set_xticks(range(len(s["labels"])), s["labels"])
            ax.set_yticks(range(len(s["labels"])), s["labels"])
            for i in range(cm.shape[0]):
                for j in range(cm.shape[1]):
                    ax.text(j, i, cm[i, j], ha="center", va="center")
            ax.set_title(f"{key}: {model}\naccuracy {s['accuracy']:.2f}, macro-F1 {s['macro_f1']:.2f}")
            ax.set_xlabel("predicted")
            ax.set_ylabel("true")
    fig.savefig(path, dpi=110)


def run(recordings: list[str], cache: Path, jobs: int, scenarios: int | None, reuse: bool,
        seed: int | None = None) -> dict:
    """Steps 1-5 of the protocol for one draw of the training sets (``seed``: their
    ``sampling.seed``, None for the recipes' own); the results by recordings subset and model."""
    cache.mkdir(parents=True, exist_ok=True)
    results = {}
    for rec in recordings:
        truth = pd.read_parquet(rec, columns=["recording_id", "dataset", "fault_type", "fault_size_m"])
        rig = str(truth["dataset"].iloc[0])
        if rig not in RIGS:
            raise SystemExit(f"{rec}: dataset {rig!r}: allowed {', '.join(RIGS)}")
        recipe, channel = RIGS[rig]
        data = training_set(recipe, cache, jobs, scenarios, reuse, seed)
        results.setdefault("training sets", {})[data.name] = dataset_facts(data)
        trained = models(data, channel, cache)
        short = rig.split("_")[0]
        # the trained model as predict's default combines a record's segments (their mean features), and
        # with the majority vote of its segments beside it (rf-vote; README, "Sim-to-real")
        runs = [(m, path, doc, []) for m, (path, doc) in trained.items()]
        runs.insert(1, ("rf-vote", trained["rf"][0], trained["rf"][1], ["--aggregate", "vote"]))
        for model, path, doc, extra in runs:
            pred_path = cache / f"pred-{short}-{model}.parquet"
            faultgen("predict", str(path), str(rec), "--out", str(pred_path), *extra)
            pred = pd.read_parquet(pred_path).merge(truth[["recording_id", "fault_size_m"]], on="recording_id")
            if "fault_type_true" not in pred:
                pred = pred.merge(truth[["recording_id", "fault_type"]].rename(columns={"fault_type": "fault_type_true"}),
                                  on="recording_id")
            order = pred.set_index("recording_id").loc[truth["recording_id"]].reset_index()
            for name, mask in subsets(truth, rig).items():
                key = f"{short} {name}"
                results.setdefault(key, {})[model] = scores(order[mask])
            results.setdefault(f"{short} simulated", {})[model] = doc.get("scores", doc.get("macro_f1"))
        sev = severity(data, channel, cache, rec, truth, short)
        if sev is not None:
            results[f"{short} severity"] = sev
    return results


def print_results(results: dict, cache: Path) -> None:
    """The table, the target lines and severity of one draw; its confusion-matrix figure in ``cache``."""
    print("\nSim-to-real (trained only on faultgen simulations; real recordings used only here, to score)")
    print(f"{'recordings':<22} {'model':<14} {'n':>3} {'accuracy':>9} {'macro-F1':>9} {'correct':>8}  recall")
    for key, by_model in results.items():
        if key.endswith(("simulated", "severity")) or key == "training sets":
            continue
        for model, s in by_model.items():
            recall = ", ".join(f"{c} {v:.2f}" for c, v in s["recall"].items())
            print(f"{key:<22} {model:<14} {s['n']:3d} {s['accuracy']:9.2f} {s['macro_f1']:9.2f} "
                  f"{s['correct']:4d}/{s['n']:<3d}  {recall}")
    for key, (metric, target) in TARGETS.items():
        if key in results:
            got = results[key]["rf"][metric]
            # four decimals: 32/33 = 0.9697 must not read as the 0.97 it misses
            print(f"target {key}: {metric} >= {target:.2f}: rf {got:.4f} ({'met' if got >= target else 'not met'}), "
                  f"envelope rule {results[key]['envelope-rule'][metric]:.4f}")
    for key in [k for k in results if k.endswith(" severity")]:
        print_severity(key, results[key])
    figure = cache / "sim_to_real_confusion.png"
    plot(results, figure)
    print(f"confusion matrices: {figure}")


#: what the seeds' summary reports: (results key, metric) of every target, and the healthy record
SUMMARY_METRICS = [(key, metric) for key, (metric, _) in TARGETS.items()] + [("cwru healthy record", "accuracy")]


def summarise_seeds(by_seed: dict) -> dict:
    """Mean, min and max over the training draws of every :data:`SUMMARY_METRICS` entry and model.

    ``by_seed``: seed -> the results of :func:`run`. Returns ``{"<key>: <metric>": {model: {"mean",
    "min", "max", "values"}}}`` for the entries every draw has; the values in the seeds' order.
    """
    out = {}
    for key, metric in SUMMARY_METRICS:
        if not all(key in r for r in by_seed.values()):
            continue
        models_ = [m for m in next(iter(by_seed.values()))[key] if all(m in r[key] for r in by_seed.values())]
        row = {}
        for model in models_:
            values = [float(r[key][model][metric]) for r in by_seed.values()]
            row[model] = {"mean": float(np.mean(values)), "min": min(values), "max": max(values), "values": values}
        out[f"{key}: {metric}"] = row
    return out


def print_summary(summary: dict, seeds: list) -> None:
    print(f"\nOver {len(seeds)} draws of the training sets (sampling.seed {', '.join(map(str, seeds))}); "
          "the envelope rule trains on nothing, so its values must not move")
    print(f"{'target':<34} {'model':<14} {'mean':>7} {'min':>7} {'max':>7}  per seed")
    for name, row in summary.items():
        for model, v in row.items():
            per = ", ".join(f"{x:.4f}" for x in v["values"])
            print(f"{name:<34} {model:<14} {v['mean']:7.4f} {v['min']:7.4f} {v['max']:7.4f}  {per}")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", nargs="+", required=True, help="recordings tables (README, \"Real recordings\")")
    ap.add_argument("--cache", default=str(ROOT / "data" / "sim2real"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--scenarios", type=int, default=None, help="override sampling.scenarios (quicker, worse)")
    ap.add_argument("--seeds", type=int, nargs="+", default=None,
                    help="repeat the protocol for these sampling.seed values of the training recipes (each "
                         "draw cached in CACHE/seed-N) and print the spread of the scores over them")
    ap.add_argument("--json", default=None, help="also write the results here")
    ap.add_argument("--reuse", action="store_true",
                    help="use complete cached training sets as they are (no faultgen generate call)")
    args = ap.parse_args(argv)
    if args.seeds is not None and len(set(args.seeds)) != len(args.seeds):
        ap.error(f"--seeds {' '.join(map(str, args.seeds))}: each seed once (a repeated draw is the same draw)")
    cache = Path(args.cache)
    if args.seeds is None:
        results = run(args.recordings, cache, args.jobs, args.scenarios, args.reuse)
        print_results(results, cache)
    else:
        by_seed = {}
        for seed in args.seeds:
            print(f"\n=== training draw sampling.seed = {seed}")
            by_seed[seed] = run(args.recordings, cache / f"seed-{seed}", args.jobs, args.scenarios, args.reuse, seed)
            print_results(by_seed[seed], cache / f"seed-{seed}")
        summary = summarise_seeds(by_seed)
        print_summary(summary, args.seeds)
        results = {"seeds": {str(k): v for k, v in by_seed.items()}, "summary": summary}
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
