"""Real (measured) recordings in: :func:`read_recordings`, and importers of public ``.mat`` layouts.

A *recording* is one measured acceleration record of a machine whose kinematics the
model knows: the samples, their sampling rate, the shaft speed, and, when the source
states them, its labels. Three file forms are read:

* **a recordings table** (Parquet, one row per record): the columns ``recording_id``,
  ``signal`` (a list column of samples), ``fs_hz``, ``shaft_speed_hz``, ``unit``
  (``g`` or ``m_s2``) and the optional labels ``fault_type``, ``fault_size_m``,
  ``fault_position``, ``load``, ``dataset``; other boolean columns (e.g. a
  ``diagnosable`` flag) are carried as *subsets* for scoring. This is the schema of
  the sim-to-real recordings (issue 14) and what :func:`import_cwru` and
  :func:`import_mfpt` write.
* **CSV** of one record (one column) or of several records (one column each; a
  ``time_s`` column is ignored; a file of numbers without a header is read as such);
* **NPY**: a 1-D array (one record) or a 2-D array of samples x records.

CSV and NPY carry no sampling rate, speed or unit: ``fs_hz`` and ``shaft_speed_hz``
must be given, and ``unit`` defaults to ``m_s2`` (SI). In a table, a value given by
argument fills the rows that have none; one contradicting a stored value is refused.

Every signal is converted to m/s² on load (1 g = 9.80665 m/s², the standard gravity of
[1]_), as float64; :attr:`Recording.unit` keeps the unit the source stored.

The public data sets' original layouts (README of the recordings, issue 14):

* **CWRU** [2]_: one MATLAB v5 file per record, ``X<nnn>_DE_time`` (drive-end
  accelerometer, g, a column vector) and ``X<nnn>RPM`` (absent in some files; then the
  nominal speed of the load, 1797/1772/1750/1730 rpm at 0/1/2/3 hp, if the load is
  known). The files carry no labels and no sampling rate (the data centre's folders
  say 12 or 48 kHz): the record-number table of the data centre is not shipped (its
  terms are unstated), so labels come from a user's CSV (``file, fault_type,
  fault_size_m, fault_position, load``) or stay empty.
* **MFPT** [3]_: a struct ``bearing`` with ``sr`` (Hz), ``gs`` (g), ``load`` (lbs) and
  ``rate`` (shaft Hz); the fault type follows from the file name (``baseline_*`` none,
  ``InnerRaceFault_*`` inner, ``OuterRaceFault_*`` outer).

References
----------
.. [1] BIPM, *The International System of Units (SI)*, 9th ed., 2019: g_n = 9.80665 m/s².
.. [2] Case Western Reserve University Bearing Data Center, seeded-fault test data,
   https://engineering.case.edu/bearingdatacenter.
.. [3] E. Bechhoefer, *Condition Based Maintenance Fault Database for Testing of
   Diagnostic and Prognostics Algorithms*, MFPT Society, 2013.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .model.accelerometer import STANDARD_GRAVITY_M_S2

__all__ = ["Recording", "read_recordings", "import_cwru", "import_mfpt", "recordings_table",
           "STANDARD_GRAVITY_M_S2", "UNITS", "FAULT_TYPES", "CWRU_NOMINAL_RPM"]

#: Units a recording may be stored in, and their factor to m/s².
UNITS = {"g": STANDARD_GRAVITY_M_S2, "m_s2": 1.0}
_UNIT_ALIASES = {"g": "g", "m_s2": "m_s2", "m/s2": "m_s2", "m/s^2": "m_s2", "m/s²": "m_s2", "m s-2": "m_s2"}
#: Fault labels of a recording.
FAULT_TYPES = ("none", "inner", "outer", "ball")
#: CWRU nominal motor speeds by load, rpm (the data centre's tables).
CWRU_NOMINAL_RPM = {"0hp": 1797.0, "1hp": 1772.0, "2hp": 1750.0, "3hp": 1730.0}

_LABELS = ("fault_type", "fault_size_m", "fault_position", "load", "dataset")
#: Columns of the schema that are not scoring subsets (``speed_is_nominal`` is provenance).
_KNOWN = {"recording_id", "signal", "fs_hz", "shaft_speed_hz", "unit", "speed_is_nominal", "source_file",
          "fault_extent_deg", "rig", "sensor", *_LABELS}


@dataclass(frozen=True)
class Recording:
    """One measured record.

    Attributes
    ----------
    recording_id : str
        Unique name (``<dataset>/<file stem>`` for the imported tables).
    signal : ndarray of float64
        The acceleration, **m/s²** (converted on load from :attr:`unit`).
    fs_hz : float
        Sampling rate, Hz.
    shaft_speed_hz : float
        Shaft speed (the machine's input shaft), Hz.
    unit : {"g", "m_s2"}
        The unit the source stored the samples in.
    fault_type, fault_size_m, fault_position, load, dataset : optional
        Labels where the source states them (``fault_size_m`` in m), else None.
    subsets : dict of str to bool
        Other boolean columns of a table (e.g. ``diagnosable``), for scoring subsets.
    """

    recording_id: str
    signal: np.ndarray
    fs_hz: float
    shaft_speed_hz: float
    unit: str = "m_s2"
    fault_type: str | None = None
    fault_size_m: float | None = None
    fault_position: str | None = None
    load: str | None = None
    dataset: str | None = None
    subsets: dict = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return len(self.signal) / self.fs_hz


# --------------------------------------------------------------------------- checks
def _as_positive(value) -> float | None:
    """``value`` as a finite number > 0, or None if it is not one."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def _positive(flag: str, value) -> float | None:
    if value is None:
        return None
    v = _as_positive(value)
    if v is None:
        raise InputError(f"--{flag} {value!r}: allowed a number > 0")
    return v


def _unit_name(value, where: str) -> str:
    u = _UNIT_ALIASES.get(str(value).strip().lower()) if value is not None else None
    if u is None:
        raise InputError(f"{where}: unit {value!r}: allowed g | m_s2")
    return u


def _missing(v) -> bool:
    if v is None:
        return True
    if isinstance(v, float) and math.isnan(v):
        return True
    return isinstance(v, str) and not v.strip()


def _resolve(rid: str, key: str, flag: str, stored, given: float | None) -> float:
    """A stored per-record value, or the flag's where none is stored; a contradiction is refused."""
    if _missing(stored):
        if given is None:
            raise InputError(f"recording {rid}: no {key} in the input and no --{flag} given; "
                             f"give --{flag} (a number > 0)")
        return given
    v = _as_positive(stored)
    if v is None:
        raise InputError(f"recording {rid}: {key} {stored!r}: allowed a number > 0")
    if given is not None and abs(given - v) > 1e-9 * max(abs(v), abs(given)):
        raise InputError(f"--{flag} {given:g}: recording {rid} states {key} = {v:g}; the input's value wins, "
                         "drop the flag")
    return v


def _samples(rid: str, raw, unit: str) -> np.ndarray:
    x = np.asarray(raw, dtype=np.float64).ravel()
    if x.size == 0:
        raise InputError(f"recording {rid}: empty record (0 samples); allowed at least one sample")
    bad = ~np.isfinite(x)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        what = "NaN" if math.isnan(x[i]) else "infinite"
        raise InputError(f"recording {rid}: sample {i} is {what} ({int(bad.sum())} non-finite samples); "
                         "allowed finite samples only")
    return x * UNITS[unit]


def _label(v):
    if _missing(v):
        return None
    return v.item() if isinstance(v, np.generic) else v


def _fault_type(rid: str, v):
    v = _label(v)
    if v is None:
        return None
    v = str(v).strip().lower()
    if v not in FAULT_TYPES:
        raise InputError(f"recording {rid}: fault_type {v!r}: allowed {' | '.join(FAULT_TYPES)} or empty")
    return v


# --------------------------------------------------------------------------- readers
def read_recordings(path, *, fs_hz: float | None = None, shaft_speed_hz: float | None = None,
                    unit: str | None = None) -> list[Recording]:
    """The records of a recordings table (Parquet), a CSV or a NPY file.

    Parameters
    ----------
    path : path
        ``.parquet`` (the recordings schema), ``.csv`` or ``.npy`` (see the module docstring).
    fs_hz : float, optional
        Sampling rate, Hz: required for CSV/NPY; for a table, used where a row has none.
    shaft_speed_hz : float, optional
        Shaft speed, Hz: as ``fs_hz``.
    unit : {"g", "m_s2"}, optional
        Unit of CSV/NPY samples (default ``m_s2``); for a table, used where a row has none.

    Returns
    -------
    list of Recording
        In file order; signals in m/s².

    Raises
    ------
    InputError
        A missing or unreadable file, no ``fs_hz`` or speed (and none given), NaN or
        infinite samples (naming the record and the sample), an unknown unit, an empty
        record, duplicate ``recording_id``, an unknown ``fault_type``.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"recordings {path}: no such file")
    if p.is_dir():
        raise InputError(f"recordings {path}: is a directory; allowed a .parquet, .csv or .npy file")
    fs = _positive("fs-hz", fs_hz)
    speed = _positive("speed-hz", shaft_speed_hz)
    u = None if unit is None else _unit_name(unit, f"--unit {unit}")
    suffix = p.suffix.lower()
    if suffix == ".parquet":
        recs = _read_parquet(p, fs, speed, u)
    elif suffix in (".csv", ".npy"):
        recs = _read_columns(p, suffix[1:], fs, speed, u or "m_s2")
    else:
        raise InputError(f"recordings {path}: suffix {p.suffix!r}: allowed .parquet, .csv or .npy")
    if not recs:
        raise InputError(f"recordings {path}: no records")
    seen = set()
    for r in recs:
        if r.recording_id in seen:
            raise InputError(f"recordings {path}: recording_id {r.recording_id!r} appears twice; allowed unique ids")
        seen.add(r.recording_id)
    return recs


def is_recordings_table(path) -> bool:
    """Whether a Parquet file has the recordings schema (a ``signal`` column)."""
    import pyarrow.parquet as pq

    try:
        return "signal" in pq.read_schema(path).names
    except Exception:  # noqa: BLE001 - not Parquet: not a recordings table
        return False


def _signal_column(path: Path, col):
    """Per-row float64 arrays of a list column (None for a null row)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    if not (pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type)):
        raise InputError(f"recordings {path}: column 'signal' has type {arr.type}; allowed a list of numbers")
    if not (pa.types.is_floating(arr.type.value_type) or pa.types.is_integer(arr.type.value_type)):
        raise InputError(f"recordings {path}: column 'signal' holds {arr.type.value_type}; allowed numbers")
    lengths = pc.list_value_length(arr).fill_null(0).to_numpy(zero_copy_only=False).astype(np.int64)
    flat = arr.flatten().cast(pa.float64()).to_numpy(zero_copy_only=False)  # null samples become NaN
    ends = np.cumsum(lengths)
    nulls = arr.is_null().to_numpy(zero_copy_only=False)
    return [None if nulls[i] else flat[e - n:e] for i, (n, e) in enumerate(zip(lengths, ends))]


