"""Benchmark: feature extraction, per 1 s quick.toml scenario and of a 10 s, 20-channel run.

Run as ``python benchmarks/bench_features.py [--scenarios N] [--baseline TREE]``;
``main()`` returns the numbers.

* **quick.toml** (issue #15): ``N`` scenarios of ``recipes/quick.toml`` (1 s at 10 kHz,
  the paper's machine, 20 feature channels) are simulated once with this tree, and
  :func:`extract_features` is timed on each (CPU time, best and median of ``--repeat``
  rounds, every scenario once a round), as a dataset worker calls it after a
  simulation: a large array is allocated and freed first, which leaves glibc's malloc
  thresholds where a simulation leaves them (without it, the first arrays of each call
  are fresh pages, and page faults add ~20 %). ``--baseline TREE`` times the
  ``faultgen`` of another checkout (e.g. ``git worktree add /tmp/base HEAD``) on the
  same pickled signals, in a subprocess, in alternation with this tree, and prints the
  ratio.
* **10 s run**: a synthetic run (mesh line and harmonics amplitude-modulated at a
  defect rate, bearing lines, periodic decaying impulses and white noise on every
  channel) with the machine frequencies of the paper's transmission at 20 Hz (target
  < 0.5 s); its content does not change the work done, which depends only on the
  channel count, the record length and the line set.

The machine may be shared: compare best-of-N and alternate the trees (as
``--baseline`` does).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if __name__ == "__main__" and __package__ in (None, ""):     # python benchmarks/bench_features.py
    sys.path.insert(0, str(ROOT))

TARGET_S = 0.5
FS_HZ = 10_000.0
DURATION_S = 10.0
#: bytes allocated and freed before timing: the malloc state of a worker after a simulation
MALLOC_WARMUP_BYTES = 24 * 2 ** 20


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


def synthetic_run(seed: int = 0, duration_s: float = DURATION_S):
    """20 channels (accelerations and bearing forces of B1..B4), ``duration_s`` at 10 kHz."""
    from faultgen.features import DEFAULT_QUANTITIES
    from faultgen.signals import Signals

    machine = _machine()
    rng = np.random.default_rng(seed)
    n = int(duration_s * FS_HZ)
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


def simulate_quick(scenarios: int) -> list:
    """The first ``scenarios`` of ``recipes/quick.toml`` that simulate, as Signals."""
    from faultgen.dataset import sample_scenarios
    from faultgen.dataset.sampler import scenario_recipe
    from faultgen.recipe import load_recipe
    from faultgen.simulation import simulate

    base = load_recipe(str(ROOT / "recipes" / "quick.toml"))
    runs = []
    for scenario in sample_scenarios(base):
        if len(runs) == scenarios:
            break
        try:
            runs.append(simulate(scenario_recipe(base, scenario)))
        except Exception as exc:                              # noqa: BLE001 - a recipe being edited
            print(f"  (scenario {scenario.scenario_id} skipped: {str(exc).splitlines()[0][:80]})")
    return runs


def time_per_scenario(runs: list, repeat: int) -> list:
    """CPU seconds of :func:`extract_features` per round (mean over the runs), ``repeat`` rounds."""
    from faultgen.features import extract_features

    big = np.ones(MALLOC_WARMUP_BYTES // 8)
    del big
    for run in runs:                                          # caches (windows, plans, FFT plans)
        extract_features(run)
    rounds = []
    for _ in range(repeat):
        t0 = time.process_time()
        for run in runs:
            extract_features(run)
        rounds.append((time.process_time() - t0) / len(runs))
    return rounds


def _baseline_rounds(tree: str, signals_path: str, repeat: int) -> list:
    # this module imported from the benchmarks directory, faultgen from ``tree``
    code = ("import pickle, sys, json; sys.path[:0] = [sys.argv[1], sys.argv[2]]; "
            "import bench_features as b; runs = pickle.load(open(sys.argv[3], 'rb')); "
            "print('ROUNDS' + json.dumps(b.time_per_scenario(runs, int(sys.argv[4]))))")
    env = dict(os.environ, PYTHONPATH="")
    out = subprocess.run([sys.executable, "-c", code, tree, str(Path(__file__).resolve().parent), signals_path,
                          str(repeat)], capture_output=True, text=True, env=env, check=True).stdout
    return json.loads(out.split("ROUNDS", 1)[1])


def quick_benchmark(scenarios: int = 3, repeat: int = 5, baseline: str | None = None) -> dict:
    """Features per quick.toml scenario with this tree (and ``baseline``'s), in ms; see the module docstring."""
    runs = simulate_quick(scenarios)
    result = {"scenarios": len(runs), "channels": 0, "columns": 0}
    if not runs:
        print("quick.toml: no scenario simulated")
        return result
    from faultgen.features import extract_features

    row = extract_features(runs[0])
    result.update(channels=len({k.split("__")[0] for k in row}), columns=len(row))
    new, old = [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "runs.pkl")
        with open(path, "wb") as f:
            pickle.dump(runs, f)
        for _ in range(2 if baseline else 1):                 # alternate the trees
            new += time_per_scenario(runs, repeat)
            if baseline:
                old += _baseline_rounds(baseline, path, repeat)
    result.update(time_ms=1e3 * statistics.median(new), best_time_ms=1e3 * min(new))
    print(f"features per quick.toml scenario ({result['channels']} channels, 1 s at 10 kHz, "
          f"{result['columns']} columns; {len(runs)} scenarios): {result['time_ms']:.1f} ms "
          f"(median of {len(new)} rounds, best {result['best_time_ms']:.1f} ms, CPU time)")
    if baseline:
        result.update(baseline_time_ms=1e3 * statistics.median(old), baseline_best_time_ms=1e3 * min(old))
        result["speedup"] = result["baseline_time_ms"] / result["time_ms"]
        print(f"  baseline {baseline}: {result['baseline_time_ms']:.1f} ms (best "
              f"{result['baseline_best_time_ms']:.1f} ms): {result['speedup']:.2f}x faster "
              f"(best {result['baseline_best_time_ms'] / result['best_time_ms']:.2f}x)")
    return result


def main(repeat: int = 5, scenarios: int = 3, baseline: str | None = None) -> dict:
    """Both benchmarks; returns ``{"quick": ..., "ten_seconds": ...}``."""
    from faultgen.features import extract_features

    quick = quick_benchmark(scenarios, repeat, baseline)
    run = synthetic_run()
    extract_features(run)                           # warm caches (windows, imports)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        row = extract_features(run)
        times.append(time.perf_counter() - t0)
    median = statistics.median(times)
    ten = {
        "channels": len(run.channels),
        "samples_per_channel": run.n_samples,
        "columns": len(row),
        "time_s": median,
        "best_time_s": min(times),
        "target_s": TARGET_S,
        "ratio_to_target": median / TARGET_S,
    }
    print(f"features: {ten['channels']} channels x {ten['samples_per_channel']} samples "
          f"(10 s at 10 kHz) -> {ten['columns']} columns in {median:.3f} s "
          f"(median of {repeat}, best {min(times):.3f} s); target {TARGET_S} s, "
          f"ratio {ten['ratio_to_target']:.2f}")
    return {"quick": quick, "ten_seconds": ten}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=3, help="quick.toml scenarios simulated (default 3)")
    parser.add_argument("--repeat", type=int, default=5, help="timing rounds (default 5)")
    parser.add_argument("--baseline", help="another checkout's root whose faultgen is timed as well")
    args = parser.parse_args()
    main(args.repeat, args.scenarios, args.baseline)
