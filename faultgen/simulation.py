"""One run: recipe (or System + scenario) → :class:`~faultgen.signals.Signals`.

This is the "simulation" object of the model / parameter set / solver /
simulation split: it takes the System (model + parameters, shared between
scenarios), the scenario's own recipe (speed, fault, solver settings), builds
the inputs of the Newmark kernel, runs it in chunks, low-pass filters and
decimates the internal-rate record to ``simulation.fs_hz``, and adds sensor
noise.

Band limit: the output is trustworthy up to 0.4 · ``simulation.fs_hz``
(4 kHz at the default 10 kHz; the anti-alias filter passes 0–0.4 fs flat
and the internal step keeps Newmark's frequency warping below 1 % there with
the default 2 steps per sample... see :func:`band_limit_hz`).
"""
from __future__ import annotations

import math
import time
from typing import Any, Mapping

import numpy as np
import scipy.signal

from . import __version__
from .errors import InputError, SimulationError
from .model import kinematics
from .model import system as sysmod
from .model.bearing import ball_spin_frequency_hz, cage_frequency_hz
from .model.gear import mesh_stiffness_at
from .model.waviness import combine_terms, empty_terms, waviness_terms
from .recipe import Recipe
from .signals import CHANNEL_QUANTITIES, SCHEMA_VERSION, Signals, channel_names
from .solver import newmark

__all__ = ["simulate", "band_limit_hz", "prepare", "scenario_labels"]

#: internal steps per kernel call (bounds the memory of the internal-rate record)
CHUNK_STEPS = 1 << 16
#: refresh the Newton tangent when one iteration reduces the correction by less than this factor
REFRESH_RATIO = 0.1


def band_limit_hz(recipe: Recipe) -> float:
    """Upper end of the trustworthy output band, Hz: 0.4 · ``simulation.fs_hz``."""
    return 0.4 * recipe["simulation.fs_hz"]


def scenario_labels(recipe: Recipe) -> dict:
    """The label columns of a run (DESIGN.md "Label columns")."""
    healthy = recipe["fault.type"] == "none"
    return {
        "fault_type": recipe["fault.type"],
        "fault_bearing": "none" if healthy else recipe["fault.bearing"],
        "fault_order": 0 if healthy else int(recipe["fault.order"]),
        "fault_amplitude_m": 0.0 if healthy else float(recipe["fault.amplitude_m"]),
        "input_speed_hz": float(recipe["operating.input_speed_hz"]),
        "input_torque_nm": float(recipe["operating.input_torque_nm"]),
        "snr_db": float(recipe["noise.snr_db"]),
    }


def _resolve(recipe_or_system, scenario) -> tuple[sysmod.System, Recipe]:
    if isinstance(recipe_or_system, sysmod.System):
        system = recipe_or_system
        recipe = system.recipe
    elif isinstance(recipe_or_system, Recipe):
        recipe = recipe_or_system
        system = None
    else:
        raise InputError(f"simulate: expected a Recipe or a System, got {type(recipe_or_system).__name__}")
    if scenario:
        if isinstance(scenario, Recipe):
            recipe = scenario
        else:
            recipe = recipe.with_overrides(dict(scenario))
    if system is None:
        system = sysmod.build_system(recipe)
    elif recipe.system_fingerprint() != system.recipe.system_fingerprint():
        raise InputError("simulate: the scenario changes the geometry, load or modal settings of the "
                         "System; build a System for it with faultgen.build_system")
    return system, recipe


def _fault_terms(system: sysmod.System, recipe: Recipe, rng: np.random.Generator):
    """Waviness terms of the four bearings (only the faulty one is non-empty)."""
    z = system.bearing_geometry.ball_count
    f_in, f_out = kinematics.shaft_speeds_hz(recipe)
    terms = [empty_terms(z) for _ in system.bearings]
    kind = recipe["fault.type"]
    if kind == "none":
        return terms
    index = [s.name for s in system.bearings].index(recipe["fault.bearing"])
    site = system.bearings[index]
    f_shaft = f_in if site.shaft == "input" else f_out
    geometry = system.bearing_geometry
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


