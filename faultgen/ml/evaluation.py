"""Honest evaluation of a baseline classifier on a features table.

:func:`evaluate` fits a fresh pipeline (:func:`faultgen.ml.models.make_model`) on the
training rows of every fold of a split (:mod:`faultgen.ml.splits`) and scores it on the
held-out rows only: scaling, imputation and trees see no test row. Scores: macro-F1
(unweighted mean of the per-class F1, classes of the truth and the predictions),
balanced accuracy (mean per-class recall), accuracy, the per-class report and the
confusion matrix (rows true, columns predicted, classes in :func:`class_order`). For
the group split they are those of the pooled out-of-fold predictions.

Feature importances are grouped permutation importances on the held-out rows
(Breiman 2001; scikit-learn's ``permutation_importance`` permutes one column at a time,
which with thousands of correlated columns says little and costs much): all columns of
one *feature kind* (the same quantity of every channel, e.g. ``spec__bpfo_in__amp``), or
of one channel, are permuted together with one row permutation, and the importance is
the mean drop of macro-F1 over the repeats.
"""
from __future__ import annotations

import contextlib
import time

import numpy as np

from ..errors import InputError
from .models import LABEL_COLUMNS, MODELS, TARGETS, class_order, feature_columns, make_model
from .splits import make_split

__all__ = ["evaluate", "feature_kind", "feature_channel", "grouped_permutation_importance", "score",
           "thread_limit"]

#: Tables smaller than this (rows) are fitted on one thread: OpenMP thread start-up and
#: synchronisation cost more than they save on small tables (and far more on busy cores).
SMALL_TABLE_ROWS = 5000


def thread_limit(n_rows: int):
    """Context limiting BLAS/OpenMP to one thread for small tables (a no-op otherwise)."""
    if n_rows >= SMALL_TABLE_ROWS:
        return contextlib.nullcontext()
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


def feature_channel(name: str) -> str:
    """The channel prefix of a feature column (``b1_ax_m_s2`` of ``b1_ax_m_s2__rms_m_s2``)."""
    return name.split("__", 1)[0]


def feature_kind(name: str) -> str:
    """The quantity a feature column measures, whatever the channel: its importance group.

    The channel prefix and the unit are dropped, and so is the last field when there are
    several (the amplitude and the SNR of one line, the edges and SK of the envelope
    band, go together): ``b1_ax_m_s2__spec__bpfo_in__amp_m_s2`` -> ``spec__bpfo_in``,
    ``b3_radial_force_n__envband__sk`` -> ``envband``, ``b1_ax_m_s2__rms_m_s2`` -> ``rms``.
    """
    from ..features.extract import channel_unit

    channel, _, rest = name.partition("__")
    unit = channel_unit(channel)
    if unit != "au" and rest.endswith("_" + unit):
        rest = rest[: -len(unit) - 1]
    fields = rest.split("__")
    if len(fields) >= 2:
        fields = fields[:-1]
    return "__".join(fields) or name


def score(y_true, y_pred, labels) -> dict:
    """Macro-F1, balanced accuracy, accuracy, per-class report and confusion matrix."""
    from sklearn.metrics import (accuracy_score, balanced_accuracy_score, classification_report,
                                 confusion_matrix, f1_score)

    y_true, y_pred = _as_str(y_true), _as_str(y_pred)
    labels = [str(c) for c in labels]
    rep = classification_report(y_true, y_pred, labels=labels, output_dict=True, zero_division=0)
    per_class = {c: {k: (float(v) if k != "support" else int(v)) for k, v in rep[c].items()}
                 for c in labels if c in rep}
    present = [c for c in labels if c in set(y_true.tolist()) | set(y_pred.tolist())]
    return {
        "macro_f1": float(f1_score(y_true, y_pred, labels=present, average="macro", zero_division=0)),
        "balanced_accuracy": float(balanced_accuracy_score(y_true, y_pred)),
        "accuracy": float(accuracy_score(y_true, y_pred)),
        "per_class": per_class,
        "confusion_matrix": confusion_matrix(y_true, y_pred, labels=labels).tolist(),
    }


def _macro_f1(y_true, y_pred) -> float:
    from sklearn.metrics import f1_score

    return float(f1_score(_as_str(y_true), _as_str(y_pred), average="macro", zero_division=0))


def _as_str(y) -> np.ndarray:
    """Class labels as a str array (scikit-learn cannot type object arrays of ints)."""
    return np.array([str(v) for v in y], dtype=str)


