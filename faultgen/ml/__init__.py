"""Baseline fault classifiers on faultgen datasets, evaluated without leakage.

::

    result = faultgen.ml.train("data/quick")                    # fault_type, HGB, held-out speeds
    print(result["macro_f1"], result["model_dir"])              # data/quick/models/fault_type-hgb
    faultgen.ml.predict(result["model_dir"], "run.parquet")     # a simulated run
    faultgen.ml.predict(result["model_dir"], "acc.csv", fs_hz=25600, speed_hz=24.5,
                        channels=["acc1=b1_ax_m_s2"])           # measured signals (model trained
                                                                # with channels=["b1_ax_m_s2"])
    ev = faultgen.ml.evaluate(table, target="fault_order", split="group", model="rf")
    size = faultgen.ml.train("data/sim2real/cwru_train", target="fault_size_m",   # defect size, m: a regressor
                             channels=["de_acc_g"], split="random")             # of the faulty rows

Splits: :mod:`faultgen.ml.splits`; evaluation: :mod:`faultgen.ml.evaluation`; models: :mod:`faultgen.ml.models`; model directory:
:mod:`faultgen.ml.store`; inputs of :func:`predict`: :mod:`faultgen.ml.prediction`; the defect-size regressor
(``target="fault_size_m"``): :mod:`faultgen.ml.severity`.
"""
from .evaluation import evaluate, feature_kind, grouped_permutation_importance
from .feature_sets import FEATURE_SETS, select_feature_set
from .models import LABEL_COLUMNS, MODELS, TARGETS, feature_columns, make_model
from .prediction import parse_channel_map, predict, signals_features
from .splits import SPLITS, OperatingConditionSplit, make_split, operating_groups, speed_bins
from .store import Model, load_model
from .training import train

#: The public names. The others imported here (``feature_kind``, ``grouped_permutation_importance``,
#: ``make_split``, ``speed_bins``, ``operating_groups``, ``parse_channel_map``, ``signals_features``,
#: ``select_feature_set``) stay importable for existing code and live in their modules.
__all__ = ["train", "predict", "evaluate", "load_model", "Model", "FeatureExtractor", "OperatingConditionSplit",
           "make_model", "feature_columns", "MODELS", "TARGETS", "SPLITS", "FEATURE_SETS", "LABEL_COLUMNS"]


def __getattr__(name):
    if name == "FeatureExtractor":   # imports faultgen.features only when asked for
        from .extractor import FeatureExtractor

        return FeatureExtractor
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
