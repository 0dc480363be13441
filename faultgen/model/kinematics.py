"""Characteristic frequencies of the transmission, from its kinematics only.

Shaft speeds follow from the tooth numbers (the output shaft turns the other
way), bearing frequencies from rolling without slip at the nominal contact
angle (Harris & Kotzalas; docs/model.md §2), waviness lines from the classical
waviness table (Wardle 1988, Yhland 1992; docs/model.md §5).

:func:`machine_frequencies` depends on the machine and the operating speed,
never on the fault; :func:`machine_metadata` gives them at the speed a user reads for
the run (``operating.speed_reading_error_fraction``: what feature extraction reads) and
at the speed simulated.
:func:`fault_lines` gives the lines the *active* fault is expected to excite,
for plots and reports only.
"""
from __future__ import annotations

import math

from ..errors import InputError
from ..recipe import Recipe, shaft_speed_ratios
from . import bearing as brg
from .waviness import waviness_lines_hz

__all__ = ["machine_frequencies", "machine_metadata", "fault_lines", "bearing_geometry", "shaft_speeds_hz"]


def bearing_geometry(recipe: Recipe, name: str) -> brg.BearingGeometry:
    """The :class:`~faultgen.model.bearing.BearingGeometry` of the recipe's bearing ``name``."""
    b = recipe.section("bearings")[name]
    return brg.BearingGeometry(
        ball_count=int(b["ball_count"]), ball_diameter_m=b["ball_diameter_m"],
        pitch_diameter_m=b["pitch_diameter_m"], inner_groove_radius_m=b["inner_groove_radius_m"],
        outer_groove_radius_m=b["outer_groove_radius_m"],
        contact_angle_rad=math.radians(b["contact_angle_deg"]))


def shaft_speeds_hz(recipe: Recipe, input_speed_hz: float | None = None) -> dict[str, float]:
    """Signed speed of every shaft, Hz, by name (through the meshes: f_gear = −f_pinion z1/z2).

    ``input_speed_hz`` overrides ``operating.input_speed_hz`` (Hz).
    """
    f_in = recipe["operating.input_speed_hz"] if input_speed_hz is None else float(input_speed_hz)
    return {name: ratio * f_in for name, ratio in shaft_speed_ratios(recipe).items()}


def machine_frequencies(recipe: Recipe, input_speed_hz: float | None = None) -> dict:
    """Characteristic frequencies of the machine at an operating speed.

    Parameters
    ----------
    recipe : Recipe
        Only the components and ``operating.input_speed_hz`` / ``input_shaft`` are read.
    input_speed_hz : float, optional
        Overrides ``operating.input_speed_hz`` (e.g. for external signals).

    Returns
    -------
    dict
        The JSON shape of ``faultgen frequencies --json`` (README.md, "A tour"):
        ``input_shaft`` (its name), ``sensors`` (sensor name → its bearing), ``shafts_hz`` (signed speed of every shaft by name), ``input_shaft_hz``
        and ``output_shaft_hz`` (magnitudes: the input shaft and the shaft
        driven by the first mesh; null without a mesh), ``mesh_hz`` (Feng =
        z1 f_pinion; null without a mesh), ``teeth``, and per bearing ``shaft``,
        ``shaft_hz``, ``cage_hz``, ``ball_spin_hz``, ``ball_pass_outer_hz``,
        ``ball_pass_inner_hz`` (Hz), ``ball_count``, ``designation`` and the
        geometry (``ball_diameter_m``, ``pitch_diameter_m``,
        ``contact_angle_deg``).
    """
    if input_speed_hz is not None:
        input_speed_hz = float(input_speed_hz)
        if not (math.isfinite(input_speed_hz) and input_speed_hz > 0):
            raise InputError(f"input_speed_hz = {input_speed_hz!r}: allowed a finite number > 0 (Hz)")
    speeds = shaft_speeds_hz(recipe, input_speed_hz)
    inp = recipe["operating.input_shaft"]
    bearings = {}
    for name, b in recipe.section("bearings").items():
        geometry = bearing_geometry(recipe, name)
        entry = brg.bearing_frequencies(geometry, speeds[b["shaft"]])
        entry["ball_count"] = geometry.ball_count
        entry["shaft"] = b["shaft"]
        entry["designation"] = b["designation"]
        for key in ("ball_diameter_m", "pitch_diameter_m", "contact_angle_deg"):
            entry[key] = float(b[key])
        bearings[name] = entry
    meshes = recipe.section("meshes")
    mesh = next(iter(meshes.values()), None)
    return {
        "input_shaft": inp,
        "sensors": {name: sn["bearing"] for name, sn in recipe.section("sensors").items()},
        "shafts_hz": {k: float(v) for k, v in speeds.items()},
        "input_shaft_hz": float(abs(speeds[inp])),
        "output_shaft_hz": float(abs(speeds[mesh["gear_shaft"]])) if mesh else None,
        "mesh_hz": float(mesh["teeth"][0] * abs(speeds[mesh["pinion_shaft"]])) if mesh else None,
        "teeth": [int(z) for z in mesh["teeth"]] if mesh else None,
        "bearings": bearings,
    }


