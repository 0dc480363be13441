"""Run every benchmark and print its numbers with the ratio to its target (``make bench``).

Targets (from the issues): simulation real-time factor >= 10 on one core;
feature extraction of a 10 s, 20-channel run < 0.5 s; dataset generation of
``recipes/quick.toml`` end to end >= 25 simulated seconds per wall second with 2
workers, < 25 % of the workers' time outside the kernel, speed-up >= 1.8 on 2
cores, and a peak memory that does not grow with the number of scenarios (issue
#15; ``bench_generate`` prints its numbers beside those before the issue, and beside
them the same runs of the CWRU rig's training recipe, ``recipes/cwru_train.toml``).
``--quick`` shortens the runs; ``--json PATH`` also writes the results.
"""
from __future__ import annotations

import importlib
import inspect
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

BENCHES = ("bench_simulate", "bench_features", "bench_generate")


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    quick = "--quick" in argv
    results = {}
    for name in BENCHES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError:
            continue
        print(f"\n=== {name} ===")
        t0 = time.perf_counter()
        params = inspect.signature(module.main).parameters    # not co_varnames: its locals too
        kwargs = {"quick": True} if quick and "quick" in params else {}
        if "argv" in params:
            kwargs["argv"] = []     # this script's options (--json PATH) are not the benchmark's
        results[name] = module.main(**kwargs)
        print(f"({time.perf_counter() - t0:.0f} s)")
    if "--json" in argv:
        path = Path(argv[argv.index("--json") + 1])
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(results, indent=2, default=float))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
