"""Dataset writer: Parquet tables of a chunk, atomic part files, resume state, consolidation.

Layout of a dataset directory ``DIR`` (README.md, "Datasets"):

``DIR/scenarios.parquet``
    one row per scenario: ``scenario_id``, the label columns, ``param__<section>__<key>``
    per sampled key, ``seed``, ``status`` (``ok`` | ``failed``), ``error``.
``DIR/features.parquet``
    one row per finished scenario: ``scenario_id``, labels, features.
``DIR/signals/part-NNNNN.parquet``
    one row per finished scenario: ``scenario_id``, labels, ``fs_hz``, one
    ``list<float32>`` column per channel; zstd, byte-stream-split floats.
``DIR/dataset.json``, ``DIR/README.md``
    the description and the data card; ``dataset.json`` is written last: its
    presence marks a complete dataset.

While a run is going on, ``DIR/_parts/`` holds the plan (``plan.json``) and one
scenarios and one features part (Arrow IPC files) per finished chunk; the signals part of chunk
``k`` is written straight to ``DIR/signals/part-k.parquet``. Every file is
written under a hidden temporary name (``.name.XXXX.tmp``) and renamed when
complete, and a chunk's scenarios part is renamed last: a chunk is done if and
only if ``_parts/scenarios/chunk-k.arrow`` exists. Resuming removes
temporary files, redoes every chunk that is not done (its signals part, if
any, is replaced) and consolidates; consolidation only reads parts and
replaces files, so it can be interrupted and redone.
"""
from __future__ import annotations

import io
import json
import os
import shutil
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import InputError
from ..storage import atomic_write_bytes, atomic_write_text, dumps, is_temporary, json_restore

__all__ = ["LABEL_COLUMNS", "DatasetDir", "label_schema", "features_table", "signals_table",
           "table_to_parquet_bytes", "table_to_ipc_bytes", "scenarios_table", "atomic_write_bytes"]

DATASET_SCHEMA_VERSION = 1
LABEL_COLUMNS = ("fault_type", "fault_bearing", "fault_order", "fault_amplitude_m", "input_speed_hz",
                 "input_torque_nm", "snr_db")
PARTS = "_parts"
#: target uncompressed size of a row group of the signals parts, bytes
SIGNALS_ROW_GROUP_BYTES = 32 * 2 ** 20


def _pa():
    import pyarrow as pa

    return pa


def label_schema():
    pa = _pa()
    return [pa.field("fault_type", pa.string()), pa.field("fault_bearing", pa.string()),
            pa.field("fault_order", pa.int64()), pa.field("fault_amplitude_m", pa.float64()),
            pa.field("input_speed_hz", pa.float64()), pa.field("input_torque_nm", pa.float64()),
            pa.field("snr_db", pa.float64())]


def _label_arrays(labels: list[Mapping]) -> list:
    pa = _pa()
    return [pa.array([row[f.name] for row in labels], type=f.type) for f in label_schema()]


# --------------------------------------------------------------------------- tables
def features_table(ids: list[int], labels: list[Mapping], features: list[Mapping[str, float]]):
    """``scenario_id``, labels, then the features (the union of the rows' names, first-seen order)."""
    pa = _pa()
    first = list(features[0]) if features else []
    if all(list(row) == first for row in features):  # the usual case: one column set for the chunk
        names = first
        matrix = np.array([np.fromiter(row.values(), np.float64, count=len(names)) for row in features])
    else:
        names = list(dict.fromkeys(k for row in features for k in row))
        matrix = np.array([[row.get(name, np.nan) for name in names] for row in features], dtype=np.float64)
    matrix = np.asfortranarray(matrix.reshape(len(features), len(names)))
    arrays = [pa.array(ids, type=pa.int64())] + _label_arrays(labels)
    fields = [pa.field("scenario_id", pa.int64())] + label_schema()
    for j, name in enumerate(names):
        arrays.append(pa.array(matrix[:, j]))
        fields.append(pa.field(name, pa.float64()))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def signals_table(ids: list[int], labels: list[Mapping], fs_hz: list[float],
                  channels: list[Mapping[str, np.ndarray]], names: list[str]):
    """``scenario_id``, labels, ``fs_hz``, one ``list<float32>`` column per channel."""
    pa = _pa()
    arrays = [pa.array(ids, type=pa.int64())] + _label_arrays(labels) + [pa.array(fs_hz, type=pa.float64())]
    fields = [pa.field("scenario_id", pa.int64())] + label_schema() + [pa.field("fs_hz", pa.float64())]
    lengths = np.array([len(next(iter(c.values()))) if c else 0 for c in channels], dtype=np.int64)
    offsets = pa.array(np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32))
    for name in names:
        values = np.concatenate([np.asarray(c[name], dtype=np.float32) for c in channels]) if channels else \
            np.zeros(0, np.float32)
        arrays.append(pa.ListArray.from_arrays(offsets, pa.array(values, type=pa.float32())))
        fields.append(pa.field(name, pa.list_(pa.float32())))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def table_to_ipc_bytes(table) -> bytes:
    """Encode a table as an Arrow IPC file in memory (the scenarios and features parts of a chunk:
    an order of magnitude faster than Parquet for thousands of columns)."""
    import pyarrow as pa
    import pyarrow.ipc as ipc

    sink = pa.BufferOutputStream()
    with ipc.new_file(sink, table.schema) as writer:
        writer.write_table(table)
    return sink.getvalue().to_pybytes()


