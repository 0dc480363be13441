"""Benchmark: feature extraction of a 10 s, 20-channel run at fs = 10 kHz (target < 0.5 s).

Run as ``python benchmarks/bench_features.py``; ``main()`` returns the numbers. The run
is synthetic (mesh line and harmonics amplitude-modulated at a defect rate, bearing
lines, periodic decaying impulses and white noise on every channel) with the machine
frequencies of the paper's transmission at 20 Hz; its content does not change the work
done, which depends only on the channel count, the record length and the line set.
"""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):                     # python benchmarks/bench_features.py
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from faultgen.features import DEFAULT_QUANTITIES, extract_features  # noqa: E402
from faultgen.signals import Signals  # noqa: E402

TARGET_S = 0.5
FS_HZ = 10_000.0
DURATION_S = 10.0


def _machine(input_hz: float = 20.0, teeth=(26, 157), z: int = 10) -> dict:
    gamma = 12.7e-3 * math.cos(math.radians(10.2)) / 70e-3      # Db cos(alpha0) / Dm
    def bearing(f):
        fc = 0.5 * f * (1 - gamma)
        return {"shaft_hz": f, "cage_hz": fc, "ball_spin_hz": 70 / (2 * 12.7) * (1 - gamma ** 2) * f,
                "ball_pass_outer_hz": z * fc, "ball_pass_inner_hz": z * (f - fc), "ball_count": z}
    out_hz = input_hz * teeth[0] / teeth[1]
    return {"input_shaft_hz": input_hz, "output_shaft_hz": out_hz, "mesh_hz": teeth[0] * input_hz,
            "teeth": list(teeth), "bearings": {"B1": bearing(input_hz), "B2": bearing(input_hz),
                                               "B3": bearing(out_hz), "B4": bearing(out_hz)}}


def synthetic_run(seed: int = 0) -> Signals:
    """20 channels (accelerations and bearing forces of B1..B4), 10 s at 10 kHz."""
    machine = _machine()
    rng = np.random.default_rng(seed)
    n = int(DURATION_S * FS_HZ)
    t = np.arange(n) / FS_HZ
    feng, fd = machine["mesh_hz"], machine["bearings"]["B1"]["ball_pass_inner_hz"]
    mesh = (1 + 0.1 * np.cos(2 * np.pi * fd * t)) * (np.cos(2 * np.pi * feng * t)
                                                     + 0.3 * np.cos(4 * np.pi * feng * t))
    tm = np.mod(t, 1 / machine["bearings"]["B1"]["ball_pass_outer_hz"])
    impulses = np.exp(-tm / 1e-3) * np.sin(2 * np.pi * 3000.0 * tm)
    channels = {}
    for b in ("b1", "b2", "b3", "b4"):
        for q in DEFAULT_QUANTITIES:
            x = mesh + 0.2 * impulses + 0.05 * np.sin(2 * np.pi * 20.0 * t) \
                + 0.1 * rng.standard_normal(n)
            channels[f"{b}_{q}"] = x.astype(np.float32)
    return Signals(channels, FS_HZ, {"machine": machine})


def main(repeat: int = 5) -> dict:
    """Time :func:`extract_features` on the synthetic run; returns the numbers."""
    run = synthetic_run()
    extract_features(run)                           # warm caches (windows, imports)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        row = extract_features(run)
        times.append(time.perf_counter() - t0)
    median = statistics.median(times)
    result = {
        "channels": len(run.channels),
        "samples_per_channel": run.n_samples,
        "columns": len(row),
        "time_s": median,
        "best_time_s": min(times),
        "target_s": TARGET_S,
        "ratio_to_target": median / TARGET_S,
    }
    print(f"features: {result['channels']} channels x {result['samples_per_channel']} samples "
          f"(10 s at 10 kHz) -> {result['columns']} columns in {median:.3f} s "
          f"(median of {repeat}, best {min(times):.3f} s); target {TARGET_S} s, "
          f"ratio {result['ratio_to_target']:.2f}")
    return result


if __name__ == "__main__":
    main()