def _read_parquet(path: Path, fs, speed, unit) -> list[Recording]:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several types for a non-Parquet file
        raise InputError(f"recordings {path}: not a readable Parquet file ({exc.__class__.__name__})") from None
    names = table.column_names
    if "signal" not in names:
        raise InputError(f"recordings {path}: no 'signal' column (it has {', '.join(names[:10])}); allowed the "
                         "recordings schema: one row per record, a list column 'signal'")
    signals = _signal_column(path, table.column("signal"))
    cols = {c: table.column(c).to_pylist() for c in names if c != "signal"}
    subset_cols = [c for c in names if c not in _KNOWN and str(table.schema.field(c).type) == "bool"]
    n = table.num_rows
    ids = cols.get("recording_id") or [f"{path.stem}/{i}" for i in range(n)]
    out = []
    for i in range(n):
        rid = str(ids[i]) if not _missing(ids[i]) else f"{path.stem}/{i}"
        row_unit = cols["unit"][i] if "unit" in cols else None
        if _missing(row_unit):
            if unit is None:
                raise InputError(f"recording {rid}: no unit in the input and no --unit given; allowed g | m_s2")
            u = unit
        else:
            u = _unit_name(row_unit, f"recording {rid}")
            if unit is not None and u != unit:
                raise InputError(f"--unit {unit}: recording {rid} states unit = {u}; the input's value wins, "
                                 "drop the flag")
        if signals[i] is None:
            raise InputError(f"recording {rid}: empty record (null signal); allowed at least one sample")
        x = _samples(rid, signals[i], u)
        f = _resolve(rid, "fs_hz", "fs-hz", cols.get("fs_hz", [None] * n)[i], fs)
        s = _resolve(rid, "shaft_speed_hz", "speed-hz", cols.get("shaft_speed_hz", [None] * n)[i], speed)
        size = _label(cols.get("fault_size_m", [None] * n)[i])
        out.append(Recording(
            recording_id=rid, signal=x, fs_hz=f, shaft_speed_hz=s, unit=u,
            fault_type=_fault_type(rid, cols.get("fault_type", [None] * n)[i]),
            fault_size_m=None if size is None else float(size),
            fault_position=_label(cols.get("fault_position", [None] * n)[i]),
            load=_label(cols.get("load", [None] * n)[i]),
            dataset=_label(cols.get("dataset", [None] * n)[i]),
            subsets={c: bool(cols[c][i]) for c in subset_cols if cols[c][i] is not None}))
    return out


