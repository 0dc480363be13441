"""Strict JSON and atomic files: the one place every writer of faultgen goes through.

* :func:`json_safe` / :func:`json_restore` — JSON has no ``inf`` (``noise.snr_db
  = inf`` means "no noise"), so non-finite floats travel as the strings
  ``"inf"``/``"-inf"`` (NaN as ``null``); numpy scalars and arrays become
  Python numbers and lists, tuples become lists.
* :func:`atomic_write_bytes` — a hidden temporary file beside the target,
  fsynced, then renamed over it: readers see the old file or the new one, never
  half of one, and a killed process leaves at most a ``.*.tmp`` file.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["json_safe", "json_restore", "dumps", "atomic_write_bytes", "atomic_write_text",
           "write_parquet_atomic", "is_temporary", "atomic_path", "new_temporary", "commit_temporary"]



def json_safe(obj: Any) -> Any:
    """A strict-JSON copy of ``obj`` (see the module docstring)."""
    if isinstance(obj, np.ndarray):
        return [json_safe(v) for v in obj.tolist()]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, Mapping):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def json_restore(obj: Any) -> Any:
    """Inverse of :func:`json_safe` for the values faultgen writes (``"inf"`` → ``inf``)."""
    if obj == "inf":
        return math.inf
    if obj == "-inf":
        return -math.inf
    if isinstance(obj, dict):
        return {k: json_restore(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [json_restore(v) for v in obj]
    return obj


def dumps(obj: Any, **kwargs) -> str:
    """``json.dumps`` of :func:`json_safe` (strict: no NaN or Infinity tokens)."""
    return json.dumps(json_safe(obj), allow_nan=False, **kwargs)


def new_temporary(directory: str | os.PathLike, name: str) -> Path:
    """A new empty temporary file for ``directory/name``, in ``directory``: hidden, named as
    :func:`is_temporary` recognises (``.name.XXXX.tmp``, so that a run that never renames it
    leaves a file the next start removes), private until :func:`commit_temporary`."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=directory)
    os.close(fd)
    return Path(tmp)


def commit_temporary(tmp: str | os.PathLike, path: str | os.PathLike) -> None:
    """Give the written temporary file ``tmp`` the permissions ``open()`` would have (mkstemp makes
    it private), sync it to disk and rename it onto ``path`` (atomic on POSIX and Windows)."""
    os.chmod(tmp, 0o666 & ~_umask())
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """A temporary file beside ``path`` to write to (:func:`new_temporary`); on success it is synced
    to disk and renamed onto ``path`` (:func:`commit_temporary`), on any exception deleted: ``path``
    is the old file or the new one, never a part."""
    path = Path(path)
    tmp = new_temporary(path.parent, path.name)
    try:
        yield tmp
        commit_temporary(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename: :func:`atomic_path`)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_parquet_atomic(table, path: str | os.PathLike, **kwargs) -> Path:
    """Write a pyarrow Table as zstd Parquet, atomically."""
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(table, buf, compression=kwargs.pop("compression", "zstd"), **kwargs)
    return atomic_write_bytes(path, buf.getvalue())


def is_temporary(name: str) -> bool:
    """Whether a file name is one of :func:`atomic_write_bytes`'s temporary files."""
    return name.startswith(".") and name.endswith(".tmp")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
