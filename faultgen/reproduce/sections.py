"""Sections of the reproduction report: one function per table or figure of the paper.

Each function takes the :class:`Context` (the finished runs, the modes, the
output folder), writes its figures and returns a :class:`Section`: Markdown text,
the figure files and the :class:`~.statements.Statement` rows it checked.

Predicted frequencies come from theory only: the kinematics of the machine
(``RunResult.metadata["machine_simulated"]``, else ``["machine"]``, from
:func:`faultgen.model.kinematics.machine_frequencies`) and the waviness table
(``metadata["fault_lines"]``, from :func:`faultgen.model.waviness.waviness_lines_hz`).
The simulation supplies only the measured side.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import plots
from ..features.spectra import AmplitudeSpectrum, amplitude_spectrum
from ..plots import MarkedLine, merge_lines
from ..signals import simulated_machine
from .statements import Statement, check_line

__all__ = ["Section", "Context", "SECTIONS", "PAPER_TABLE2_HZ", "PAPER_FIG5_CAGE_HZ", "MESH_ENERGY_THRESHOLD",
           "sweep_peaks", "mode_counts", "quoted_tolerance"]

#: The paper's Table 2, Hz.
PAPER_TABLE2_HZ = (0.0, 89.0, 99.5, 171.0, 180.0, 386.0, 563.0, 720.0, 1290.0)
#: The paper's "operating band" of section 4.1, Hz.
PAPER_BAND_HZ = 1200.0
#: A mode is "mesh-significant" when at least this share of its strain energy is in the mesh.
MESH_ENERGY_THRESHOLD = 0.01
#: Table 2 agreement: relative difference at most this.
TABLE2_TOLERANCE = 0.05
#: Fig. 8: a resonance peak is explained by a mode when k Feng is within this of f_n.
SWEEP_TOLERANCE = 0.03
#: Fig. 12: seconds of orbit drawn (the RMS radius uses the whole record)
ORBIT_WINDOW_S = 0.5
#: Fig. 6: a spring-model line counts only above this fraction of the Hertz model's line
SPRING_RELATIVE = 1e-3
#: Fig. 12: "the orbit is larger" when its RMS radius grows at least by this factor.
ORBIT_GROWTH = 1.1
#: Fig. 5b: the cage frequencies the paper quotes, Hz, under its own labels (fcB1, fcB2).
PAPER_FIG5_CAGE_HZ = {"fcB1": 1.35, "fcB2": 8.3}

UM = 1e6  # m → µm


def quoted_tolerance(value: float) -> float:
    """Half a unit of the last digit of a quoted decimal number (1.35 → 0.005, 8.3 → 0.05).

    The tolerance of the paper's quoted frequencies: a value agrees with theory when theory
    rounds to it (the paper gives no uncertainty; this is the one its digits carry).
    """
    text = repr(float(value))
    decimals = len(text.split(".")[1].rstrip("0")) if "." in text and "e" not in text else 0
    return 0.5 * 10.0 ** -decimals


@dataclass
class Section:
    """One section of the report."""

    id: str
    title: str
    body: str
    statements: list = field(default_factory=list)
    figures: list = field(default_factory=list)


class Context:
    """The finished runs and what the sections share (spectra are computed once)."""

    def __init__(self, out: Path, results: dict, settings: dict, modes: dict):
        self.out = Path(out)
        self.results = results
        self.settings = settings
        self.modes = modes
        self._spectra: dict = {}

    @property
    def quick(self) -> bool:
        return bool(self.settings.get("quick"))

    def run(self, key: str):
        return self.results[key]

    def x(self, key: str, channel: str) -> np.ndarray:
        return np.asarray(self.results[key].channels[channel], dtype=float)

    def fs(self, key: str) -> float:
        return self.results[key].fs_hz

    def spectrum(self, key: str, channel: str) -> AmplitudeSpectrum:
        k = (key, channel)
        if k not in self._spectra:
            self._spectra[k] = amplitude_spectrum(self.x(key, channel), self.fs(key))
        return self._spectra[k]

    def machine(self, key: str) -> dict:
        return simulated_machine(self.results[key].metadata)

    def fault_lines(self, key: str) -> dict:
        return self.results[key].metadata["fault_lines"]

    def save(self, fig, name: str) -> Path:
        return plots.save_figure(fig, self.out / name)


def theory(machine: dict) -> dict:
    """Named characteristic frequencies (Hz) of a machine dict, input bearing B1, output B3."""
    b1, b3 = machine["bearings"]["B1"], machine["bearings"]["B3"]
    return {
        "feng": machine["mesh_hz"], "fi": machine["input_shaft_hz"], "fo": machine["output_shaft_hz"],
        "fc_in": abs(b1["cage_hz"]), "fc_out": abs(b3["cage_hz"]),
        "zfc_in": b1["ball_pass_outer_hz"], "zfc_out": b3["ball_pass_outer_hz"],
        "fb_in": b1["ball_spin_hz"], "bpfi_in": b1["ball_pass_inner_hz"], "z": b1["ball_count"],
    }


def _um() -> dict:
    """Keyword arguments of :meth:`Statement.from_line` for a displacement line reported in µm."""
    return dict(unit="µm", scale=UM)


def _fmt_hz(f) -> str:
    return "" if f is None or (isinstance(f, float) and not math.isfinite(f)) else f"{f:.2f}"


def _verdicts(statements) -> str:
    lines = []
    for s in statements:
        mark = "✔" if s.agrees else "✘"
        lines.append(f"- {mark} **{s.statement}** — {s.note}")
    return "\n".join(lines)


def _img(path: Path, alt: str) -> str:
    return f"![{alt}]({path.name})"


# ----------------------------------------------------------------------------------- Table 2
def mode_counts(frequencies_hz, mesh_energy_fraction, band_hz=PAPER_BAND_HZ,
                thresholds=(0.0, 1e-4, 3e-4, 1e-3, 1e-2, 1e-1)) -> dict:
    """Number of flexible modes (f > 0) in ``(0, band_hz]`` whose mesh energy share ≥ each threshold."""
    f = np.asarray(frequencies_hz)
    e = np.asarray(mesh_energy_fraction)
    inside = (f > 0) & (f <= band_hz)
    return {float(t): int(np.sum(inside & (e >= t))) for t in thresholds}


def table2(ctx: Context) -> Section:
    modes = ctx.modes["paper"]
    f = modes.frequencies_hz
    frac = modes.mesh_energy_fraction
    desc = modes.descriptions
    rows = ["| mode | paper Table 2 [Hz] | ours [Hz] | difference | mesh energy | description |",
            "|---:|---:|---:|---:|---:|---|"]
    shown = max(len(PAPER_TABLE2_HZ), int(np.sum(f <= 1300.0)))
    for i in range(min(shown, len(f))):
        paper = PAPER_TABLE2_HZ[i] if i < len(PAPER_TABLE2_HZ) else None
        diff = "" if paper is None else ("0" if paper == 0 and f[i] == 0 else f"{100 * (f[i] - paper) / paper:+.1f} %")
        rows.append(f"| {i + 1} | {'' if paper is None else f'{paper:g}'} | {f[i]:.1f} | {diff} | "
                    f"{100 * frac[i]:.3f} % | {desc[i]} |")
    statements = []
    for i, paper in enumerate(PAPER_TABLE2_HZ):
        ours = float(f[i])
        nearest = int(np.argmin(np.abs(f - paper)))
        if paper == 0:
            agrees = ours == 0.0
            note = f"mode 1 is the torsional rigid-body rotation of the gear train ({desc[i]})"
        else:
            agrees = abs(ours - paper) <= TABLE2_TOLERANCE * paper
            note = f"ours {ours:.1f} Hz ({100 * (ours - paper) / paper:+.1f} %), {desc[i]}"
            if 1 <= i <= 4:
                note += ("; by construction: the unstated shaft diameters, bearing positions and wheel body "
                         "of paper.toml were fitted to modes 2-5 (faultgen calibrate)")
            if not agrees:
                note += (f"; nearest of our modes: {f[nearest]:.1f} Hz (mode {nearest + 1}). Not reproducible "
                         "from the published data: the paper does not give the shaft diameters, bearing "
                         "positions, gear bodies, preload or mesh stiffness, and with the fitted values our model "
                         f"has {int(np.sum((f > 0) & (f <= PAPER_BAND_HZ)))} flexible modes below 1200 Hz "
                         "where Table 2 has 7")
        statements.append(Statement(id=f"table2.mode{i + 1}", figure="Table 2",
                                    statement=f"natural frequency of mode {i + 1} = {paper:g} Hz",
                                    predicted_hz=float(paper), measured_hz=ours, agrees=bool(agrees), note=note,
                                    predicted=float(paper), measured=ours, unit="Hz"))
    counts = mode_counts(f, frac)
    n_all = counts[0.0]
    n_sig = counts[MESH_ENERGY_THRESHOLD]
    band = np.sort(frac[(f > 0) & (f <= PAPER_BAND_HZ)])[::-1]
    finding = (f"{n_all} of our flexible modes lie in (0, 1200] Hz; {n_sig} of them store at least "
               f"{100 * MESH_ENERGY_THRESHOLD:g} % of their strain energy in the mesh (the largest share below "
               f"1200 Hz is {100 * float(band[0] if band.size else 0.0):.2f} %). "
               "Counts by threshold: " + ", ".join(f"≥ {100 * t:g} %: {n}" for t, n in counts.items()) + ". ")
    if band.size >= 7:
        lo7 = float(band[7]) if band.size > 7 else 0.0
        finding += (f"A count of 7 needs a threshold in ({100 * lo7:.3f} %, {100 * float(band[6]):.3f} %], shares "
                    "of a few parts in ten thousand that single out no physical class of modes (the mesh "
                    "spring is nearly rigid against the shafts and bearings in all of them), so the mesh-energy "
                    "filter does not explain the paper's 7.")
    else:
        finding += "Fewer than 7 modes lie in the band, so no filter gives 7."
    statements.append(Statement(
        id="table2.count", figure="Sec. 4.1",
        statement="7 natural frequencies (modes 2-8) can be excited in the operating band 0-1200 Hz",
        predicted_hz=None, measured_hz=None, agrees=n_all == 7, predicted=7, measured=n_all, unit="modes",
        note=finding + (" The paper's model evidently has fewer modes in the band (its geometry differs in "
                        "ways the paper does not state); ours has more bending pairs of both shafts and the "
                        "axial modes of the two shafts (preloaded 10.2° bearings are soft axially)."
                        if n_all != 7 else ""),
        extra={"counts_by_threshold": {f"{t:g}": n for t, n in counts.items()},
               "threshold": MESH_ENERGY_THRESHOLD, "significant": n_sig}))
    body = (
        "Natural frequencies of `recipes/paper.toml` (26/157; bearings linearised at the loaded static "
        "equilibrium; `faultgen modes recipes/paper.toml`) beside the paper's Table 2. The mesh energy is the "
        "share of the mode's strain energy stored in the mesh spring, k̄ (Vᵀφ)² / (φᵀ K̄ φ).\n\n"
        + "\n".join(rows) + "\n\n**The paper's 7 modes in 0–1200 Hz.** " + finding + "\n\n"
        + _verdicts(statements))
    return Section("table2", "Table 2 — natural frequencies", body, statements, [])


# ----------------------------------------------------------------------------------- Fig. 5
def fig5(ctx: Context) -> Section:
    key = "paper"
    m = ctx.machine(key)
    th = theory(m)
    fs = ctx.fs(key)
    x = ctx.x(key, "b1_x_m")
    sp = ctx.spectrum(key, "b1_x_m")
    lines = plots.characteristic_lines(m, mesh_harmonics=2)
    fig, _ = plots.spectrum_figure(
        [(x, None)], fs, lines=lines, xlim=(0.0, 2.5 * th["feng"]), channel="b1_x_m",
        title=f"Fig. 5a — B1 radial displacement b1_x_m (x = line of centres), 26/157 at {th['fi']:g} Hz, "
              f"healthy, Hertz bearings; {ctx.run(key).channels['b1_x_m'].size / fs:g} s, {sp.bin_hz:.3g} Hz bins")
    fa = ctx.save(fig, "fig5a_spectrum.png")
    inter = th["feng"] - 6 * th["zfc_in"]
    zoom = merge_lines(plots.characteristic_lines(m, mesh_harmonics=0, cage_harmonics=2, ball_pass_harmonics=2,
                                                  shafts=True)
                       + [MarkedLine(inter, "Feng−6Z·fc in", "other")])
    fig, _ = plots.spectrum_figure(
        [(x, None)], fs, lines=zoom, xlim=(0.0, 35.0), channel="b1_x_m",
        title=f"Fig. 5b — zoom 0–35 Hz: cage lines fc of the input (B1, B2) and output (B3, B4) bearings, "
              f"{sp.bin_hz:.3g} Hz bins")
    fb = ctx.save(fig, "fig5b_zoom_0-35hz.png")

    st = [Statement.from_line("fig5.feng", "Fig. 5a", "gear mesh frequency Feng = 520 Hz in the B1 spectrum",
                              check_line(sp, th["feng"]), key=True, note="theory Feng = z1 fi = 26 × 20 Hz",
                              **_um())]
    # the paper's two numbers against theory's two cage frequencies, whichever shaft each belongs to,
    # then with the paper's labels (B1 = input bearing, the paper's own usage for Fig. 7)
    quoted = sorted(PAPER_FIG5_CAGE_HZ.items(), key=lambda kv: kv[1])  # (label, Hz), low first
    tolerance = {k: quoted_tolerance(v) for k, v in PAPER_FIG5_CAGE_HZ.items()}
    theory_low_high = (("output", th["fc_out"]), ("input", th["fc_in"]))
    value_rows, values_ok = [], True
    for (label, paper), (shaft, ours) in zip(quoted, theory_low_high):
        tol = tolerance[label]
        ok = abs(paper - ours) <= tol
        values_ok &= ok
        value_rows.append(f"{paper:g} Hz vs fc of the {shaft} shaft {ours:.4f} Hz "
                          f"({100 * (paper - ours) / ours:+.2f} %, {'within' if ok else 'beyond'} the "
                          f"±{tol:g} Hz of the quoted digits)")
    # fc = f/2 (1 − (Db/Dm) cos α): the (Db/Dm) cos α that each quoted value needs on its shaft
    (_, low), (_, high) = quoted
    need_out = 1.0 - 2.0 * low / th["fo"]
    need_in = 1.0 - 2.0 * high / th["fi"]
    worst = max(abs(v - f) / f for (_, v), (_, f) in zip(quoted, theory_low_high))
    st.append(Statement(
        id="fig5.fc_values", figure="Fig. 5b",
        statement=(f"cage frequencies of the two shafts' bearings are {PAPER_FIG5_CAGE_HZ['fcB1']:g} Hz and "
                   f"{PAPER_FIG5_CAGE_HZ['fcB2']:g} Hz"),
        predicted_hz=None, measured_hz=None, agrees=bool(values_ok),
        predicted=[round(th["fc_out"], 4), round(th["fc_in"], 4)],
        measured=[PAPER_FIG5_CAGE_HZ["fcB1"], PAPER_FIG5_CAGE_HZ["fcB2"]], unit="Hz",
        note=(f"kinematics (rolling without slip, α0 = 10.2°; output shaft {th['fo']:.4f} Hz, input "
              f"{th['fi']:g} Hz): " + "; ".join(value_rows)
              + ("" if values_ok else
                 f". Within {100 * worst:.3g} %, but theory does not round to the paper's digits, and no "
                 f"contact angle gives both: {low:g} Hz on the output shaft needs (Db/Dm) cos α = "
                 f"{need_out:.4f}, {high:g} Hz on the input shaft {need_in:.4f}"))))
    labelled = {"fcB1": ("input", th["fc_in"]), "fcB2": ("output", th["fc_out"])}  # B1, B2: input shaft
    label_ok = all(abs(PAPER_FIG5_CAGE_HZ[k] - f) <= tolerance[k] for k, (_, f) in labelled.items())
    other = {"fcB1": th["fc_out"], "fcB2": th["fc_in"]}
    swapped = all(abs(PAPER_FIG5_CAGE_HZ[k] - other[k]) < abs(PAPER_FIG5_CAGE_HZ[k] - f)
                  for k, (_, f) in labelled.items())
    label_rows = "; ".join(f"{k} = {PAPER_FIG5_CAGE_HZ[k]:g} Hz vs {shaft} fc {f:.4f} Hz "
                           f"({100 * (PAPER_FIG5_CAGE_HZ[k] - f) / f:+.1f} %)" for k, (shaft, f) in labelled.items())
    b1, b2 = PAPER_FIG5_CAGE_HZ["fcB1"], PAPER_FIG5_CAGE_HZ["fcB2"]
    st.append(Statement(
        id="fig5.fc_labels", figure="Fig. 5b",
        statement=f"fcB1 = {b1:g} Hz is the input bearings' and fcB2 = {b2:g} Hz the output bearings' cage frequency",
        predicted_hz=th["fc_in"], measured_hz=b1, agrees=bool(label_ok),
        predicted={"input": th["fc_in"], "output": th["fc_out"]},
        measured={"input (paper)": b1, "output (paper)": b2}, unit="Hz",
        note=(label_rows + f"; tolerance ±{tolerance['fcB1']:g} / ±{tolerance['fcB2']:g} Hz (the quoted digits)"
              + ((f"; labels swapped in the paper: each value lies nearer the other shaft's cage frequency. B1 is "
                  f"the input bearing (the paper itself says so for Fig. 7); the input shaft turns at "
                  f"{th['fi']:g} Hz, so its cage turns at {th['fc_in']:.2f} Hz (the paper's {b2:g}), and the "
                  f"output bearings' cage at {th['fc_out']:.2f} Hz (the paper's {b1:g})")
                 if swapped and not label_ok else ""))))
    ideal = ("not reproduced, as theory expects: with Z identical, equally spaced balls and no defect the "
             "bearing force is periodic in Z·fc, so an ideal bearing makes no line at fc or its non-multiples of "
             "Z; isolated cage lines need a ball-to-ball asymmetry (a different ball, cage run-out) that the "
             "paper's model (eqs. 5, 7-10) does not contain. The lines in this band are Z·fc of the output "
             f"bearings ({th['zfc_out']:.2f} Hz, {2 * th['zfc_out']:.2f} Hz) and intermodulation products of "
             f"Feng and Z·fc (Feng − 6 Z·fc_in = {inter:.2f} Hz)")
    for name, f0, lab in (("fc_out", th["fc_out"], "output"), ("fc_in", th["fc_in"], "input")):
        st.append(Statement.from_line(f"fig5.{name}", "Fig. 5b",
                                      f"cage line of the {lab} bearings fc = {f0:.2f} Hz in the B1 spectrum",
                                      check_line(sp, f0), explain=ideal, **_um()))
        st.append(Statement.from_line(f"fig5.2{name}", "Fig. 5b",
                                      f"harmonic 2fc = {2 * f0:.2f} Hz of the {lab} cage line",
                                      check_line(sp, 2 * f0), explain="see the fc line above", **_um()))
    st.append(Statement.from_line("fig5.zfc_out", "Fig. 5b (theory)",
                                  f"ideal bearings: ball pass Z·fc of the output bearings = {th['zfc_out']:.2f} Hz "
                                  "in 0-35 Hz (what the band holds instead of fc)",
                                  check_line(sp, th["zfc_out"]), **_um()))
    body = (
        f"`recipes/paper.toml` (26/157, Table 1), input {th['fi']:g} Hz, 300 N·m, healthy, Hertz bearings; "
        f"{ctx.run(key).channels['b1_x_m'].size / fs:g} s kept after {ctx.settings['settle_s']:g} s of settling, "
        f"fs = {fs:g} Hz, Hann amplitude spectrum ({sp.bin_hz:.3g} Hz bins, enough to separate "
        f"fc_out = {th['fc_out']:.3f} Hz from its neighbours).\n\n"
        + _img(fa, "Fig. 5a") + "\n\n" + _img(fb, "Fig. 5b") + "\n\n" + _verdicts(st))
    return Section("fig5", "Fig. 5 — B1 displacement spectrum, 26/157 at 20 Hz", body, st, [fa, fb])


# ----------------------------------------------------------------------------------- Fig. 6
def fig6(ctx: Context) -> Section:
    m = ctx.machine("healthy")
    th = theory(m)
    fs = ctx.fs("healthy")
    xh, xs = ctx.x("healthy", "b1_x_m"), ctx.x("spring", "b1_x_m")
    rh, rs = float(np.std(xh)), float(np.std(xs))
    sh, ss = ctx.spectrum("healthy", "b1_x_m"), ctx.spectrum("spring", "b1_x_m")
    feng, zfc, fc = th["feng"], th["zfc_in"], th["fc_in"]
    lines = merge_lines([MarkedLine(feng, "Feng", "mesh"), MarkedLine(2 * feng, "2Feng", "mesh"),
                         MarkedLine(zfc, "Z·fc", "ball_pass"), MarkedLine(2 * zfc, "2Z·fc", "ball_pass"),
                         MarkedLine(feng - zfc, "Feng−Z·fc", "sideband"), MarkedLine(feng + zfc, "Feng+Z·fc", "sideband"),
                         MarkedLine(feng - fc, "Feng−fc", "cage"), MarkedLine(feng + fc, "Feng+fc", "cage")])
    fig, _ = plots.spectrum_figure(
        [(xh, f"Hertz bearings (RMS {rh * UM:.3g} µm)", "C0"), (xs, f"spring bearings (RMS {rs * UM:.3g} µm)", "C1")],
        fs, lines=lines, xlim=(0.0, 2.2 * feng), channel="b1_x_m",
        title=f"Fig. 6 — B1 radial displacement b1_x_m, 18/18 at {th['fi']:g} Hz: nonlinear Hertz contact vs "
              f"constant-stiffness spring bearings; {sh.bin_hz:.3g} Hz bins")
    path = ctx.save(fig, "fig6_spring_vs_hertz.png")
    st = [Statement.from_line("fig6.feng", "Fig. 6", "gear mesh frequency Feng = 360 Hz (both bearing models)",
                              check_line(sh, feng), key=True, note="theory Feng = 18 × 20 Hz", **_um())]
    cs = check_line(ss, feng)
    st.append(Statement.from_line("fig6.spring.feng", "Fig. 6", "spring bearings: Feng = 360 Hz present", cs, **_um()))
    explain = ("not reproduced: perfect bearings modulate the mesh response at the ball-pass rate Z·fc (the "
               "stiffness of Z equally spaced balls is periodic in Z·fc), not at fc; the Feng ± Z·fc sidebands "
               "are present (next rows), which is what the paper itself reports for Fig. 7, so 'fc' in the Fig. 6 "
               "text most likely stands for the ball-pass frequency")
    for sign, lab in ((-1, "−"), (1, "+")):
        st.append(Statement.from_line(f"fig6.hertz.feng{'m' if sign < 0 else 'p'}fc", "Fig. 6",
                                      f"Hertz bearings: modulation Feng {lab} fc = {feng + sign * fc:.2f} Hz",
                                      check_line(sh, feng + sign * fc), explain=explain, **_um()))
    for sign, lab in ((-1, "−"), (1, "+")):
        f0 = feng + sign * zfc
        ch = check_line(sh, f0)
        cspr = check_line(ss, f0)
        tag = "m" if sign < 0 else "p"
        st.append(Statement.from_line(f"fig6.hertz.feng{tag}zfc", "Fig. 6",
                                      f"Hertz bearings: modulation Feng {lab} Z·fc = {f0:.2f} Hz", ch, key=True,
                                      note=f"{ch.amplitude / max(cspr.amplitude, 1e-300):.3g}x the spring model",
                                      **_um()))
        # the spring model's spectrum is clean down to float32 rounding of the stored channel (1e-19 µm);
        # "absent" is judged against the Hertz model's line, not against that numerical floor
        spring_present = cspr.present and cspr.amplitude >= SPRING_RELATIVE * ch.amplitude
        s = Statement.from_line(f"fig6.spring.feng{tag}zfc", "Fig. 6",
                                f"spring bearings: no Feng {lab} Z·fc modulation (constant stiffness)", cspr,
                                expect_present=False, key=True, **_um(),
                                note=(f"{cspr.amplitude / max(ch.amplitude, 1e-300):.2g}x the Hertz line; counted "
                                      f"as absent below {SPRING_RELATIVE:g}x (the spring spectrum is clean down to "
                                      "float32 rounding of the stored channel)"))
        s.agrees = not spring_present
        s.note = ("present: " if spring_present else "absent: ") + s.note.split(": ", 1)[1]
        st.append(s)
    ry, rys = float(np.std(ctx.x("healthy", "b1_y_m"))), float(np.std(ctx.x("spring", "b1_y_m")))
    rz, rzs = float(np.std(ctx.x("healthy", "b1_z_m"))), float(np.std(ctx.x("spring", "b1_z_m")))
    db = 20 * math.log10(rs / rh)
    st.append(Statement(
        id="fig6.level", figure="Fig. 6",
        statement="the spring bearing model underestimates the global vibration level",
        predicted_hz=None, measured_hz=None, agrees=rs < rh, predicted="spring < Hertz",
        measured={"hertz_rms_m": rh, "spring_rms_m": rs}, unit="m",
        note=(f"RMS of b1_x_m (mean removed): Hertz {rh * UM:.4g} µm, spring {rs * UM:.4g} µm "
              f"({100 * (rs / rh - 1):+.1f} %, {db:+.2f} dB); b1_y_m {100 * (rys / ry - 1):+.1f} %, b1_z_m "
              f"{100 * (rzs / rz - 1):+.1f} %. The direction is reproduced; the difference is the ball-pass "
              "content (Z·fc, its harmonics and the Feng ± Z·fc sidebands) that only the Hertz model makes; "
              "whether it is 'remarkable' depends on how large the ball-pass excitation is against the mesh "
              "excitation, which the paper's unstated parameters set")))
    body = (f"`recipes/unity.toml` (18/18) at {th['fi']:g} Hz, healthy; the same run with "
            "`simulation.bearing_model = \"spring\"` (each bearing replaced by its constant tangent stiffness "
            "at the static equilibrium). Both "
            f"{xh.size / fs:g} s, {sh.bin_hz:.3g} Hz bins. The spring model's response is exactly periodic in "
            f"1/Feng; its faint lines at multiples of {fs / _period_samples(fs, feng):.4g} Hz, seven orders of "
            "magnitude below Feng, are the float32 rounding of the stored channel, which repeats every "
            f"{_period_samples(fs, feng)} samples.\n\n" + _img(path, "Fig. 6") + "\n\n" + _verdicts(st))
    return Section("fig6", "Fig. 6 — spring versus Hertz bearings", body, st, [path])


def _period_samples(fs_hz: float, f_hz: float, max_samples: int = 100000) -> int:
    """Smallest whole number of samples that holds a whole number of periods of ``f_hz``."""
    from fractions import Fraction

    return Fraction(fs_hz / f_hz).limit_denominator(max_samples).numerator


# ----------------------------------------------------------------------------------- Fig. 7
def fig7(ctx: Context) -> Section:
    import matplotlib.pyplot as plt

    key = "healthy"
    m = ctx.machine(key)
    th = theory(m)
    fs = ctx.fs(key)
    f_n = ctx.x(key, "b1_radial_force_n")
    sp = ctx.spectrum(key, "b1_radial_force_n")
    feng, zfc = th["feng"], th["zfc_in"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9.0, 6.6), constrained_layout=True)
    n = min(f_n.size, int(round(3.0 / zfc * fs)))
    t = np.arange(n) / fs
    a1.plot(t * 1e3, f_n[:n], linewidth=0.7)
    a1.set_xlabel("time [ms]")
    a1.set_ylabel("B1 radial force [N]")
    a1.grid(True, alpha=0.3)
    a1.set_title(f"Fig. 7a — B1 radial force b1_radial_force_n, 18/18 at {th['fi']:g} Hz, healthy: "
                 f"three ball-pass periods 3/(Z·fc) (mean {np.mean(f_n):.1f} N)", fontsize=8.5)
    lines = [MarkedLine(k * feng, "Feng" if k == 1 else f"{k}Feng", "mesh") for k in (1, 2, 3)]
    lines += [MarkedLine(k * zfc, "Z·fc" if k == 1 else f"{k}Z·fc", "ball_pass") for k in (1, 2, 3, 4)]
    lines += [MarkedLine(feng - zfc, "Feng−Z·fc", "sideband"), MarkedLine(feng + zfc, "Feng+Z·fc", "sideband"),
              MarkedLine(2 * feng - zfc, "2Feng−Z·fc", "sideband"), MarkedLine(2 * feng + zfc, "2Feng+Z·fc", "sideband")]
    plots.plot_spectra(a2, [(f_n, None)], fs, lines=merge_lines(lines), xlim=(0.0, 3.2 * feng),
                       channel="b1_radial_force_n",
                       title=f"Fig. 7b — its amplitude spectrum, {sp.bin_hz:.3g} Hz bins")
    path = ctx.save(fig, "fig7_radial_force.png")
    st = [Statement.from_line("fig7.feng", "Fig. 7", "B1 radial force: line at Feng = 360 Hz", check_line(sp, feng),
                              unit="N")]
    for k in (1, 2, 3):
        st.append(Statement.from_line(f"fig7.zfc{k}", "Fig. 7",
                                      f"B1 radial force: ball pass {'' if k == 1 else k}Z·fc = {k * zfc:.2f} Hz"
                                      + (" (harmonic)" if k > 1 else ""), check_line(sp, k * zfc), unit="N"))
    for sign, lab in ((-1, "−"), (1, "+")):
        st.append(Statement.from_line(f"fig7.feng{'m' if sign < 0 else 'p'}zfc", "Fig. 7",
                                      f"B1 radial force: modulation Feng {lab} Z·fc = {feng + sign * zfc:.2f} Hz",
                                      check_line(sp, feng + sign * zfc), unit="N"))
    body = (f"`recipes/unity.toml`, healthy, Hertz bearings: the radial force of the balls on the B1 inner ring "
            f"(magnitude of the resultant in the x–y plane), {f_n.size / fs:g} s.\n\n" + _img(path, "Fig. 7")
            + "\n\n" + _verdicts(st))
    return Section("fig7", "Fig. 7 — B1 radial force", body, st, [path])


# ----------------------------------------------------------------------------------- Fig. 8
def sweep_peaks(feng_hz, rms, modes_hz, *, prominence_decades: float = 0.05, tolerance: float = SWEEP_TOLERANCE,
                harmonics=(1, 2)) -> list[dict]:
    """Resonance peaks of an RMS-versus-mesh-frequency curve and the modes that explain them.

    Peaks: :func:`scipy.signal.find_peaks` on ``log10(rms)`` with a prominence of at
    least ``prominence_decades``. Each is attributed to the pair (k, mode) that
    minimises ``|k Feng / f_n − 1|`` over the mesh harmonics ``k`` and the flexible
    natural frequencies ``f_n``; it is "explained" when that is ≤ ``tolerance``.

    Returns
    -------
    list of dict
        ``feng_hz``, ``rms``, ``prominence_decades``, ``k``, ``mode_hz``,
        ``mode_index`` (1-based, in the order of ``modes_hz``), ``relative_error``,
        ``explained``; the most prominent first.
    """
    from scipy.signal import find_peaks

    feng_hz = np.asarray(feng_hz, float)
    rms = np.asarray(rms, float)
    modes_hz = np.asarray(modes_hz, float)
    if feng_hz.size < 3:
        return []
    idx, props = find_peaks(np.log10(rms), prominence=prominence_decades)
    out = []
    flexible = np.flatnonzero(modes_hz > 0)
    for j, i in enumerate(idx):
        best = None
        for k in harmonics:
            for n in flexible:
                err = k * feng_hz[i] / modes_hz[n] - 1.0
                if best is None or abs(err) < abs(best[2]):
                    best = (k, n, err)
        k, n, err = best if best else (0, -1, math.inf)
        out.append({"feng_hz": float(feng_hz[i]), "rms": float(rms[i]),
                    "prominence_decades": float(props["prominences"][j]), "k": int(k),
                    "mode_hz": float(modes_hz[n]) if n >= 0 else None, "mode_index": int(n + 1),
                    "relative_error": float(err), "explained": bool(abs(err) <= tolerance)})
    out.sort(key=lambda p: -p["prominence_decades"])
    return out


def _coverage(modes_hz, lo, hi, harmonics, tolerance) -> float:
    """Share of the log-frequency interval [lo, hi] within ±tolerance of some f_n / k."""
    grid = np.geomspace(lo, hi, 20001)
    hit = np.zeros(grid.size, bool)
    for f in modes_hz:
        if f <= 0:
            continue
        for k in harmonics:
            hit |= np.abs(k * grid / f - 1.0) <= tolerance
    return float(hit.mean())


def fig8(ctx: Context) -> Section:
    import matplotlib.pyplot as plt

    sw = ctx.run("sweep")
    z1 = sw.machine[0]["teeth"][0] if sw.machine else 18
    feng = sw.input_speeds_hz * z1
    rms = sw.rms["b1_radial_force_n"]
    modes = ctx.modes["unity"]
    fn = modes.frequencies_hz
    frac = modes.mesh_energy_fraction
    lo, hi = float(feng.min()), float(feng.max())
    fig, ax = plt.subplots(figsize=(9.0, 4.6), constrained_layout=True)
    ax.semilogy(feng, rms, ".-", markersize=3, linewidth=0.8, label="RMS of the B1 radial force (AC part)")
    ax.set_xlim(lo, hi)
    marks = []
    for i, f in enumerate(fn):
        if f <= 0:
            continue
        if lo <= f <= hi:
            marks.append(MarkedLine(float(f), f"f{i + 1}", "mode"))
        if lo <= f / 2 <= hi:
            marks.append(MarkedLine(float(f / 2), f"f{i + 1}/2", "sideband"))
    plots.mark_lines(ax, marks, fontsize=6)
    peaks = sweep_peaks(feng, rms, fn)
    for p in peaks:
        ax.plot(p["feng_hz"], p["rms"], "v" if p["explained"] else "x", color="k", markersize=5)
    ax.set_xlabel("mesh frequency Feng = 18 · input speed [Hz]")
    ax.set_ylabel("RMS radial force [N]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(f"Fig. 8 — RMS of the B1 radial force against mesh frequency, 18/18, {len(feng)} speeds "
                 f"({ctx.settings['sweep_duration_s']:g} s each after {ctx.settings['sweep_settle_s']:g} s)\n"
                 "natural frequencies f_n (blue) and f_n/2 (pink); peaks: ▼ at k·Feng = f_n (k = 1, 2, "
                 f"±{100 * SWEEP_TOLERANCE:g} %), × elsewhere", fontsize=8.5)
    path = ctx.save(fig, "fig8_rms_sweep.png")
    explained12 = [p for p in peaks if p["explained"]]
    cover = _coverage(fn, lo, hi, (1, 2), SWEEP_TOLERANCE)
    top = peaks[0] if peaks else None
    agrees = len(explained12) >= 3 and top is not None and top["explained"]
    from scipy.stats import binom

    p_chance = float(binom.sf(len(explained12) - 1, len(peaks), cover)) if peaks else 1.0
    tops = "; ".join(
        f"{p['feng_hz']:.1f} Hz ↔ {p['k']}·Feng = f{p['mode_index']} = {p['mode_hz']:.1f} Hz "
        f"({100 * p['relative_error']:+.1f} %, mesh energy {100 * frac[p['mode_index'] - 1]:.2f} %)"
        for p in peaks[:3])
    note = (f"{len(peaks)} resonance peaks (prominence ≥ 0.05 decade); {len(explained12)} lie within "
            f"±{100 * SWEEP_TOLERANCE:g} % of a natural frequency f_n (k = 1) or of f_n/2 (k = 2, the second mesh "
            f"harmonic meets f_n). Those windows cover {100 * cover:.0f} % of the log-frequency axis: by chance "
            f"{len(explained12)} or more of {len(peaks)} would be explained with probability {p_chance:.2g}. "
            f"Most prominent: {tops or 'none'}. The peaks are resonances of modes excited by the mesh stiffness "
            "variation (the parametric excitation of the transmission error); "
            f"no mode below {2 * hi:.0f} Hz (the band the first two mesh harmonics reach) stores more than "
            f"{100 * float(np.max(np.where((fn > 0) & (fn <= 2 * hi), frac, 0))):.2g} % of its strain energy in "
            "the mesh, so 'critical' cannot be read as 'mesh-dominated' here")
    if ctx.quick and not agrees:
        note += f"; quick mode: {len(feng)} speeds are too few to resolve the resonances (run without --quick)"
    st = [Statement(id="fig8.resonances", figure="Fig. 8",
                    statement="the RMS of the B1 radial force against Feng (50-600 Hz) shows multiple "
                              "(parametric) resonances at critical modes",
                    predicted_hz=None, measured_hz=top["feng_hz"] if top else None, agrees=bool(agrees),
                    predicted="peaks at k·Feng = f_n", measured=len(explained12), unit="peaks", note=note,
                    extra={"peaks": peaks, "chance_coverage": cover, "chance_probability": p_chance})]
    rows = ["| Feng of peak [Hz] | prominence [decades] | k | mode | f_n [Hz] | k·Feng / f_n − 1 | mesh energy |",
            "|---:|---:|---:|---:|---:|---:|---:|"]
    for p in sorted(peaks, key=lambda p: p["feng_hz"]):
        i = p["mode_index"] - 1
        rows.append(f"| {p['feng_hz']:.1f} | {p['prominence_decades']:.2f} | {p['k']} | {p['mode_index']} | "
                    f"{p['mode_hz']:.1f} | {100 * p['relative_error']:+.1f} % | {100 * frac[i]:.2f} % |")
    modes_text = ", ".join(f"f{i + 1} = {f:.1f}" for i, f in enumerate(fn) if 0 < f <= 2 * hi)
    body = (f"`recipes/unity.toml` swept over {len(feng)} input speeds (Feng = 18 · speed, {lo:.0f}–{hi:.0f} Hz, "
            "log-spaced), each run settled for "
            f"{ctx.settings['sweep_settle_s']:g} s (2 % damping at the lowest mode, {fn[fn > 0][0]:.0f} Hz, decays "
            f"with a time constant of {1 / (0.02 * 2 * math.pi * fn[fn > 0][0]):.3f} s), then "
            f"{ctx.settings['sweep_duration_s']:g} s kept; RMS of `b1_radial_force_n` with its mean removed. "
            f"Natural frequencies of unity.toml [Hz]: {modes_text}.\n\n" + _img(path, "Fig. 8") + "\n\n"
            + "\n".join(rows) + "\n\n" + _verdicts(st))
    return Section("fig8", "Fig. 8 — RMS radial force against mesh frequency", body, st, [path])


# ----------------------------------------------------------------------------------- Figs. 9-10
def _inner_lines(ctx, key, with_paper_l11=False):
    m = ctx.machine(key)
    th = theory(m)
    fl = ctx.fault_lines(key)
    lines = [MarkedLine(th["feng"], "Feng", "mesh"), MarkedLine(th["fc_in"], "fc", "cage"),
             MarkedLine(th["zfc_in"], "Z·fc", "ball_pass")] + plots.fault_marked_lines(fl)
    if with_paper_l11:
        p = th["z"] * (th["fi"] - th["fc_in"]) + th["fc_in"]
        lines.append(MarkedLine(p, "paper: Z(fi−fc)+fc", "other"))
    return merge_lines(lines)


def fig9_10(ctx: Context) -> Section:
    import matplotlib.pyplot as plt

    fs = ctx.fs("healthy")
    th = theory(ctx.machine("healthy"))
    feng, fi, fc, z = th["feng"], th["fi"], th["fc_in"], th["z"]
    xh = ctx.x("healthy", "b1_x_m")
    xlim = (0.0, 1.6 * feng)
    x9 = ctx.x("inner9", "b1_x_m")
    fig, _ = plots.spectrum_figure(
        [(xh, "healthy", "0.55"), (x9, "inner race waviness l = 9, 5 µm", "C0")], fs,
        lines=_inner_lines(ctx, "inner9"), xlim=xlim, channel="b1_x_m",
        title=f"Fig. 9 — B1 radial displacement b1_x_m with and without inner race waviness l = 9 = Z − 1 on B1, "
              f"18/18 at {fi:g} Hz (Feng = {feng:g} Hz)")
    p9 = ctx.save(fig, "fig9_inner_l9.png")
    fig, axes = plt.subplots(3, 1, figsize=(9.0, 10.5), constrained_layout=True)
    for ax, l, tag in zip(axes, (9, 10, 11), "abc"):
        key = f"inner{l}"
        plots.plot_spectra(ax, [(xh, "healthy", "0.55"), (ctx.x(key, "b1_x_m"), f"inner waviness l = {l}", "C0")],
                           fs, lines=_inner_lines(ctx, key, with_paper_l11=(l == 11)), xlim=xlim,
                           channel="b1_x_m",
                           title=f"Fig. 10{tag} — B1 radial displacement b1_x_m, inner race waviness l = {l} "
                                 f"(5 µm) on B1")
    p10 = ctx.save(fig, "fig10_inner_l9_l10_l11.png")

    sh = ctx.spectrum("healthy", "b1_x_m")
    st = []
    formulas = {9: ("Z(fi−fc) − fi", z * (fi - fc) - fi), 10: ("Z(fi−fc)", z * (fi - fc)),
                11: ("Z(fi−fc) + fi", z * (fi - fc) + fi)}
    for l in (9, 10, 11):
        key = f"inner{l}"
        sp = ctx.spectrum(key, "b1_x_m")
        fl = ctx.fault_lines(key)
        fd_table = sorted(set(fl["defect_hz"]["radial"]) | set(fl["defect_hz"]["axial"]))
        direction = "radial" if fl["defect_hz"]["radial"] else "axial"
        name, fd = formulas[l]
        if not (fd_table and abs(fd_table[0] - fd) < 1e-6 * fd):  # two statements of the same theory
            raise RuntimeError(f"waviness table {fd_table} and formula {name} = {fd} disagree for l = {l}")
        fig_name = "Fig. 9" if l == 9 else "Fig. 10"
        paper_formula = {9: "fd = Z(fi−fc) − fi", 10: "fd = Z(fi−fc)", 11: None}[l]
        if paper_formula:
            st.append(Statement.from_line(
                f"fig10.l{l}.fd", fig_name, f"l = {l}: defect line {paper_formula} = {fd:.2f} Hz",
                check_line(sp, fd, sh), key=True, **_um(),
                note=(f"waviness table ({direction} row, l = {'Z−1' if l == 9 else 'Z'})"
                      + ("; an axial line in linear theory, seen radially because the helical mesh loads the "
                         "bearing with combined radial, axial and moment load" if l == 10 else ""))))
        else:
            st.append(Statement.from_line(
                f"fig10.l{l}.theory", fig_name, f"l = 11 (theory, l = Z+1): defect line Z(fi−fc) + fi = {fd:.2f} Hz",
                check_line(sp, fd, sh), key=True, note="waviness table, radial row l = Z+1", **_um()))
            paper = z * (fi - fc) + fc
            cp = check_line(sp, paper, sh)
            s = Statement.from_line(
                "fig10.l11.paper", fig_name,
                f"l = 11 (paper): the defect line appears at Z(fi−fc) + fc = {paper:.2f} Hz", cp, key=True,
                explain=(f"the paper's text is wrong: no line at {paper:.2f} Hz; the waviness table (Wardle, "
                         f"Yhland) gives Z(fi−fc) + fi = {fd:.2f} Hz for l = Z+1, and that line is there "
                         "(previous row) — most likely a typo, fc for fi"), **_um())
            s.extra["present"] = cp.present
            st.append(s)
        for sign, lab in ((-1, "−"), (1, "+")):
            f0 = feng + sign * fd
            st.append(Statement.from_line(
                f"fig10.l{l}.feng{'m' if sign < 0 else 'p'}fd", fig_name,
                f"l = {l}: mesh modulation Feng {lab} fd = {f0:.2f} Hz", check_line(sp, f0, sh), **_um()))
        cf = check_line(sp, fc)
        st.append(Statement.from_line(
            f"fig10.l{l}.fc", "Fig. 10", f"l = {l}: cage frequency fc = {fc:.2f} Hz emerges with the defect", cf,
            explain=("not reproduced: inner race waviness of order l = kZ, kZ ± 1 excites lines at "
                     "kZ(fi − fc) (± fi) and their combinations with Feng and Z·fc; none falls on fc"
                     + (f" (a combination line sits at {cf.measured_hz:.2f} Hz)" if cf.snr_db >= 10 and cf.is_peak
                        else " (the energy near fc is the skirt of a nearby combination line)"
                        if cf.snr_db >= 10 else "")),
            **_um()))
        st.append(Statement.from_line(
            f"fig10.l{l}.zfc", "Fig. 10", f"l = {l}: ball passage frequency Z·fc = {th['zfc_in']:.2f} Hz",
            check_line(sp, th["zfc_in"]), **_um()))
        st.append(Statement.from_line(
            f"fig10.l{l}.feng", "Fig. 10", f"l = {l}: gear mesh frequency Feng = {feng:g} Hz",
            check_line(sp, feng), **_um()))
    body = (f"`recipes/unity.toml` at {fi:g} Hz (Feng = {feng:g} Hz) with radial inner race waviness of B1, "
            f"5 µm (Table 1), orders l = 9, 10, 11, against the healthy run; "
            f"{xh.size / fs:g} s each, {sh.bin_hz:.3g} Hz bins. The defect lines come from the waviness table "
            "(docs/model.md §5): l = Z − 1 radial at Z(fi−fc) − fi, l = Z axial at Z(fi−fc), l = Z + 1 radial at "
            "Z(fi−fc) + fi. Fig. 10c also marks the paper's Z(fi−fc) + fc.\n\n"
            + _img(p9, "Fig. 9") + "\n\n" + _img(p10, "Fig. 10") + "\n\n" + _verdicts(st))
    return Section("fig9_10", "Figs. 9–10 — inner race waviness l = 9, 10, 11", body, st, [p9, p10])


# ----------------------------------------------------------------------------------- Fig. 11
def fig11(ctx: Context) -> Section:
    import matplotlib.pyplot as plt

    fs = ctx.fs("healthy")
    th = theory(ctx.machine("healthy"))
    feng, fb, fc, zfc = th["feng"], th["fb_in"], th["fc_in"], th["zfc_in"]
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 7.6), constrained_layout=True)
    st = []
    for row, l in enumerate((2, 4)):
        key = f"ball{l}"
        fd = l * fb
        lines = merge_lines([MarkedLine(feng, "Feng", "mesh"), MarkedLine(zfc, "Z·fc", "ball_pass"),
                             MarkedLine(fd, f"{l}fb", "defect"),
                             MarkedLine(fd - fc, f"{l}fb−fc", "ball_spin"), MarkedLine(fd + fc, f"{l}fb+fc", "ball_spin"),
                             MarkedLine(feng - fd, f"Feng−{l}fb", "sideband"),
                             MarkedLine(feng + fd, f"Feng+{l}fb", "sideband")])
        for col, (ch, what) in enumerate((("b1_x_m", "radial b1_x_m"), ("b1_z_m", "axial b1_z_m"))):
            plots.plot_spectra(axes[row, col], [(ctx.x("healthy", ch), "healthy", "0.55"),
                                                (ctx.x(key, ch), f"ball waviness l = {l}, 1 µm", "C0")],
                               fs, lines=lines, xlim=(0.0, 1.8 * feng), channel=ch,
                               title=f"Fig. 11{'ab'[col]} — B1 {what}, ball waviness l = {l} on B1")
            sp, sh = ctx.spectrum(key, ch), ctx.spectrum("healthy", ch)
            d = "radial" if col == 0 else "axial"
            st.append(Statement.from_line(
                f"fig11.l{l}.{d}", "Fig. 11", f"ball waviness l = {l}: defect line fd = {l}fb = {fd:.2f} Hz ({d})",
                check_line(sp, fd, sh), key=True,
                note=("waviness table, axial row 2k·fb" if d == "axial" else
                      "radial: with the paper's eq. 5 every ball has the same waviness phase, so the radial force "
                      "is w(t) times a Z·fc-periodic function and its line sits at l·fb itself"), **_um()))
            if col == 0:
                for sign, lab in ((-1, "−"), (1, "+")):
                    f0 = feng + sign * fd
                    st.append(Statement.from_line(
                        f"fig11.l{l}.feng{'m' if sign < 0 else 'p'}fd", "Fig. 11",
                        f"ball waviness l = {l}: mesh modulation Feng {lab} {l}fb = {f0:.2f} Hz (radial)",
                        check_line(sp, f0, sh), **_um()))
                st.append(Statement.from_line(
                    f"fig11.l{l}.zfc", "Fig. 11", f"ball waviness l = {l}: ball passage frequency Z·fc = {zfc:.2f} Hz",
                    check_line(sp, zfc), **_um()))
    path = ctx.save(fig, "fig11_ball_waviness.png")
    body = (f"`recipes/unity.toml` at {th['fi']:g} Hz with ball waviness of B1, 1 µm (Table 1), orders 2 and 4, all "
            f"balls in phase (paper eq. 5), against the healthy run; radial (b1_x_m) and axial (b1_z_m) "
            f"displacement. fb = {fb:.3f} Hz is the ball spin frequency (docs/model.md §2).\n\n" + _img(path, "Fig. 11")
            + "\n\n" + _verdicts(st))
    return Section("fig11", "Fig. 11 — ball waviness l = 2 and 4", body, st, [path])


# ----------------------------------------------------------------------------------- Fig. 12
def fig12(ctx: Context) -> Section:
    cases = [(ctx.run("healthy").channels, "healthy"), (ctx.run("ball2").channels, "ball waviness l = 2 on B1")]
    have_b4 = "ball2_b4" in ctx.results
    if have_b4:
        cases.append((ctx.run("ball2_b4").channels, "ball waviness l = 2 on B4"))
    fig = plots.orbit_figure(cases, ("b1", "b4"),
                             title="Fig. 12 — orbits of the inner-ring centres of B1 (node of B1, input shaft) and "
                                   "B4 (output shaft), 18/18 at 20 Hz, with and without ball waviness (1 µm)",
                             figsize=(11.0, 5.2), window_s=ORBIT_WINDOW_S, fs_hz=ctx.fs("healthy"))
    path = ctx.save(fig, "fig12_orbits.png")

    def radius(key, b):
        ch = ctx.run(key).channels
        return math.sqrt(float(np.var(np.asarray(ch[f"{b}_x_m"], float)) + np.var(np.asarray(ch[f"{b}_y_m"], float))))

    st = []
    r1h, r1w = radius("healthy", "b1"), radius("ball2", "b1")
    st.append(Statement(id="fig12.b1", figure="Fig. 12", statement="B1 orbit is larger with ball waviness (on B1)",
                        predicted_hz=None, measured_hz=None, agrees=r1w >= ORBIT_GROWTH * r1h,
                        predicted=f"ratio ≥ {ORBIT_GROWTH:g}", measured=r1w / r1h, unit="ratio", key=True,
                        note=f"RMS orbit radius sqrt(var x + var y): {r1h * UM:.3g} → {r1w * UM:.3g} µm "
                             f"({r1w / r1h:.3g}x)"))
    r4h, r4w = radius("healthy", "b4"), radius("ball2", "b4")
    st.append(Statement(
        id="fig12.b4_from_b1", figure="Fig. 12", statement="B4 orbit is larger with ball waviness (on B1 only)",
        predicted_hz=None, measured_hz=None, agrees=r4w >= ORBIT_GROWTH * r4h, predicted=f"ratio ≥ {ORBIT_GROWTH:g}",
        measured=r4w / r4h, unit="ratio",
        note=(f"{r4h * UM:.3g} → {r4w * UM:.3g} µm ({r4w / r4h:.3g}x)"
              + ("" if r4w >= ORBIT_GROWTH * r4h else
                 "; waviness on B1 barely reaches B4, on the other shaft, through the mesh. The paper does not say "
                 "which bearings carry the ball waviness; with the waviness on B4 itself its orbit grows (next row)"))))
    if have_b4:
        r4b = radius("ball2_b4", "b4")
        st.append(Statement(id="fig12.b4", figure="Fig. 12", statement="B4 orbit is larger with ball waviness (on B4)",
                            predicted_hz=None, measured_hz=None, agrees=r4b >= ORBIT_GROWTH * r4h,
                            predicted=f"ratio ≥ {ORBIT_GROWTH:g}", measured=r4b / r4h, unit="ratio",
                            note=f"{r4h * UM:.3g} → {r4b * UM:.3g} µm ({r4b / r4h:.3g}x)"))
    body = (f"x–y motion of the inner-ring centres (static offset removed, given in the legend; the first "
            f"{ORBIT_WINDOW_S:g} s drawn, the RMS radius over the whole record) of B1 and B4, "
            "healthy and with ball waviness l = 2 (1 µm) on B1 and, separately, on B4.\n\n" + _img(path, "Fig. 12")
            + "\n\n" + _verdicts(st))
    return Section("fig12", "Fig. 12 — orbits with and without ball waviness", body, st, [path])


SECTIONS = (table2, fig5, fig6, fig7, fig8, fig9_10, fig11, fig12)