def table_to_parquet_bytes(table, kind: str) -> bytes:
    """Encode a table as a Parquet file in memory (done by the workers; the writer only renames)."""
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    if kind == "signals":
        list_cols = [f.name for f in table.schema if str(f.type).startswith("list")]
        row_bytes = max(1, sum(len(table.column(c).combine_chunks().values) * 4 for c in list_cols)
                        // max(1, table.num_rows))
        rows = max(1, min(table.num_rows, SIGNALS_ROW_GROUP_BYTES // row_bytes))
        pq.write_table(table, buf, compression="zstd", row_group_size=rows,
                       use_dictionary=["fault_type", "fault_bearing"], use_byte_stream_split=list_cols,
                       write_statistics=["scenario_id"] + list(LABEL_COLUMNS) + ["fs_hz"])
    else:
        pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def _arrow_type(kind: str):
    pa = _pa()
    return {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(), "str": pa.string(),
            "int_pair": pa.list_(pa.int64()), "float_pair": pa.list_(pa.float64())}.get(kind, pa.string())


def scenarios_table(rows: list[Mapping], param_keys: list[str], param_kinds: Mapping[str, str]):
    """One row per scenario: id, labels, ``param__*``, seed, status, error."""
    from .sampler import param_column

    pa = _pa()
    arrays = [pa.array([r["scenario_id"] for r in rows], type=pa.int64())]
    arrays += _label_arrays([r["labels"] for r in rows])
    fields = [pa.field("scenario_id", pa.int64())] + label_schema()
    for key in param_keys:
        typ = _arrow_type(param_kinds[key])
        vals = [r["params"].get(key) for r in rows]
        if typ == pa.string():
            vals = [None if v is None else str(v) for v in vals]
        arrays.append(pa.array(vals, type=typ))
        fields.append(pa.field(param_column(key), typ))
    arrays += [pa.array([r["seed"] for r in rows], type=pa.int64()),
               pa.array([r["status"] for r in rows], type=pa.string()),
               pa.array([r["error"] for r in rows], type=pa.string())]
    fields += [pa.field("seed", pa.int64()), pa.field("status", pa.string()), pa.field("error", pa.string())]
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


# --------------------------------------------------------------------------- the directory
class DatasetDir:
    """Paths and state of a dataset directory."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        self.parts = self.root / PARTS
        self.plan_path = self.parts / "plan.json"
        self.scen_parts = self.parts / "scenarios"
        self.feat_parts = self.parts / "features"
        self.signals = self.root / "signals"
        self.info_path = self.root / "dataset.json"

    # ---- names
    def chunk_scenarios(self, k: int) -> Path:
        return self.scen_parts / f"chunk-{k:05d}.arrow"

    def chunk_features(self, k: int) -> Path:
        return self.feat_parts / f"chunk-{k:05d}.arrow"

    def chunk_signals(self, k: int) -> Path:
        return self.signals / f"part-{k:05d}.parquet"

    # ---- state
    def visible_entries(self) -> list[Path]:
        """Files under the directory but temporaries (empty sub-directories do not count)."""
        if not self.root.exists():
            return []
        return [p for p in self.root.rglob("*") if not is_temporary(p.name) and not p.is_dir()]

    def is_complete(self) -> bool:
        return self.info_path.is_file()

    def read_info(self) -> dict:
        return json_restore(json.loads(self.info_path.read_text()))

    def read_plan(self) -> dict | None:
        if not self.plan_path.is_file():
            return None
        return json.loads(self.plan_path.read_text())

    def done_chunks(self) -> set[int]:
        if not self.scen_parts.is_dir():
            return set()
        done = set()
        for p in self.scen_parts.iterdir():
            if p.name.startswith("chunk-") and p.suffix == ".arrow":
                done.add(int(p.stem.split("-")[1]))
        return done

    def remove_temporaries(self) -> int:
        count = 0
        for d in (self.root, self.parts, self.scen_parts, self.feat_parts, self.signals):
            if d.is_dir():
                for p in d.iterdir():
                    if is_temporary(p.name) and p.is_file():
                        p.unlink()
                        count += 1
        return count

    def check_target(self, plan_doc: dict, resume: bool) -> str:
        """Decide what to do with the directory: ``"new"``, ``"resume"`` or ``"complete"``.

        Raises InputError (before anything is written) for a file, a non-empty
        directory without ``resume``, a directory that is not a faultgen
        dataset, or a resume with another recipe or plan.
        """
        root = self.root
        if root.exists() and not root.is_dir():
            raise InputError(f"generate: --out {root}: is a file; allowed a directory (new or empty, or an "
                             f"interrupted dataset with --resume)")
        entries = self.visible_entries()
        if not entries:
            return "new"
        if not resume:
            what = "a complete dataset" if self.is_complete() else (
                "an interrupted dataset" if self.plan_path.exists() else "not empty")
            raise InputError(f"generate: --out {root}: exists and is {what}; allowed an empty or new "
                             f"directory (use --resume to finish an interrupted run of the same recipe)")
        if self.is_complete():
            old = self.read_info()
        else:
            old = self.read_plan()
            if old is None:
                raise InputError(f"generate --resume: {root} is not a faultgen dataset (no dataset.json "
                                 f"nor {PARTS}/plan.json); allowed the directory of an interrupted run")
        if old.get("recipe_fingerprint") != plan_doc["recipe_fingerprint"]:
            raise InputError(f"generate --resume: {root} was made from another recipe (fingerprint "
                             f"{old.get('recipe_fingerprint')}, this recipe {plan_doc['recipe_fingerprint']}); "
                             f"allowed the same recipe and --set overrides as the interrupted run")
        if old.get("plan_hash") != plan_doc["plan_hash"]:
            raise InputError(f"generate --resume: {root} has another scenario plan (plan {old.get('plan_hash')}, "
                             f"now {plan_doc['plan_hash']}); allowed the faultgen version of the interrupted run")
        return "complete" if self.is_complete() else "resume"

    def start(self, plan_doc: dict) -> None:
        self.scen_parts.mkdir(parents=True, exist_ok=True)
        self.feat_parts.mkdir(parents=True, exist_ok=True)
        self.signals.mkdir(parents=True, exist_ok=True)
        if not self.plan_path.exists():
            atomic_write_text(self.plan_path, dumps(plan_doc, indent=1))

    def write_chunk(self, k: int, scenarios_bytes: bytes, features_bytes: bytes | None,
                    signals_bytes: bytes | None) -> None:
        """The chunk's files; the scenarios part last (it marks the chunk done)."""
        if signals_bytes is not None:
            atomic_write_bytes(self.chunk_signals(k), signals_bytes)
        elif self.chunk_signals(k).exists():  # a previous attempt of this chunk
            self.chunk_signals(k).unlink()
        if features_bytes is not None:
            atomic_write_bytes(self.chunk_features(k), features_bytes)
        elif self.chunk_features(k).exists():
            self.chunk_features(k).unlink()
        atomic_write_bytes(self.chunk_scenarios(k), scenarios_bytes)

    def remove_stale_signals(self, chunks: Iterable[int]) -> None:
        keep = {self.chunk_signals(k).name for k in chunks}
        if self.signals.is_dir():
            for p in self.signals.iterdir():
                if p.suffix == ".parquet" and p.name not in keep:
                    p.unlink()

    def finish(self) -> None:
        """Drop the parts once dataset.json is written."""
        if self.parts.exists():
            shutil.rmtree(self.parts)


def read_tables(paths: Iterable[Path]):
    """Concatenate Arrow IPC parts (schemas unified, missing columns null), sorted by scenario_id."""
    import pyarrow as pa
    import pyarrow.ipc as ipc

    tables = []
    for p in sorted(paths):
        tables.append(ipc.open_file(pa.py_buffer(Path(p).read_bytes())).read_all())
    if not tables:
        return None
    if all(t.schema.equals(tables[0].schema) for t in tables):
        table = pa.concat_tables(tables)
    else:
        table = pa.concat_tables(tables, promote_options="default")
    return table.sort_by("scenario_id").combine_chunks()


def disk_size_bytes(root: Path) -> int:
    return sum(p.stat().st_size for p in Path(root).rglob("*") if p.is_file())


def channel_units(names: Iterable[str]) -> list[dict[str, Any]]:
    """Channel, bearing, quantity and unit of each channel name (``b1_ax_m_s2`` → m/s^2)."""
    quantities = {
        "x_m": ("inner-ring centre displacement, x (radial)", "m"),
        "y_m": ("inner-ring centre displacement, y (radial)", "m"),
        "z_m": ("inner-ring centre displacement, z (axial)", "m"),
        "ax_m_s2": ("inner-ring centre acceleration, x", "m/s^2"),
        "ay_m_s2": ("inner-ring centre acceleration, y", "m/s^2"),
        "az_m_s2": ("inner-ring centre acceleration, z", "m/s^2"),
        "radial_force_n": ("total radial force of the balls on the inner ring", "N"),
        "axial_force_n": ("total axial force of the balls on the inner ring", "N"),
    }
    out = []
    for name in names:
        bearing, _, q = name.partition("_")
        desc, unit = quantities.get(q, (q, ""))
        out.append({"name": name, "bearing": bearing.upper(), "quantity": desc, "unit": unit})
    return out
