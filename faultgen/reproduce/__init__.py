"""Reproduce the seed paper's results: ``faultgen reproduce paper``.

:func:`reproduce` runs the simulations behind Table 2 and Figs. 5-12 of the
paper (sections 4.1-4.3) in parallel, draws each figure with the theoretical
lines marked, checks every statement the paper makes against theory and the
simulation, and writes

* ``OUT/README.md``: the report (Markdown, figures beside it);
* ``OUT/statements.json``: the statement table, one object per statement
  (``id``, ``figure``, ``statement``, ``predicted_hz``, ``measured_hz``,
  ``agrees``, ``note``, and the measured amplitude, SNR and ratio to the
  healthy run where relevant);
* ``OUT/*.png``: the figures.

``quick=True`` shortens every run (a few seconds of signal, a coarse sweep of 8
speeds) for the test suite; the statements that need resolution (Fig. 8) then
say so in their note.
"""
from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from .. import __version__
from .runs import RunSpec, SweepSpec, execute, recipe_file
from .sections import SECTIONS, Context
from .statements import MIN_HEALTHY_RATIO, MIN_SNR_DB, statements_json

__all__ = ["reproduce", "plan", "SETTINGS_FULL", "SETTINGS_QUICK", "write_report", "export_figures",
           "README_FIGURES"]

#: Durations of the full report (s) and the sweep.
SETTINGS_FULL = dict(quick=False, paper_duration_s=20.0, unity_duration_s=10.0, settle_s=1.0,
                     sweep_speeds=250, sweep_duration_s=1.0, sweep_settle_s=0.5, sweep_mesh_hz=(50.0, 600.0))
#: Durations of ``quick=True`` (test suite).
SETTINGS_QUICK = dict(quick=True, paper_duration_s=4.0, unity_duration_s=2.0, settle_s=0.5,
                      sweep_speeds=8, sweep_duration_s=0.5, sweep_settle_s=0.5, sweep_mesh_hz=(50.0, 600.0))

RACE_AMPLITUDE_M = 5e-6   # Table 1, races
BALL_AMPLITUDE_M = 1e-6   # Table 1, balls


def plan(settings: dict, jobs: int = 2) -> list:
    """The runs of the report: :class:`RunSpec` and :class:`SweepSpec` objects."""
    def sim(duration):
        return {"simulation.duration_s": float(duration), "simulation.settle_s": float(settings["settle_s"])}

    u = sim(settings["unity_duration_s"])
    specs = [
        RunSpec("paper", "paper", sim(settings["paper_duration_s"])),
        RunSpec("healthy", "unity", u),
        RunSpec("spring", "unity", {**u, "simulation.bearing_model": "spring"}),
    ]
    for l in (9, 10, 11):
        specs.append(RunSpec(f"inner{l}", "unity", {**u, "fault.type": "inner", "fault.bearing": "B1",
                                                     "fault.order": l, "fault.amplitude_m": RACE_AMPLITUDE_M}))
    for l in (2, 4):
        specs.append(RunSpec(f"ball{l}", "unity", {**u, "fault.type": "ball", "fault.bearing": "B1",
                                                    "fault.order": l, "fault.amplitude_m": BALL_AMPLITUDE_M}))
    specs.append(RunSpec("ball2_b4", "unity", {**u, "fault.type": "ball", "fault.bearing": "B4",
                                                "fault.order": 2, "fault.amplitude_m": BALL_AMPLITUDE_M}))
    lo, hi = settings["sweep_mesh_hz"]
    z1 = 18  # unity.toml
    speeds = np.geomspace(lo, hi, int(settings["sweep_speeds"])) / z1
    n_chunks = max(1, min(len(speeds), 4 * max(1, jobs)))
    sweep = {"simulation.duration_s": float(settings["sweep_duration_s"]),
             "simulation.settle_s": float(settings["sweep_settle_s"])}
    for chunk in np.array_split(speeds, n_chunks):
        if chunk.size:
            specs.append(SweepSpec("sweep", "unity", sweep, tuple(float(v) for v in chunk)))
    return specs


