""":func:`predict`: apply a trained model to a run, a dataset, or external (measured) signals.

Inputs
------
a dataset directory
    Its ``features.parquet`` (one prediction per scenario; accuracy against its labels).
a one-run Parquet file (``faultgen simulate --out RUN.parquet``)
    Sampling rate and machine frequencies from its metadata.
external samples: ``.csv``, ``.npy`` or a Parquet file without faultgen metadata
    One column per channel (a ``time_s`` column is ignored), a sampling rate
    (``fs_hz``) and the input shaft speed (``speed_hz``) given by the caller. Columns
    named like faultgen channels (``b1_ax_m_s2``) are taken as such; others are mapped
    with ``COLUMN=CHANNEL`` (``acc1=b1_ax_m_s2``; for ``.npy``, 2-D samples x channels,
    the column is the index, or plain names are given in column order). The machine
    frequencies are those of the model's stored geometry at ``speed_hz``.
recordings: a Parquet table with a ``signal`` list column, or a CSV/NPY of records
    Measured records of one accelerometer (:mod:`faultgen.recordings`), mapped onto the
    model's single acceleration channel from its metadata; one prediction per record,
    the majority vote of its segments (see :func:`predict`).

Features of signals are computed with the model's :class:`FeatureConfig` restricted to
the channels the model uses, so they are the columns it was trained on. To keep them
comparable with the training records:

* a sampling rate above the training rate is resampled to it
  (:func:`scipy.signal.resample_poly`, polyphase with an anti-aliasing FIR); a lower
  one is accepted only if every feature the model uses can still be computed (all its
  lines and order bands below the Nyquist frequency);
* the record is cut into segments of the training record length (the frequency
  resolution ``1/T`` of the training spectra), at most :data:`MAX_SEGMENTS`, and a
  classifier is given the mean of the segments' feature values (:data:`AGGREGATES`;
  ``aggregate="vote"``: the majority of the segments' classes). A record shorter than
  one training record is refused. The envelope rule (:attr:`Model.reads_whole_record`), which learned
  nothing from the training length, reads each record whole, as issue #14 states it and
  measured its reference numbers (it still refuses a record shorter than the training
  records, on which its simulated scores were measured).

Everything that makes the model's features uncomputable is refused with an
:class:`~faultgen.errors.InputError` of one line: unknown model directory, a channel
the model uses missing, ``fs_hz`` too low, a record too short, ``fs_hz``/``speed_hz``
missing for external files, an unreadable file.
"""
from __future__ import annotations

import json
import math
import warnings
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..recordings import UNITS  # acceleration units and their size in m/s²
from .store import Model, load_model

__all__ = ["predict", "parse_channel_map", "signals_features", "recording_channel", "recording_metrics",
           "predictions_table", "feature_matrix", "MAX_SEGMENTS", "MAX_RECORDING_SEGMENTS", "AGGREGATES"]

#: Most segments of one training record length averaged per input.
MAX_SEGMENTS = 16
#: How a classifier combines the segments of one record (:func:`predict`, ``aggregate``):
#: ``"features"`` classifies the mean of the segments' feature values (default); ``"vote"`` is
#: the majority of the segments' classes (a tie goes to the highest mean probability).
AGGREGATES = ("features", "vote")
_REL = 1e-6


# --------------------------------------------------------------------------- channel mapping
def parse_channel_map(channels, columns: list[str], positional: bool = False, known=None) -> dict:
    """``{column: channel}`` from ``["COLUMN=CHANNEL", ...]`` (or a dict, or plain names in order).

    Columns already named like faultgen channels (``known``: the paper's machine's, plus the
    channels a model uses, plus a run's own columns) map to themselves unless mapped.

    Raises
    ------
    InputError
        Malformed entry, unknown column, unknown channel name, two columns for one channel.
    """
    from ..signals import channel_names

    known = set(channel_names()) | set(known or ())
    if isinstance(channels, dict):
        pairs = list(channels.items())
    else:
        entries = [channels] if isinstance(channels, str) else list(channels or ())
        pairs, bare = [], []
        for e in entries:
            col, eq, ch = str(e).partition("=")
            if eq:
                if not col.strip() or not ch.strip():
                    raise InputError(f"--channel {e!r}: expected COLUMN=CHANNEL, e.g. acc1=b1_ax_m_s2")
                pairs.append((col.strip(), ch.strip()))
            else:
                bare.append(str(e).strip())
        if bare:
            if not positional:
                raise InputError(f"--channel {bare[0]!r}: expected COLUMN=CHANNEL, e.g. acc1=b1_ax_m_s2 "
                                 "(plain names in column order are for .npy files)")
            if pairs:
                raise InputError("--channel: give either plain names in column order or INDEX=CHANNEL, not both")
            if len(bare) != len(columns):
                raise InputError(f"--channel: {len(bare)} names for {len(columns)} columns of the array; "
                                 "give one name per column, in order")
            pairs = list(zip(columns, bare))
    mapping = {}
    for col, ch in pairs:
        col = str(col)
        if col not in columns:
            raise InputError(f"--channel {col}={ch}: the input has no column {col!r} (it has "
                             f"{', '.join(columns[:12])}{', ...' if len(columns) > 12 else ''})")
        if ch not in known:
            raise InputError(f"--channel {col}={ch}: {ch!r} is not a faultgen channel name; allowed "
                             "b1_x_m .. b4_axial_force_n (<bearing>_<quantity>_<unit>, e.g. b1_ax_m_s2)")
        mapping[col] = ch
    for col in columns:
        if col in known and col not in mapping and col not in mapping.values():
            mapping[col] = col
    seen = {}
    for col, ch in mapping.items():
        if ch in seen:
            raise InputError(f"--channel: columns {seen[ch]!r} and {col!r} both give channel {ch}")
        seen[ch] = col
    return mapping