def _read_columns(path: Path, kind: str, fs, speed, unit: str) -> list[Recording]:
    if fs is None or speed is None:
        flag = "--fs-hz" if fs is None else "--speed-hz"
        raise InputError(f"recordings {path}: a {kind.upper()} file states no sampling rate or speed; give "
                         f"{flag} (a number > 0)")
    if kind == "npy":
        a = load_samples_npy(path, "records", f"recordings {path}")
        cols = {str(j): a[:, j] for j in range(a.shape[1])}
    else:
        import pandas as pd

        try:
            df = pd.read_csv(path)
            if len(df.columns) and all(_is_number(c) for c in df.columns):   # no header: numbers only
                df = pd.read_csv(path, header=None)
                df.columns = [str(j) for j in range(df.shape[1])]
        except Exception as exc:  # noqa: BLE001 - parser errors of many kinds
            raise InputError(f"recordings {path}: not a readable CSV file ({exc.__class__.__name__})") from None
        cols = {}
        for c in df.columns:
            if str(c) == "time_s":
                continue
            try:
                cols[str(c)] = df[c].to_numpy(dtype=np.float64)
            except (TypeError, ValueError):
                raise InputError(f"recordings {path}: column {str(c)!r} is not numeric; allowed numbers "
                                 "(one column per record)") from None
        if not cols:
            raise InputError(f"recordings {path}: no data columns")
    if len(cols) == 1:
        ((name, x),) = cols.items()
        return [Recording(path.stem, _samples(path.stem, x, unit), fs, speed, unit)]
    return [Recording(f"{path.stem}/{c}", _samples(f"{path.stem}/{c}", x, unit), fs, speed, unit)
            for c, x in cols.items()]


