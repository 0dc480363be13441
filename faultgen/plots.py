"""Figures of one run and the building blocks of the paper-reproduction report.

Figures are :class:`matplotlib.figure.Figure` objects with the Agg canvas attached
(:func:`subplots`): no display is needed or opened, pyplot's figure manager is not
used and matplotlib's global backend is never set, so importing this module leaves
an interactive session's backend alone (matplotlib is imported with this module, not
with ``import faultgen``).
Spectra are the one-sided Hann amplitude spectra of
:func:`faultgen.features.spectra.amplitude_spectrum` (peak scaling: a sinusoid
``a cos 2πft`` reads ``a``), drawn on a logarithmic amplitude axis, with the
characteristic lines of the machine (kinematics, docs/model.md §2) and of the
active fault (waviness table, docs/model.md §5) marked as vertical lines. The
marked lines come from theory (``Signals.metadata["machine_simulated"]``, the
kinematics at the simulated speed, else ``["machine"]``, and ``["fault_lines"]``),
never from the spectrum itself.

Displacement channels are plotted in µm and forces in N; the time axes in s
or ms, frequency axes in Hz.

The radial displacement shown is ``b1_x_m``: the x axis of the global frame is
the direction of the line of centres of the gear pair (the wheel lies along +x
of the pinion for ``gear.centre_line_angle_deg = 0``), which is where the mesh
force acts.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import matplotlib.transforms as mtransforms
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .features.spectra import AmplitudeSpectrum, amplitude_spectrum
from .signals import simulated_machine

__all__ = [
    "MarkedLine",
    "LINE_COLOURS",
    "subplots",
    "characteristic_lines",
    "fault_marked_lines",
    "merge_lines",
    "mark_lines",
    "plot_spectrum",
    "plot_spectra",
    "spectrum_figure",
    "time_figure",
    "orbit_figure",
    "save_figure",
    "run_figures",
    "RUN_FIGURE_NAMES",
]

#: Colour of each kind of marked line.
LINE_COLOURS = {
    "mesh": "tab:red",
    "shaft": "tab:gray",
    "cage": "tab:green",
    "ball_pass": "tab:orange",
    "ball_spin": "tab:brown",
    "defect": "tab:purple",
    "sideband": "tab:pink",
    "mode": "tab:blue",
    "other": "black",
}

#: File names written by :func:`run_figures`, in order.
RUN_FIGURE_NAMES = ("spectrum_b1_x.png", "spectrum_b1_x_0-35hz.png", "time_b1_x.png", "orbits_b1_b4.png")


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=(9.0, 4.2), dpi: float | None = None, squeeze: bool = True,
             **kwargs):
    """A new figure with a grid of axes, like ``pyplot.subplots`` but without pyplot.

    The figure is a :class:`matplotlib.figure.Figure` on a ``FigureCanvasAgg`` with
    constrained layout; pyplot's state and the global backend are not touched.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes.
    figsize : (float, float)
        Width and height, inches.
    dpi : float, optional
        Dots per inch of the figure, default ``rcParams["figure.dpi"]``
        (:func:`save_figure` sets the file's).
    squeeze : bool
        As ``Figure.subplots``: drop length-1 dimensions of the axes array.
    **kwargs
        Passed to ``Figure.subplots`` (``sharex``, ``sharey``, ``subplot_kw``, ...).

    Returns
    -------
    (Figure, Axes or ndarray of Axes)
    """
    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze, **kwargs)


_UNIT_SCALE = {"m": (1e6, "µm"), "m_s2": (1.0, "m/s²"), "n": (1.0, "N")}


@dataclass(frozen=True)
class MarkedLine:
    """A theoretical line to mark on a spectrum.

    Attributes
    ----------
    frequency_hz : float
        Where the line is expected, Hz.
    label : str
        Short text drawn beside it (e.g. ``"Feng"``, ``"Z·fc in"``).
    kind : str
        A key of :data:`LINE_COLOURS` (sets its colour).
    """

    frequency_hz: float
    label: str
    kind: str = "other"


def characteristic_lines(machine: Mapping, *, mesh_harmonics: int = 2, ball_pass_harmonics: int = 1,
                         cage_harmonics: int = 1, shafts: bool = False) -> list[MarkedLine]:
    """Lines of the healthy machine from its kinematics (``Signals.metadata["machine"]``).

    Parameters
    ----------
    machine : mapping
        As :func:`faultgen.model.kinematics.machine_frequencies` returns: ``mesh_hz``,
        ``input_shaft_hz``, ``output_shaft_hz`` and ``bearings`` with ``cage_hz`` and
        ``ball_pass_outer_hz`` (= Z fc) per bearing, Hz.
    mesh_harmonics : int
        Feng, 2 Feng, ... up to this multiple.
    ball_pass_harmonics, cage_harmonics : int
        Harmonics of Z·fc and of fc of each shaft.
    shafts : bool
        Also mark the two shaft speeds.

    Returns
    -------
    list of MarkedLine
        Lines of the input shaft (bearing B1) are suffixed ``in``, of the output shaft
        (B3) ``out``. Equal lines are merged (:func:`merge_lines`), e.g. in the
        unity-ratio case where both shafts share fc.
    """
    if not machine:
        return []
    lines = []
    feng = float(machine.get("mesh_hz", 0.0))
    for k in range(1, mesh_harmonics + 1):
        if feng > 0:
            lines.append(MarkedLine(k * feng, "Feng" if k == 1 else f"{k}Feng", "mesh"))
    bearings = machine.get("bearings", {})
    for name, suffix in (("B1", "in"), ("B3", "out")):
        b = bearings.get(name)
        if not b:
            continue
        fc = abs(float(b["cage_hz"]))
        zfc = abs(float(b["ball_pass_outer_hz"]))
        for k in range(1, cage_harmonics + 1):
            lines.append(MarkedLine(k * fc, f"fc {suffix}" if k == 1 else f"{k}fc {suffix}", "cage"))
        for k in range(1, ball_pass_harmonics + 1):
            lines.append(MarkedLine(k * zfc, f"Z·fc {suffix}" if k == 1 else f"{k}Z·fc {suffix}", "ball_pass"))
    if shafts:
        for key, suffix in (("input_shaft_hz", "in"), ("output_shaft_hz", "out")):
            if machine.get(key):
                lines.append(MarkedLine(abs(float(machine[key])), f"f {suffix}", "shaft"))
    return merge_lines(lines)


def fault_marked_lines(fault_lines: Mapping | None) -> list[MarkedLine]:
    """Lines of the active fault (``Signals.metadata["fault_lines"]``): fd and Feng ± fd.

    Radial defect lines are labelled ``fd``, axial ones ``fd ax`` (one line may be
    both); the mesh sidebands ``Feng±fd``. Empty for a healthy run.
    """
    if not fault_lines or fault_lines.get("type", "none") == "none":
        return []
    defect = fault_lines.get("defect_hz", {})
    lines = [MarkedLine(float(f), "fd", "defect") for f in defect.get("radial", [])]
    lines += [MarkedLine(float(f), "fd ax", "defect") for f in defect.get("axial", [])]
    lines += [MarkedLine(float(f), "Feng±fd", "sideband") for f in fault_lines.get("mesh_sidebands_hz", [])]
    return merge_lines(lines)


def merge_lines(lines: Iterable[MarkedLine], rel_tol: float = 1e-6) -> list[MarkedLine]:
    """Merge lines at the same frequency (relative difference < ``rel_tol``) into one.

    The labels are joined with ``", "`` (identical labels once); the first line's kind
    is kept. The result is sorted by frequency.
    """
    out: list[MarkedLine] = []
    for line in sorted(lines, key=lambda l: l.frequency_hz):
        if out and abs(line.frequency_hz - out[-1].frequency_hz) <= rel_tol * max(abs(line.frequency_hz), 1e-300):
            prev = out[-1]
            if line.label not in prev.label.split(", "):
                out[-1] = MarkedLine(prev.frequency_hz, f"{prev.label}, {line.label}", prev.kind)
            continue
        out.append(line)
    return out


def mark_lines(ax, lines: Iterable[MarkedLine], *, labels: bool = True, fontsize: float = 6.5,
               linewidth: float = 0.8, alpha: float = 0.55) -> int:
    """Draw theoretical lines as dashed verticals with rotated labels along the top.

    Only lines inside the current x limits are drawn (set the limits first).

    Parameters
    ----------
    ax : matplotlib Axes
    lines : iterable of MarkedLine
    labels : bool
        Write each line's label (rotated 90°, just below the top of the axes).

    Returns
    -------
    int
        Number of lines drawn.
    """
    lo, hi = sorted(ax.get_xlim())
    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    n = 0
    for line in lines:
        f = line.frequency_hz
        if not (lo <= f <= hi) or not math.isfinite(f):
            continue
        colour = LINE_COLOURS.get(line.kind, "black")
        ax.axvline(f, color=colour, linestyle="--", linewidth=linewidth, alpha=alpha, zorder=1)
        if labels and line.label:
            ax.text(f, 0.985, f" {line.label} {f:.4g}", transform=trans, rotation=90, va="top", ha="right",
                    fontsize=fontsize, color=colour, clip_on=True)
        n += 1
    return n


def _channel_unit(channel: str | None) -> tuple[float, str]:
    if channel:
        for suffix, (scale, unit) in _UNIT_SCALE.items():
            if channel.endswith("_" + suffix):
                return scale, unit
    return 1.0, ""


def plot_spectrum(ax, x, fs_hz: float, *, label: str | None = None, scale: float = 1.0, xlim=None,
                  color=None, linewidth: float = 0.7, spectrum: AmplitudeSpectrum | None = None,
                  autoscale: bool = True) -> AmplitudeSpectrum:
    """Draw the Hann amplitude spectrum of ``x`` (times ``scale``) on a log axis.

    Parameters
    ----------
    ax : matplotlib Axes
    x : array_like
        Signal (its mean is removed by the spectrum).
    fs_hz : float
        Sampling rate, Hz.
    scale : float
        Factor applied to the amplitudes (e.g. 1e6 for m → µm).
    xlim : (float, float), optional
        Frequency range, Hz; the amplitude axis is fitted to the data inside it.
    spectrum : AmplitudeSpectrum, optional
        A spectrum already computed for ``x``.

    Returns
    -------
    AmplitudeSpectrum
        The spectrum (unscaled).
    """
    sp = spectrum if spectrum is not None else amplitude_spectrum(x, fs_hz)
    f = sp.frequency_hz
    lo, hi = xlim if xlim is not None else (0.0, f[-1])
    sel = (f >= lo) & (f <= hi)
    amp = sp.amplitude[sel] * scale
    tiny = np.finfo(float).tiny
    ax.semilogy(f[sel], np.maximum(amp, tiny), label=label, color=color, linewidth=linewidth)
    ax.set_xlim(lo, hi)
    if autoscale and np.any(amp > 0):
        pos = amp[amp > 0]
        top, bottom = float(pos.max()), float(np.percentile(pos, 1))
        prev = getattr(ax, "_faultgen_amplitude_range", None)  # other traces on the same axes
        if prev is not None:
            bottom, top = min(bottom, prev[0]), max(top, prev[1])
        ax._faultgen_amplitude_range = (bottom, top)
        bottom = max(bottom, top * 1e-9)
        ax.set_ylim(bottom / 2, top * 30)  # room above the top peak for the line labels
    ax.set_xlabel("frequency [Hz]")
    ax.grid(True, which="major", alpha=0.3)
    return sp


def plot_spectra(ax, traces: Sequence[tuple], fs_hz: float, *, lines: Iterable[MarkedLine] = (),
                 xlim=None, channel: str | None = None, title: str = "", ylabel: str | None = None,
                 legend_loc: str = "lower right") -> list[AmplitudeSpectrum]:
    """Overlay the spectra of several signals on ``ax`` and mark theoretical lines.

    Parameters
    ----------
    ax : matplotlib Axes
    traces : sequence of (x, label) or (x, label, colour)
        Signals of one channel (e.g. healthy and faulty runs) at ``fs_hz``; drawn in
        order (later traces on top). ``label`` may be None.
    fs_hz : float
        Sampling rate, Hz.
    lines : iterable of MarkedLine
        Theoretical lines to mark (:func:`mark_lines`).
    xlim : (float, float), optional
        Frequency range, Hz.
    channel : str, optional
        Channel name; sets the unit (``_m`` → µm, ``_n`` → N).

    Returns
    -------
    list of AmplitudeSpectrum
        One per trace (unscaled).
    """
    scale, unit = _channel_unit(channel)
    spectra = []
    for i, trace in enumerate(traces):
        x, label = trace[0], trace[1]
        colour = trace[2] if len(trace) > 2 else f"C{i}"
        spectra.append(plot_spectrum(ax, x, fs_hz, label=label, scale=scale, xlim=xlim, color=colour,
                                     linewidth=0.7 if i == 0 else 0.6))
    mark_lines(ax, lines)
    ax.set_ylabel(ylabel or (f"amplitude [{unit}]" if unit else "amplitude"))
    if title:
        ax.set_title(title, fontsize=8.5)
    if any(t[1] for t in traces):
        ax.legend(loc=legend_loc, fontsize=7, framealpha=0.85)
    return spectra


def spectrum_figure(traces: Sequence[tuple], fs_hz: float, *, lines: Iterable[MarkedLine] = (),
                    title: str = "", xlim=None, channel: str | None = None, ylabel: str | None = None,
                    figsize=(9.0, 4.2)):
    """A figure with one spectrum axes (:func:`plot_spectra`): traces overlaid, lines marked.

    Returns
    -------
    (Figure, list of AmplitudeSpectrum)
    """
    fig, ax = subplots(figsize=figsize)
    spectra = plot_spectra(ax, traces, fs_hz, lines=lines, xlim=xlim, channel=channel, title=title,
                           ylabel=ylabel)
    return fig, spectra


def time_figure(x, fs_hz: float, windows_s: Sequence[float], *, channel: str | None = None,
                title: str = "", start_s: float = 0.0, figsize=(9.0, 5.0)):
    """The time signal in stacked panels, one per window length (the mean removed).

    Parameters
    ----------
    x : array_like
        Signal.
    fs_hz : float
        Sampling rate, Hz.
    windows_s : sequence of float
        Window lengths, s (each clipped to the record).
    channel : str, optional
        Channel name (sets the unit); the removed mean is given in the legend.
    start_s : float
        Start of every window, s from the beginning of the record.

    Returns
    -------
    Figure
    """
    x = np.asarray(x, dtype=float)
    scale, unit = _channel_unit(channel)
    mean = float(np.mean(x)) if x.size else 0.0
    n0 = min(int(round(start_s * fs_hz)), max(len(x) - 2, 0))
    fig, axes = subplots(len(windows_s), 1, figsize=figsize, squeeze=False)
    for ax, w in zip(axes[:, 0], windows_s):
        n = max(2, min(len(x) - n0, int(round(w * fs_hz))))
        t = (n0 + np.arange(n)) / fs_hz
        ms = t[-1] - t[0] < 0.2
        ax.plot(t * (1e3 if ms else 1.0), (x[n0:n0 + n] - mean) * scale, linewidth=0.7,
                label=f"mean {mean * scale:.4g} {unit} removed")
        ax.set_xlabel("time [ms]" if ms else "time [s]")
        ax.set_ylabel(f"{channel or 'signal'} [{unit}]" if unit else (channel or "signal"))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    if title:
        axes[0, 0].set_title(title, fontsize=9)
    return fig


def orbit_figure(cases: Sequence[tuple], bearings: Sequence[str] = ("b1", "b4"), *, title: str = "",
                 figsize=(9.0, 4.4), window_s: float | None = None, fs_hz: float | None = None):
    """Orbits of inner-ring centres: x–y of each bearing, static offset removed.

    Parameters
    ----------
    cases : sequence of (channels, label)
        ``channels`` maps names to arrays and must hold ``<b>_x_m`` and ``<b>_y_m``
        for every bearing (e.g. ``Signals.channels``).
    bearings : sequence of str
        Bearing prefixes, one panel each.
    window_s, fs_hz : float, optional
        Draw only the first ``window_s`` seconds (sampled at ``fs_hz``) so that the
        orbit's shape stays visible; the offset and RMS radius use the whole record.

    Returns
    -------
    Figure
        One panel per bearing, µm, equal aspect; the legend gives each case's static
        offset (the mean, which is removed) and RMS orbit radius
        ``sqrt(var x + var y)``.
    """
    fig, axes = subplots(1, len(bearings), figsize=figsize, squeeze=False)
    n_draw = int(round(window_s * fs_hz)) if window_s and fs_hz else None
    for ax, b in zip(axes[0], bearings):
        artists = []
        # later cases (usually the larger, faulty orbits) are drawn first so that they do not hide the others
        for i, (channels, label) in reversed(list(enumerate(cases))):
            x = np.asarray(channels[f"{b}_x_m"], dtype=float)
            y = np.asarray(channels[f"{b}_y_m"], dtype=float)
            mx, my = float(np.mean(x)), float(np.mean(y))
            r = math.sqrt(float(np.var(x) + np.var(y)))
            (line,) = ax.plot((x[:n_draw] - mx) * 1e6, (y[:n_draw] - my) * 1e6, linewidth=0.6, color=f"C{i}",
                              alpha=0.85, label=f"{label}: RMS radius {r * 1e6:.3g} µm\n  (offset {mx * 1e6:.2f}, "
                                                f"{my * 1e6:.2f} µm)")
            artists.append(line)
        artists.reverse()
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{b.upper()} x − mean [µm]")
        ax.set_ylabel(f"{b.upper()} y − mean [µm]")
        ax.set_title(f"bearing {b.upper()}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(handles=artists, loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=6.5, framealpha=0.8)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def save_figure(fig, path: str | Path, dpi: int = 100) -> Path:
    """Write ``fig`` as PNG and close it. Returns the path.

    A figure of :func:`subplots` needs no closing (it is freed with its last
    reference); one made with pyplot is closed through pyplot, if the caller
    imported it (this module never does).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)
    return path


