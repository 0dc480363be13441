"""The recipe's fault and the cage's irregularity as inputs of the contact model.

* ``fault.kind = "waviness"``: the paper's eqs. 1–5 on the inner race, the outer
  race or the balls of the bearing named by ``fault.bearing``, as the cosine
  terms of :mod:`faultgen.model.waviness` (docs/model.md §5);
* ``fault.kind = "spall"``: a localized defect (:mod:`faultgen.model.spall`,
  docs/model.md §14), as the parameter row of its loss kernel;
* every bearing's cage slip and ball jitter (``bearings.NAME.cage_slip_fraction``,
  ``ball_jitter_fraction``), the jitter drawn from the scenario's seed.

All are evaluated by the kernel at every step; every other bearing is healthy.
"""
from __future__ import annotations

import math

import numpy as np

from typing import NamedTuple

from ..recipe import Recipe
from . import spall as spall_mod
from .bearing import ball_pass_outer_hz, ball_spin_frequency_hz, cage_frequency_hz
from .system import static_ball_loads_n
from .waviness import WavinessTerms, combine_terms, empty_terms, waviness_terms

__all__ = ["fault_terms", "FaultInputs", "fault_inputs"]


class FaultInputs(NamedTuple):
    """What the kernel needs of the fault and the cages (:func:`fault_inputs`)."""

    terms: list          #: WavinessTerms per bearing
    spall: np.ndarray    #: (nb, spall.N_PARAMS) localized-defect parameters (kind 0: none)
    slip: np.ndarray     #: (nb,) mean cage slip fraction
    jitter: list         #: per bearing a jitter table (n_knots, Z), rad, or None
    jitter_knot_s: np.ndarray  #: (nb,) s between knots (one ball pass 1/BPFO)


def fault_terms(system, recipe: Recipe, rng: np.random.Generator) -> list[WavinessTerms]:
    """Waviness terms of every bearing of ``system`` (only the faulty one is non-empty).

    Parameters
    ----------
    system : faultgen.model.system.System
    recipe : Recipe
        The scenario: ``fault.*`` and ``operating.input_speed_hz``.
    rng : numpy.random.Generator
        Draws the random ball phases (``fault.ball_phases = "random"``).
    """
    terms = [empty_terms(site.geometry.ball_count) for site in system.bearings]
    kind = recipe["fault.type"]
    if kind == "none" or recipe["fault.kind"] != "waviness":
        return terms
    index = [s.name for s in system.bearings].index(recipe["fault.bearing"])
    site = system.bearings[index]
    geometry = site.geometry
    z = geometry.ball_count
    f_shaft = site.speed_ratio * recipe["operating.input_speed_hz"]
    fc = float(cage_frequency_hz(geometry, f_shaft))
    fb = float(ball_spin_frequency_hz(geometry, f_shaft))
    offsets = None
    if kind == "ball" and recipe["fault.ball_phases"] == "random":
        offsets = rng.uniform(0.0, 2 * np.pi, z)
    terms[index] = combine_terms(waviness_terms(
        kind, z, recipe["fault.order"],
        radial_amplitude_m=recipe["fault.amplitude_m"],
        axial_amplitude_m=0.0 if kind == "ball" else recipe["fault.axial_amplitude_m"],
        radial_phase_rad=recipe["fault.phase_rad"],
        axial_phase_rad=0.0 if kind == "ball" else recipe["fault.axial_phase_rad"],
        inner_speed_rad_s=2 * np.pi * f_shaft, outer_speed_rad_s=0.0,
        cage_speed_rad_s=2 * np.pi * fc, ball_spin_rad_s=2 * np.pi * fb,
        ball_phase_offsets_rad=offsets))
    return terms


