"""Characteristic frequencies of the transmission, from its kinematics only.

Shaft speeds follow from the tooth numbers (the output shaft turns the other
way), bearing frequencies from rolling without slip at the nominal contact
angle (Harris & Kotzalas; docs/model.md §2), waviness lines from the classical
waviness table (Wardle 1988, Yhland 1992; docs/model.md §5).

:func:`machine_frequencies` depends on the machine and the operating speed,
never on the fault: it is what feature extraction may read.
:func:`fault_lines` gives the lines the *active* fault is expected to excite,
for plots and reports only.
"""
from __future__ import annotations

import math

from ..recipe import Recipe
from . import bearing as brg
from .waviness import waviness_lines_hz

__all__ = ["machine_frequencies", "fault_lines", "bearing_geometry", "shaft_speeds_hz"]

INPUT_BEARINGS = ("B1", "B2")
OUTPUT_BEARINGS = ("B3", "B4")


def bearing_geometry(recipe: Recipe) -> brg.BearingGeometry:
    """The :class:`~faultgen.model.bearing.BearingGeometry` of the recipe's ``[bearing]``."""
    b = recipe.section("bearing")
    return brg.BearingGeometry(
        ball_count=b["ball_count"], ball_diameter_m=b["ball_diameter_m"],
        pitch_diameter_m=b["pitch_diameter_m"], inner_groove_radius_m=b["inner_groove_radius_m"],
        outer_groove_radius_m=b["outer_groove_radius_m"],
        contact_angle_rad=math.radians(b["contact_angle_deg"]))


def shaft_speeds_hz(recipe: Recipe) -> tuple[float, float]:
    """Signed speeds (input, output) of the two shafts, Hz: f_out = −f_in z1/z2."""
    z1, z2 = recipe["gear.teeth"]
    f_in = recipe["operating.input_speed_hz"]
    return f_in, -f_in * z1 / z2


def machine_frequencies(recipe: Recipe, input_speed_hz: float | None = None) -> dict:
    """Characteristic frequencies of the machine at an operating speed.

    Parameters
    ----------
    recipe : Recipe
        Only ``[gear]``, ``[bearing]`` and ``operating.input_speed_hz`` are read.
    input_speed_hz : float, optional
        Overrides ``operating.input_speed_hz`` (e.g. for external signals).

    Returns
    -------
    dict
        The JSON shape of ``faultgen frequencies --json`` (README.md, "A tour"):
        ``input_shaft_hz``, ``output_shaft_hz`` (magnitudes), ``mesh_hz``
        (Feng = z1 f_in), ``teeth``, and per bearing ``shaft_hz``, ``cage_hz``,
        ``ball_spin_hz``, ``ball_pass_outer_hz``, ``ball_pass_inner_hz`` and
        ``ball_count``; all Hz.
    """
    if input_speed_hz is not None:
        recipe = recipe.with_overrides({"operating.input_speed_hz": float(input_speed_hz)})
    f_in, f_out = shaft_speeds_hz(recipe)
    geometry = bearing_geometry(recipe)
    z1, z2 = recipe["gear.teeth"]
    bearings = {}
    for names, f in ((INPUT_BEARINGS, f_in), (OUTPUT_BEARINGS, f_out)):
        for name in names:
            entry = brg.bearing_frequencies(geometry, f)
            entry["ball_count"] = geometry.ball_count
            bearings[name] = entry
    return {
        "input_shaft_hz": float(f_in),
        "output_shaft_hz": float(abs(f_out)),
        "mesh_hz": float(z1 * f_in),
        "teeth": [int(z1), int(z2)],
        "bearings": bearings,
    }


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
    out["mesh_sidebands_hz"] = sorted({abs(m["mesh_hz"] + s * f) for f in fd for s in (-1, 1)})
    return out