def _describe(meta: Mapping) -> str:
    sc = meta.get("scenario") or {}
    machine = simulated_machine(meta)
    teeth = machine.get("teeth")
    parts = []
    if teeth:
        parts.append(f"{teeth[0]}/{teeth[1]}")
    if sc.get("input_speed_hz") is not None:
        parts.append(f"{sc['input_speed_hz']:g} Hz")
    kind = sc.get("fault_type")
    if kind and kind != "none":
        parts.append(f"{kind} waviness l={sc.get('fault_order')} on {sc.get('fault_bearing')}, "
                     f"{1e6 * float(sc.get('fault_amplitude_m', 0.0)):.3g} µm")
    elif kind == "none":
        parts.append("healthy")
    model = (meta.get("recipe") or {}).get("simulation", {}).get("bearing_model")
    if model:
        parts.append(f"{model} bearings")
    return ", ".join(parts)


#: File names written by :func:`rig_figures` for a sensor channel ``<ch>``, in order.
RIG_FIGURE_NAMES = ("time_{ch}.png", "envelope_{ch}.png", "spectrum_{ch}.png")


def _bearing_lines(machine: Mapping, bearing: str) -> list[MarkedLine]:
    """Shaft speed, FTF, BPFO, BPFI, 2 BSF of one bearing and their second harmonics."""
    b = (machine.get("bearings") or {}).get(bearing) or {}
    out = []
    for key, label, kind in (("shaft_hz", "fr", "shaft"), ("cage_hz", "FTF", "cage"),
                             ("ball_pass_outer_hz", "BPFO", "ball_pass"), ("ball_pass_inner_hz", "BPFI", "defect"),
                             ("ball_spin_hz", "2BSF", "ball_spin")):
        if key in b:
            f = abs(float(b[key])) * (2.0 if label == "2BSF" else 1.0)
            out.append(MarkedLine(f, label, kind))
            if label in ("BPFO", "BPFI", "2BSF"):
                out.append(MarkedLine(2 * f, "4BSF" if label == "2BSF" else f"2{label}", kind))
    return out