def _load_angle_rad(force_n: np.ndarray) -> float:
    """Direction of the static radial load on the inner ring (the centre of the load zone), rad:
    opposite to the balls' force on it; −π/2 (gravity along −y) when it carries no radial load."""
    fx, fy = float(force_n[0]), float(force_n[1])
    if math.hypot(fx, fy) <= 1e-9:
        return -0.5 * math.pi
    return math.atan2(-fy, -fx)


def _hit_seed(recipe: Recipe, seed_jitter: np.random.SeedSequence) -> int:
    """Seed of a ball spall's missed turns: a further child of the jitter seed (drawn only when turns
    can be missed, so that every other run keeps its streams), below 2**52."""
    if recipe["fault.type"] != "ball" or recipe["fault.ball_hit_probability"] >= 1.0:
        return 0
    child = np.random.SeedSequence(seed_jitter.entropy, spawn_key=(*seed_jitter.spawn_key, 1 << 30))
    return int(child.generate_state(1, np.uint64)[0] % np.uint64(spall_mod._HIT_SEED_MODULUS))


def fault_inputs(system, recipe: Recipe, rng_faults: np.random.Generator,
                 seed_jitter: np.random.SeedSequence, settle_s: float) -> FaultInputs:
    """The fault (waviness or spall) and the cage irregularity of every bearing of ``system``.

    Parameters
    ----------
    system : faultgen.model.system.System
        Its static state gives the load direction of an outer-race spall's ``position_deg``.
    recipe : Recipe
        The scenario.
    rng_faults : numpy.random.Generator
        Random ball phases of a ball waviness.
    seed_jitter : numpy.random.SeedSequence
        Spawns one generator per bearing for its jitter table (never from a label).
    settle_s : float
        The run's settling time, s (:func:`faultgen.solver.modal.settle_time_s`): the jitter
        tables cover it and the kept record.
    """
    nb = len(system.bearings)
    terms = fault_terms(system, recipe, rng_faults)
    params = np.zeros((nb, spall_mod.N_PARAMS))
    f_in = recipe["operating.input_speed_hz"]
    bearings = recipe.section("bearings")
    if recipe["fault.type"] != "none" and recipe["fault.kind"] == "spall":
        index = [s.name for s in system.bearings].index(recipe["fault.bearing"])
        site = system.bearings[index]
        defect = spall_mod.Spall(location=recipe["fault.type"], size_m=recipe["fault.size_m"],
                                 depth_m=recipe["fault.depth_m"], profile=recipe["fault.edge_profile"],
                                 edge_fraction=recipe["fault.edge_fraction"],
                                 position_deg=recipe["fault.position_deg"], ball_index=recipe["fault.ball_index"],
                                 hit_probability=recipe["fault.ball_hit_probability"],
                                 hit_seed=_hit_seed(recipe, seed_jitter), shape=recipe["fault.shape"])
        brg_r = bearings[site.name]
        q_ref = float(static_ball_loads_n(system, index).max()) if defect.shape == "round" else None
        params[index] = spall_mod.spall_parameters(
            defect, site.geometry, _load_angle_rad(system.static.bearing_force_n[index]),
            reference_ball_load_n=q_ref, young_modulus_pa=brg_r["young_modulus_pa"],
            poisson_ratio=brg_r["poisson_ratio"])
    slip = np.array([bearings[s.name]["cage_slip_fraction"] for s in system.bearings])
    seeds = seed_jitter.spawn(nb)
    duration = recipe["simulation.duration_s"] + float(settle_s) + 0.1
    jitter, knots = [], np.ones(nb)
    for b, site in enumerate(system.bearings):
        fraction = bearings[site.name]["ball_jitter_fraction"]
        bpfo = abs(float(ball_pass_outer_hz(site.geometry, site.speed_ratio * f_in)))
        knots[b] = 1.0 / bpfo
        jitter.append(spall_mod.jitter_table(site.geometry.ball_count, duration, knots[b], fraction, seeds[b])
                      if fraction > 0 else None)
    return FaultInputs(terms=terms, spall=params, slip=slip, jitter=jitter, jitter_knot_s=knots)