def load_samples_npy(path, what: str, where: str) -> np.ndarray:
    """A ``.npy`` file of samples as a 2-D array, samples x ``what`` (records or channels).

    Raises
    ------
    InputError
        An unreadable file, not 1-D or 2-D numeric, or fewer samples than columns (one line,
        starting with ``where``).
    """
    try:
        a = np.load(path, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"{where}: not a readable .npy file ({exc.__class__.__name__})") from None
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise InputError(f"{where}: a {a.ndim}-D {a.dtype} array; allowed a 1-D or 2-D numeric array "
                         f"(samples x {what})")
    if a.shape[1] > 1 and a.shape[0] < a.shape[1]:
        raise InputError(f"{where}: shape {a.shape} has fewer samples than {what}; the array must be "
                         f"samples x {what} (transpose it)")
    return a


def _is_number(s) -> bool:
    try:
        float(s)
    except (TypeError, ValueError):
        return False
    return True


# --------------------------------------------------------------------------- the table
#: Columns of the recordings schema, in order (README of the recordings, issue 14).
SCHEMA_COLUMNS = ("recording_id", "dataset", "source_file", "fault_type", "fault_size_m", "fault_extent_deg",
                  "fault_position", "load", "rig", "shaft_speed_hz", "speed_is_nominal", "fs_hz", "sensor",
                  "unit", "signal")