def _modes() -> dict:
    from ..model.system import build_system, natural_modes
    from ..recipe import load_recipe

    return {name: natural_modes(build_system(load_recipe(recipe_file(name)))) for name in ("paper", "unity")}


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _num(v, spec=".2f") -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return format(v, spec) if np.isfinite(v) else str(v)
    return str(v)


def statement_table(statements) -> str:
    """The statement table as Markdown."""
    rows = ["| # | where | paper's statement | predicted [Hz] | measured [Hz] | agrees | measurement, explanation |",
            "|---:|---|---|---:|---:|:---:|---|"]
    for i, s in enumerate(statements, 1):
        pred = _num(s.predicted_hz) if s.predicted_hz is not None else _cell(_num(s.predicted))
        meas = _num(s.measured_hz, ".3f") if s.measured_hz is not None else _cell(
            _num(s.measured, ".3g") if not isinstance(s.measured, dict) else
            ", ".join(f"{k} {_num(v, '.3g')}" for k, v in s.measured.items()))
        rows.append(f"| {i} | {_cell(s.figure)} | {_cell(s.statement)} | {pred} | {meas} | "
                    f"{'yes' if s.agrees else '**no**'} | {_cell(s.note)} |")
    return "\n".join(rows)


def write_report(out: Path, sections, settings: dict, wall_s: float, run_info: dict) -> tuple[Path, Path]:
    """Write ``README.md`` and ``statements.json`` into ``out``."""
    statements = [s for sec in sections for s in sec.statements]
    agree = sum(s.agrees for s in statements)
    disagree = [s for s in statements if not s.agrees]
    mode = "quick (short runs, coarse sweep — for tests)" if settings["quick"] else "full"
    head = [
        "# Reproduction of the seed paper (sections 4.1–4.3, Table 2, Figs. 5–12)",
        "",
        f"Written by `faultgen reproduce paper` (faultgen {__version__}, {mode}) in {wall_s:.0f} s on "
        f"{run_info['jobs']} worker(s) ({platform.python_implementation()} {platform.python_version()}).",
        "",
        "The paper: a helical gear pair on two flexible shafts and four angular-contact ball bearings with "
        "Hertzian contact and waviness, Newmark + Newton–Raphson in a modal basis, 2 % modal damping. Here the "
        "same model (faultgen's engine) runs on `recipes/paper.toml` (26/157, Table 1, 20 Hz, 300 N·m) and "
        "`recipes/unity.toml` (the paper's 18/18 configuration of sections 4.2–4.3).",
        "",
        f"**{len(statements)} statements checked: {agree} reproduced, {len(disagree)} not reproduced, each "
        "with its explanation.** Predicted frequencies come from theory only (bearing kinematics, the "
        "waviness table of Wardle and Yhland), never from the simulation.",
        "",
        "How a line is measured: the largest bin of the Hann amplitude spectrum within ±1 bin of the "
        "prediction (the model prescribes the same rolling-without-slip kinematics, so theory's frequencies are "
        "exact for it), with Hann-interpolated frequency and amplitude. It counts as *present* when that bin is "
        f"a local maximum of the spectrum (a line, not the skirt of a neighbour) and it stands ≥ {MIN_SNR_DB:g} dB "
        "above the local floor (median of the power spectrum over ±50 bins, the search window excluded); a "
        f"fault line must also be ≥ {MIN_HEALTHY_RATIO:g}× the healthy run's amplitude at that frequency. "
        "Displacements "
        "are the B1 inner-ring centre; the radial direction plotted is x, the direction of the line of centres "
        "of the gear pair.",
        "",
        "Runs: " + ", ".join(f"`{k}` {v}" for k, v in run_info["runs"].items()) + ".",
        "",
        "## Where the paper and the reproduction differ",
        "",
    ]
    for s in disagree:
        head.append(f"- **{s.figure}: {s.statement}** — {s.note}")
    head += ["", "## Statement table", "", statement_table(statements), ""]
    for sec in sections:
        head += [f"## {sec.title}", "", sec.body, ""]
    readme = out / "README.md"
    readme.write_text("\n".join(head))
    js = out / "statements.json"
    js.write_text(json.dumps({"faultgen_version": __version__, "quick": settings["quick"],
                              "wall_time_s": wall_s, "criteria": {"min_snr_db": MIN_SNR_DB,
                                                                  "min_healthy_ratio": MIN_HEALTHY_RATIO,
                                                                  "window": "1 bin"},
                              "statements": statements_json(statements)}, indent=2, default=str) + "\n")
    return readme, js


