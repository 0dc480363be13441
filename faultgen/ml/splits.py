"""Train/test splits that keep operating conditions apart (no leakage between them).

Two runs at the same operating point share everything but the fault and the noise
draw, so a split that puts them on both sides measures memory of the operating point
as much as diagnosis. The default splits hold whole operating conditions out:

``"speed"`` (default): held-out operating speeds
    The input speeds are cut into *speed bins* (:func:`speed_bins`): every distinct
    speed is a bin when there are at most :data:`MAX_LEVELS` of them (a dataset
    sampled on a speed grid), otherwise :data:`N_BINS` bins of equal width between the
    lowest and the highest speed. Bins are numbered in ascending speed ``0 .. n-1``;
    the test set is every scenario in a bin ``i`` with ``i % 3 == 1`` and
    ``0 < i < n - 1`` (every third bin, never the lowest or the highest one, so the
    test speeds lie between training speeds: interpolation, not extrapolation). With
    the 11 speeds 15, 17, .., 35 Hz of ``recipes/quick.toml`` the test speeds are 17, 23
    and 29 Hz. Deterministic: no random number is drawn. Needs at least 3 bins.
``"group"``: GroupKFold by operating condition
    Group = (speed bin, torque level, noise level), each binned by the same rule as the
    speed; ``GroupKFold(n_splits=min(5, groups))``, so a condition is never on both
    sides of a fold. Scores are those of the pooled out-of-fold predictions.
``"extrapolate"``: the top third of the speed range held out
    Test = every scenario with an input speed ``>= lo + 2/3 (hi - lo)`` (lowest and
    highest speed of the table): the model must extrapolate to speeds above any it
    was trained on (:class:`OperatingConditionSplit`, ``mode="extrapolate"``). The
    harder test; what ``benchmarks/learning_curve.py`` measures.
``"random"``: stratified random 25 % test split (seed 0)
    Allowed for comparison; rows of one operating condition land on both sides, so its
    scores are *optimistic* (flagged in the report and the JSON).
``"domain:KEY"``: a held-out part of a randomised parameter's range
    ``KEY`` is a recipe key the dataset's recipe samples (its ``param__`` column of the
    scenarios table, e.g. ``domain:sensors.DE.background_density_m_s2_rthz``). Two
    folds: the scenarios above the parameter's 2/3 quantile held out (trained on the
    rest), then those below its 1/3 quantile; scores are those of the pooled
    out-of-fold predictions. Scenarios where the key is not drawn (``fault.size_m`` of a
    healthy run) are trained on in both folds and never tested. Quantiles, not the value range, so that a log-uniform
    draw holds out a third of the rows. A model that has to extrapolate in what the
    domain randomisation varies is scored on a shift, the way a rig the simulation
    does not know shifts it (Tobin et al. 2017); the random split scores it inside the
    randomised box. Needs the parameter column on the table
    (:func:`with_split_column`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..dataset.sampler import param_column, param_key
from ..errors import InputError

__all__ = ["SPLITS", "MAX_LEVELS", "N_BINS", "Fold", "Split", "levels", "speed_bins", "operating_groups",
           "make_split", "check_split", "split_column", "with_split_column", "OperatingConditionSplit"]

SPLITS = ("speed", "group", "random", "extrapolate")
#: Prefix of the domain splits, ``domain:<recipe key>`` (module docstring).
DOMAIN_PREFIX = "domain:"
#: At most this many distinct values: each is its own bin.
MAX_LEVELS = 24
#: Otherwise this many bins of equal width.
N_BINS = 12
#: GroupKFold folds (at most).
GROUP_FOLDS = 5
#: Test fraction of the random split.
RANDOM_TEST_FRACTION = 0.25


@dataclass(frozen=True)
class Fold:
    """Row indices (positions) of one train/test split."""

    train: np.ndarray
    test: np.ndarray


@dataclass(frozen=True)
class Split:
    """A split of a table: its folds and a description for reports.

    Attributes
    ----------
    name : str
        ``speed`` | ``group`` | ``random`` | ``extrapolate`` | ``domain:<key>``.
    folds : list of Fold
        One fold (speed, random) or several (group).
    optimistic : bool
        True when rows of one operating condition can be on both sides (random).
    detail : dict
        JSON-ready description (held-out speeds, groups, folds).
    """

    name: str
    folds: list
    optimistic: bool
    detail: dict = field(default_factory=dict)


def levels(values, max_levels: int = MAX_LEVELS, n_bins: int = N_BINS) -> tuple[np.ndarray, list]:
    """Integer bin codes of ``values`` (ascending) and the bins' (lo, hi) ranges.

    Every distinct value (to 1e-9 relative) is a bin when there are at most
    ``max_levels`` of them; otherwise ``n_bins`` equal-width bins over the finite range,
    with ``+inf`` (no noise) a bin of its own above them.
    """
    v = np.asarray(values, dtype=float)
    if np.isnan(v).any():
        raise InputError("split: an operating value (speed, torque or snr) is NaN")
    key = np.where(np.isfinite(v), np.round(v, 9), v)
    distinct = np.unique(key)
    if distinct.size <= max_levels:
        codes = np.searchsorted(distinct, key)
        return codes, [(float(d), float(d)) for d in distinct]
    finite = np.isfinite(key)
    lo, hi = float(key[finite].min()), float(key[finite].max())
    edges = np.linspace(lo, hi, n_bins + 1)
    codes = np.clip(np.digitize(key, edges[1:-1], right=False), 0, n_bins - 1)
    ranges = [(float(a), float(b)) for a, b in zip(edges[:-1], edges[1:])]
    extra = sorted(set(key[~finite].tolist()))
    for k, x in enumerate(extra):
        codes = np.where(key == x, n_bins + k, codes)
        ranges.append((x, x))
    used = np.unique(codes)  # renumber so that empty bins do not count
    return np.searchsorted(used, codes), [ranges[u] for u in used]


def speed_bins(speed_hz) -> tuple[np.ndarray, list]:
    """Speed bin code of every row and the bins' (lo, hi) speeds, Hz (see module docstring)."""
    return levels(speed_hz)


