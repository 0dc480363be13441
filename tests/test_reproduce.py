"""`faultgen reproduce paper --quick`: the report, its figures and its statement table.

The predicted frequencies of the key statements are compared with the numbers of
docs/model.md §2, §5.3, §5.7 and §6.1 (typed in here: kinematics and the waviness table
worked out by hand), and the measured side must reproduce them in the simulated
spectra. The measurement helpers are checked on synthetic spectra whose lines are known.
"""
import json
import re

import numpy as np
import pytest

from faultgen.cli import main
from faultgen.features.spectra import amplitude_spectrum
from faultgen.reproduce import reproduce
from faultgen.reproduce.sections import mode_counts, sweep_peaks
from faultgen.reproduce.statements import check_line

#: statement id → theory's frequency, Hz (docs/model.md §5.3, §5.7, §6.1)
KEY_LINES_HZ = {
    "fig5.feng": 520.0,
    "fig6.feng": 360.0,
    "fig6.hertz.fengmzfc": 277.86,
    "fig6.hertz.fengpzfc": 442.14,
    "fig6.spring.fengmzfc": 277.86,
    "fig6.spring.fengpzfc": 442.14,
    "fig10.l9.fd": 97.86,
    "fig10.l10.fd": 117.86,
    "fig10.l11.theory": 137.86,
    "fig10.l11.paper": 126.07,
    "fig11.l2.radial": 106.72,
    "fig11.l2.axial": 106.72,
    "fig11.l4.radial": 213.44,
    "fig11.l4.axial": 213.44,
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    result = reproduce(out, quick=True, jobs=2, quiet=True)
    doc = json.loads((out / "statements.json").read_text())
    return out, result, {s["id"]: s for s in doc["statements"]}, doc


def test_report_and_figures_exist(report):
    out, result, _, _ = report
    text = (out / "README.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(images) >= 9
    for name in images:
        assert (out / name).is_file(), name
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    for fig in ("fig5a", "fig5b", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12"):
        assert any(n.startswith(fig) for n in images), fig
    assert set(result["figures"]) == {out / n for n in images}
    assert "| # | where | paper's statement |" in text
    assert result["report"].startswith("wrote ")


#: statements the reproduction does not confirm, each explained in faultgen/reproduce/sections.py:
#: the paper's data cannot place Table 2's modes 6-9 nor its mode count; its cage labels are
#: swapped and ideal bearings make no isolated cage lines (Fig. 5b), no Feng ± fc (Fig. 6),
#: no fc line from inner waviness (Fig. 10); its l = 11 formula is a typo; waviness on B1
#: barely reaches the B4 orbit on the other shaft (Fig. 12).
DISAGREE = {
    "table2.mode6", "table2.mode7", "table2.mode8", "table2.mode9", "table2.count",
    "fig5.fc_labels", "fig5.2fc_out", "fig5.fc_in", "fig5.2fc_in",
    "fig6.hertz.fengmfc", "fig6.hertz.fengpfc",
    "fig10.l10.fc", "fig10.l11.paper", "fig10.l11.fc",
    "fig12.b4_from_b1",
}
#: in the quick report only: its 8-speed sweep is too coarse for Fig. 8's resonance peaks and
#: its 2 s records too short to separate Feng ± 4 fb from neighbouring lines (the full report,
#: 10-20 s records and 250 speeds, confirms all three)
QUICK_ONLY = {"fig8.resonances", "fig11.l4.fengmfd", "fig11.l4.fengpfd"}


def test_every_statement_agrees_or_is_explained(report):
    _, _, by_id, doc = report
    assert len(by_id) == len(doc["statements"]) >= 50  # unique ids
    for s in doc["statements"]:
        assert set(s) >= {"statement", "predicted_hz", "measured_hz", "agrees", "note"}
        assert isinstance(s["agrees"], bool)
    disagree = {s["id"] for s in doc["statements"] if not s["agrees"]}
    assert disagree - QUICK_ONLY <= DISAGREE, disagree - QUICK_ONLY - DISAGREE  # nothing unexplained
    assert DISAGREE <= disagree  # and the known ones stay known
    # the paper's errors are recorded as disagreements, with the reason
    assert not by_id["fig5.fc_labels"]["agrees"] and "swapped" in by_id["fig5.fc_labels"]["note"]
    assert "typo" in by_id["fig10.l11.paper"]["note"]


@pytest.mark.parametrize("sid", sorted(KEY_LINES_HZ))
def test_key_statements_predicted_from_theory(report, sid):
    _, _, by_id, _ = report
    assert by_id[sid]["key"]
    assert by_id[sid]["predicted_hz"] == pytest.approx(KEY_LINES_HZ[sid], abs=0.01)


@pytest.mark.parametrize("sid", sorted(set(KEY_LINES_HZ) - {"fig10.l11.paper"}))
def test_key_physical_statements_agree(report, sid):
    s = report[2][sid]
    assert s["agrees"], s
    if not sid.startswith("fig6.spring"):
        assert s["measured_hz"] == pytest.approx(KEY_LINES_HZ[sid], abs=0.02)  # the simulated peak


def test_l11_line_at_plus_fi_not_at_the_papers_plus_fc(report):
    by_id = report[2]
    assert by_id["fig10.l11.theory"]["agrees"]
    paper = by_id["fig10.l11.paper"]
    assert paper["agrees"] is False and paper["extra"]["present"] is False
    # the theory line is orders of magnitude above whatever sits at 126.07 Hz
    assert by_id["fig10.l11.theory"]["amplitude"] > 1e3 * paper["amplitude"]


def test_spring_has_no_ball_pass_modulation(report):
    by_id = report[2]
    for tag in ("m", "p"):
        hertz, spring = by_id[f"fig6.hertz.feng{tag}zfc"], by_id[f"fig6.spring.feng{tag}zfc"]
        assert hertz["agrees"] and spring["agrees"]
        assert spring["amplitude"] < 1e-3 * hertz["amplitude"]


def test_orbit_grows_with_ball_waviness(report):
    s = report[2]["fig12.b1"]
    assert s["agrees"] and s["measured"] > 1.1


# ----------------------------------------------------------------------------- helpers
def _spectrum(lines, fs=4000.0, n=8000, noise=1e-6, seed=1):
    t = np.arange(n) / fs
    x = np.random.default_rng(seed).normal(0, noise, n)
    for f, a in lines:
        x = x + a * np.cos(2 * np.pi * f * t + 0.3)
    return amplitude_spectrum(x, fs)


def test_check_line_present_absent_and_skirt():
    sp = _spectrum([(100.3, 1e-3), (250.0, 1e-3)])
    c = check_line(sp, 100.3)
    assert c.present and c.measured_hz == pytest.approx(100.3, abs=0.02) and c.amplitude == pytest.approx(1e-3, rel=0.02)
    assert not check_line(sp, 170.0).present  # noise only
    skirt = check_line(sp, 250.6)  # one bin (0.5 Hz) beside a strong line: its skirt, no local maximum
    assert not skirt.present and not skirt.is_peak


def test_check_line_needs_the_fault_to_raise_the_line():
    healthy = _spectrum([(100.0, 1e-3)], seed=2)
    faulty = _spectrum([(100.0, 2e-3), (137.0, 1e-4)], seed=3)
    assert not check_line(faulty, 100.0, healthy).present  # only 2x the healthy line
    c = check_line(faulty, 137.0, healthy)
    assert c.present and c.healthy_ratio > 10


def test_sweep_peaks_attributes_resonances_to_modes():
    feng = np.geomspace(50, 600, 400)
    modes = np.array([0.0, 150.0, 400.0])
    # forced response of two 2 % damped modes to the mesh fundamental and of mode 2 to the 2nd harmonic
    def h(f, fn, zeta=0.02):
        r = f / fn
        return 1 / np.sqrt((1 - r ** 2) ** 2 + (2 * zeta * r) ** 2)
    rms = 1 + h(feng, 150) + h(feng, 400) + 0.3 * h(2 * feng, 400)
    peaks = sweep_peaks(feng, rms, modes)
    found = sorted((round(p["feng_hz"]), p["k"], p["mode_index"]) for p in peaks)
    assert [(k, m) for _, k, m in found] == [(1, 2), (2, 3), (1, 3)]
    assert [f for f, _, _ in found] == pytest.approx([150, 200, 400], rel=0.01)
    assert all(p["explained"] for p in peaks)


def test_mode_counts():
    f = np.array([0.0, 90.0, 500.0, 1100.0, 1300.0])
    e = np.array([0.0, 1e-4, 0.02, 0.5, 0.9])
    assert mode_counts(f, e, 1200.0, thresholds=(0.0, 1e-3, 0.1)) == {0.0: 3, 1e-3: 2, 0.1: 1}


def test_cli_rejects_unknown_target(capsys):
    assert main(["reproduce", "thesis", "--out", "x", "--quick"]) == 2
    assert "allowed 'paper'" in capsys.readouterr().err


def test_export_figures_for_the_readme(report, tmp_path):
    from faultgen.reproduce import README_FIGURES, export_figures

    paths = export_figures(report[0], tmp_path)
    assert [p.name for p in paths] == [v[0] for v in README_FIGURES.values()]
    for p in paths:
        assert p.read_bytes()[:4] == b"\x89PNG" and p.stat().st_size <= 150_000