def prepare(system: sysmod.System, recipe: Recipe, rng: np.random.Generator | None = None) -> dict:
    """All arrays and scalars of :func:`faultgen.solver.newmark.integrate` for one scenario.

    Exposed for benchmarks and tests; :func:`simulate` is the normal entry point.
    """
    if rng is None:
        rng = np.random.default_rng(recipe["simulation.seed"])
    sim = recipe.section("simulation")
    basis = sysmod.simulation_basis(system, sim["mode_cutoff_hz"], sim["static_correction"])
    dynamic = ~basis.is_correction
    phi = basis.shapes[:, dynamic]
    omega = basis.omega_rad_s[dynamic]
    dt = 1.0 / (sim["fs_hz"] * sim["steps_per_sample"])
    damping = 2.0 * sim["damping_ratio"] * omega
    omega2 = omega ** 2
    d_inv = 1.0 / (4.0 / dt ** 2 + (2.0 / dt) * damping + omega2)
    bdofs = np.array([d for s in system.bearings for d in s.dofs])

    def coupling(shapes):
        return np.hstack([shapes[bdofs, :].T, (system.mesh_vector @ shapes)[:, None]])

    u = np.ascontiguousarray(coupling(phi))
    p = u.T @ (d_inv[:, None] * u)
    if (~dynamic).any():  # massless static correction vectors: U_s diag(1/ω²) U_sᵀ
        u_s = coupling(basis.shapes[:, ~dynamic])
        p += u_s.T @ (u_s / basis.omega_rad_s[~dynamic][:, None] ** 2)
    p = np.ascontiguousarray(p)
    xyz = np.array([s.dofs[c] for s in system.bearings for c in range(3)])
    ua = np.ascontiguousarray(phi[xyz, :])
    static = system.static
    qs = static.displacement_m
    qs_b = np.ascontiguousarray(qs[bdofs].reshape(4, 5))
    f_in, f_out = kinematics.shaft_speeds_hz(recipe)
    geometry = system.bearing_geometry
    cage_rate = np.array([2 * np.pi * float(cage_frequency_hz(geometry, f_in if s.shaft == "input" else f_out))
                          for s in system.bearings])
    z = geometry.ball_count
    ri = geometry.inner_groove_centre_radius_m  # converts tilts to contact displacements
    base = 2 * np.pi * np.arange(z) / z
    terms = _fault_terms(system, recipe, rng)
    offsets = np.cumsum([0] + [t.n_terms for t in terms]).astype(np.int64)
    allt = combine_terms(*terms)
    return dict(
        dt=dt, damping=damping, omega2=omega2, d_inv=d_inv, u=u, ut=np.ascontiguousarray(u.T), p=p, ua=ua,
        y_scale=np.concatenate([np.tile([1.0, 1.0, 1.0, ri, ri], 4), [1.0]]),
        hertz=sim["bearing_model"] == "hertz", qs_b=qs_b,
        qs_xyz=np.ascontiguousarray(qs_b[:, :3]), fb0=np.ascontiguousarray(static.bearing_force),
        kb0=np.ascontiguousarray(static.bearing_stiffness), cage_rate=cage_rate,
        cos_base=np.cos(base), sin_base=np.sin(base), wav_offsets=offsets,
        wav_channel=np.ascontiguousarray(allt.channel), wav_rate=np.ascontiguousarray(allt.rate_rad_s),
        wav_amp=np.ascontiguousarray(allt.amplitude_m), wav_phase=np.ascontiguousarray(allt.phase_rad),
        geom=np.array(sysmod.bearing_kernel_args(system)), hand=np.array([float(s.hand) for s in system.bearings]),
        preload=float(system.preload_m), kp=float(system.hertz_constant),
        mesh_hz=float(recipe["gear.teeth"][0] * f_in), mesh_shape=system.mesh_shape,
        k_mean=float(system.mesh_stiffness_n_m), static_mesh=float(static.mesh_deflection_m),
        tol=float(sim["newton_tolerance_m"]), max_iter=int(sim["max_newton_iterations"]),
        n_modes=len(omega), n_corrections=int((~dynamic).sum()),
    )