def recordings_table(rows: list[dict]):
    """A pyarrow Table of the recordings schema from dicts (missing labels empty / NaN)."""
    import pyarrow as pa

    schema = pa.schema([("recording_id", pa.string()), ("dataset", pa.string()), ("source_file", pa.string()),
                        ("fault_type", pa.string()), ("fault_size_m", pa.float64()),
                        ("fault_extent_deg", pa.float64()), ("fault_position", pa.string()),
                        ("load", pa.string()), ("rig", pa.string()), ("shaft_speed_hz", pa.float64()),
                        ("speed_is_nominal", pa.bool_()), ("fs_hz", pa.float64()), ("sensor", pa.string()),
                        ("unit", pa.string()), ("signal", pa.list_(pa.float32()))])
    defaults = {"fault_type": "", "fault_size_m": math.nan, "fault_extent_deg": math.nan, "fault_position": "",
                "load": "", "rig": "", "speed_is_nominal": False, "sensor": "", "source_file": ""}
    data = {c: [] for c in SCHEMA_COLUMNS}
    for r in rows:
        for c in SCHEMA_COLUMNS:
            v = r.get(c, defaults.get(c))
            data[c].append(np.asarray(v, dtype=np.float32) if c == "signal" else v)
    return pa.table({c: pa.array(data[c], type=schema.field(c).type) for c in SCHEMA_COLUMNS}, schema=schema)


def _mat_files(dir) -> list[Path]:
    d = Path(dir)
    if not d.is_dir():
        raise InputError(f"{dir}: no such directory; allowed a directory of .mat files")
    files = sorted(p for p in d.iterdir() if p.suffix.lower() == ".mat" and p.is_file())
    if not files:
        raise InputError(f"{dir}: no .mat files in the directory")
    return files


def _loadmat(path: Path) -> dict:
    from scipy.io import loadmat

    try:
        return loadmat(path, simplify_cells=True)
    except Exception as exc:  # noqa: BLE001 - scipy raises several types for a bad file
        raise InputError(f"{path}: not a readable MATLAB .mat file ({exc.__class__.__name__})") from None


def _labels_csv(path, stems: set) -> tuple[dict, list]:
    """``{file stem: labels}`` of a user's labels CSV; notes on rows that match no file."""
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise InputError(f"--labels {path}: no such file")
    try:
        df = pd.read_csv(p, dtype=str, keep_default_na=False)
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"--labels {path}: not a readable CSV file ({exc.__class__.__name__})") from None
    if "file" not in df.columns:
        raise InputError(f"--labels {path}: no 'file' column (it has {', '.join(map(str, df.columns))}); allowed "
                         "columns file, fault_type, fault_size_m, fault_position, load")
    allowed = {"file", "fault_type", "fault_size_m", "fault_position", "load"}
    extra = [c for c in df.columns if c not in allowed]
    if extra:
        raise InputError(f"--labels {path}: unknown column {extra[0]!r}; allowed {', '.join(sorted(allowed))}")
    out, unmatched = {}, []
    for i, row in df.iterrows():
        stem = Path(str(row["file"]).strip()).stem
        where = f"--labels {path} row {i + 2} ({row['file']})"
        ft = str(row.get("fault_type", "")).strip().lower()
        if ft and ft not in FAULT_TYPES:
            raise InputError(f"{where}: fault_type {ft!r}: allowed {' | '.join(FAULT_TYPES)} or empty")
        size = str(row.get("fault_size_m", "")).strip()
        try:
            size_m = float(size) if size else math.nan
        except ValueError:
            raise InputError(f"{where}: fault_size_m {size!r}: allowed a number (m) or empty") from None
        if size and not (math.isfinite(size_m) and 0 <= size_m < 0.1):
            raise InputError(f"{where}: fault_size_m {size!r}: allowed a size in m, 0 <= size < 0.1 "
                             "(0.007 in is 1.778e-4 m)")
        if stem in out:
            raise InputError(f"{where}: file {stem!r} is labelled twice")
        out[stem] = {"fault_type": ft, "fault_size_m": size_m,
                     "fault_position": str(row.get("fault_position", "")).strip(),
                     "load": str(row.get("load", "")).strip().lower().replace(" ", "")}
        if stem not in stems:
            unmatched.append(stem)
    return out, unmatched


