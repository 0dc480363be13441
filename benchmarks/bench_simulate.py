"""Benchmark of one simulation: real-time factor of the Newmark–Newton kernel.

Prints, for ``recipes/unity.toml`` at its default accuracy settings (healthy and
inner-race l = 9) and the paper's machine of ``recipes/quick.toml`` (healthy): the
real-time factor (simulated seconds per wall second, one core), µs per internal
step, Newton iterations and tangent factorisations per step, and the numba
compile time of a fresh process; for ``recipes/cwru.toml``
(issue #13 targets) the real-time factor of an outer-race spall at 12 kHz output
(band 4.8 kHz, target >= 10) and at 48 kHz (band 19.2 kHz, target >= 3), beside a
healthy run. Comparison runs:

* the same kernel with exact Newton (tangent refreshed at every iteration),
* the same equations of motion integrated by ``scipy.integrate.solve_ivp``
  (LSODA, rtol 1e-6, a numba-compiled right-hand side; no static correction and
  no prewarping, so that both solve the same ODE), with the ratio of the two
  and the agreement of the two time histories.

Run: ``python benchmarks/bench_simulate.py`` (or ``make bench``).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from faultgen import simulation as sim  # noqa: E402
from faultgen.model import system as sysmod  # noqa: E402
from faultgen.model.faults import fault_inputs  # noqa: E402
from faultgen.recipe import load_recipe  # noqa: E402
from faultgen.solver import modal, newmark  # noqa: E402

UNITY = str(ROOT / "recipes" / "unity.toml")
CWRU = str(ROOT / "recipes" / "cwru.toml")
QUICK = str(ROOT / "recipes" / "quick.toml")
TARGET_RTF = 10.0
#: issue #13: cwru.toml with an outer-race spall, one core
RIG_TARGETS = {12000.0: 10.0, 48000.0: 3.0}
#: unity.toml kernel, one core, this benchmark (--quick) run on the first version (commit 09aab31) on this
#: machine: the healthy path must not get slower
BEFORE_UNITY_RTF = 18.9


def kernel_speed(overrides: dict, duration_s: float = 10.0, reuse_tangent: bool = True, repeat: int = 3,
                 recipe_path: str = UNITY) -> dict:
    """Real-time factor of the kernel alone (best of ``repeat``), and its Newton statistics."""
    recipe = load_recipe(recipe_path, {"simulation.duration_s": duration_s, "simulation.settle_s": 0.0, **overrides})
    system = sysmod.build_system(recipe)
    seeds = np.random.SeedSequence(recipe["simulation.seed"]).spawn(4)
    faults = fault_inputs(system, recipe, np.random.default_rng(seeds[0]), seeds[2], 0.0)
    model, _ = modal.prepare(system, recipe, faults)
    model = model._replace(reuse_tangent=reuse_tangent)
    k = model.steps_per_sample
    n_steps = int(round(duration_s / model.dt))
    best, stats = np.inf, None
    for _ in range(repeat):
        state = modal.new_state(model)
        modal.initial_acceleration(model, state)
        out = np.zeros((n_steps // k + 1, state.ring.shape[1]))
        t0 = time.perf_counter()
        status = newmark.integrate(n_steps, 0, model, state, out)
        wall = time.perf_counter() - t0
        assert status[0] == newmark.OK, status
        if wall < best:
            best, stats = wall, state.stats.copy()
    return {
        "real_time_factor": n_steps * model.dt / best,
        "us_per_step": 1e6 * best / n_steps,
        "newton_iterations_per_step": stats[0] / n_steps,
        "factorisations_per_step": stats[1] / n_steps,
        "modes": int(model.u.shape[0]), "internal_rate_hz": 1.0 / model.dt,
    }


def simulate_speed(overrides: dict, duration_s: float = 10.0, recipe_path: str = UNITY) -> dict:
    """Real-time factor of ``faultgen.simulate`` end to end (integration, decimation, sensors, metadata)."""
    recipe = load_recipe(recipe_path, {"simulation.duration_s": duration_s, **overrides})
    sim.simulate(recipe.with_overrides({"simulation.duration_s": 0.1}))  # warm: System cache, kernels
    t0 = time.perf_counter()
    s = sim.simulate(recipe)
    wall = time.perf_counter() - t0
    simulated = recipe["simulation.duration_s"] + s.metadata["solver"]["settle_s"]
    return {"real_time_factor": simulated / wall, "wall_s": wall, "integrator_share": s.metadata["solver"]["wall_time_s"] / wall}


def compile_time() -> float:
    """Seconds a fresh process with an empty numba cache spends before its first step."""
    code = ("import time; t=time.perf_counter(); from faultgen.recipe import load_recipe; "
            "from faultgen.simulation import simulate; "
            f"simulate(load_recipe({UNITY!r}, {{'simulation.duration_s': 0.01, 'simulation.settle_s': 0.0}})); "
            "print(time.perf_counter()-t)")
    times = {}
    with tempfile.TemporaryDirectory() as cache:
        for label in ("cold", "warm"):
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True,
                                 check=True)
            times[label] = float(out.stdout.strip().splitlines()[-1])
    return times["cold"] - times["warm"]


# --------------------------------------------------------------------------- solve_ivp comparison
def solve_ivp_comparison(duration_s: float = 0.05) -> dict:
    """The same ODE (modes to 4 kHz, no static correction) by LSODA and by the Newmark kernel."""
    from faultgen.solver.reference import compare_with_solve_ivp

    return compare_with_solve_ivp(load_recipe(UNITY, {"simulation.mode_cutoff_hz": 4000.0}), duration_s)


def main(quick: bool = False) -> dict:
    duration = 2.0 if quick else 10.0
    results = {
        "healthy": kernel_speed({}, duration),
        "inner_l9": kernel_speed({"fault.type": "inner", "fault.order": 9}, duration),
        "healthy_exact_newton": kernel_speed({}, duration / 5, reuse_tangent=False, repeat=1),
        "paper_quick": kernel_speed({}, duration, recipe_path=QUICK),
        "simulate_end_to_end": simulate_speed({}, duration),
        "solve_ivp": solve_ivp_comparison(0.02 if quick else 0.05),
        "compile_s": compile_time(),
    }
    for fs, target in RIG_TARGETS.items():
        for fault in ("outer", "none"):
            results[f"cwru_{fault}_{fs / 1e3:g}k"] = {
                **kernel_speed({"fault.type": fault, "simulation.fs_hz": fs}, duration / 2, recipe_path=CWRU),
                "simulate": simulate_speed({"fault.type": fault, "simulation.fs_hz": fs}, duration / 2, CWRU),
                "target": target if fault == "outer" else None}
    h = results["healthy"]
    print(f"unity.toml, default accuracy ({h['internal_rate_hz'] / 1e3:.0f} kHz internal, {h['modes']} modes), one core")
    print(f"{'run':<22} {'real-time factor':>16} {'us/step':>8} {'Newton it/step':>15} {'factor./step':>13} {'vs target 10':>12}")
    for name in ("healthy", "inner_l9", "healthy_exact_newton"):
        r = results[name]
        print(f"{name:<22} {r['real_time_factor']:16.1f} {r['us_per_step']:8.2f} {r['newton_iterations_per_step']:15.2f} "
              f"{r['factorisations_per_step']:13.3f} {r['real_time_factor'] / TARGET_RTF:11.2f}x")
    q = results["paper_quick"]
    print(f"quick.toml (the paper's machine: 4 Hertz bearings of 10 balls, helical mesh; {q['modes']} modes), healthy "
          f"kernel: real-time factor {q['real_time_factor']:.1f}, {q['us_per_step']:.2f} us/step, "
          f"{q['newton_iterations_per_step']:.2f} Newton it/step")
    e = results["simulate_end_to_end"]
    print(f"faultgen.simulate end to end: real-time factor {e['real_time_factor']:.1f} "
          f"(integrator {100 * e['integrator_share']:.0f} % of the wall time)")
    print(f"tangent reuse vs exact Newton: {h['real_time_factor'] / results['healthy_exact_newton']['real_time_factor']:.2f}x")
    s = results["solve_ivp"]
    print(f"solve_ivp LSODA on the same ODE ({s['modes']} modes to 4 kHz, {s['simulated_s']} s; prewarped "
          f"Newmark at {s['internal_rate_hz'] / 1e3:.0f} kHz): {s['lsoda_wall_s']:.2f} s, "
          f"{s['lsoda_rhs_evaluations']} RHS evaluations; Newmark {s['newmark_wall_s']:.4f} s -> "
          f"Newmark is {s['speed_ratio']:.0f}x faster; B1 x below {s['band_limit_hz']:.0f} Hz agrees to {100 * s['max_difference_relative']:.2f} % of its range")
    print(f"numba compile time of a fresh process: {results['compile_s']:.1f} s (cached on disk afterwards)")
    print(f"unity.toml healthy kernel against the first version ({BEFORE_UNITY_RTF}, this benchmark on commit 09aab31): "
          f"{h['real_time_factor'] / BEFORE_UNITY_RTF:.2f}x")
    print(f"\ncwru.toml (issue #13), one core: kernel / faultgen.simulate real-time factor")
    print(f"{'run':<22} {'band [kHz]':>10} {'internal':>9} {'modes':>6} {'kernel':>8} {'simulate':>9} {'vs target':>10}")
    for fs, target in RIG_TARGETS.items():
        for fault in ("outer", "none"):
            r = results[f"cwru_{fault}_{fs / 1e3:g}k"]
            ratio = f"{r['simulate']['real_time_factor'] / r['target']:9.2f}x" if r["target"] else ""
            print(f"{'spall ' + fault if fault != 'none' else 'healthy':<12} {fs / 1e3:5g} kHz {0.4 * fs / 1e3:10.1f} "
                  f"{r['internal_rate_hz'] / 1e3:6.0f}kHz {r['modes']:6d} {r['real_time_factor']:8.1f} "
                  f"{r['simulate']['real_time_factor']:9.1f} {ratio:>10}")
    return results


if __name__ == "__main__":
    res = main(quick="--quick" in sys.argv)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