class _State:
    """Integrator state between kernel calls."""

    def __init__(self, m: int, r: int, ntaps: int = 1, ncol: int = 4 * newmark.N_OUT):
        self.ring = np.zeros((ntaps, ncol))
        self.ring_pos = np.zeros(1, np.int64)
        self.eta = np.zeros(m)
        self.deta = np.zeros(m)
        self.ddeta = np.zeros(m)
        self.y = np.zeros(r)
        self.h_hist = np.zeros((3, r))
        self.lu = np.zeros((r, r))
        self.piv = np.zeros(r, np.int64)
        self.jinv = np.zeros((r, r))
        self.factored = np.zeros(1, np.int64)
        self.stats = np.zeros(3, np.int64)


def _kernel_call(args: dict, state: _State, n_steps: int, step0: int, out: np.ndarray, reuse_tangent=True,
                 refresh_ratio=REFRESH_RATIO):
    a = args
    return newmark.integrate(
        n_steps, step0, a["dt"], a["damping"], a["omega2"], a["d_inv"], a["u"], a["ut"], a["p"], a["ua"],
        a["y_scale"], a["hertz"], a["qs_b"], a["qs_xyz"], a["fb0"], a["kb0"], a["cage_rate"], a["cos_base"],
        a["sin_base"], a["wav_offsets"], a["wav_channel"], a["wav_rate"], a["wav_amp"], a["wav_phase"],
        a["geom"], a["hand"], a["preload"], a["kp"], a["mesh_hz"], a["mesh_shape"], a["k_mean"],
        a["static_mesh"], a["tol"], a["max_iter"], reuse_tangent, refresh_ratio, state.eta, state.deta,
        state.ddeta, state.y, state.h_hist, state.lu, state.piv, state.jinv, state.factored,
        a["taps"], state.ring, state.ring_pos, a["first_out_step"], a["steps_per_sample"], out, state.stats)


def _initial_acceleration(args: dict, state: _State) -> None:
    """η̈(0) = −U h(0, 0): consistent start (the mesh is off its mean stiffness at t = 0)."""
    a = args
    r = a["u"].shape[1]
    h = np.zeros(r)
    h[-1] = a["k_mean"] * mesh_stiffness_at(0.0, a["mesh_hz"], a["mesh_shape"]) * a["static_mesh"]
    state.ddeta[:] = -(a["u"] @ h)
    state.h_hist[:] = h


