"""The simulations behind the reproduction report, and their parallel execution.

Every figure of the paper's sections 4.2-4.3 needs one or a few runs of the
engine (:func:`faultgen.simulate`) on the two configurations of the paper,
``recipes/paper.toml`` (26/157) and ``recipes/unity.toml`` (18/18), plus a speed
sweep for Fig. 8. A run is described by a :class:`RunSpec` (recipe file,
overrides, the channels to keep) and a sweep by a :class:`SweepSpec`; both are
plain picklable data, executed by :func:`execute` in worker processes with
joblib (loky), the longest tasks first, a tqdm bar on stderr when it is a TTY.

Workers return only the channels the report needs (float32 arrays) and the
run metadata, so the parent holds a few MB per run.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError

__all__ = ["RunSpec", "SweepSpec", "RunResult", "SweepResult", "recipe_file", "execute", "run_task",
           "KEPT_CHANNELS"]

#: channels kept from every run (B1 displacements and forces, B4 orbit)
KEPT_CHANNELS = ("b1_x_m", "b1_y_m", "b1_z_m", "b1_radial_force_n", "b1_axial_force_n", "b4_x_m", "b4_y_m")


def recipe_file(name: str) -> Path:
    """Path of a shipped recipe (``"paper"`` → ``faultgen/recipes/paper.toml``)."""
    from ..recipe import shipped_recipe

    path = shipped_recipe(name)
    if path is None:
        raise InputError(f"reproduce: no shipped recipe {name!r}")
    return path


@dataclass(frozen=True)
class RunSpec:
    """One simulation: ``simulate(load_recipe(recipes/<recipe>.toml, overrides))``.

    Attributes
    ----------
    key : str
        Name of the run in the report (``"healthy"``, ``"inner9"``, ...).
    recipe : str
        Shipped recipe name (``"paper"`` or ``"unity"``).
    overrides : mapping
        Dotted recipe keys, e.g. ``{"fault.type": "inner", "fault.order": 9}``.
    channels : tuple of str
        Channels returned to the parent.
    """

    key: str
    recipe: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    channels: tuple = KEPT_CHANNELS

    @property
    def cost_s(self) -> float:
        """Simulated time (settle + duration), s: the task's relative cost."""
        o = self.overrides
        return float(o.get("simulation.duration_s", 2.0)) + float(o.get("simulation.settle_s", 0.5))


@dataclass(frozen=True)
class SweepSpec:
    """A speed sweep: one short run per input speed, keeping the RMS of channels.

    Attributes
    ----------
    key : str
    recipe : str
    overrides : mapping
        Applied to every speed (durations, fault, ...).
    input_speeds_hz : tuple of float
        The speeds of this task (a chunk of the whole sweep).
    channels : tuple of str
        Channels whose AC RMS (standard deviation) is kept.
    """

    key: str
    recipe: str
    overrides: Mapping[str, Any]
    input_speeds_hz: tuple
    channels: tuple = ("b1_radial_force_n", "b1_x_m")

    @property
    def cost_s(self) -> float:
        o = self.overrides
        per = float(o.get("simulation.duration_s", 2.0)) + float(o.get("simulation.settle_s", 0.5))
        return per * len(self.input_speeds_hz)


@dataclass
class RunResult:
    """What a worker returns for a :class:`RunSpec`: kept channels, fs, metadata, wall time."""

    key: str
    channels: dict
    fs_hz: float
    metadata: dict
    wall_s: float

    def signals(self):
        """The run as :class:`faultgen.signals.Signals` (kept channels only)."""
        from ..signals import Signals

        return Signals(channels=self.channels, fs_hz=self.fs_hz, metadata=self.metadata)


@dataclass
class SweepResult:
    """What a worker returns for a :class:`SweepSpec`: RMS per speed and channel."""

    key: str
    input_speeds_hz: np.ndarray
    rms: dict
    machine: list
    wall_s: float


def run_task(spec):
    """Execute one :class:`RunSpec` or :class:`SweepSpec` (in a worker process)."""
    from ..model.system import build_system
    from ..recipe import load_recipe
    from ..simulation import simulate

    t0 = time.perf_counter()
    recipe = load_recipe(recipe_file(spec.recipe), dict(spec.overrides))
    if isinstance(spec, SweepSpec):
        system = build_system(recipe)
        rms = {c: [] for c in spec.channels}
        machine = []
        for speed in spec.input_speeds_hz:
            s = simulate(system, {"operating.input_speed_hz": float(speed)})
            for c in spec.channels:
                rms[c].append(float(np.std(np.asarray(s.channels[c], dtype=float))))
            machine.append(s.machine_simulated)
        return SweepResult(spec.key, np.asarray(spec.input_speeds_hz, float),
                           {c: np.asarray(v) for c, v in rms.items()}, machine, time.perf_counter() - t0)
    s = simulate(recipe)
    channels = {c: np.asarray(s.channels[c], dtype=np.float32) for c in spec.channels}
    return RunResult(spec.key, channels, float(s.fs_hz), dict(s.metadata), time.perf_counter() - t0)


def _merge_sweeps(parts: Sequence[SweepResult]) -> SweepResult:
    parts = sorted(parts, key=lambda p: p.input_speeds_hz[0] if len(p.input_speeds_hz) else 0.0)
    speeds = np.concatenate([p.input_speeds_hz for p in parts])
    rms = {c: np.concatenate([p.rms[c] for p in parts]) for c in parts[0].rms}
    machine = [m for p in parts for m in p.machine]
    order = np.argsort(speeds)
    return SweepResult(parts[0].key, speeds[order], {c: v[order] for c, v in rms.items()},
                       [machine[i] for i in order], sum(p.wall_s for p in parts))


def _progress(total: float, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=round(total, 1), unit="sim-s", desc="reproduce", file=sys.stderr, leave=False)


def execute(specs: Sequence, jobs: int | None = None, quiet: bool = False) -> dict:
    """Run every spec, in parallel, and return ``{key: RunResult or SweepResult}``.

    Sweep chunks with the same key are merged into one :class:`SweepResult`
    sorted by speed. Tasks are submitted longest first (load balance).

    Parameters
    ----------
    specs : sequence of RunSpec and SweepSpec
    jobs : int, optional
        Worker processes (default: all cores); 1 runs in this process.
    quiet : bool
        No progress bar (there is none either when stderr is not a TTY).
    """
    specs = sorted(specs, key=lambda s: -s.cost_s)
    jobs = int(jobs) if jobs else (os.cpu_count() or 1)
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: allowed an integer >= 1")
    bar = _progress(sum(s.cost_s for s in specs), quiet)
    results: dict = {}
    sweeps: dict = {}
    try:
        if jobs == 1 or len(specs) == 1:
            iterator = (_indexed(i, s) for i, s in enumerate(specs))
        else:
            from joblib import Parallel, delayed

            parallel = Parallel(n_jobs=min(jobs, len(specs)), backend="loky", return_as="generator_unordered")
            iterator = parallel(delayed(_indexed)(i, s) for i, s in enumerate(specs))
        for i, res in iterator:
            if isinstance(res, SweepResult):
                sweeps.setdefault(res.key, []).append(res)
            else:
                results[res.key] = res
            if bar is not None:
                bar.update(round(specs[i].cost_s, 1))
    finally:
        if bar is not None:
            bar.close()
    for key, parts in sweeps.items():
        results[key] = _merge_sweeps(parts)
    return results


def _indexed(index: int, spec):
    return index, run_task(spec)
