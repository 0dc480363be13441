"""Benchmark: dataset generation throughput, parallel scaling and runner overhead.

Generates the same small dataset (the runs of ``recipes/quick.toml``: 1 s kept after
0.3 s settling at 10 kHz, fault types, speeds and noise drawn by a Latin hypercube)
twice, on one worker process and on all cores, each into a temporary directory, and
prints:

* scenarios per hour on one core and on all cores;
* the speed-up (target >= 1.8 on 2 cores) and the parallel efficiency (speed-up / cores);
* the share of the workers' wall time (cores x wall time) spent outside the integrator
  (the Newmark kernel time of every run is ``Signals.metadata["solver"]["wall_time_s"]``),
  split into the rest of ``simulate`` (decimation filter, noise, metadata), feature
  extraction and the dataset runner itself (recipe handling, Parquet encoding,
  scheduling, idle workers, consolidation); target < 10 %.

Numba kernels are compiled (or loaded from the cache), and the worker processes started
with the System built, before the clock starts: the numbers are the steady state of a
long run; the cold start is printed separately.
Run as ``python benchmarks/bench_generate.py [--scenarios N] [--jobs J]``; ``main()``
returns the numbers.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if __package__ in (None, ""):                     # python benchmarks/bench_generate.py
    sys.path.insert(0, str(ROOT))

from faultgen.dataset import generate  # noqa: E402
from faultgen.recipe import load_recipe  # noqa: E402

TARGET_SPEEDUP_2_CORES = 1.8
TARGET_OVERHEAD_SHARE = 0.10


def _warm_up(recipe, jobs: int) -> float:
    """Compile / load the numba kernels and build the System in this process and in the workers.

    The loky pool is kept between runs, so the timed parallel run finds its workers
    started, with the System of the recipe built. Returns the wall time of the parallel
    warm-up (process start, imports, System and modal basis in every worker: the cold
    start a real run pays once).
    """
    from faultgen.simulation import simulate

    short = {"simulation.duration_s": 0.05, "simulation.settle_s": 0.0}
    simulate(recipe.with_overrides({"sampling.space": {}, **short}))
    if jobs == 1:
        return 0.0
    warm = recipe.with_overrides({**short, "sampling.scenarios": 2 * jobs})
    with tempfile.TemporaryDirectory(prefix="faultgen-bench-") as tmp:
        t0 = time.perf_counter()
        generate(warm, Path(tmp) / "warm", jobs=jobs, quiet=True, chunk_size=1)
        return time.perf_counter() - t0


def _run(recipe, jobs: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="faultgen-bench-") as tmp:
        t0 = time.perf_counter()
        summary = generate(recipe, Path(tmp) / "ds", jobs=jobs, quiet=True)
        wall = time.perf_counter() - t0
    busy = jobs * wall
    return {
        "jobs": jobs,
        "scenarios": summary["computed"],
        "wall_time_s": wall,
        "scenarios_per_hour": summary["computed"] / wall * 3600.0,
        "integrator_time_s": summary["integrator_time_s"],
        "features_time_s": summary["features_time_s"],
        "outside_integrator_share": 1.0 - summary["integrator_time_s"] / busy,
        "worker_utilisation": summary["worker_time_s"] / busy,
        "simulate_rest_share": (summary["simulate_time_s"] - summary["integrator_time_s"]) / busy,
        "features_share": summary["features_time_s"] / busy,
        "runner_overhead_share": 1.0 - (summary["simulate_time_s"] + summary["features_time_s"]) / busy,
    }


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=96, help="scenarios per run (default 96)")
    parser.add_argument("--jobs", type=int, default=None, help="workers of the parallel run (default: all cores)")
    parser.add_argument("--recipe", default=str(ROOT / "recipes" / "quick.toml"))
    args = parser.parse_args(argv)
    from joblib import cpu_count

    cores = args.jobs or cpu_count()
    recipe = load_recipe(args.recipe, {"sampling.scenarios": args.scenarios})
    cold_start_s = _warm_up(recipe, cores)
    one = _run(recipe, 1)
    many = _run(recipe, cores) if cores > 1 else one
    speedup = many["scenarios_per_hour"] / one["scenarios_per_hour"]
    simulated_s = recipe["simulation.duration_s"] + recipe["simulation.settle_s"]
    result = {
        "recipe": args.recipe,
        "scenarios": args.scenarios,
        "simulated_s_per_scenario": simulated_s,
        "cores": cores,
        "one_core": one,
        "all_cores": many,
        "scenarios_per_hour_1_core": one["scenarios_per_hour"],
        "scenarios_per_hour_all_cores": many["scenarios_per_hour"],
        "speedup": speedup,
        "parallel_efficiency": speedup / cores,
        "outside_integrator_share_1_core": one["outside_integrator_share"],
        "outside_integrator_share_all_cores": many["outside_integrator_share"],
        "real_time_factor_1_core": simulated_s * one["scenarios"] / one["wall_time_s"],
        "cold_start_s": cold_start_s,
        "worker_utilisation_all_cores": many["worker_utilisation"],
        "load_average_1min": os.getloadavg()[0],
    }
    w = 26
    print(f"dataset generation: {args.scenarios} scenarios of {simulated_s:g} s simulated "
          f"({recipe['simulation.duration_s']:g} s kept) from {Path(args.recipe).name}")
    print(f"{'':{w}} {'1 core':>10} {f'{cores} cores':>10}")
    print(f"{'wall time [s]':{w}} {one['wall_time_s']:10.1f} {many['wall_time_s']:10.1f}")
    print(f"{'scenarios per hour':{w}} {one['scenarios_per_hour']:10.0f} {many['scenarios_per_hour']:10.0f}")
    print(f"{'outside integrator':{w}} {one['outside_integrator_share']:10.1%} "
          f"{many['outside_integrator_share']:10.1%}   (target < {TARGET_OVERHEAD_SHARE:.0%})")
    print(f"{'  simulate, not integrator':{w}} {one['simulate_rest_share']:10.1%} "
          f"{many['simulate_rest_share']:10.1%}   (filter, noise, metadata)")
    print(f"{'  feature extraction':{w}} {one['features_share']:10.1%} {many['features_share']:10.1%}")
    print(f"{'  dataset runner':{w}} {one['runner_overhead_share']:10.1%} {many['runner_overhead_share']:10.1%}"
          f"   (recipes, Parquet, scheduling, idle, consolidation)")
    print(f"{'workers busy':{w}} {one['worker_utilisation']:10.1%} {many['worker_utilisation']:10.1%}"
          f"   (time in chunks / cores x wall: the runner's own scaling, whatever else loads the machine)")
    target = f"   (target >= {TARGET_SPEEDUP_2_CORES} on 2 cores)" if cores == 2 else ""
    print(f"speed-up {speedup:.2f} on {cores} cores, parallel efficiency {speedup / cores:.0%}{target}")
    print(f"real-time factor on one core: {result['real_time_factor_1_core']:.2f} simulated s per wall s "
          f"(whole pipeline)")
    print(f"load average (1 min) at the end: {result['load_average_1min']:.2f} (other processes make the "
          f"speed-up smaller)")
    print(f"cold start of {cores} workers (spawn, imports, System and modal basis; paid once per run, "
          f"not in the numbers above): {cold_start_s:.1f} s")
    return result


if __name__ == "__main__":
    main()