def machine_metadata(recipe: Recipe) -> dict:
    """The kinematics of a simulated run's metadata: ``machine`` at the speed a user reads for
    the run, ``machine_simulated`` at the speed simulated (:func:`machine_frequencies`, Hz).

    A real record's speed comes from a tachometer, a nameplate or a value noted by hand
    (CWRU: "noted by hand", 1797-1720 rpm per motor load [1]_), so the kinematics a
    diagnosis searches its lines at are off by a fraction of a percent; a line search
    trained only on exact speeds never meets a line off its nominal place by that
    fraction. The speed read is ``operating.input_speed_hz x (1 + e)``,
    ``e = operating.speed_reading_error_fraction`` (default 0: exact, and then both are one
    dict); sampling ``e`` in +-0.5 % is the domain randomisation of [2]_. Only the
    frequencies given to the features change; the dynamics run at ``input_speed_hz``.

    Returns
    -------
    dict
        ``{"machine": ..., "machine_simulated": ...}``: ``Signals.metadata["machine"]`` is what
        the features read (as a real record's speed is what its user knows),
        ``["machine_simulated"]`` the theory a plot of the simulated spectrum marks.

    References
    ----------
    .. [1] Case Western Reserve University Bearing Data Center, apparatus and procedures
       page: speed and horsepower "noted by hand", 1797-1720 rpm for 0-3 hp (checked
       against the page: the project's notes on localized defects, section 4.1, tag [V]).
    .. [2] The project's notes on localized defects (shared LOCALIZED.md): section 6,
       "Randomise what the rig leaves open", speed error +-0.5 % (an engineering estimate,
       tag [E]).
    """
    simulated = machine_frequencies(recipe)
    e = float(recipe["operating.speed_reading_error_fraction"])
    read = simulated if e == 0.0 else machine_frequencies(recipe, recipe["operating.input_speed_hz"] * (1.0 + e))
    return {"machine": read, "machine_simulated": simulated}


def fault_lines(recipe: Recipe) -> dict:
    """Lines the recipe's fault is expected to excite (theory, for plots and reports).

    Returns
    -------
    dict
        ``{"type", "bearing", "order", "defect_hz": {"radial": [...], "axial": [...]},
        "mesh_sidebands_hz": [...]}``: the waviness-table lines fd of the faulty
        bearing and Feng ± fd. Empty lists for a healthy machine or an order that
        excites nothing.
    """
    kind = recipe["fault.type"]
    out = {"type": kind, "bearing": recipe["fault.bearing"], "order": recipe["fault.order"],
           "defect_hz": {"radial": [], "axial": []}, "mesh_sidebands_hz": []}
    if kind == "none":
        return out
    m = machine_frequencies(recipe)
    b = m["bearings"][recipe["fault.bearing"]]
    lines = waviness_lines_hz(kind, recipe["fault.order"], b["ball_count"], b["shaft_hz"], b["cage_hz"],
                              b["ball_spin_hz"], max_k=1)
    out["defect_hz"] = {k: [float(v) for v in lines[k]] for k in ("radial", "axial")}
    fd = sorted(set(out["defect_hz"]["radial"]) | set(out["defect_hz"]["axial"]))
    if m["mesh_hz"]:
        out["mesh_sidebands_hz"] = sorted({abs(m["mesh_hz"] + s * f) for f in fd for s in (-1, 1)})
    return out