# --------------------------------------------------------------------------- features of signals
def _check_rate(name: str, value) -> float:
    if value is None:
        raise InputError(f"--{name.replace('_', '-')} is required for external signals (a CSV, NumPy or "
                         "plain Parquet file of samples)")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"--{name.replace('_', '-')} {value}: allowed a number > 0")
    return v


def _resample(channels: dict, fs: float, fs_train: float) -> tuple[dict, float, str | None]:
    from scipy.signal import resample_poly

    ratio = Fraction(fs_train / fs).limit_denominator(1000)
    up, down = ratio.numerator, ratio.denominator
    fs_new = fs * up / down
    out = {k: resample_poly(np.asarray(v, dtype=np.float64), up, down) for k, v in channels.items()}
    return out, fs_new, f"resampled from {fs:g} Hz to {fs_new:g} Hz (the training rate {fs_train:g} Hz)"


def signals_features(model: Model, channels: dict, fs_hz: float, machine: dict, *,
                     max_segments: int = MAX_SEGMENTS, record: str | None = None) -> tuple[list[dict], list[str]]:
    """Feature rows of one record for a model: one per segment of the training length.

    Parameters
    ----------
    model : Model
    channels : dict of str to 1-D array
        Faultgen channel names to samples (SI units as the names say).
    fs_hz : float
        Sampling rate, Hz.
    machine : dict
        Characteristic frequencies (:func:`faultgen.model.kinematics.machine_frequencies`).
    max_segments : int
        Most segments used (the first ones).
    record : str, optional
        Name of the record, for the messages.

    Returns
    -------
    rows : list of dict
        Feature dicts of the segments.
    notes : list of str
        What was done to the record (resampling, segments).

    Raises
    ------
    InputError
        Missing channel, fs too low, record too short, features not computable.
    """
    from ..features import extract_features
    from ..signals import Signals

    need = model.channels
    missing = [c for c in need if c not in channels]
    if missing:
        def some(names):
            return ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")

        raise InputError(f"input lacks {len(missing)} channel(s) the model uses: {some(missing)} (it has "
                         f"{some(sorted(channels)) or 'none'}); map columns with --channel COLUMN=CHANNEL, or "
                         "train a model on the channels you have (faultgen.ml.train(DIR, channels=[...]))")
    sig = model.meta["signals"]
    fs_train = float(sig["fs_hz"])
    duration_train = float(sig["duration_s"])
    notes = []
    chans = {c: np.asarray(channels[c], dtype=np.float64) for c in need}
    for c, x in chans.items():
        if x.ndim != 1:
            raise InputError(f"channel {c}: expected 1-D samples, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise InputError(f"channel {c}: holds non-finite values (NaN or inf)")
    fs = float(fs_hz)
    if fs > fs_train * (1 + _REL):
        chans, fs, note = _resample(chans, fs, fs_train)
        notes.append(note)
    elif fs < fs_train * (1 - _REL):
        notes.append(f"sampling rate {fs:g} Hz below the training rate {fs_train:g} Hz: broadband statistics "
                     "(rms, peak, kurtosis) see a narrower band than in training")
    n = len(next(iter(chans.values())))
    tag = f"recording {record}: " if record else ""
    seg_train = int(round(duration_train * fs))
    if n < seg_train - 1:
        raise InputError(f"{tag}record too short: {n / fs:.4g} s ({n} samples at {fs:g} Hz); the model was trained on "
                         f"{duration_train:g} s records (frequency resolution {1 / duration_train:g} Hz): give "
                         f"at least {duration_train:g} s")
    seg = n if model.reads_whole_record else min(seg_train, n)
    n_seg = max(1, n // seg)
    if model.reads_whole_record:
        if n > seg_train + 1:
            notes.append(f"the envelope rule reads each record whole, not in {duration_train:g} s segments")
    elif n_seg > max_segments:
        notes.append(f"used the first {max_segments} of {n_seg} segments of {duration_train:g} s")
        n_seg = max_segments
    elif n_seg > 1 or n > seg:
        notes.append(f"{n_seg} segment(s) of {duration_train:g} s of the {n / fs:.4g} s record, "
                     + ("the median of their sizes" if model.is_regressor else "combined"))
    cfg = replace(model.feature_config, channels=tuple(need), quantities=None)
    usual_nan = set(model.meta.get("features_with_nan_in_training", ()))
    rows = []
    for k in range(n_seg):
        part = Signals(channels={c: x[k * seg:(k + 1) * seg] for c, x in chans.items()}, fs_hz=fs,
                       metadata={"machine": machine})
        feats = extract_features(part, cfg)
        absent = [f for f in model.features if f not in feats]
        if absent:
            raise InputError(f"the model's features cannot be computed from these signals: {len(absent)} missing "
                             f"(e.g. {absent[0]}); the model's machine or FeatureConfig differs from these signals'")
        bad = [f for f in model.features if f not in usual_nan and not math.isfinite(feats[f])]
        if bad:
            if fs < fs_train * (1 - _REL):
                raise InputError(f"{tag}--fs-hz {fs_hz:g} too low for the lines the model uses: {len(bad)} of its "
                                 f"features lie above the Nyquist frequency {fs / 2:g} Hz (e.g. {bad[0]}); "
                                 f"the model was trained at {fs_train:g} Hz")
            raise InputError(f"{tag}{len(bad)} features the model uses cannot be computed from these signals "
                             f"(e.g. {bad[0]}: NaN); is a channel constant?")
        rows.append(feats)
    return rows, notes


def feature_matrix(model: Model, rows: list[dict]) -> np.ndarray:
    """The (segments, features) matrix of feature dicts ``rows``, in the model's column order."""
    return np.array([[row[f] for f in model.features] for row in rows], dtype=np.float64)


def _probabilities(model: Model, rows: list[dict]) -> np.ndarray:
    from .evaluation import thread_limit

    X = feature_matrix(model, rows)
    with thread_limit(len(X)):
        return model.pipeline.predict_proba(X)


def _mean_features(model: Model, rows: list[dict]) -> dict:
    """One feature row: the mean over the segments of each feature the model uses, of its finite
    values (NaN where no segment has one, as the model's imputer expects)."""
    X = feature_matrix(model, rows)
    with warnings.catch_warnings():             # "Mean of empty slice": an all-NaN column is NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(np.where(np.isfinite(X), X, np.nan), axis=0)
    return dict(zip(model.features, mean.tolist()))


def _combine(model: Model, rows: list[dict], aggregate: str) -> tuple:
    """``(class, {class: p})`` of a record from its segments' feature rows (:data:`AGGREGATES`).

    ``"features"``: the probabilities of the mean feature row (:func:`_mean_features`),
    the class their largest; ``"vote"``: the majority of the segments' classes
    (:func:`_vote`), the probabilities the mean of the segments'.
    """
    if aggregate == "features":
        return _prediction(model, _probabilities(model, [_mean_features(model, rows)])[0])
    proba = _probabilities(model, rows)
    _, probs = _prediction(model, proba.mean(axis=0))
    return model.classes[_vote(proba)], probs


def _check_aggregate(aggregate: str) -> str:
    if aggregate not in AGGREGATES:
        raise InputError(f"predict: aggregate={aggregate!r}: allowed {' | '.join(AGGREGATES)}")
    return aggregate


def _prediction(model: Model, proba: np.ndarray) -> tuple:
    labels = [str(c) for c in model.meta["labels"]]
    by_class = {str(c): float(p) for c, p in zip(model.classes, proba)}
    probs = {c: by_class.get(c, 0.0) for c in labels}
    best = model.classes[int(np.argmax(proba))]
    return best, probs


# --------------------------------------------------------------------------- readers
def _faultgen_meta(path: Path):
    import pyarrow.parquet as pq

    try:
        schema = pq.read_schema(path)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several types for a non-Parquet file
        raise InputError(f"{path}: not a readable Parquet file ({exc.__class__.__name__})") from None
    raw = (schema.metadata or {}).get(b"faultgen")
    if not raw:
        return None
    try:
        return json.loads(raw)
    except ValueError:
        return None


def _read_table(path: Path, kind: str):
    """Columns of an external file: (names, dict name -> 1-D float array)."""
    if kind == "npy":
        from ..recordings import load_samples_npy

        a = load_samples_npy(path, "channels", str(path))
        names = [str(j) for j in range(a.shape[1])]
        return names, {n: a[:, j] for j, n in enumerate(names)}
    import pandas as pd

    try:
        df = pd.read_csv(path) if kind == "csv" else pd.read_parquet(path)
    except Exception as exc:  # noqa: BLE001 - parser errors of many kinds
        raise InputError(f"{path}: not a readable {kind.upper()} file ({exc.__class__.__name__})") from None
    names = [str(c) for c in df.columns]
    return names, {str(c): df[c] for c in df.columns}


def _numeric(name: str, values) -> np.ndarray:
    try:
        x = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"column {name!r}: not numeric") from None
    return x


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= _REL * max(abs(a), abs(b))


def _machine_check(model: Model, machine: dict) -> str | None:
    from ..model.kinematics import machine_frequencies
    from .training import geometry_recipe

    try:
        mine = machine_frequencies(geometry_recipe(model.meta["geometry"]), machine["input_shaft_hz"])
    except Exception:  # noqa: BLE001 - a foreign machine dict: report, do not fail
        return "the run's machine frequencies could not be compared with the model's geometry"
    same = list(mine.get("teeth") or []) == list(machine.get("teeth") or []) and all(
        _same(float(mine["bearings"][b][k]), float(machine["bearings"][b][k]))
        for b in mine["bearings"] if b in machine.get("bearings", {})
        for k in ("cage_hz", "ball_spin_hz", "ball_pass_outer_hz"))
    return None if same else "the run's machine (teeth, bearing frequencies) differs from the model's: " \
                             "its features are out of the training domain"


def _speed_note(model: Model, speed: float) -> str | None:
    s = model.meta["signals"]
    lo, hi = float(s["speed_min_hz"]), float(s["speed_max_hz"])
    if speed < lo * (1 - 1e-9) or speed > hi * (1 + 1e-9):
        return f"input speed {speed:g} Hz outside the training speeds {lo:g}-{hi:g} Hz (extrapolation)"
    return None


# --------------------------------------------------------------------------- recordings
#: Most segments of one training record length voted per recording (a 10 s record of a
#: model trained on 1 s records has 10).
MAX_RECORDING_SEGMENTS = 256


def recording_channel(model: Model, channels=()) -> str:
    """The model channel a single-accelerometer recording feeds.

    A model that uses exactly one acceleration channel (unit ``m_s2`` or ``g``, from
    its metadata) takes the recording on it, with no mapping. Otherwise ``channels``
    must be ``["signal=CHANNEL"]`` naming the model's one channel.

    Raises
    ------
    InputError
        The model uses several channels (a recording is one sensor), or one that is
        not an acceleration and no mapping names it, or a mapping to another channel.
    """
    from ..features.extract import channel_unit

    need = model.channels
    entries = [channels] if isinstance(channels, str) else list(channels or ())
    if isinstance(channels, dict):
        entries = [f"{k}={v}" for k, v in channels.items()]
    if len(need) != 1:
        raise InputError(f"model {model.path}: uses {len(need)} channels ({', '.join(need[:4])}"
                         f"{', ...' if len(need) > 4 else ''}); a recording is one accelerometer: train a model "
                         "on one acceleration channel (faultgen train DIR --channel CHANNEL)")
    (ch,) = need
    if entries:
        if len(entries) != 1:
            raise InputError(f"--channel: {len(entries)} entries; a recording has one signal: allowed "
                             f"--channel signal={ch}")
        col, eq, target = str(entries[0]).partition("=")
        target = (target if eq else col).strip()
        if eq and col.strip() != "signal":
            raise InputError(f"--channel {entries[0]}: a recording's column is 'signal'; allowed --channel "
                             f"signal={ch}")
        if target != ch:
            raise InputError(f"--channel {entries[0]}: the model uses channel {ch} only; allowed --channel "
                             f"signal={ch}")
        return ch
    if channel_unit(ch) not in UNITS:
        raise InputError(f"model {model.path}: its channel {ch} is not an acceleration (unit "
                         f"{channel_unit(ch)}); map the recording only if it measures that: --channel signal={ch}")
    return ch


def _vote(proba: np.ndarray) -> int:
    """Majority vote of the segments' classes; a tie goes to the highest mean probability."""
    votes = np.bincount(np.argmax(proba, axis=1), minlength=proba.shape[1])
    tied = np.flatnonzero(votes == votes.max())
    mean = proba.mean(axis=0)
    return int(tied[np.argmax(mean[tied])])


def recording_metrics(y_true, y_pred, labels) -> dict:
    """Accuracy, macro-F1, per-class recall and confusion matrix (scikit-learn), for records with a truth.

    Parameters
    ----------
    y_true, y_pred : sequence of str
    labels : sequence of str
        The model's classes; true classes it does not know are appended.

    Returns
    -------
    dict
        ``n``, ``accuracy``, ``macro_f1`` (over the classes present in truth or
        prediction, scikit-learn's default), ``balanced_accuracy``, ``per_class_recall``
        (the classes present in truth), ``confusion_labels`` and ``confusion_matrix``
        (rows true, columns predicted).
    """
    from sklearn.metrics import accuracy_score, balanced_accuracy_score, confusion_matrix, f1_score, recall_score

    t = [str(v) for v in y_true]
    p = [str(v) for v in y_pred]
    labels = [str(c) for c in labels]
    labels += sorted(set(t) - set(labels))
    present = [c for c in labels if c in set(t)]
    recall = recall_score(t, p, labels=present, average=None, zero_division=0)
    with warnings.catch_warnings():     # one class only (a subset of healthy records): sklearn warns, rightly 1.0
        warnings.simplefilter("ignore", UserWarning)
        balanced = float(balanced_accuracy_score(t, p))
    return {"n": len(t), "accuracy": float(accuracy_score(t, p)),
            "macro_f1": float(f1_score(t, p, average="macro", zero_division=0)),
            "balanced_accuracy": balanced,
            "per_class_recall": {c: float(r) for c, r in zip(present, recall)},
            "confusion_labels": labels, "confusion_matrix": confusion_matrix(t, p, labels=labels).tolist()}


def _predict_recordings(model: Model, recordings, channels, aggregate: str = "features") -> dict:
    from ..model.kinematics import machine_frequencies
    from .training import geometry_recipe

    if model.meta.get("geometry_varies"):
        raise InputError(f"model {model.path}: trained on several machine geometries "
                         f"({', '.join(model.meta['geometry_varies'])}); it predicts on dataset features only")
    ch = recording_channel(model, channels)
    from ..features.extract import channel_unit

    factor = UNITS.get(channel_unit(ch), 1.0)
    geometry = geometry_recipe(model.meta["geometry"])
    preds, warnings, outside, notes_all = [], [], [], {}
    for rec in recordings:
        machine = machine_frequencies(geometry, rec.shaft_speed_hz)
        if _speed_note(model, rec.shaft_speed_hz):
            outside.append(rec.recording_id)
        rows, notes = signals_features(model, {ch: rec.signal / factor}, rec.fs_hz, machine,
                                       max_segments=MAX_RECORDING_SEGMENTS, record=rec.recording_id)
        for note in notes:
            if "segment" not in note:
                notes_all.setdefault(note, []).append(rec.recording_id)
        if model.is_regressor:
            from .severity import segment_sizes

            row = {"recording_id": rec.recording_id, "input": rec.recording_id, **segment_sizes(model, rows),
                   "fs_hz": rec.fs_hz, "speed_hz": rec.shaft_speed_hz}
            if rec.fault_size_m is not None or rec.fault_type is not None:
                row["true"] = rec.fault_size_m
                row["true_fault_type"] = rec.fault_type
            if rec.subsets:
                row["subsets"] = dict(rec.subsets)
            preds.append(row)
            continue
        best, probs = _combine(model, rows, aggregate)
        row = {"recording_id": rec.recording_id, "input": rec.recording_id, "predicted": best,
               "probabilities": probs, "segments": len(rows), "fs_hz": rec.fs_hz, "speed_hz": rec.shaft_speed_hz}
        if rec.fault_type is not None and model.target == "fault_type":
            row["true"] = rec.fault_type
        if rec.subsets:
            row["subsets"] = dict(rec.subsets)
        preds.append(row)
    for note, ids in notes_all.items():
        warnings.append(f"{note} ({len(ids)} record(s))" if len(recordings) > 1 else note)
    if outside:
        s = model.meta["signals"]
        warnings.append(f"{len(outside)} record(s) outside the training speeds {float(s['speed_min_hz']):g}-"
                        f"{float(s['speed_max_hz']):g} Hz (extrapolation): {', '.join(outside[:5])}"
                        f"{' ...' if len(outside) > 5 else ''}")
    out = {"input_kind": "recordings", "channel": ch, "predictions": preds, "warnings": warnings}
    if model.is_regressor:
        out.update(_severity_scores(preds, warnings, per_size=True))
        return out
    truth = [r for r in preds if "true" in r]
    if truth:
        labels = model.meta["labels"]
        m = recording_metrics([r["true"] for r in truth], [r["predicted"] for r in truth], labels)
        if len(truth) < len(preds):
            warnings.append(f"{len(preds) - len(truth)} record(s) without fault_type are not scored")
        subsets = {}
        for name in sorted({k for r in truth for k in r.get("subsets", {})}):
            sel = [r for r in truth if r.get("subsets", {}).get(name)]
            if sel:
                subsets[name] = recording_metrics([r["true"] for r in sel], [r["predicted"] for r in sel], labels)
        out.update({k: m[k] for k in ("accuracy", "macro_f1", "balanced_accuracy", "per_class_recall",
                                      "confusion_labels", "confusion_matrix")})
        out["scored"] = m["n"]
        out["subsets"] = subsets
    return out


def predictions_table(result: dict):
    """The predictions of :func:`predict` as a pyarrow Table, one row per input, record or scenario.

    Columns: the key (``recording_id``, ``scenario_id`` or ``input``), the predicted
    target (named as the model's target, e.g. ``fault_type``), ``p_<class>`` (the mean
    over segments), ``segments`` for signals, ``<target>_true`` where the truth is
    known, and the boolean subset columns of a recordings table.
    """
    import pyarrow as pa

    rows = result["predictions"]
    target = result["target"]
    labels = [str(c) for c in result["labels"]]
    key = next((k for k in ("recording_id", "scenario_id") if rows and k in rows[0]), "input")
    if result.get("task") == "regression":
        return _severity_table(rows, key, target)
    cols = {key: [r[key] for r in rows], target: [str(r["predicted"]) for r in rows]}
    for c in labels:
        cols[f"p_{c}"] = pa.array([float(r["probabilities"][c]) for r in rows], type=pa.float64())
    if rows and "segments" in rows[0]:
        cols["segments"] = pa.array([int(r["segments"]) for r in rows], type=pa.int64())
    if any("true" in r for r in rows):
        cols[f"{target}_true"] = [None if r.get("true") is None else str(r["true"]) for r in rows]
    for name in sorted({k for r in rows for k in r.get("subsets", {})}):
        cols[name] = pa.array([r.get("subsets", {}).get(name) for r in rows], type=pa.bool_())
    return pa.table(cols)


def _severity_table(rows: list, key: str, target: str):
    """:func:`predictions_table` of a severity model: sizes in m."""
    import pyarrow as pa

    def floats(values):
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())

    cols = {key: [r[key] for r in rows], target: floats(r["predicted"] for r in rows)}
    if rows and "q25_m" in rows[0]:
        cols[f"{target[:-2]}_q25_m"] = floats(r["q25_m"] for r in rows)
        cols[f"{target[:-2]}_q75_m"] = floats(r["q75_m"] for r in rows)
        cols["segments"] = pa.array([int(r["segments"]) for r in rows], type=pa.int64())
    if any("true" in r for r in rows):
        cols[f"{target}_true"] = floats(r.get("true") for r in rows)
        cols["fault_type_true"] = [None if r.get("true_fault_type") is None else str(r["true_fault_type"])
                                   for r in rows]
    for name in sorted({k for r in rows for k in r.get("subsets", {})}):
        cols[name] = pa.array([r.get("subsets", {}).get(name) for r in rows], type=pa.bool_())
    return pa.table(cols)