def held_out_speed_bins(n_bins: int) -> list[int]:
    """Indices of the test bins among ``n_bins`` ascending speed bins."""
    return [i for i in range(n_bins) if i % 3 == 1 and 0 < i < n_bins - 1]


def operating_groups(speed_hz, torque_nm, snr_db) -> np.ndarray:
    """Operating-condition group of every row: (speed bin, torque level, noise level)."""
    s, _ = speed_bins(speed_hz)
    t, _ = levels(torque_nm)
    n, _ = levels(snr_db)
    combo = np.stack([s, t, n], axis=1)
    _, codes = np.unique(combo, axis=0, return_inverse=True)
    return codes.ravel()


def _speed_split(table) -> Split:
    codes, ranges = speed_bins(table["input_speed_hz"].to_numpy())
    n = len(ranges)
    test_bins = held_out_speed_bins(n)
    if not test_bins:
        raise InputError(f"split speed: the dataset has {n} speed bin(s) (distinct input speeds); "
                         "held-out speeds need at least 3; use --split random or generate more speeds")
    test = np.isin(codes, test_bins)
    speeds = table["input_speed_hz"].to_numpy(dtype=float)
    detail = {
        "rule": "speed bins ascending, test = bins i with i % 3 == 1, never the lowest or highest bin",
        "speed_bins": n,
        "binning": "distinct speeds" if all(a == b for a, b in ranges) else f"{n} equal-width bins",
        "test_speed_bins_hz": [list(ranges[i]) for i in test_bins],
        "train_speeds_hz": sorted(set(np.round(speeds[~test], 9).tolist())),
        "test_speeds_hz": sorted(set(np.round(speeds[test], 9).tolist())),
    }
    return Split("speed", [Fold(np.flatnonzero(~test), np.flatnonzero(test))], False, detail)


