"""`faultgen generate` from the command line: exit codes, one-line errors, kill -9 and --resume."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from faultgen.cli import main

BAD_SPACES = [
    ('"fault.oder" = [9]', "did you mean 'fault.order'"),
    ('"fault.order" = ["nine"]', 'fault.order = "nine"'),
    ('"noise.snr_db" = []', "non-empty list"),
    ('"operating.input_speed_hz" = {min = 35.0, max = 15.0}', "min <= max"),
    ('"fault.amplitude_m" = {min = -1e-6, max = 1e-6, log = true}', "log range with min > 0"),
    ('"fault.order" = {inner = [9], outr = [9]}', "'outr' is not a fault type"),
    ('"operating.input_speed_hz" = {min = 15.0, max = 35.0}', "num"),
]


def _recipe(tmp_path, space_line, method="grid", n=0):
    path = tmp_path / "bad.toml"
    path.write_text(textwrap.dedent(f"""\
        [sampling]
        method = "{method}"
        scenarios = {n}

        [sampling.space]
        "fault.type" = ["none", "inner"]
        {space_line}
        """))
    return path


@pytest.mark.parametrize("space_line, message", BAD_SPACES)
def test_bad_sampling_is_exit_2_one_line_nothing_written(tmp_path, capsys, space_line, message):
    path = _recipe(tmp_path, space_line)
    out = tmp_path / "out"
    assert main(["generate", str(path), "--out", str(out), "--jobs", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: sampling error:") and message in err
    assert not out.exists()


def test_zero_scenarios_for_lhs_and_bad_set_via_subprocess(tmp_path):
    path = _recipe(tmp_path, '"operating.input_speed_hz" = [20.0]', method="lhs", n=0)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "faultgen.cli", "generate", str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        'error: sampling error: sampling.scenarios = 0: allowed an integer >= 1 for method = "lhs" '
        '(grid takes the full product)']
    assert not out.exists()
    proc = subprocess.run([sys.executable, "-m", "faultgen.cli", "generate", str(path), "--out", str(out),
                           "--set", "sampling.scenarios=4", "--set", 'sampling.space={"fault.typo" = ["none"]}'],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "did you mean 'fault.type'" in proc.stderr and not out.exists()


def test_existing_dataset_without_resume_is_exit_2(reference, tiny_recipe_path, capsys):
    out, _ = reference
    before = sorted(p.name for p in out.rglob("*"))
    assert main(["generate", str(tiny_recipe_path), "--out", str(out), "--jobs", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--resume" in err
    assert sorted(p.name for p in out.rglob("*")) == before


def _done_chunks(out: Path) -> int:
    d = out / "_parts" / "scenarios"
    return len(list(d.glob("chunk-*.arrow"))) if d.is_dir() else 0


def test_kill_9_then_resume_gives_the_uninterrupted_dataset(tmp_path, tiny_writer, same_dataset):
    from faultgen.dataset import generate
    from faultgen.recipe import load_recipe

    recipe_path = tiny_writer(tmp_path / "kill.toml", n=40, seed=5)  # 10 chunks of 4
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "faultgen.cli", "generate", str(recipe_path), "--out", str(out), "--jobs", "2",
           "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while _done_chunks(out) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the run and its loky workers, as kill -9 would
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read()
    killed_at = _done_chunks(out)
    assert 2 <= killed_at < 10 and not (out / "dataset.json").exists()
    assert main(["generate", str(recipe_path), "--out", str(out), "--jobs", "2", "--quiet", "--resume"]) == 0
    assert not (out / "_parts").exists() and not list(out.rglob("*.tmp"))
    reference = tmp_path / "uninterrupted"
    generate(load_recipe(recipe_path), reference, jobs=1, quiet=True)
    same_dataset(reference, out)