def _severity_scores(preds: list, warnings: list, per_size: bool) -> dict:
    """Severity metrics of the predictions whose truth is a fault of known size; the others excluded, said so."""
    from .severity import severity_mask, severity_metrics

    if not any(r.get("true") is not None for r in preds):
        return {}
    types = [r.get("true_fault_type") for r in preds]
    sizes = [r.get("true") for r in preds]
    mask = severity_mask(types, sizes)
    healthy = sum(1 for t, m in zip(types, mask) if not m and t == "none")
    sizeless = int((~mask).sum()) - healthy
    scored = [r for r, m in zip(preds, mask) if m]
    reason = (f"{healthy} with true fault_type none (no defect size), {sizeless} without a finite true "
              f"fault_size_m > 0")
    if (~mask).any():
        warnings.append(f"{int((~mask).sum())} of {len(preds)} excluded from the severity metrics: {reason}")

    def metrics(sel):
        return severity_metrics([r["true"] for r in sel], [r["predicted"] for r in sel],
                                [r.get("true_fault_type") or "unknown" for r in sel], per_size=per_size)

    m = metrics(scored) if scored else {"n": 0, "spearman": None, "mae_m": None, "median_relative_error": None}
    subsets = {}
    for name in sorted({k for r in scored for k in r.get("subsets", {})}):
        sel = [r for r in scored if r.get("subsets", {}).get(name)]
        if sel:
            subsets[name] = metrics(sel)
    return {**{k: v for k, v in m.items() if k != "n"}, "scored": m["n"],
            "excluded": {"n": int((~mask).sum()), "healthy": healthy, "without_size": sizeless, "reason": reason,
                         "ids": [str(r.get("recording_id", r.get("scenario_id", r.get("input"))))
                                 for r, k in zip(preds, mask) if not k]},
            "subsets": subsets}


