"""Baseline fault classifiers on faultgen datasets, evaluated without leakage.

::

    result = faultgen.ml.train("data/quick")                    # fault_type, HGB, held-out speeds
    print(result["macro_f1"], result["model_dir"])              # data/quick/models/fault_type-hgb
    faultgen.ml.predict(result["model_dir"], "run.parquet")     # a simulated run
    faultgen.ml.predict(result["model_dir"], "acc.csv", fs_hz=25600, speed_hz=24.5,
                        channels=["acc1=b1_ax_m_s2"])           # measured signals (model trained
                                                                # with channels=["b1_ax_m_s2"])
    ev = faultgen.ml.evaluate(table, target="fault_order", split="group", model="rf")

Splits: :mod:`faultgen.ml.splits`; evaluation: :mod:`faultgen.ml.evaluation`; models: :mod:`faultgen.ml.models`; model directory:
:mod:`faultgen.ml.store`; inputs of :func:`predict`: :mod:`faultgen.ml.prediction`.
"""
from .evaluation import evaluate, feature_kind, grouped_permutation_importance
from .models import LABEL_COLUMNS, MODELS, TARGETS, feature_columns, make_model
from .prediction import parse_channel_map, predict, signals_features
from .splits import SPLITS, make_split, operating_groups, speed_bins
from .store import Model, load_model
from .training import train

__all__ = ["train", "predict", "evaluate", "load_model", "Model", "feature_columns", "make_model",
           "make_split", "speed_bins", "operating_groups", "feature_kind", "grouped_permutation_importance",
           "parse_channel_map", "signals_features", "MODELS", "TARGETS", "SPLITS", "LABEL_COLUMNS"]
