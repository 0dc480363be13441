"""The baseline classifiers and the choice of their input columns.

Three scikit-learn pipelines, all seeded (``random_state``) so that a training run is
reproducible, chosen to generalise to operating speeds outside the training range on
small and large data sets alike (README.md, "Classifiers": the learning curve of
``benchmarks/learning_curve.py``):

``"hgb"`` (default)
    non-finite values to NaN, ``HistGradientBoostingClassifier`` regularised for small
    data sets: 100 rounds of trees of at most 8 leaves with at least 4 rows each, an L2
    penalty of 1 on the leaf values and 20 % of the columns drawn at random for every
    split (``max_features``: feature selection inside every tree, and decorrelated
    trees). NaN is a value the trees route, so no imputation. On the learning curve
    (README.md, "Classifiers": speeds above the training range) it scores macro-F1 0.86
    at 50 training scenarios, where scikit-learn's defaults on all 3380 columns score
    0.76, but levels off near 0.95 from 500 scenarios on, where ``"rf"`` and
    ``"logreg"`` reach 0.98-1.00: with many scenarios, prefer those.
``"rf"``
    non-finite values to NaN, median imputation, removal of constant columns, the
    quarter of the columns with the largest ANOVA F statistic on the training rows
    (``SelectPercentile(f_classif, 25)``), ``RandomForestClassifier`` (300 trees).
``"envelope-rule"`` (:data:`RULE_MODELS`, not in :data:`MODELS`)
    not a pipeline: the training-free expert envelope rule
    (:class:`faultgen.ml.envelope_rule.EnvelopeRule`), which reads the three
    ``<ch>__diag__<hyp>__rule__ratio`` columns of one acceleration channel; the
    reference of every comparison.
``"logreg"``
    non-finite values to NaN, median imputation, removal of constant columns,
    standardisation, the same ANOVA selection, multinomial ``LogisticRegression``
    (L2, C = 0.1): the linear baseline.

Every selection is a pipeline step, fitted on the training rows of each fold only
(never on test rows). ``"rf"`` and ``"logreg"`` weight the classes inversely to their
frequency (``class_weight="balanced"``), in line with the metrics they are judged by
(macro-F1, balanced accuracy). ``"hgb"`` does not: with sample weights scikit-learn
1.9's HistGradientBoosting fits ~12 times slower (measured: 132 s against 11 s for 30
rounds on 351 rows x 3380 features), and faultgen's samplers balance the fault types
anyway.

Feature columns (:func:`feature_columns`) are the numeric columns of a features table
that are not the scenario id, a label column (README.md, "Datasets"), a sampled parameter
(``param__...``) or run metadata; the label columns can never be features. Which of
them a model uses is its *feature set* (:mod:`faultgen.ml.feature_sets`; default the
compact ``"diagnostic"`` set).
"""
from __future__ import annotations

import numpy as np

from ..dataset.writer import LABEL_COLUMNS
from ..errors import InputError

__all__ = ["MODELS", "RULE_MODELS", "TARGETS", "SEVERITY_TARGET", "LABEL_COLUMNS", "NON_FEATURE_COLUMNS",
           "feature_columns", "make_model", "to_finite_or_nan", "class_order"]

#: Label columns of every faultgen table (README.md, "Datasets"): ``LABEL_COLUMNS``, whose one
#: source is faultgen.dataset.writer.
#: Columns that are never features: id, labels and run metadata of the dataset tables.
NON_FEATURE_COLUMNS = ("scenario_id",) + LABEL_COLUMNS + ("seed", "status", "error", "retried_steps", "fs_hz")
#: Targets a classifier can be trained for.
TARGETS = ("fault_type", "fault_order", "fault_bearing")
#: The target of the severity regressor (:mod:`faultgen.ml.severity`): the defect size, m.
SEVERITY_TARGET = "fault_size_m"
#: Model names and what they are.
MODELS = {
    "hgb": "HistGradientBoostingClassifier, regularised (100 rounds, <= 8 leaves of >= 4 rows, L2 1, "
           "20 % of the columns per split)",
    "rf": "median imputation + ANOVA selection (top 25 % of the columns) + RandomForestClassifier (300 trees)",
    "logreg": "median imputation + standardise + ANOVA selection (top 25 %) + LogisticRegression "
              "(multinomial, L2, C = 0.1)",
}
#: Training-free rules: saved and predicted like the models, but they read fixed columns of their own
#: (not a feature set) and learn nothing, so they are not among MODELS (the models compared on one
#: feature set); :func:`faultgen.ml.train` reports the rule as every comparison's reference.
RULE_MODELS = {
    "envelope-rule": "training-free expert rule: 2-5.5 kHz envelope, largest of BPFI/BPFO/2 BSF (+-2 %) over the "
                     "median envelope level, below 5 -> none (Randall & Antoni 2011; faultgen.ml.envelope_rule)",
}
#: Share of the columns the ANOVA selection of "rf" and "logreg" keeps, percent.
SELECT_PERCENTILE = 25