def import_cwru(dir, *, labels=None, fs_hz: float = 12000.0) -> tuple:
    """The recordings table of a directory of original CWRU ``.mat`` files (drive end).

    Parameters
    ----------
    dir : path
        A directory of the data centre's ``.mat`` files of one sampling rate (not searched
        recursively: the data centre's folders are per rate).
    labels : path, optional
        A CSV ``file, fault_type, fault_size_m, fault_position, load`` (``file``: the
        ``.mat`` name or stem; ``fault_size_m`` in m; ``load`` as ``0hp``..``3hp``). The
        files hold no labels and the data centre's record table is not shipped: without
        this, the labels stay empty.
    fs_hz : float
        Sampling rate of the folder, Hz (12 kHz or 48 kHz; the files do not state it).

    Returns
    -------
    table : pyarrow.Table
        The recordings schema; ``recording_id`` ``cwru_<k>k_drive_end/<file stem>``,
        ``unit`` g; the speed from ``X<nnn>RPM``, else the nominal speed of the
        labelled load (``speed_is_nominal``), else NaN (predict then needs ``--speed-hz``).
    notes : list of str

    Raises
    ------
    InputError
        No such directory or no ``.mat`` in it, an unreadable file, a file without (or with
        several, none matching its name) ``X<nnn>_DE_time``, a bad labels CSV.
    """
    fs = _positive("fs-hz", fs_hz)
    files = _mat_files(dir)
    lab, unmatched = _labels_csv(labels, {p.stem for p in files}) if labels is not None else ({}, [])
    notes = [f"labels: {len(unmatched)} row(s) of {labels} match no file ({', '.join(unmatched[:5])})"] \
        if unmatched else []
    dataset = f"cwru_{fs / 1000:g}k_drive_end"
    rows, no_speed = [], []
    for p in files:
        mat = _loadmat(p)
        de = {m.group(1): k for k in mat if (m := re.fullmatch(r"X(\d+)_DE_time", k))}
        if not de:
            keys = [k for k in mat if not k.startswith("__")]
            raise InputError(f"{p}: no X<nnn>_DE_time variable (it has {', '.join(keys[:8]) or 'none'}); allowed "
                             "a CWRU drive-end record")
        num = re.match(r"\d+", p.stem)
        if len(de) == 1:
            nnn = next(iter(de))
        else:
            match = [n for n in de if num and int(n) == int(num.group())]
            if len(match) != 1:
                raise InputError(f"{p}: {len(de)} drive-end records ({', '.join(sorted(de.values()))}) and none "
                                 "named like the file; allowed one X<nnn>_DE_time per file")
            nnn = match[0]
        rid = f"{dataset}/{p.stem}"
        x = np.asarray(mat[de[nnn]], dtype=np.float64).ravel()
        if x.size == 0:
            raise InputError(f"{p}: {de[nnn]} is empty; allowed at least one sample")
        lb = lab.get(p.stem, {})
        rpm = mat.get(f"X{nnn}RPM")
        nominal = False
        if rpm is not None and np.size(rpm) == 1 and np.isfinite(float(np.ravel(rpm)[0])) \
                and float(np.ravel(rpm)[0]) > 0:
            speed = float(np.ravel(rpm)[0]) / 60.0
        elif lb.get("load") in CWRU_NOMINAL_RPM:
            speed, nominal = CWRU_NOMINAL_RPM[lb["load"]] / 60.0, True
        else:
            speed = math.nan
            no_speed.append(p.stem)
        rows.append({"recording_id": rid, "dataset": dataset, "source_file": p.name, **lb,
                     "shaft_speed_hz": speed, "speed_is_nominal": nominal, "fs_hz": fs,
                     "sensor": "drive-end accelerometer, motor housing, 12 o'clock", "unit": "g", "signal": x})
    if no_speed:
        notes.append(f"{len(no_speed)} file(s) without X<nnn>RPM and without a labelled load "
                     f"({', '.join(no_speed[:5])}): shaft_speed_hz left empty (give --speed-hz to predict)")
    if labels is None:
        notes.append("no --labels: fault_type, fault_size_m, fault_position and load left empty (the files hold "
                     "no labels; the data centre's record table is not shipped)")
    return recordings_table(rows), notes