def _severity_dataset(model: Model, table, X: np.ndarray, warnings: list) -> dict:
    from .evaluation import thread_limit

    with thread_limit(len(X)):
        sizes = np.asarray(model.pipeline.predict(X), dtype=float)
    has_size = "fault_size_m" in table.columns
    preds = []
    for i in range(len(table)):
        row = {"scenario_id": int(table["scenario_id"].iloc[i]), "predicted": float(sizes[i])}
        if has_size:
            row["true"] = float(table["fault_size_m"].iloc[i])
            row["true_fault_type"] = str(table["fault_type"].iloc[i]) if "fault_type" in table.columns else None
        preds.append(row)
    out = {"input_kind": "dataset", "predictions": preds, "warnings": warnings}
    out.update(_severity_scores(preds, warnings, per_size=False))
    return out


# --------------------------------------------------------------------------- predict
def _predict_dataset(model: Model, path: Path) -> dict:
    from ..dataset import load_dataset
    from .evaluation import _as_str, score

    ds = load_dataset(path)
    table = ds.features
    absent = [f for f in model.features if f not in table.columns]
    if absent:
        raise InputError(f"dataset {path}: lacks {len(absent)} feature(s) the model uses (e.g. {absent[0]}); "
                         "it was made with another machine, channel set or FeatureConfig")
    warnings = []
    if len(table) == 0:
        raise InputError(f"dataset {path}: no finished scenario to predict")
    prov = model.meta.get("provenance", {})
    if Path(prov.get("dataset_path", "")) == Path(ds.path).resolve():
        warnings.append("this is the model's training dataset: the saved model was refit on all of it, so "
                        "these predictions are in-sample (see report.md for the held-out scores)")
    X = table[model.features].to_numpy(dtype=np.float64)
    from .evaluation import thread_limit

    if model.is_regressor:
        return _severity_dataset(model, table, X, warnings)
    with thread_limit(len(X)):
        proba = model.pipeline.predict_proba(X)
    preds = []
    target = model.target
    truth = table[target].tolist() if target in table.columns else None
    for i in range(len(table)):
        best, probs = _prediction(model, proba[i])
        row = {"scenario_id": int(table["scenario_id"].iloc[i]), "predicted": best, "probabilities": probs}
        if truth is not None:
            row["true"] = truth[i]
        preds.append(row)
    out = {"input_kind": "dataset", "predictions": preds, "warnings": warnings}
    if truth is not None:
        sc = score(_as_str(truth), _as_str([r["predicted"] for r in preds]), model.meta["labels"])
        out.update({"accuracy": sc["accuracy"], "macro_f1": sc["macro_f1"],
                    "balanced_accuracy": sc["balanced_accuracy"], "confusion_matrix": sc["confusion_matrix"]})
    return out