def grouped_permutation_importance(pipeline, X: np.ndarray, y, groups: dict, n_repeats: int = 3,
                                   random_state: int = 0) -> dict:
    """Mean and standard deviation of the macro-F1 drop when each group of columns is permuted.

    Parameters
    ----------
    pipeline : fitted estimator
    X : ndarray (rows, features)
        Held-out rows.
    y : array
        Their true classes.
    groups : dict of str to list of int
        Column indices of each group.
    n_repeats : int
        Permutations per group.

    Returns
    -------
    dict of str to (float, float)
        ``{group: (mean drop, std)}``; a drop near 0 means the model does not rely on it.
    """
    rng = np.random.default_rng(random_state)
    base = _macro_f1(y, pipeline.predict(X))
    out = {}
    perms = [rng.permutation(len(y)) for _ in range(n_repeats)]
    for name, cols in groups.items():
        cols = np.asarray(cols)
        drops = []
        for perm in perms:
            Xp = X.copy()
            Xp[:, cols] = X[perm][:, cols]
            drops.append(base - _macro_f1(y, pipeline.predict(Xp)))
        out[name] = (float(np.mean(drops)), float(np.std(drops)))
    return out


def _groups_of(features: list[str]) -> tuple[dict, dict]:
    by_kind, by_channel = {}, {}
    for j, f in enumerate(features):
        by_kind.setdefault(feature_kind(f), []).append(j)
        by_channel.setdefault(feature_channel(f), []).append(j)
    return by_kind, by_channel


def _merge_importance(parts: list[dict], weights: list[int]) -> list:
    names = list(parts[0])
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    rows = []
    for n in names:
        means = np.array([p[n][0] for p in parts])
        stds = np.array([p[n][1] for p in parts])
        rows.append({"name": n, "importance": float(np.dot(w, means)), "std": float(np.dot(w, stds))})
    rows.sort(key=lambda r: (-r["importance"], r["name"]))
    return rows


def check_target(table, target: str) -> np.ndarray:
    """The target column as an object array; refuses unknown targets and fewer than 2 classes."""
    if target not in TARGETS:
        raise InputError(f"target {target!r}: allowed {' | '.join(TARGETS)}")
    if target not in table.columns:
        raise InputError(f"target {target!r}: not a column of the features table")
    y = table[target].to_numpy(dtype=object)
    y = np.array([v.item() if hasattr(v, "item") else v for v in y], dtype=object)
    n_classes = len(set(y.tolist()))
    if n_classes < 2:
        raise InputError(f"target {target!r}: the dataset has {n_classes} class(es); a classifier needs >= 2")
    return y