_MFPT_TYPES = (("baseline", "none"), ("innerracefault", "inner"), ("outerracefault", "outer"))


def import_mfpt(dir) -> tuple:
    """The recordings table of a directory of original MFPT ``.mat`` files.

    Parameters
    ----------
    dir : path
        A directory of ``.mat`` files each holding a struct ``bearing`` (``sr`` Hz,
        ``gs`` g, ``load`` lbs, ``rate`` shaft Hz).

    Returns
    -------
    table : pyarrow.Table
        The recordings schema; ``recording_id`` ``mfpt/<file stem>``, ``fault_type``
        from the file name (``baseline`` none, ``InnerRaceFault`` inner,
        ``OuterRaceFault`` outer, else empty), ``load`` ``<n>lbs``.
    notes : list of str

    Raises
    ------
    InputError
        No such directory or no ``.mat`` in it, an unreadable file, no ``bearing``
        struct or one lacking ``sr``/``gs``/``rate`` or holding bad values.
    """
    rows, notes, unknown = [], [], []
    for p in _mat_files(dir):
        mat = _loadmat(p)
        b = mat.get("bearing")
        if not isinstance(b, dict):
            keys = [k for k in mat if not k.startswith("__")]
            raise InputError(f"{p}: no struct 'bearing' (it has {', '.join(keys[:8]) or 'none'}); allowed an MFPT "
                             "record (bearing.sr, .gs, .load, .rate)")
        missing = [k for k in ("sr", "gs", "rate") if k not in b]
        if missing:
            raise InputError(f"{p}: bearing lacks field {missing[0]!r}; allowed a struct with sr, gs, load, rate")
        vals = {}
        for k in ("sr", "rate"):
            v = np.ravel(np.asarray(b[k], dtype=np.float64))
            if v.size != 1 or not (np.isfinite(v[0]) and v[0] > 0):
                raise InputError(f"{p}: bearing.{k} = {b[k]!r}; allowed one number > 0")
            vals[k] = float(v[0])
        x = np.asarray(b["gs"], dtype=np.float64).ravel()
        if x.size == 0:
            raise InputError(f"{p}: bearing.gs is empty; allowed at least one sample")
        low = p.stem.lower()
        ft = next((t for key, t in _MFPT_TYPES if low.startswith(key)), "")
        if not ft:
            unknown.append(p.stem)
        load = b.get("load")
        load_s = ""
        if load is not None and np.size(load) == 1 and np.isfinite(float(np.ravel(load)[0])):
            load_s = f"{float(np.ravel(load)[0]):g}lbs"
        rows.append({"recording_id": f"mfpt/{p.stem}", "dataset": "mfpt", "source_file": p.name, "fault_type": ft,
                     "load": load_s, "shaft_speed_hz": vals["rate"], "fs_hz": vals["sr"],
                     "sensor": "accelerometer on the bearing housing", "unit": "g", "signal": x})
    if unknown:
        notes.append(f"{len(unknown)} file(s) named neither baseline_*, InnerRaceFault_* nor OuterRaceFault_* "
                     f"({', '.join(unknown[:5])}): fault_type left empty")
    return recordings_table(rows), notes