def _predict_signals(model: Model, path: Path, kind: str, fs_hz, speed_hz, channels, aggregate: str = "features") -> dict:
    from ..model.kinematics import machine_frequencies
    from .training import geometry_recipe

    warnings = []
    if kind == "run":
        from ..signals import Signals

        try:
            sig = Signals.from_parquet(path)
        except Exception as exc:  # noqa: BLE001
            raise InputError(f"{path}: not a faultgen run Parquet file ({exc.__class__.__name__})") from None
        machine = sig.machine
        fs = float(sig.fs_hz)
        if fs_hz is not None and not _same(float(fs_hz), fs):
            raise InputError(f"--fs-hz {fs_hz:g}: the run {path.name} was sampled at {fs:g} Hz (its metadata)")
        speed = float(machine["input_shaft_hz"])
        if speed_hz is not None and not _same(float(speed_hz), speed):
            raise InputError(f"--speed-hz {speed_hz:g}: the run {path.name} gives {speed:g} Hz as its speed "
                             "(its metadata)")
        names = list(sig.channels)
        mapping = parse_channel_map(channels, names, known=names)
        data = {ch: sig.channels[col] for col, ch in mapping.items()}
        note = _machine_check(model, machine)
        if note:
            warnings.append(note)
    else:
        if model.meta.get("geometry_varies"):
            raise InputError(f"model {model.path}: trained on several machine geometries "
                             f"({', '.join(model.meta['geometry_varies'])}); it predicts on dataset features only")
        fs = _check_rate("fs_hz", fs_hz)
        speed = _check_rate("speed_hz", speed_hz)
        names, cols = _read_table(path, kind)
        if not names:
            raise InputError(f"{path}: no columns")
        mapping = parse_channel_map(channels, names, positional=(kind == "npy"), known=model.channels)
        if not mapping:
            raise InputError(f"{path}: no column is a faultgen channel ({', '.join(names[:8])}"
                             f"{', ...' if len(names) > 8 else ''}); map them with --channel COLUMN=CHANNEL, "
                             f"e.g. --channel {names[0]}={model.channels[0]}")
        data = {ch: _numeric(col, cols[col]) for col, ch in mapping.items()}
        ignored = [c for c in names if c not in mapping and c != "time_s"]
        if ignored:
            warnings.append(f"ignored columns: {', '.join(ignored[:10])}{' ...' if len(ignored) > 10 else ''}")
        machine = machine_frequencies(geometry_recipe(model.meta["geometry"]), speed)
    note = _speed_note(model, speed)
    if note:
        warnings.append(note)
    rows, notes = signals_features(model, data, fs, machine)
    warnings += notes
    if model.is_regressor:
        from .severity import segment_sizes

        pred = {"input": str(path), **segment_sizes(model, rows), "fs_hz": fs, "speed_hz": speed}
        return {"input_kind": "run" if kind == "run" else f"external {kind}", "predictions": [pred],
                "warnings": warnings}
    best, probs = _combine(model, rows, aggregate)
    pred = {"input": str(path), "predicted": best, "probabilities": probs, "segments": len(rows),
            "fs_hz": fs, "speed_hz": speed}
    return {"input_kind": "run" if kind == "run" else f"external {kind}", "predictions": [pred],
            "warnings": warnings}