def evaluate(table, target: str = "fault_type", split: str = "speed", model: str = "rf", *,
             features: list[str] | None = None, feature_set: str = "diagnostic", importance: bool = True,
             n_repeats: int = 3, random_state: int = 0) -> dict:
    """Fit on the training rows of each fold, score on the held-out rows.

    Parameters
    ----------
    table : pandas.DataFrame
        A features table: the label columns (README.md, "Datasets") and feature columns, e.g.
        ``faultgen.load_dataset(dir).features``.
    target : {"fault_type", "fault_order", "fault_bearing"}
    split : {"speed", "group", "random", "extrapolate"} or "domain:<recipe key>"
        See :mod:`faultgen.ml.splits`.
    model : {"hgb", "rf", "logreg"}
        See :mod:`faultgen.ml.models`.
    features : list of str, optional
        Feature columns; default the ``feature_set`` columns of :func:`feature_columns`
        of the table. Label columns are refused.
    feature_set : {"diagnostic", "all"}
        :mod:`faultgen.ml.feature_sets`; used when ``features`` is not given.
    importance : bool
        Compute grouped permutation importances on the held-out rows.
    n_repeats : int
        Permutations per group (per fold for the group split).
    random_state : int
        Seed of the models and the permutations.

    Returns
    -------
    dict
        ``target``, ``split``, ``model``, ``macro_f1``, ``balanced_accuracy``,
        ``accuracy``, ``n_train``, ``n_test`` (group split: mean training rows per fold,
        and all out-of-fold rows), ``n_features``, ``labels`` (class order), ``n_classes``,
        ``chance_macro_f1`` (1 / classes: the expected score of a guess), ``confusion_matrix``,
        ``per_class``, ``optimistic``, ``split_detail``, ``folds`` (per-fold sizes and
        macro-F1), ``importance`` (``by_kind``, ``by_channel``: lists of
        ``{name, importance, std}``, largest first; absent when not computed),
        ``fit_time_s``, ``importance_time_s``; and, not JSON, ``_y_true``, ``_y_pred``,
        ``_test_index`` (positions of the scored rows).

    Raises
    ------
    InputError
        Unknown target, split or model; a label column among the features; fewer than
        2 classes; a split without training or test rows.
    """
    if model not in MODELS:
        raise InputError(f"model {model!r}: allowed {' | '.join(MODELS)}")
    y = check_target(table, target)
    if features is None:
        from .feature_sets import select_feature_set

        feats = select_feature_set(feature_columns(table), feature_set)
    else:
        feats = list(features)
    leaked = [f for f in feats if f in LABEL_COLUMNS or f == "scenario_id" or f.startswith("param__")]
    if leaked:
        raise InputError(f"features: {leaked} are labels or parameters, never features")
    if not feats:
        raise InputError("features: the table has no feature column")
    X = np.array(table[feats].to_numpy(dtype=np.float64), dtype=np.float64)
    labels = class_order(target, y)
    sp = make_split(table, split, y)
    y_true, y_pred, test_index, fold_rows, imp_parts, imp_weights = [], [], [], [], [], []
    by_kind, by_channel = _groups_of(feats)
    t_fit = t_imp = 0.0
    with thread_limit(len(table)):
        for k, fold in enumerate(sp.folds):
            if len(fold.train) == 0 or len(fold.test) == 0:
                raise InputError(f"split {split}: fold {k} has {len(fold.train)} training and "
                                 f"{len(fold.test)} test rows; the dataset is too small for it")
            if len(set(y[fold.train].tolist())) < 2:
                raise InputError(f"split {split}: the training rows of fold {k} hold one class only")
            t0 = time.perf_counter()
            pipe = make_model(model, random_state).fit(X[fold.train], encode_labels(y[fold.train], labels))
            pred = decode_labels(pipe.predict(X[fold.test]), labels)
            t_fit += time.perf_counter() - t0
            y_true.append(y[fold.test])
            y_pred.append(pred)
            test_index.append(fold.test)
            fold_rows.append({"fold": k, "n_train": int(len(fold.train)), "n_test": int(len(fold.test)),
                              "macro_f1": _macro_f1(y[fold.test], pred)})
            if importance:
                t0 = time.perf_counter()
                yt = encode_labels(y[fold.test], labels)
                reps = n_repeats if len(sp.folds) == 1 else max(1, n_repeats // 2)
                part = grouped_permutation_importance(pipe, X[fold.test], yt, by_kind, reps, random_state + k)
                part.update(grouped_permutation_importance(pipe, X[fold.test], yt, by_channel, reps,
                                                           random_state + k))
                imp_parts.append(part)
                imp_weights.append(len(fold.test))
                t_imp += time.perf_counter() - t0
    y_true = np.concatenate(y_true)
    y_pred = np.concatenate(y_pred)
    sc = score(y_true, y_pred, labels)
    result = {
        "target": target, "split": split, "model": model,
        "macro_f1": sc["macro_f1"], "balanced_accuracy": sc["balanced_accuracy"], "accuracy": sc["accuracy"],
        "n_train": int(round(np.mean([r["n_train"] for r in fold_rows]))),
        "n_test": int(len(y_true)),
        "n_features": len(feats),
        "labels": labels,
        "n_classes": len(labels),
        "chance_macro_f1": 1.0 / len(labels),
    }
    result["confusion_matrix"] = sc["confusion_matrix"]
    result["per_class"] = sc["per_class"]
    result["optimistic"] = sp.optimistic
    result["split_detail"] = sp.detail
    result["folds"] = fold_rows
    if importance:
        merged = _merge_importance(imp_parts, imp_weights)
        result["importance"] = {
            "method": "grouped permutation importance on the held-out rows: mean drop of macro-F1 "
                      f"({n_repeats if len(sp.folds) == 1 else max(1, n_repeats // 2)} permutations"
                      f"{'' if len(sp.folds) == 1 else ' per fold'})",
            "by_kind": [r for r in merged if r["name"] in by_kind],
            "by_channel": [r for r in merged if r["name"] in by_channel and r["name"] not in by_kind],
        }
    result["fit_time_s"] = t_fit
    result["importance_time_s"] = t_imp
    result["_y_true"] = y_true
    result["_y_pred"] = y_pred
    result["_test_index"] = np.concatenate(test_index)
    return result


def encode_labels(y, labels) -> np.ndarray:
    """Class values as integer codes: their positions in ``labels`` (the class order).

    Estimators are fitted on the codes, so their ``classes_`` are ``0 .. k-1`` whatever
    the target's type (scikit-learn handles object arrays of ints, or digit strings with
    ``class_weight``, badly).
    """
    index = {str(c): i for i, c in enumerate(labels)}
    try:
        return np.array([index[str(v)] for v in y], dtype=np.int64)
    except KeyError as exc:
        raise InputError(f"class {exc.args[0]!r} is not one of {labels}") from None


def decode_labels(codes, labels) -> np.ndarray:
    """Integer codes back to the class values."""
    return np.array([labels[int(c)] for c in codes], dtype=object)