def rig_figures(signals, out_dir: str | Path, channel: str | None = None) -> list[Path]:
    """The figures of a run of a rig with an accelerometer, written as PNG into ``out_dir``.

    1. ``time_<ch>.png``: the sensor channel over 5 ball passes of the outer race and
       over 0.5 s (the impacts of a localized defect);
    2. ``envelope_<ch>.png``: the amplitude spectrum of its Hilbert envelope in the band
       1 kHz – 0.45 fs (Butterworth band-pass, zero phase), 0–600 Hz, with the shaft speed,
       FTF, BPFO, BPFI, 2 BSF (and their second harmonics) of the sensor's bearing marked:
       the envelope analysis of Randall & Antoni (2011, MSSP 25);
    3. ``spectrum_<ch>.png``: the channel's amplitude spectrum up to the band limit (the
       structural resonances the impacts excite).

    ``channel`` defaults to the run's first sensor channel (``*_acc_g`` / ``*_acc_m_s2``).
    """
    import scipy.signal

    from .features.lines import bearing_of_channel

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meta = signals.metadata or {}
    machine = simulated_machine(meta)
    fs = float(signals.fs_hz)
    if channel is None:
        sensors = [c for c in signals.channels if c.endswith(("_acc_g", "_acc_m_s2"))]
        channel = sensors[0] if sensors else next(c for c in signals.channels if c.endswith("_ay_m_s2"))
    x = np.asarray(signals.channels[channel], dtype=float)
    bearing = bearing_of_channel(channel, machine)
    lines = merge_lines(_bearing_lines(machine, bearing)) if bearing else []
    sc = meta.get("scenario") or {}
    what = (f"{sc.get('fault_type', '?')} {sc.get('fault_kind', '')} on {sc.get('fault_bearing', '?')}, "
            f"{1e3 * float(sc.get('fault_size_m') or 0.0):.3g} mm, {sc.get('input_speed_hz', 0):.4g} Hz").strip()
    names = [n.format(ch=channel) for n in RIG_FIGURE_NAMES]
    written = []
    bpfo = next((ln.frequency_hz for ln in lines if ln.label == "BPFO"), 100.0)
    fig = time_figure(x, fs, [5.0 / bpfo, min(0.5, signals.n_samples / fs)], channel=channel,
                      title=f"{channel}: 5 outer-race ball passes and 0.5 s\n{what}")
    written.append(save_figure(fig, out / names[0]))
    sos = scipy.signal.butter(4, [1000.0, 0.45 * fs], btype="band", fs=fs, output="sos")
    env = np.abs(scipy.signal.hilbert(scipy.signal.sosfiltfilt(sos, x)))
    fig, _ = spectrum_figure([(env - env.mean(), None)], fs, lines=lines, xlim=(0.0, 600.0), channel=channel,
                             title=f"Envelope spectrum of {channel} (band 1 kHz – {0.45 * fs / 1e3:.3g} kHz), "
                                   f"lines of bearing {bearing}\n{what}")
    written.append(save_figure(fig, out / names[1]))
    band = (meta.get("solver") or {}).get("band_limit_hz") or 0.4 * fs
    fig, _ = spectrum_figure([(x, None)], fs, xlim=(0.0, band), channel=channel,
                             title=f"Amplitude spectrum of {channel} to the band limit {band / 1e3:.3g} kHz\n{what}")
    written.append(save_figure(fig, out / names[2]))
    return written


