"""Reports of the baseline classifiers: the Markdown report, its figures, the console text.

Figures are drawn on :class:`matplotlib.figure.Figure` with the Agg canvas directly (no
pyplot state, no display needed).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["confusion_figure", "importance_figure", "train_markdown", "train_text", "predict_text", "severity_figure",
           "severity_markdown", "severity_text", "severity_predict_text"]

TOP_KINDS = 15
TOP_CHANNELS = 10


def _figure(width_in, height_in):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def confusion_figure(path, confusion, labels, title: str = "") -> Path:
    """PNG of a confusion matrix: counts, shaded by the fraction of the true class (row)."""
    cm = np.asarray(confusion, dtype=float)
    rows = cm.sum(axis=1, keepdims=True)
    frac = np.divide(cm, rows, out=np.zeros_like(cm), where=rows > 0)
    n = len(labels)
    fig = _figure(1.6 + 0.75 * n, 1.3 + 0.65 * n)
    ax = fig.add_subplot()
    im = ax.imshow(frac, cmap="Blues", vmin=0.0, vmax=1.0)
    for i in range(n):
        for j in range(n):
            ax.text(j, i, f"{int(cm[i, j])}", ha="center", va="center",
                    color="white" if frac[i, j] > 0.6 else "black", fontsize=9)
    ax.set_xticks(range(n), [str(c) for c in labels], rotation=45, ha="right")
    ax.set_yticks(range(n), [str(c) for c in labels])
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    if title:
        ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="fraction of the true class", shrink=0.8)
    path = Path(path)
    fig.savefig(path)
    return path


def _informative(rows, top):
    """The first ``top`` groups whose permutation changed the score (all when none did)."""
    some = [r for r in rows if r["importance"] != 0.0 or r["std"] != 0.0]
    return (some or rows)[:top]


def importance_figure(path, importance: dict) -> Path:
    """PNG of the grouped permutation importances: top feature kinds and top channels."""
    kinds = _informative(importance["by_kind"], TOP_KINDS)
    chans = _informative(importance["by_channel"], TOP_CHANNELS)
    fig = _figure(9.0, 0.5 + 0.28 * max(len(kinds), len(chans), 4))
    for k, (rows, title) in enumerate(((kinds, "feature kind (all channels)"), (chans, "channel (all features)"))):
        ax = fig.add_subplot(1, 2, k + 1)
        names = [r["name"] for r in rows][::-1]
        vals = [r["importance"] for r in rows][::-1]
        errs = [r["std"] for r in rows][::-1]
        ax.barh(range(len(rows)), vals, xerr=errs, color="tab:blue", alpha=0.8)
        ax.set_yticks(range(len(rows)), names, fontsize=7)
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set_xlabel("drop of macro-F1 when permuted")
        ax.set_title(title, fontsize=9)
    path = Path(path)
    fig.savefig(path)
    return path


def _fmt_speeds(speeds, most: int = 12) -> str:
    """The speeds, or for more than ``most`` of them (continuous speeds) their count and range."""
    if len(speeds) > most:
        return f"{len(speeds)} speeds {min(speeds):.4g}-{max(speeds):.4g}"
    return ", ".join(f"{s:g}" for s in speeds)


def split_sentence(ev: dict) -> str:
    """One sentence describing the evaluation split."""
    d = ev["split_detail"]
    if ev["split"] == "speed":
        return (f"held-out operating speeds: trained on {_fmt_speeds(d['train_speeds_hz'])} Hz, tested on "
                f"{_fmt_speeds(d['test_speeds_hz'])} Hz ({d['speed_bins']} speed bins, {d['binning']}; "
                f"{d['rule']})")
    if ev["split"] == "group":
        return (f"GroupKFold over {d['groups']} operating conditions (speed bin x torque x snr), {d['folds']} "
                f"folds, pooled out-of-fold predictions; n_train is the mean per fold")
    if ev["split"] == "extrapolate":
        lo, hi = d["train_speed_range_hz"]
        tlo, thi = d["test_speed_range_hz"]
        return f"extrapolation: trained on {lo:.4g}-{hi:.4g} Hz, tested on {tlo:.4g}-{thi:.4g} Hz ({d['rule']})"
    if "column" in d:
        (a, b), (c, e) = d["test_ranges"]
        from ..dataset.sampler import param_key

        return (f"held-out domain, {param_key(d['column'])} "
                f"(drawn {d['range'][0]:.4g}-{d['range'][1]:.4g}): tested on {a:.4g}-{b:.4g}, then on {c:.4g}-{e:.4g}, "
                f"each trained on the rest ({d['not_drawn']} rows without it trained on in both); pooled out-of-fold "
                f"predictions, n_train is the mean per fold")
    return f"{d['rule']}. WARNING: {d['warning']}"


def _md_table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def train_markdown(ev: dict, meta: dict, figures: dict) -> str:
    """The Markdown report of a training run (written as ``MODEL_DIR/report.md``)."""
    prov = meta["provenance"]
    lines = [f"# Fault classifier: `{ev['target']}` ({ev['model']})", ""]
    lines += [f"Model `{meta['model_name']}`: {meta['model_description']}. Trained {meta['trained']} with "
              f"faultgen {meta['faultgen_version']} (scikit-learn {meta['sklearn_version']}) on the dataset "
              f"`{prov['dataset_path']}` ({prov['rows']} finished scenarios, created {prov.get('created')}, "
              f"dataset.json sha256 `{prov['dataset_json_sha256'][:16]}`).", ""]
    lines += ["## Evaluation", "", f"Split `{ev['split']}`: {split_sentence(ev)}.", ""]
    if ev["optimistic"]:
        lines += ["> **Optimistic.** The random split puts runs of one operating condition on both sides; "
                  "compare models with `--split speed` or `--split group`.", ""]
    lines += _md_table(["metric", "value"], [
        ["macro-F1", f"{ev['macro_f1']:.3f}"], ["balanced accuracy", f"{ev['balanced_accuracy']:.3f}"],
        ["accuracy", f"{ev['accuracy']:.3f}"],
        ["chance macro-F1 (1 / classes)", f"{ev['chance_macro_f1']:.3f}"],
        ["training rows", ev["n_train"]], ["test rows", ev["n_test"]], ["features", ev["n_features"]]])
    lines += ["", "### Per class", ""]
    lines += _md_table(["class", "precision", "recall", "F1", "support"],
                       [[c, f"{r['precision']:.3f}", f"{r['recall']:.3f}", f"{r['f1-score']:.3f}", r["support"]]
                        for c, r in ev["per_class"].items()])
    lines += ["", "### Confusion matrix (rows true, columns predicted)", "",
              f"![confusion matrix]({figures['confusion']})", ""]
    lines += _md_table(["true \\ predicted"] + [str(c) for c in ev["labels"]],
                       [[str(c)] + row for c, row in zip(ev["labels"], ev["confusion_matrix"])])
    imp = ev.get("importance")
    if imp:
        lines += ["", "## Feature importance", "", f"{imp['method']}. A feature kind is one quantity of every "
                  "channel (amplitude and SNR of a line together); a channel is all its features.", "",
                  f"![feature importance]({figures['importance']})", ""]
        for key, head, top in (("by_kind", "feature kind", TOP_KINDS), ("by_channel", "channel", TOP_CHANNELS)):
            shown = _informative(imp[key], top)
            lines += _md_table([head, "macro-F1 drop", "std"],
                               [[f"`{r['name']}`", f"{r['importance']:.3f}", f"{r['std']:.3f}"] for r in shown])
            rest = len(imp[key]) - len(shown)
            lines += ["", f"({rest} other {head} groups not shown; permuting them changed the score "
                          "less, most of them not at all.)" if rest else "", ""]
    lines += ["", "## The saved model", ""]
    lines += [f"- Refit on all {prov['rows']} rows after the evaluation: the scores above are those of models "
              "that never saw their test rows; the saved model has seen every row of this dataset, so its "
              "predictions on this dataset are in-sample.",
              f"- {len(meta['features'])} features of {len(meta['channels'])} channels: "
              f"{', '.join(meta['channels'])}.",
              f"- Trained on records of {meta['signals']['duration_s']} s at {meta['signals']['fs_hz']} Hz, input "
              f"speeds {meta['signals']['speed_min_hz']:g}-{meta['signals']['speed_max_hz']:g} Hz; "
              f"{_machine_summary(meta['geometry'])}.",
              "- Files: `model.joblib` (the fitted pipeline), `model.json` (feature list, FeatureConfig, "
              "machine geometry, provenance, these scores).", ""]
    fs = meta["signals"]["fs_hz"]
    chans = meta["channels"]
    if len(chans) <= 3:
        external = (f"faultgen predict {meta['model_dir']} samples.csv --fs-hz {fs:g} --speed-hz 20 "
                    + " ".join(f"--channel col{k + 1}={c}" for k, c in enumerate(chans)))
    else:
        external = (f"faultgen predict {meta['model_dir']} samples.csv --fs-hz {fs:g} --speed-hz 20   "
                    f"# columns named {chans[0]}, ... (all {len(chans)} channels)")
    lines += ["Use it:", "", "```", f"faultgen predict {meta['model_dir']} RUN.parquet",
              f"faultgen predict {meta['model_dir']} DATASET_DIR", external, "```", ""]
    return "\n".join(lines)


def train_text(ev: dict, meta: dict) -> str:
    """The console summary of a training run."""
    lines = [f"trained {ev['model']} for {ev['target']} on {meta['provenance']['dataset_path']} "
             f"({meta['provenance']['rows']} rows, {ev['n_features']} features, set "
             f"{ev.get('feature_set', meta.get('feature_set', 'all'))})",
             f"evaluation, split {ev['split']}: {split_sentence(ev)}",
             f"  macro-F1 {ev['macro_f1']:.3f}, balanced accuracy {ev['balanced_accuracy']:.3f}, accuracy "
             f"{ev['accuracy']:.3f} (chance macro-F1 {ev['chance_macro_f1']:.3f}); {ev['n_train']} training, "
             f"{ev['n_test']} test rows" + ("  [OPTIMISTIC: random split]" if ev["optimistic"] else "")]
    width = max(len(str(c)) for c in ev["labels"]) + 2
    lines.append("  confusion (rows true, columns predicted):")
    lines.append("  " + " " * width + "".join(f"{str(c):>{width}}" for c in ev["labels"]))
    for c, row in zip(ev["labels"], ev["confusion_matrix"]):
        lines.append("  " + f"{str(c):>{width}}" + "".join(f"{v:>{width}d}" for v in row))
    imp = ev.get("importance")
    if imp:
        top = ", ".join(f"{r['name']} {r['importance']:.2f}" for r in imp["by_kind"][:5])
        lines.append(f"  most important feature kinds (macro-F1 drop): {top}")
    return _closing_lines(lines, ev, meta, "every model type", "macro-F1",
                          lambda v: f"{v['macro_f1']:.3f}", "all rows")


def _closing_lines(lines: list, ev: dict, meta: dict, who: str, metric: str, value, rows: str) -> str:
    """``lines`` and the last two of a training summary (every model type's score, where the model went)."""
    others = ev.get("models") or {}
    if len(others) > 1:
        lines.append(f"  {who} on the same split and columns ({metric}): "
                     + ", ".join(f"{k} {value(v)}" for k, v in others.items()))
    lines.append(f"model refit on {rows}, saved to {meta['model_dir']} (report.md, model.joblib, model.json)")
    return "\n".join(lines)


def predict_text(result: dict) -> str:
    """The console text of a prediction."""
    labels = [str(c) for c in result["labels"]]
    lines = [f"model {result['model_dir']} ({result['model']}, target {result['target']}); input {result['input']} "
             f"({result['input_kind']})"]
    lines += [f"note: {w}" for w in result.get("warnings", [])]
    rows = result["predictions"]
    key = "scenario_id" if rows and "scenario_id" in rows[0] else "input"
    show = rows if len(rows) <= 40 else rows[:40]
    head = f"{key:>12}  {'predicted':>10}  " + "  ".join(f"{'p(' + c + ')':>9}" for c in labels)
    if rows and "true" in rows[0]:
        head += f"  {'true':>8}"
    lines.append(head)
    for r in show:
        name = r[key] if key == "scenario_id" else Path(str(r[key])).name
        line = f"{str(name):>12}  {str(r['predicted']):>10}  " + "  ".join(
            f"{r['probabilities'][c]:9.3f}" for c in labels)
        if "true" in r:
            line += f"  {str(r['true']):>8}"
        lines.append(line)
    if len(rows) > len(show):
        lines.append(f"... {len(rows) - len(show)} more rows (use --json for all)")
    if result.get("accuracy") is not None:
        lines.append(f"accuracy against the dataset's labels: {result['accuracy']:.3f} "
                     f"(macro-F1 {result['macro_f1']:.3f}, {len(rows)} rows)")
    return "\n".join(lines)


def _machine_summary(geometry: dict) -> str:
    """Teeth of the meshes and balls of the bearings of a stored machine (flat or component form)."""
    if "gear" in geometry:
        return f"teeth {geometry['gear']['teeth']}, {geometry['bearing']['ball_count']} balls"
    meshes = [f"teeth {list(m['teeth'])}" for m in geometry.get("meshes", {}).values()]
    bearings = [f"{n} {b.get('designation') or ''} {b['ball_count']} balls".replace("  ", " ")
                for n, b in geometry.get("bearings", {}).items()]
    return ", ".join(meshes + bearings)


# --------------------------------------------------------------------------- severity (faultgen.ml.severity)
def _mm(v) -> str:
    """A size in m as mm with 3 decimals ("n/a" for None)."""
    return "n/a" if v is None else f"{1e3 * v:.3f}"


def _num(v, digits: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{digits}f}"


def severity_figure(path, true_m, pred_m, fault_type, title: str = "") -> Path:
    """PNG of predicted against true defect sizes (mm, log axes) of held-out rows, by fault type."""
    t, p = 1e3 * np.asarray(true_m, dtype=float), 1e3 * np.asarray(pred_m, dtype=float)
    ft = np.asarray([str(v) for v in fault_type])
    fig = _figure(4.6, 4.2)
    ax = fig.add_subplot()
    for k, colour in (("inner", "tab:red"), ("outer", "tab:blue"), ("ball", "tab:green")):
        sel = ft == k
        if sel.any():
            ax.scatter(t[sel], p[sel], s=12, alpha=0.7, color=colour, label=k)
    lo, hi = float(min(t.min(), p.min())) * 0.9, float(max(t.max(), p.max())) * 1.1
    ax.plot([lo, hi], [lo, hi], color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("true defect size [mm]")
    ax.set_ylabel("predicted defect size [mm]")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    path = Path(path)
    fig.savefig(path)
    return path


def _severity_rows(ev: dict) -> list:
    rows = [["all", ev["n"], _num(ev["spearman"]), _mm(ev["mae_m"]), _num(ev["median_relative_error"])]]
    rows += [[k, r["n"], _num(r["spearman"]), _mm(r["mae_m"]), _num(r["median_relative_error"])]
             for k, r in ev.get("per_fault_type", {}).items()]
    c = ev["constant"]
    rows.append(["constant (training median)", c["n"], "-", _mm(c["mae_m"]), _num(c["median_relative_error"])])
    return rows


def severity_markdown(ev: dict, meta: dict, figure: str) -> str:
    """The Markdown report of a severity regressor (``MODEL_DIR/report.md``)."""
    prov = meta["provenance"]
    rows = ev["rows"]
    lines = [f"# Severity regressor: `{ev['target']}` ({ev['model']})", "",
             f"Model `{meta['model_name']}`: {meta['model_description']}. Trained {meta['trained']} with faultgen "
             f"{meta['faultgen_version']} (scikit-learn {meta['sklearn_version']}) on the {rows['faulty']} faulty rows "
             f"of `{prov['dataset_path']}` (defect sizes {_mm(rows['size_range_m'][0])}-{_mm(rows['size_range_m'][1])} "
             f"mm; {rows['healthy_left_out']} healthy rows left out: a healthy run has no defect size).", "",
             "## Evaluation", "", f"Split `{ev['split']}`: {split_sentence(ev)}.", ""]
    if ev["optimistic"]:
        lines += ["> **Optimistic.** The random split puts runs of one operating condition on both sides.", ""]
    lines += _md_table(["held-out rows", "n", "Spearman", "MAE [mm]", "median relative error"], _severity_rows(ev))
    lines += ["", f"![predicted against true size]({figure})", "",
              "## The saved model", "",
              f"- Refit on all {rows['faulty']} faulty rows after the evaluation; {len(meta['features'])} features of "
              f"{', '.join(meta['channels'])}; the target is {'log(size)' if meta['log_target'] else 'the size'}.",
              "- It predicts a size for any record: read it where a classifier (or the truth) finds a fault.",
              "", "Use it:", "", "```", f"faultgen predict {meta['model_dir']} RECORDINGS.parquet --json", "```", ""]
    return "\n".join(lines)


def severity_text(ev: dict, meta: dict) -> str:
    """The console summary of training a severity regressor."""
    rows = ev["rows"]
    lines = [f"trained {ev['model']} for {ev['target']} (regressor of "
             f"{'log(size)' if meta['log_target'] else 'the size'}) on {meta['provenance']['dataset_path']}: "
             f"{rows['faulty']} faulty rows, sizes {_mm(rows['size_range_m'][0])}-{_mm(rows['size_range_m'][1])} mm "
             f"({rows['healthy_left_out']} healthy rows left out: no defect size; {ev['n_features']} features, set "
             f"{ev['feature_set']})",
             f"evaluation, split {ev['split']}: {split_sentence(ev)}",
             f"  Spearman {_num(ev['spearman'])}, MAE {_mm(ev['mae_m'])} mm, median relative error "
             f"{_num(ev['median_relative_error'])}; constant prediction (training median): MAE "
             f"{_mm(ev['constant']['mae_m'])} mm, median relative error "
             f"{_num(ev['constant']['median_relative_error'])}; "
             f"{ev['n_train']} training, {ev['n_test']} test rows" + ("  [OPTIMISTIC: random split]"
                                                                     if ev["optimistic"] else "")]
    for k, r in ev.get("per_fault_type", {}).items():
        lines.append(f"  {k:>6} ({r['n']}): Spearman {_num(r['spearman'])}, MAE {_mm(r['mae_m'])} mm, median "
                     f"relative error {_num(r['median_relative_error'])}")
    return _closing_lines(lines, ev, meta, "every regressor", "Spearman", lambda v: _num(v["spearman"]),
                          "all faulty rows")


def severity_predict_text(result: dict) -> str:
    """The console text of a severity model's predictions (sizes in mm)."""
    lines = [f"model {result['model_dir']} ({result['model']}, target {result['target']}, regressor); input "
             f"{result['input']} ({result['input_kind']})"]
    lines += [f"note: {w}" for w in result.get("warnings", [])]
    rows = result["predictions"]
    key = next((k for k in ("recording_id", "scenario_id") if rows and k in rows[0]), "input")
    segs = bool(rows) and "q25_m" in rows[0]
    head = f"{key:>24}  {'size [mm]':>9}" + (f"  {'segments q25-q75 [mm]':>21}" if segs else "")
    truth = any("true" in r for r in rows)
    if truth:
        head += f"  {'true [mm]':>9}  {'true type':>9}"
    lines.append(head)
    show = rows if len(rows) <= 80 else rows[:80]
    for r in show:
        name = r[key] if key != "input" else Path(str(r[key])).name
        line = f"{str(name):>24}  {_mm(r['predicted']):>9}"
        if segs:
            spread = f"{_mm(r['q25_m'])}-{_mm(r['q75_m'])} ({r['segments']})"
            line += f"  {spread:>21}"
        if truth:
            line += f"  {_mm(r.get('true')):>9}  {str(r.get('true_fault_type') or '-'):>9}"
        lines.append(line)
    if len(rows) > len(show):
        lines.append(f"... {len(rows) - len(show)} more rows (use --json for all)")
    if result.get("scored") is not None:
        lines += severity_metric_lines(result)
    return "\n".join(lines)


def severity_metric_lines(m: dict, name: str = "scored") -> list[str]:
    """Lines of the metrics of :func:`faultgen.ml.severity.severity_metrics` (and the exclusions)."""
    lines = [f"{name} ({m['scored'] if 'scored' in m else m['n']} with a fault of known size): Spearman "
             f"{_num(m['spearman'])}, MAE {_mm(m['mae_m'])} mm, median relative error "
             f"{_num(m['median_relative_error'])}"]
    excl = m.get("excluded")
    if excl and excl["n"]:
        lines.append(f"  excluded from the metrics: {excl['n']} ({excl['reason']})")
    for r in m.get("per_size", []):
        lines.append(f"  true {_mm(r['size_m'])} mm ({r['n']}): mean predicted {_mm(r['mean_pred_m'])} mm, median "
                     f"{_mm(r['median_pred_m'])} mm, MAE {_mm(r['mae_m'])} mm")
    for k, r in m.get("per_fault_type", {}).items():
        lines.append(f"  {k} ({r['n']}): Spearman {_num(r['spearman'])}, MAE {_mm(r['mae_m'])} mm")
    for sub, s in m.get("subsets", {}).items():
        lines.append(f"  subset {sub} ({s['n']}): Spearman {_num(s['spearman'])}, MAE {_mm(s['mae_m'])} mm")
    return lines
