"""benchmarks/bench_generate.py: the quick.toml runs and, beside them, the rig recipe's (issue #15, item 2).

Tiny scenario counts: this checks the paths and the bookkeeping, not the speed.
"""
import math
from pathlib import Path

import pytest


#: the parts of ``cores x wall time`` that run_generate splits it into: with the kernel they add up to 1
PARTS = ("kernel_share", "simulate_rest_share", "system_share", "features_share", "encode_share",
         "chunk_rest_share", "start_idle_consolidate_share")


@pytest.fixture(scope="module")
def bench(benchmark_module):
    return benchmark_module("bench_generate")


def _check_run(r, jobs, scenarios):
    assert r["jobs"] == jobs and r["computed"] == scenarios
    assert r["sim_s_per_wall_s"] > 0 and r["scenarios_per_hour"] > 0
    assert 0 < r["outside_kernel_share"] < 1
    assert math.isclose(sum(r[k] for k in PARTS), 1.0, abs_tol=1e-9)
    for k in ("before_generate_share", "to_first_chunk_share", "between_chunks_share", "tail_share",
              "consolidate_share"):
        assert r[k] >= 0


def test_the_rig_is_measured_beside_quick(bench, capsys):
    result = bench.main(["--scenarios", "2", "--rig-scenarios", "2", "--jobs", "2", "--no-memory"])
    _check_run(result["one_core"], 1, 2)            # quick.toml's numbers, keys as before
    _check_run(result["all_cores"], 2, 2)
    assert Path(result["recipe"]).name == "quick.toml" and result["before"] is bench.BEFORE
    rig = result["rig"]
    assert Path(rig["recipe"]).name == "cwru_train.toml" and rig["cores"] == 2
    assert rig["simulated_s_per_scenario"] == pytest.approx(1.3)   # 1 s kept + 0.3 s settle (cwru.toml)
    _check_run(rig["one_core"], 1, 2)
    _check_run(rig["all_cores"], 2, 2)
    assert rig["speedup"] == pytest.approx(rig["one_core"]["total_wall_s"] / rig["all_cores"]["total_wall_s"])
    assert rig["one_core"]["system_time_s"] > 0
    out = capsys.readouterr().out
    assert "cwru_train.toml" in out
    line = next(s for s in out.splitlines() if s.startswith("simulated s per wall s"))
    assert len(line.split("(")[0].split()) == 5 + 6      # the label's words, then 4 quick + 2 rig columns
    assert f"{rig['all_cores']['sim_s_per_wall_s']:.1f}" in line


def test_no_rig(bench, capsys):
    result = bench.main(["--scenarios", "1", "--jobs", "1", "--no-memory", "--no-rig"])
    assert result["rig"] is None
    _check_run(result["one_core"], 1, 1)
    assert "cwru_train" not in capsys.readouterr().out