def run_figures(signals, out_dir: str | Path) -> list[Path]:
    """The figures a person looks at for one run, written as PNG into ``out_dir``.

    A run without the paper's channels (``b1_x_m``), a rig with an accelerometer, gets
    :func:`rig_figures` instead.

    1. ``spectrum_b1_x.png``: amplitude spectrum of the B1 radial displacement
       ``b1_x_m`` (x = direction of the line of centres), log axis, 0 to
       ``min(2.5 Feng, band limit)``, with Feng, 2Feng, fc and Z·fc of both
       shafts and, for a faulty run, fd and Feng ± fd of the active fault marked.
    2. ``spectrum_b1_x_0-35hz.png``: its 0–35 Hz zoom (cage lines of both shafts,
       2fc, Z·fc of the output shaft, shaft speeds).
    3. ``time_b1_x.png``: ``b1_x_m`` over 3 mesh periods and over a longer window
       (three input-cage periods, at most the record).
    4. ``orbits_b1_b4.png``: x–y orbits of the B1 and B4 inner-ring centres
       over the first second, static offset removed (given in the legend).

    Parameters
    ----------
    signals : Signals
        A run (needs ``b1_x_m``, ``b1_y_m``, ``b4_x_m``, ``b4_y_m``); the marked
        lines come from its ``metadata["machine_simulated"]`` (else ``["machine"]``) and ``["fault_lines"]`` (none
        are marked when the metadata lacks them).
    out_dir : str or Path
        Created when missing.

    Returns
    -------
    list of Path
        The files written, in the order above.
    """
    if "b1_x_m" not in signals.channels:
        return rig_figures(signals, out_dir)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meta = signals.metadata or {}
    machine = simulated_machine(meta)
    fault = meta.get("fault_lines") or {}
    fs = float(signals.fs_hz)
    x = np.asarray(signals.channels["b1_x_m"], dtype=float)
    what = _describe(meta)
    feng = float(machine.get("mesh_hz", 0.0)) or None
    band = (meta.get("solver") or {}).get("band_limit_hz") or 0.4 * fs
    fmax = min(2.5 * feng, band) if feng else band
    lines = characteristic_lines(machine) + fault_marked_lines(fault)
    written = []

    sp = amplitude_spectrum(x, fs)
    fig, _ = spectrum_figure([(x, None)], fs, lines=merge_lines(lines), xlim=(0.0, fmax), channel="b1_x_m",
                             title=f"B1 radial displacement b1_x_m (x = line of centres), Hann amplitude spectrum, "
                                   f"{sp.bin_hz:.3g} Hz bins\n{what}")
    written.append(save_figure(fig, out / RUN_FIGURE_NAMES[0]))

    zoom = characteristic_lines(machine, mesh_harmonics=0, cage_harmonics=2, ball_pass_harmonics=2, shafts=True)
    fig, _ = spectrum_figure([(x, None)], fs, lines=merge_lines(zoom + fault_marked_lines(fault)),
                             xlim=(0.0, min(35.0, 0.5 * fs)), channel="b1_x_m",
                             title=f"B1 radial displacement b1_x_m, 0–35 Hz (cage lines of both shafts), "
                                   f"{sp.bin_hz:.3g} Hz bins\n{what}")
    written.append(save_figure(fig, out / RUN_FIGURE_NAMES[1]))

    short = 3.0 / feng if feng else 0.05
    fc_in = abs(float(machine.get("bearings", {}).get("B1", {}).get("cage_hz", 0.0)))
    long_ = 3.0 / fc_in if fc_in > 0 else 1.0
    fig = time_figure(x, fs, [short, min(long_, signals.n_samples / fs)], channel="b1_x_m",
                      title=f"B1 radial displacement b1_x_m (x = line of centres): 3 mesh periods and 3 input-cage "
                            f"periods\n{what}")
    written.append(save_figure(fig, out / RUN_FIGURE_NAMES[2]))

    fig = orbit_figure([(signals.channels, "this run")], ("b1", "b4"), window_s=1.0, fs_hz=fs,
                       title=f"Orbits of the inner-ring centres of B1 (input shaft) and B4 (output shaft)\n{what}",
                       figsize=(9.0, 5.2))
    written.append(save_figure(fig, out / RUN_FIGURE_NAMES[3]))
    return written