def _as_recordings(model: Model, path: Path, kind: str, channels) -> bool:
    """Whether a CSV/NPY file is read as recordings (columns = records) rather than as channels.

    As recordings when the model takes one acceleration channel, no ``--channel`` is
    given and no column is named like a faultgen channel; otherwise as today (columns =
    channels).
    """
    from ..features.extract import channel_unit
    from ..signals import channel_names

    if channels or len(model.channels) != 1 or channel_unit(model.channels[0]) not in UNITS:
        return False
    if kind == "npy":
        return True
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            header = fh.readline()
    except OSError:
        return False
    names = {c.strip().strip('"') for c in header.split(",")}
    return not (names & (set(channel_names()) | set(model.channels)))


def predict(model_dir, input, fs_hz: float | None = None, speed_hz: float | None = None, channels=(),
            unit: str | None = None, aggregate: str = "features") -> dict:
    """Predict the target of a trained model for a run, a dataset, or external signals.

    Parameters
    ----------
    model_dir : path
        A model directory written by :func:`faultgen.ml.train`.
    input : path
        A dataset directory, a one-run Parquet file, or a ``.csv`` / ``.npy`` / Parquet
        file of samples (see the module docstring).
    fs_hz : float, optional
        Sampling rate of external samples, Hz (required for them).
    speed_hz : float, optional
        Input shaft speed of external samples, Hz (required for them).
    channels : sequence of str or dict
        ``COLUMN=CHANNEL`` entries (or ``{column: channel}``); for ``.npy``, plain names
        in column order; for recordings ``signal=CHANNEL`` (only needed when the model's
        one channel is not an acceleration).
    unit : {"g", "m_s2"}, optional
        Unit of recordings read from CSV/NPY (default m/s²; :func:`faultgen.recordings.read_recordings`).
    aggregate : {"features", "vote"}
        How a classifier combines the segments of a record or signal file (:data:`AGGREGATES`):
        the class of the mean of the segments' feature values (default; the practice of the
        lumped-model sim-to-real study, issue #14's notes: line-over-floor ratios "averaged over
        1 s segments"), or the majority vote of the segments' classes. On 120 simulated 10 s
        CWRU records both give the same classes (README, "Sim-to-real").

    Notes
    -----
    **Recordings** (:mod:`faultgen.recordings`): a Parquet file with a ``signal`` list
    column, or a CSV/NPY when the model takes exactly one acceleration channel and no
    ``--channel`` is given and no column is named like a faultgen channel (then each
    column is one record). Each record is converted to the unit of the model's channel
    (a ``_g`` channel takes g), resampled to the training rate where it is higher,
    cut into non-overlapping segments of the training record length (at most
    :data:`MAX_RECORDING_SEGMENTS`), and classified from the mean of its segments'
    features (``aggregate="vote"``: the majority vote of the segments, a tie going to
    the highest mean probability, ``probabilities`` the means). The envelope rule reads
    each record whole. The machine frequencies are those of the model's stored geometry at the
    record's shaft speed. With ``fault_type`` in the input, the result holds
    ``accuracy``, ``macro_f1``, ``balanced_accuracy``, ``per_class_recall``,
    ``confusion_labels``, ``confusion_matrix`` (:func:`recording_metrics`) and
    ``subsets`` (the same per boolean column of the input, on its true rows).

    **Severity models** (``faultgen train DIR --target fault_size_m``,
    :mod:`faultgen.ml.severity`): ``predicted`` is a defect size, m — for signals and
    recordings the median over the segments, with their quartiles ``q25_m``, ``q75_m``
    and ``segments``. Where the input states ``fault_size_m`` (a dataset, a recordings
    table), the result holds ``spearman``, ``mae_m``, ``median_relative_error``,
    ``per_fault_type``, for recordings ``per_size`` (:func:`~faultgen.ml.severity.severity_metrics`),
    ``scored``, ``subsets`` and ``excluded`` (``n``, ``healthy``, ``without_size``,
    ``reason``, ``ids``): rows whose true ``fault_type`` is ``none`` or whose size is
    unknown are not scored, and a warning says how many. ``task`` is ``"regression"``,
    ``labels`` empty.

    Returns
    -------
    dict
        ``report`` (text), ``model_dir``, ``model``, ``target``, ``labels``, ``input``,
        ``input_kind`` (``dataset`` | ``run`` | ``external csv|npy|parquet``),
        ``predictions`` (per input or per scenario: ``predicted``, ``probabilities``
        ``{class: p}``, and ``scenario_id`` and ``true`` for a dataset, ``segments``,
        ``fs_hz``, ``speed_hz`` for signals), ``warnings``; for a dataset with labels
        also ``accuracy``, ``macro_f1``, ``balanced_accuracy``, ``confusion_matrix``.

    Raises
    ------
    InputError
        Unknown model directory, unreadable input, missing channel, fs too low, record
        too short, missing ``fs_hz``/``speed_hz`` for external samples.
    """
    from .report import predict_text

    _check_aggregate(aggregate)
    model = load_model(model_dir)
    path = Path(input)
    if not path.exists():
        raise InputError(f"predict: {input}: no such file or directory")
    if path.is_dir():
        if channels or fs_hz is not None or speed_hz is not None or unit is not None:
            raise InputError(f"predict: {input} is a dataset directory; --fs-hz, --speed-hz, --unit and --channel "
                             "are for signal files")
        body = _predict_dataset(model, path)
    else:
        suffix = path.suffix.lower()
        from ..recordings import is_recordings_table, read_recordings

        if suffix == ".parquet":
            meta = _faultgen_meta(path)
            kind = "run" if meta and meta.get("machine") else (
                "recordings" if is_recordings_table(path) else "parquet")
        elif suffix == ".csv":
            kind = "csv"
        elif suffix == ".npy":
            kind = "npy"
        else:
            raise InputError(f"predict: {input}: allowed a dataset directory, a .parquet, .csv or .npy file")
        if kind in ("csv", "npy") and _as_recordings(model, path, kind, channels):
            kind = "recordings"
        if kind == "recordings":
            recs = read_recordings(path, fs_hz=fs_hz, shaft_speed_hz=speed_hz, unit=unit)
            body = _predict_recordings(model, recs, channels, aggregate)
        else:
            if unit is not None:
                raise InputError(f"predict: --unit {unit}: for recordings only (a recordings table, or a CSV/NPY "
                                 "of records for a model of one acceleration channel)")
            body = _predict_signals(model, path, kind, fs_hz, speed_hz, channels, aggregate)
    result = {"model_dir": str(model.path), "model": model.meta["model_name"], "target": model.target,
              "labels": list(model.meta.get("labels", [])), "input": str(path), **body}
    if model.is_regressor:
        from .report import severity_predict_text

        result["task"] = "regression"
        result["report"] = severity_predict_text(result)
    else:
        result["report"] = predict_text(result)
    return result