_CANONICAL_ORDER = {
    "fault_type": ("none", "inner", "outer", "ball"),
    "fault_bearing": ("none", "B1", "B2", "B3", "B4"),
}


def feature_columns(columns) -> list[str]:
    """The feature columns of a features table, in table order.

    Parameters
    ----------
    columns : iterable of str, or pandas.DataFrame
        Column names (a DataFrame: only its numeric columns are candidates).

    Returns
    -------
    list of str
        Every column that is not in :data:`NON_FEATURE_COLUMNS` and does not start
        with ``param__`` (a sampled recipe parameter, e.g. ``param__fault__order``).
    """
    if hasattr(columns, "dtypes"):
        from pandas.api.types import is_bool_dtype, is_numeric_dtype

        names = [c for c, t in columns.dtypes.items() if is_numeric_dtype(t) and not is_bool_dtype(t)]
    else:
        names = list(columns)
    excluded = set(NON_FEATURE_COLUMNS)
    return [c for c in names if c not in excluded and not str(c).startswith("param__")]


def to_finite_or_nan(X):
    """``X`` as float64 with ``+-inf`` replaced by NaN (a picklable pipeline step)."""
    X = np.array(X, dtype=np.float64, copy=True)
    X[~np.isfinite(X)] = np.nan
    return X


def class_order(target: str, values) -> list:
    """Classes present in ``values``, in the canonical order of the target.

    ``fault_type``: none, inner, outer, ball; ``fault_bearing``: none, B1..B4;
    otherwise ascending (``fault_order``: 0 = healthy, then the orders).
    """
    present = list(dict.fromkeys(v.item() if hasattr(v, "item") else v for v in values))
    canon = _CANONICAL_ORDER.get(target)
    if canon is not None:
        return [c for c in canon if c in present] + sorted(c for c in present if c not in canon)
    return sorted(present)


def make_model(model: str = "rf", random_state: int = 0):
    """A fresh, unfitted pipeline for ``model`` (see :data:`MODELS`).

    Raises
    ------
    InputError
        Unknown model name.
    """
    from sklearn.ensemble import HistGradientBoostingClassifier, RandomForestClassifier
    from sklearn.feature_selection import SelectPercentile, VarianceThreshold, f_classif
    from sklearn.impute import SimpleImputer
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import FunctionTransformer, StandardScaler

    finite = ("finite", FunctionTransformer(to_finite_or_nan, feature_names_out="one-to-one"))
    impute = ("impute", SimpleImputer(strategy="median", keep_empty_features=True))
    select = [("constant", VarianceThreshold(0.0)),
              ("select", SelectPercentile(f_classif, percentile=SELECT_PERCENTILE))]
    if model == "hgb":
        steps = [finite,
                 ("clf", HistGradientBoostingClassifier(max_iter=100, learning_rate=0.1, max_leaf_nodes=8,
                                                        min_samples_leaf=4, l2_regularization=1.0,
                                                        max_features=0.2, early_stopping=False,
                                                        random_state=random_state))]
    elif model == "rf":
        steps = [finite, impute, *select,
                 ("clf", RandomForestClassifier(n_estimators=300, class_weight="balanced", n_jobs=1,
                                                random_state=random_state))]
    elif model == "logreg":
        steps = [finite, impute, select[0], ("scale", StandardScaler()), select[1],
                 ("clf", LogisticRegression(C=0.1, max_iter=5000, class_weight="balanced",
                                            random_state=random_state))]
    elif model == "envelope-rule":
        from .envelope_rule import EnvelopeRule

        return EnvelopeRule()
    else:
        raise InputError(f"model {model!r}: allowed {' | '.join(list(MODELS) + list(RULE_MODELS))}")
    return Pipeline(steps)
