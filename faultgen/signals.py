"""The :class:`Signals` container of one simulated (or measured) run and its Parquet I/O.

A run is a set of equally sampled channels, named ``<bearing>_<quantity>_<unit>``
in lower case (README.md, "Signals and their accuracy"), plus metadata: the sampling rate, the
resolved recipe, the scenario and the characteristic frequencies of the machine.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .storage import dumps, json_restore, write_parquet_atomic

SCHEMA_VERSION = 1
METADATA_KEY = b"faultgen"

#: Channel quantities per bearing, in the column order of the one-run schema.
CHANNEL_QUANTITIES = (
    "x_m", "y_m", "z_m",
    "ax_m_s2", "ay_m_s2", "az_m_s2",
    "radial_force_n", "axial_force_n",
)
#: Channel quantities per bearing housing (``<bearing>_housing_<quantity>``): its absolute
#: displacement and acceleration.
HOUSING_QUANTITIES = ("x_m", "y_m", "z_m", "ax_m_s2", "ay_m_s2", "az_m_s2")
#: The bearings of the paper's machine (recipes/paper.toml).
BEARINGS = ("B1", "B2", "B3", "B4")


def channel_names(bearings=BEARINGS, housings=()) -> list[str]:
    """Column names of the one-run schema, in order.

    Per bearing ``<name>_x_m, _y_m, _z_m`` (the inner ring relative to the outer
    ring), ``_ax_m_s2, _ay_m_s2, _az_m_s2`` (the inner ring's acceleration),
    ``_radial_force_n, _axial_force_n`` (force of the balls on the inner ring);
    then per housed bearing ``<name>_housing_x_m`` ... ``_az_m_s2`` (the
    housing's absolute displacement and acceleration). Names are lower case:
    ``b1_x_m`` ... ``b4_axial_force_n`` for the paper's machine.
    """
    names = [f"{b.lower()}_{q}" for b in bearings for q in CHANNEL_QUANTITIES]
    return names + [f"{b.lower()}_housing_{q}" for b in housings for q in HOUSING_QUANTITIES]


def simulated_machine(metadata) -> dict:
    """The kinematics at the speed a run was simulated at, Hz, of its metadata
    (``metadata["machine_simulated"]``, :func:`faultgen.model.kinematics.machine_metadata`), else
    ``metadata["machine"]`` (a real record, older files), else ``{}``."""
    metadata = metadata or {}
    return metadata.get("machine_simulated") or metadata.get("machine") or {}


@dataclass
class Signals:
    """Sampled channels of one run.

    Parameters
    ----------
    channels : dict of str to ndarray
        One 1-D float array per channel, all of the same length; SI units as the
        channel name says (``_m``, ``_m_s2``, ``_n``).
    fs_hz : float
        Sampling rate, Hz.
    metadata : dict
        JSON-serialisable metadata. Keys written by :func:`faultgen.simulate`:
        ``recipe`` (resolved recipe as a dict), ``scenario`` (the labels),
        ``machine`` (characteristic frequencies of the machine, independent of
        the fault), ``fault_lines`` (lines of the active fault, for plots only;
        never read by feature extraction), ``faultgen_version``,
        ``schema_version``.
    """

    channels: dict[str, np.ndarray]
    fs_hz: float
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        lengths = {len(v) for v in self.channels.values()}
        if len(lengths) > 1:
            raise ValueError(f"channels have different lengths: {sorted(lengths)}")
        if not self.fs_hz > 0:
            raise ValueError(f"fs_hz must be > 0, got {self.fs_hz!r}")

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return len(next(iter(self.channels.values()))) if self.channels else 0

    @property
    def duration_s(self) -> float:
        """Length of the record, s."""
        return self.n_samples / self.fs_hz

    @property
    def time_s(self) -> np.ndarray:
        """Sample times, s, starting at 0 (the end of the discarded settling time)."""
        return np.arange(self.n_samples) / self.fs_hz

    @property
    def machine(self) -> dict:
        """Characteristic frequencies of the machine at the speed its user reads, Hz: what the
        features search (:func:`faultgen.model.kinematics.machine_metadata`)."""
        return self.metadata.get("machine", {})

    @property
    def machine_simulated(self) -> dict:
        """Characteristic frequencies at the speed the run was simulated at, Hz
        (:func:`simulated_machine` of its metadata)."""
        return simulated_machine(self.metadata)

    def to_frame(self):
        """The run as a :class:`pandas.DataFrame`: ``time_s`` then one column per channel."""
        import pandas as pd

        data = {"time_s": self.time_s}
        data.update({k: np.asarray(v, dtype=np.float32) for k, v in self.channels.items()})
        return pd.DataFrame(data)

    def to_parquet(self, path: str | os.PathLike) -> Path:
        """Write the one-run Parquet file atomically (temporary name, then rename).

        Columns: ``time_s`` (float64) and one float32 column per channel. The
        file's key-value metadata key ``faultgen`` holds the JSON metadata with
        ``fs_hz`` and ``schema_version`` added.
        """
        import pyarrow as pa

        path = Path(path)
        arrays = [pa.array(self.time_s, type=pa.float64())]
        names = ["time_s"]
        for name, values in self.channels.items():
            arrays.append(pa.array(np.asarray(values, dtype=np.float32), type=pa.float32()))
            names.append(name)
        meta = dict(self.metadata)
        meta["fs_hz"] = float(self.fs_hz)
        meta.setdefault("schema_version", SCHEMA_VERSION)
        table = pa.Table.from_arrays(arrays, names=names)
        table = table.replace_schema_metadata({METADATA_KEY: dumps(meta)})
        write_parquet_atomic(table, path)
        return path

    @classmethod
    def from_parquet(cls, path: str | os.PathLike) -> "Signals":
        """Read a one-run Parquet file written by :meth:`to_parquet`."""
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        raw = (table.schema.metadata or {}).get(METADATA_KEY)
        meta = json_restore(json.loads(raw)) if raw else {}
        names = [n for n in table.column_names if n != "time_s"]
        channels = {n: table.column(n).to_numpy() for n in names}
        fs = meta.get("fs_hz")
        if fs is None and "time_s" in table.column_names and table.num_rows > 1:
            t = table.column("time_s").to_numpy()
            fs = 1.0 / float(np.median(np.diff(t)))
        return cls(channels=channels, fs_hz=float(fs), metadata=meta)