def anti_alias_filter(steps_per_sample: int) -> np.ndarray:
    """Linear-phase FIR taps for decimation by ``steps_per_sample``.

    Kaiser window, ≥ 80 dB stop band from 0.6 fs_out (what folds into
    0–0.4 fs_out), pass band flat to 0.4 fs_out. An odd number of taps whose
    group delay is a multiple of ``steps_per_sample``.
    """
    k = steps_per_sample
    numtaps, beta = scipy.signal.kaiserord(80.0, 0.2 / k * 2)  # width (0.4..0.6 fs_out) in Nyquist units
    half = -(-(numtaps - 1) // 2)
    half = -(-half // k) * k
    return scipy.signal.firwin(2 * half + 1, 1.0 / k, window=("kaiser", beta))


def _initial_record(args: dict) -> np.ndarray:
    """The recorded channels at t = 0 (static equilibrium): the filter's initial history."""
    rec = np.zeros((4, newmark.N_OUT))
    rec[:, :3] = args["qs_xyz"]
    rec[:, 6] = np.hypot(args["fb0"][:, 0], args["fb0"][:, 1])
    rec[:, 7] = args["fb0"][:, 2]
    return rec.ravel()


def _run(system: sysmod.System, recipe: Recipe, args: dict, progress=None) -> tuple[np.ndarray, dict]:
    """Integrate settle + duration and return the decimated record (n_out, 32) and solver statistics."""
    sim = recipe.section("simulation")
    k = sim["steps_per_sample"]
    dt = args["dt"]
    n_out = int(round(sim["duration_s"] * sim["fs_hz"]))
    settle_steps = int(round(sim["settle_s"] / dt))
    taps = anti_alias_filter(k) if k > 1 else np.ones(1)
    delay = (len(taps) - 1) // 2  # group delay of the linear-phase filter, internal steps
    args = dict(args, taps=taps, first_out_step=settle_steps + delay, steps_per_sample=k)
    total = settle_steps + delay + (n_out - 1) * k
    m, r = args["u"].shape
    state = _State(m, r, len(taps))
    state.ring[:] = _initial_record(args)
    _initial_acceleration(args, state)
    result = np.full((n_out, 4 * newmark.N_OUT), np.nan)
    step = 0
    t0 = time.perf_counter()
    while step < total:
        n = min(CHUNK_STEPS, total - step)
        status, at, res = _kernel_call(args, state, n, step, result)
        if status != newmark.OK:
            what = "Newton did not converge" if status == newmark.NOT_CONVERGED else "the solution is not finite"
            raise SimulationError(f"{what} at step {at + 1} (t = {(at + 1) * dt:.6f} s); largest correction "
                                  f"{res:.3e} m (tolerance {args['tol']:.1e} m)")
        step += n
        if progress is not None:
            progress(step / total)
    wall = time.perf_counter() - t0
    if not np.all(np.isfinite(result)):
        raise SimulationError("the decimated signals contain non-finite values")
    stats = state.stats
    info = {
        "internal_steps": int(total), "time_step_s": dt, "wall_time_s": wall,
        "real_time_factor": total * dt / wall if wall > 0 else math.inf,
        "newton_iterations_per_step": float(stats[0]) / total,
        "factorisations_per_step": float(stats[1]) / total,
        "force_evaluations_per_step": float(stats[2]) / total,
        "modes": args["n_modes"], "static_correction_modes": args["n_corrections"],
        "band_limit_hz": band_limit_hz(recipe),
    }
    return result, info


def add_noise(channels: dict, snr_db: float, rng: np.random.Generator) -> dict:
    """White Gaussian sensor noise per channel at ``snr_db`` (signal power = variance of the channel).

    The DC part (the static deflection and load) does not count as signal.
    ``snr_db = inf`` returns the channels unchanged.
    """
    if math.isinf(snr_db):
        return channels
    out = {}
    for name, x in channels.items():
        sigma = math.sqrt(float(np.var(x)) / 10 ** (snr_db / 10))
        out[name] = x + rng.normal(0.0, sigma, size=x.shape)
    return out


def simulate(recipe_or_system, scenario: Mapping[str, Any] | Recipe | None = None, *,
             progress=None) -> Signals:
    """Simulate one run and return its signals.

    Parameters
    ----------
    recipe_or_system : Recipe or System
        A recipe (its System is built, or taken from the cache), or a System
        built by :func:`faultgen.build_system`.
    scenario : mapping or Recipe, optional
        Overrides ``{"fault.type": "inner", "operating.input_speed_hz": 25.0, ...}``
        applied to the recipe (or the System's recipe), or the full recipe of
        the scenario. It must not change geometry, load or modal settings of a
        given System.
    progress : callable, optional
        Called with the fraction done (0–1) after every chunk.

    Returns
    -------
    Signals
        32 float32 channels (``b1_x_m`` ... ``b4_axial_force_n``) at
        ``simulation.fs_hz``, ``simulation.duration_s`` long, starting after
        ``simulation.settle_s``; metadata with the recipe, the labels, the
        machine frequencies, the fault's expected lines and solver statistics.

    Raises
    ------
    SimulationError
        Newton failure or divergence (step, time and residual in the message).
    """
    system, recipe = _resolve(recipe_or_system, scenario)
    seeds = np.random.SeedSequence(recipe["simulation.seed"]).spawn(2)
    args = prepare(system, recipe, np.random.default_rng(seeds[0]))
    record, info = _run(system, recipe, args, progress)
    names = channel_names()
    channels = {name: record[:, i] for i, name in enumerate(names)}
    channels = add_noise(channels, recipe["noise.snr_db"], np.random.default_rng(seeds[1]))
    channels = {k: v.astype(np.float32) for k, v in channels.items()}
    metadata = {
        "recipe": recipe.to_dict(),
        "scenario": scenario_labels(recipe),
        "machine": kinematics.machine_frequencies(recipe),
        "fault_lines": kinematics.fault_lines(recipe),
        "solver": info,
        "faultgen_version": __version__,
        "schema_version": SCHEMA_VERSION,
    }
    return Signals(channels=channels, fs_hz=float(recipe["simulation.fs_hz"]), metadata=metadata)


assert len(CHANNEL_QUANTITIES) == newmark.N_OUT