def _group_split(table) -> Split:
    from sklearn.model_selection import GroupKFold

    groups = operating_groups(table["input_speed_hz"].to_numpy(), table["input_torque_nm"].to_numpy(),
                              table["snr_db"].to_numpy())
    n_groups = int(groups.max()) + 1 if len(groups) else 0
    if n_groups < 2:
        raise InputError(f"split group: the dataset has {n_groups} operating condition(s) "
                         "(speed bin x torque x snr); GroupKFold needs at least 2")
    k = min(GROUP_FOLDS, n_groups)
    folds = [Fold(np.asarray(tr), np.asarray(te))
             for tr, te in GroupKFold(n_splits=k).split(np.zeros(len(groups)), groups=groups)]
    detail = {"rule": "GroupKFold over operating conditions (speed bin x torque level x snr level)",
              "groups": n_groups, "folds": k}
    return Split("group", folds, False, detail)


def _random_split(table, y) -> Split:
    from sklearn.model_selection import ShuffleSplit, StratifiedShuffleSplit

    _, counts = np.unique(np.asarray(y).astype(str), return_counts=True)
    X0 = np.zeros(len(y))
    if counts.min() >= 2 and round(RANDOM_TEST_FRACTION * len(y)) >= len(counts):
        tr, te = next(StratifiedShuffleSplit(1, test_size=RANDOM_TEST_FRACTION, random_state=0).split(X0, y))
        how = "stratified"
    else:
        tr, te = next(ShuffleSplit(1, test_size=RANDOM_TEST_FRACTION, random_state=0).split(X0))
        how = "unstratified (a class has < 2 rows)"
    detail = {"rule": f"{how} random {RANDOM_TEST_FRACTION:.0%} test split, seed 0",
              "warning": "rows of the same operating condition are on both sides: scores are optimistic"}
    return Split("random", [Fold(np.sort(tr), np.sort(te))], True, detail)


def _extrapolate_split(table) -> Split:
    cv = OperatingConditionSplit("input_speed_hz", n_splits=1, mode="extrapolate", test_fraction=1.0 / 3.0)
    speeds = table["input_speed_hz"].to_numpy(dtype=float)
    train, test = next(cv.split(table, groups=speeds))
    detail = {"rule": "test = input speeds in the top third of the speed range (extrapolation)",
              "train_speed_range_hz": [float(speeds[train].min()), float(speeds[train].max())],
              "test_speed_range_hz": [float(speeds[test].min()), float(speeds[test].max())]}
    return Split("extrapolate", [Fold(train, test)], False, detail)


def check_split(split) -> str:
    """``split`` if it names a split (:data:`SPLITS` or ``domain:<recipe key>``), else one line.

    Raises
    ------
    InputError
        Anything else.
    """
    if isinstance(split, str) and (split in SPLITS or (split.startswith(DOMAIN_PREFIX)
                                                      and split[len(DOMAIN_PREFIX):].strip())):
        return split
    raise InputError(f"--split {split!r}: allowed {' | '.join(SPLITS)} | domain:<a sampled recipe key>")


def split_column(split: str) -> str | None:
    """The scenarios-table column a split reads beyond the labels: ``param__<key>`` (dots as ``__``) of a
    ``domain:<key>`` split, else None."""
    if not split.startswith(DOMAIN_PREFIX):
        return None
    return param_column(split[len(DOMAIN_PREFIX):].strip())


def with_split_column(features, scenarios, split: str):
    """The features table with the column :func:`split_column` names, taken from the scenarios
    table by ``scenario_id`` (the table itself when the split needs none).

    The column is never a feature (:func:`faultgen.ml.models.feature_columns` leaves out
    every ``param__`` column).

    Raises
    ------
    InputError
        The dataset's recipe does not sample that key.
    """
    col = split_column(split)
    if col is None or col in features.columns:
        return features
    if col not in scenarios.columns:
        sampled = sorted(param_key(c) for c in scenarios.columns if c.startswith("param__"))
        raise InputError(f"--split {split}: the dataset's recipe does not sample {split[len(DOMAIN_PREFIX):]}; "
                         f"allowed one of {', '.join(sampled) or '(no sampled key)'}")
    values = scenarios.set_index("scenario_id")[col]
    out = features.copy()
    out[col] = features["scenario_id"].map(values).to_numpy()
    return out