def reproduce(out_dir, quick: bool = False, jobs: int | None = None, quiet: bool = False) -> dict:
    """Reproduce the paper's Table 2 and Figs. 5-12 and write the report.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created): ``README.md``, ``statements.json``, figures.
    quick : bool
        Short runs and a coarse sweep (about a minute; for tests).
    jobs : int, optional
        Worker processes (default: all cores).
    quiet : bool
        No progress bar.

    Returns
    -------
    dict
        ``report`` (text to print), ``out``, ``readme``, ``statements_json``,
        ``statements`` (list of :class:`~.statements.Statement`), ``figures``,
        ``wall_time_s``.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    settings = dict(SETTINGS_QUICK if quick else SETTINGS_FULL)
    n_jobs = int(jobs) if jobs else (os.cpu_count() or 1)
    specs = plan(settings, n_jobs)
    results = execute(specs, jobs=n_jobs, quiet=quiet)
    ctx = Context(out, results, settings, _modes())
    sections = [make(ctx) for make in SECTIONS]
    wall = time.perf_counter() - t0
    run_info = {"jobs": n_jobs, "runs": {
        "paper": f"{settings['paper_duration_s']:g} s",
        "unity (8 runs)": f"{settings['unity_duration_s']:g} s each",
        "settle": f"{settings['settle_s']:g} s",
        "sweep": f"{settings['sweep_speeds']} speeds × {settings['sweep_duration_s']:g} s"}}
    readme, js = write_report(out, sections, settings, wall, run_info)
    statements = [s for sec in sections for s in sec.statements]
    figures = [p for sec in sections for p in sec.figures]
    n_ok = sum(s.agrees for s in statements)
    lines = [f"wrote {readme} ({len(figures)} figures) and {js} in {wall:.0f} s",
             f"{len(statements)} statements: {n_ok} reproduced, {len(statements) - n_ok} not (explained in the report)"]
    for s in statements:
        if not s.agrees:
            lines.append(f"  not reproduced: {s.figure}: {s.statement}")
    return {"report": "\n".join(lines), "out": out, "readme": readme, "statements_json": js,
            "statements": statements, "figures": figures, "wall_time_s": wall}


#: Report figures copied, downsized, for the project README: report name → (docs name, width in px).
README_FIGURES = {
    "fig10_inner_l9_l10_l11.png": ("paper_fig10_inner_race_waviness.png", 760),
    "fig6_spring_vs_hertz.png": ("paper_fig6_spring_vs_hertz.png", 820),
    "fig8_rms_sweep.png": ("paper_fig8_rms_sweep.png", 820),
    "fig12_orbits.png": ("paper_fig12_orbits.png", 820),
}


def export_figures(report_dir, out_dir="docs/figures", figures=None, colors: int = 128) -> list[Path]:
    """Copy report figures, downsized and palette-quantised (≈ 30-100 kB each), e.g. for a README.

    Parameters
    ----------
    report_dir : str or Path
        A folder written by :func:`reproduce`.
    out_dir : str or Path
        Destination (created).
    figures : mapping, optional
        ``{report file name: (output name, width in pixels)}``; default :data:`README_FIGURES`.
    colors : int
        Palette size of the quantised PNG.

    Returns
    -------
    list of Path
    """
    from PIL import Image

    src, dst = Path(report_dir), Path(out_dir)
    dst.mkdir(parents=True, exist_ok=True)
    written = []
    for name, (out, width) in (figures or README_FIGURES).items():
        with Image.open(src / name) as im:
            im = im.convert("RGB")
            height = round(im.height * width / im.width)
            small = im.resize((width, height), Image.LANCZOS).quantize(
                colors=colors, method=Image.Quantize.MAXCOVERAGE, dither=Image.Dither.NONE)
        small.save(dst / out, optimize=True)
        written.append(dst / out)
    return written