def _domain_split(table, split: str) -> Split:
    import pandas as pd

    col = split_column(split)
    if col not in table.columns:
        raise InputError(f"--split {split}: the table has no {col} column (faultgen.ml.splits.with_split_column)")
    raw = table[col]
    num = pd.to_numeric(raw, errors="coerce")
    v = num.to_numpy(dtype=float)
    drawn = np.isfinite(v)
    if (raw.notna() & ~drawn).any() or not drawn.any():
        raise InputError(f"--split {split}: {col} has values that are not finite numbers; allowed a numeric "
                         "sampled key")
    lo, hi = (float(q) for q in np.quantile(v[drawn], [1.0 / 3.0, 2.0 / 3.0]))
    folds, held = [], []
    for name, test in (("above the 2/3 quantile", drawn & (v > hi)), ("below the 1/3 quantile", drawn & (v < lo))):
        if test.all() or not test.any():
            raise InputError(f"--split {split}: holding out the rows {name} of {col} leaves "
                             f"{int((~test).sum())} training and {int(test.sum())} test rows; allowed a key "
                             "with more distinct values")
        folds.append(Fold(np.flatnonzero(~test), np.flatnonzero(test)))
        held.append([float(v[test].min()), float(v[test].max())])
    detail = {"rule": "two folds: the rows above the parameter's 2/3 quantile held out, then those below its "
                      "1/3 quantile (pooled out-of-fold scores); rows where it is not drawn (a key of other "
                      "fault types) are trained on in both",
              "column": col, "quantiles": [lo, hi], "test_ranges": held,
              "range": [float(v[drawn].min()), float(v[drawn].max())], "not_drawn": int((~drawn).sum())}
    return Split(split, folds, False, detail)


def make_split(table, split: str, y=None) -> Split:
    """The :class:`Split` ``split`` of a features table (pandas DataFrame with the label columns).

    Raises
    ------
    InputError
        Unknown split name, or a dataset that cannot be split that way.
    """
    if split == "speed":
        return _speed_split(table)
    if split == "group":
        return _group_split(table)
    if split == "random":
        return _random_split(table, y if y is not None else np.zeros(len(table)))
    if split == "extrapolate":
        return _extrapolate_split(table)
    return _domain_split(table, check_split(split))   # a domain split, or the one-line refusal


class OperatingConditionSplit:
    """Cross-validation splitter that holds whole operating conditions out (scikit-learn API).

    Usable wherever scikit-learn takes a ``cv`` (``cross_validate``, ``GridSearchCV``,
    ``learning_curve``): ``split(X, y, groups)`` yields (train, test) row positions,
    ``get_n_splits()`` their number. The operating value of each row (e.g. the input
    speed, Hz) is taken, in this order, from ``groups`` (an array of the values), from
    the column ``column`` of ``X`` when ``X`` is a pandas DataFrame that has it, or,
    for ``column="input_speed_hz"`` and ``X`` a sequence of
    :class:`~faultgen.signals.Signals`, from their ``machine["input_shaft_hz"]``. No
    random number is drawn.

    Parameters
    ----------
    column : str
        The operating quantity (a label column of a features table).
    n_splits : int
        ``mode="extrapolate"``: 1 (the top ``test_fraction`` of the range held out)
        or 2 (and then the bottom ``test_fraction``, in a second fold).
        ``mode="interleave"``: the number of folds, >= 2.
    mode : {"extrapolate", "interleave"}
        ``"extrapolate"``: the test values lie *outside* the training range: fold 0
        tests the rows with a value ``>= lo + (1 - test_fraction) (hi - lo)`` and
        trains on the others, fold 1 (``n_splits=2``) tests the rows ``<= lo +
        test_fraction (hi - lo)``. ``"interleave"``: the values are binned
        (:func:`levels`: each distinct value when there are at most
        :data:`MAX_LEVELS`, else :data:`N_BINS` equal-width bins), bins numbered
        ``0 .. n-1`` ascending; fold ``k`` tests the bins ``i`` with
        ``i % n_splits == k`` and ``0 < i < n - 1``, so that every test value lies
        between training values (interpolation) and every bin is tested once, but the
        lowest and the highest.
    test_fraction : float
        Share of the value range (not of the rows) held out by ``"extrapolate"``,
        0 < f < 1 (``2 f <= 1`` for two folds).

    Raises
    ------
    InputError
        A bad parameter (at :meth:`split`, as scikit-learn checks parameters at
        fit), an operating value that is NaN or missing, too few bins, or a fold
        without training or test rows.
    """

    MODES = ("extrapolate", "interleave")

    def __init__(self, column: str = "input_speed_hz", n_splits: int = 1, mode: str = "extrapolate",
                 test_fraction: float = 1.0 / 3.0):
        self.column = column
        self.n_splits = n_splits
        self.mode = mode
        self.test_fraction = test_fraction

    def __repr__(self) -> str:
        return (f"OperatingConditionSplit(column={self.column!r}, n_splits={self.n_splits}, "
                f"mode={self.mode!r}, test_fraction={self.test_fraction:.6g})")

    def _check(self) -> None:
        if self.mode not in self.MODES:
            raise InputError(f"OperatingConditionSplit mode={self.mode!r}: allowed {' | '.join(self.MODES)}")
        n = self.n_splits
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool):
            raise InputError(f"OperatingConditionSplit n_splits={n!r}: allowed an integer")
        if self.mode == "extrapolate":
            if n not in (1, 2):
                raise InputError(f"OperatingConditionSplit n_splits={n}: allowed 1 or 2 with mode='extrapolate' "
                                 "(above and below the training range)")
            f = self.test_fraction
            if not (isinstance(f, (int, float)) and 0.0 < f < 1.0 and n * f <= 1.0):
                raise InputError(f"OperatingConditionSplit test_fraction={f!r}: allowed 0 < f < 1 "
                                 f"(and 2 f <= 1 with n_splits=2)")
        elif n < 2:
            raise InputError(f"OperatingConditionSplit n_splits={n}: allowed an integer >= 2 with mode='interleave'")

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        """Number of folds."""
        self._check()
        return int(self.n_splits)

    def values(self, X, groups=None) -> np.ndarray:
        """The operating value of every row (see the class docstring)."""
        if groups is not None:
            v = np.asarray(groups, dtype=float).ravel()
        elif hasattr(X, "columns") and self.column in X.columns:
            v = X[self.column].to_numpy(dtype=float)
        elif (self.column == "input_speed_hz" and isinstance(X, (list, tuple))
              and all(hasattr(s, "machine") for s in X)):
            v = np.array([abs(float(getattr(s, "machine_simulated", s.machine)["input_shaft_hz"])) for s in X], dtype=float)
        else:
            raise InputError(f"OperatingConditionSplit column={self.column!r}: give the values as groups=, "
                             "or X as a DataFrame with that column")
        if np.isnan(v).any():
            raise InputError(f"OperatingConditionSplit column={self.column!r}: a value is NaN")
        return v

    def split(self, X, y=None, groups=None):
        """Yield (train, test) arrays of row positions, one pair per fold."""
        self._check()
        v = self.values(X, groups)
        if self.mode == "extrapolate":
            finite = v[np.isfinite(v)]
            if finite.size == 0:
                raise InputError(f"OperatingConditionSplit column={self.column!r}: no finite value")
            lo, hi = float(finite.min()), float(finite.max())
            f = float(self.test_fraction)
            tests = [v >= lo + (1.0 - f) * (hi - lo)]
            if self.n_splits == 2:
                tests.append(v <= lo + f * (hi - lo))
        else:
            codes, ranges = levels(v)
            n = len(ranges)
            if n < self.n_splits + 2:
                raise InputError(f"OperatingConditionSplit: {n} bins of {self.column}; mode='interleave' with "
                                 f"n_splits={self.n_splits} needs at least {self.n_splits + 2}")
            tests = [np.isin(codes, [i for i in range(1, n - 1) if i % self.n_splits == k])
                     for k in range(self.n_splits)]
        for k, test in enumerate(tests):
            if test.all() or not test.any():
                raise InputError(f"OperatingConditionSplit: fold {k} has {int((~test).sum())} training and "
                                 f"{int(test.sum())} test rows (all {self.column} values equal?)")
            yield np.flatnonzero(~test), np.flatnonzero(test)
