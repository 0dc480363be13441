"""The modal model of one scenario and its time integration: System + recipe → kernel inputs → record.

This is the solver's side of the model / solver / simulation split: it takes
the System (shared between scenarios) and the scenario's recipe (speed, fault
terms, solver settings), builds the typed inputs of the Newmark kernel
(prewarped modes, static feedthrough, bearing parameters, rotating loads;
:class:`~faultgen.solver.newmark.KernelModel`), runs it with the in-kernel
anti-alias decimation and completes the accelerations at the output rate.
:mod:`faultgen.simulation` names the channels and adds the sensor noise.

Band limit: see :func:`band_limit_hz` — 2 kHz at the default settings
(output 10 kHz, internal 20 kHz).
"""
from __future__ import annotations

import functools
import math
import threading
import time
from typing import TYPE_CHECKING, Callable, NamedTuple

import numpy as np

from ..errors import InputError, SimulationError
from ..recipe import Recipe, mode_cutoff_hz, steps_per_sample

# scipy.signal and scipy.ndimage, the model (scipy.linalg, scipy.optimize) and the kernel (numba) are
# imported by the functions that use them: ``band_limit_hz`` is all a dataset's writer needs of this
# module, and importing the rest costs a second or two.
if TYPE_CHECKING:  # pragma: no cover
    from ..model import system as sysmod
    from ..model.faults import FaultInputs
    from . import newmark

__all__ = ["band_limit_hz", "settle_time_s", "prewarp", "prepare", "anti_alias_filter", "acceleration_filters",
           "OutputLayout", "integrate_record", "new_state"]

#: internal steps per kernel call (the progress callback runs between calls; results do not depend on it)
CHUNK_STEPS = 1 << 16
#: refresh the Newton tangent when one iteration reduces the correction by less than this factor
REFRESH_RATIO = 0.1


def band_limit_hz(recipe: Recipe) -> float:
    """Upper end of the trustworthy output band, Hz.

    ``min(0.4 fs, 0.1 fs_internal)`` with ``fs_internal = fs · steps_per_sample``:
    the anti-alias filter is flat to 0.4 fs, and below a tenth of the internal
    rate halving the time step changes the amplitude spectrum by less than 2 %
    (measured in tests/test_simulation.py). 2 kHz at the defaults
    (fs = 10 kHz, 2 steps per sample); 4 kHz with 4 steps per sample.
    """
    fs = recipe["simulation.fs_hz"]
    return min(0.4 * fs, 0.1 * fs * steps_per_sample(recipe))


#: ``simulation.settle_s = "auto"``: this many time constants of the slowest kept non-rigid mode
SETTLE_TIME_CONSTANTS = 5.0
#: modes below this fraction of the highest kept natural frequency count as rigid-body modes
RIGID_MODE_FRACTION = 1e-6


def settle_time_s(system: sysmod.System, recipe: Recipe) -> float:
    """Discarded start-up time of a run, s.

    ``simulation.settle_s`` when it is a number; for ``"auto"`` (the default)
    ``5 τ`` with ``τ = 1 / (ζ ω)`` of the slowest kept non-rigid mode: the
    modal damping ζ (``simulation.damping_ratio``) makes every free vibration
    decay as ``exp(−ζ ω t)`` [1]_, so the start-up transient from the static
    equilibrium has fallen to ``e⁻⁵ = 0.7 %`` of its initial amplitude when
    the record begins. Rigid-body modes (ω below 1e-6 of the highest kept
    mode) carry no transient and the massless static-correction vectors no
    dynamics; neither counts. 0.43 s for ``recipes/paper.toml`` (92.6 Hz at
    2 %), 0.28 s for ``recipes/unity.toml`` (144.5 Hz).

    Raises
    ------
    InputError
        ``"auto"`` with ``simulation.damping_ratio = 0`` (an undamped transient never decays).

    References
    ----------
    .. [1] Rao, S. S., *Mechanical Vibrations*, 5th ed., Pearson, 2011, §2.6
       (free vibration with viscous damping; time constant 1/(ζ ω_n)).
    """
    from ..model import system as sysmod

    value = recipe["simulation.settle_s"]
    if value != "auto":
        return float(value)
    sim = recipe.section("simulation")
    zeta = float(sim["damping_ratio"])
    if not zeta > 0:
        raise InputError(f'recipe error: simulation.settle_s = "auto": allowed only with simulation.damping_ratio '
                         f'> 0 (got {zeta:g}: an undamped transient never decays); give settle_s in s')
    cutoff, static_correction = mode_cutoff_hz(recipe), bool(sim["static_correction"])

    def slowest():
        basis = sysmod.simulation_basis(system, cutoff, static_correction)
        omega = basis.omega_rad_s[~basis.is_correction]
        elastic = omega[omega > RIGID_MODE_FRACTION * omega.max()] if len(omega) else omega
        return float(elastic.min()) if len(elastic) else None

    omega_min = _per_system(system, ("slowest elastic mode", cutoff, static_correction), slowest)
    if omega_min is None:
        return 0.0
    return SETTLE_TIME_CONSTANTS / (zeta * omega_min)


# --------------------------------------------------------------------------- what scenarios of a System share
#: the key of this module's entries in ``System._cache`` (the System's own cache, next to its modes)
_CACHE_KEY = "faultgen.solver.modal"
#: time-step constant sets kept per System (one per distinct ``fs_hz``, steps per sample, damping
#: ratio, retry sub-steps and prewarp setting; a recipe that samples one of them keeps the last few)
MAX_STEP_SETS = 8
_CACHE_LOCK = threading.Lock()   # dask runs scenarios of one System in threads


def _per_system(system: sysmod.System, key: tuple, build: Callable, bound: int | None = None):
    """``build()`` once per System and ``key``, kept in the System's cache (the oldest of more than
    ``bound`` entries of the same kind, ``key[0]``, dropped). ``build`` runs outside the lock: two
    threads may both build an entry, and they build the same one."""
    store = system._cache.setdefault(_CACHE_KEY, {})
    hit = store.get(key)
    if hit is None:
        hit = build()
        with _CACHE_LOCK:
            if bound is not None:
                same = [k for k in store if k[0] == key[0]]
                for k in same[:max(0, len(same) - bound + 1)]:
                    store.pop(k, None)
            store[key] = hit
    return hit


class _SystemPart(NamedTuple):
    """The kernel inputs that depend on the System alone (its basis, output points, bearings, mesh)."""

    phi: np.ndarray            # (n, m) dynamic mode shapes
    omega: np.ndarray          # (m,) rad/s
    u_raw: np.ndarray          # (m, r) Φᵀ of the coupling loads
    rows: list                 # output DOFs
    layout: "OutputLayout"
    p_static: np.ndarray       # (r, r) static correction seen by the coupling coordinates
    pm_static: np.ndarray      # (rows, r) static correction seen at the output points
    qs_b: np.ndarray
    n_balls: np.ndarray
    cos_base: np.ndarray
    sin_base: np.ndarray
    y_scale: np.ndarray
    geom: np.ndarray
    hand: np.ndarray
    preload: np.ndarray
    clearance: np.ndarray
    kp: np.ndarray


def _system_part(system: sysmod.System, cutoff_hz: float, static_correction: bool) -> _SystemPart:
    from ..model import system as sysmod

    basis = sysmod.simulation_basis(system, cutoff_hz, static_correction)
    dynamic = ~basis.is_correction
    phi = basis.shapes[:, dynamic]
    loads = sysmod.coupling_loads(system)  # (n, r): Tᵀ per bearing coordinate, V per mesh
    u_raw = phi.T @ loads
    rows, layout = _output_rows(system, int((~dynamic).sum()))
    p_static = np.zeros((u_raw.shape[1], u_raw.shape[1]))
    pm_static = np.zeros((len(rows), u_raw.shape[1]))
    if (~dynamic).any():  # massless static correction vectors: U_s diag(1/ω²) U_sᵀ
        shapes_s = basis.shapes[:, ~dynamic]
        w2_s = basis.omega_rad_s[~dynamic][:, None] ** 2
        u_s = shapes_s.T @ loads
        p_static = u_s.T @ (u_s / w2_s)
        pm_static = shapes_s[rows, :] @ (u_s / w2_s)
    qs = system.static.displacement_m
    nb = len(system.bearings)
    qs_b = np.ascontiguousarray(np.array([site.relative_map(system.n_dofs) @ qs for site in system.bearings]))
    n_balls = np.array([s.geometry.ball_count for s in system.bearings], dtype=np.int64)
    zmax = int(n_balls.max())
    cos_base = np.zeros((nb, zmax))
    sin_base = np.zeros((nb, zmax))
    for b, z in enumerate(n_balls):
        base = 2 * np.pi * np.arange(z) / z
        cos_base[b, :z] = np.cos(base)
        sin_base[b, :z] = np.sin(base)
    # tilts are converted to contact displacements by the inner groove-centre radius
    y_scale = np.concatenate([np.array([1.0, 1.0, 1.0, s.geometry.inner_groove_centre_radius_m,
                                        s.geometry.inner_groove_centre_radius_m]) for s in system.bearings]
                             + [np.ones(len(system.meshes))])
    return _SystemPart(
        phi=phi, omega=basis.omega_rad_s[dynamic], u_raw=u_raw, rows=rows, layout=layout, p_static=p_static,
        pm_static=pm_static, qs_b=qs_b, n_balls=n_balls, cos_base=cos_base, sin_base=sin_base, y_scale=y_scale,
        geom=np.array([sysmod.bearing_kernel_args(s) for s in system.bearings]),
        hand=np.array([float(s.hand) for s in system.bearings]),
        preload=np.array([s.preload_m for s in system.bearings]),
        clearance=np.array([s.radial_clearance_m for s in system.bearings]),
        kp=np.array([s.hertz_constant_n_m1p5 for s in system.bearings]))


class _StepPart(NamedTuple):
    """The kernel inputs of one time step, damping and retry setting (System + those settings)."""

    dt: float
    damping: np.ndarray
    d_inv: np.ndarray
    u: np.ndarray
    ut: np.ndarray
    p: np.ndarray
    pm: np.ndarray
    ua: np.ndarray
    shapes_g: np.ndarray       # (n, m) gain-scaled mode shapes (the rotating loads)
    taps: np.ndarray
    sub_k: int
    dt_f: float
    damping_f: np.ndarray
    d_inv_f: np.ndarray
    ut_f: np.ndarray
    p_f: np.ndarray
    to_fine: np.ndarray


def _step_part(system: sysmod.System, sp: _SystemPart, dt: float, k: int, damping_ratio: float, sub_k: int,
               prewarped: bool) -> _StepPart:
    from ..model import system as sysmod

    zeta0 = sysmod.modal_damping_ratios(system, sp.phi, sp.omega, damping_ratio)
    damping, d_inv, u, p, gain, feed = _step_constants(sp.omega, zeta0, dt, prewarped, sp.u_raw, sp.p_static)
    # the massless part seen at the output points: prewarp feedthrough and static correction
    pm = sp.phi[sp.rows, :] @ (feed[:, None] * sp.u_raw) + sp.pm_static
    ua = np.ascontiguousarray(sp.phi[sp.rows, :] * np.sqrt(gain)[None, :])
    shapes_g = sp.phi * np.sqrt(gain)[None, :]
    # the retry model: sub_k steps of dt / sub_k, prewarped for that step (the same modes)
    dt_f = dt / max(sub_k, 1)
    damping_f, d_inv_f, u_f, p_f, gain_f, _ = _step_constants(sp.omega, zeta0, dt_f, prewarped, sp.u_raw,
                                                              sp.p_static)
    return _StepPart(
        dt=float(dt), damping=np.ascontiguousarray(damping), d_inv=np.ascontiguousarray(d_inv), u=u,
        ut=np.ascontiguousarray(u.T), p=p, pm=np.ascontiguousarray(pm), ua=ua, shapes_g=shapes_g,
        taps=anti_alias_filter(k), sub_k=sub_k if sub_k > 1 else 0, dt_f=float(dt_f),
        damping_f=np.ascontiguousarray(damping_f), d_inv_f=np.ascontiguousarray(d_inv_f),
        ut_f=np.ascontiguousarray(u_f.T), p_f=p_f, to_fine=np.sqrt(gain / gain_f))


def prewarp(omega_rad_s: np.ndarray, damping_ratio, dt_s: float, limit: float = 1.2):
    """Modal parameters that make average-acceleration Newmark reproduce each resonance.

    The trapezoidal rule responds to a forcing frequency ω as the continuous
    system does at ω' = (2/Δt) tan(ωΔt/2) (its period elongation; Bathe 1996
    §9.4). For a mode of frequency ω and damping ζ, with x = ωΔt/2, we use

    * ω̃ = (2/Δt) tan x: the discrete resonance falls at exactly ω;
    * ζ̃ = ζ · 2x / sin 2x: its half-power bandwidth is the physical 2ζω;
    * a force (and displacement) gain g = tan x / (x cos² x) on the mode, which
      undoes the compression dω/dω' = cos² x of the frequency axis, so that the
      response near resonance has the physical height;

    The static compliance changes from 1/ω² to g/ω̃²; a static feedthrough
    1/ω² − g/ω̃² = (Δt²/4)(1/x² − 2/(x sin 2x)) restores it (returned as
    ``feed``, computed in that form because the difference of the two large
    terms loses its digits for small x). Applied to modes with
    1e-4 < x < ``limit``; the others are left as they are (feed 0).

    Deviation from plain Newmark (the paper gives no time step): without it a
    mesh harmonic near a lightly damped mode changes by tens of per cent when
    Δt halves; with it by under 2 % (tests/test_simulation.py).

    Parameters
    ----------
    omega_rad_s : ndarray
        Natural frequencies, rad/s.
    damping_ratio : float or ndarray
        Modal damping ratio(s).
    dt_s : float
        Time step, s.

    Returns
    -------
    omega, zeta, gain, feed : ndarray
        rad/s, 1, 1 and s² (compliance per unit modal force).
    """
    dt = dt_s
    x = omega_rad_s * dt / 2
    warp = (x > 1e-4) & (x < limit)
    omega = omega_rad_s.copy()
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), omega.shape).copy()
    gain = np.ones(len(omega))
    feed = np.zeros(len(omega))
    xw = x[warp]
    omega[warp] = 2.0 / dt * np.tan(xw)
    zeta[warp] = zeta[warp] * 2 * xw / np.sin(2 * xw)
    gain[warp] = np.tan(xw) / (xw * np.cos(xw) ** 2)
    feed[warp] = dt ** 2 / 4 * (1 / xw ** 2 - 2 / (xw * np.sin(2 * xw)))
    return omega, zeta, gain, feed


class OutputLayout(NamedTuple):
    """What the kernel's record columns are.

    ``bearings`` names the bearings (5 columns each: x, y, z, radial and axial
    force); the output rows are x, y, z of the inner ring of every bearing, then of
    every housing (``housings``: the bearings that have one); the last
    ``3 · len(housings)`` rows also record a displacement.
    """

    bearings: tuple
    housings: tuple
    static_xyz: np.ndarray  # (3 · points,) static displacement of every output row, m
    n_corrections: int  # static correction vectors in the basis


def _output_rows(system: sysmod.System, n_corrections: int) -> tuple[list[int], OutputLayout]:
    rows = [site.dofs[c] for site in system.bearings for c in range(3)]
    housed = [site for site in system.bearings if site.housing_dofs]
    rows += [d for site in housed for d in site.housing_dofs]
    qs = system.static.displacement_m
    return rows, OutputLayout(bearings=tuple(s.name for s in system.bearings),
                              housings=tuple(s.name for s in housed), static_xyz=qs[rows].copy(),
                              n_corrections=int(n_corrections))


def _step_constants(omega_rad_s, zeta, dt_s: float, prewarped: bool, u_raw, p_static):
    """Newmark constants of one time step: damping 2ζ̃ω̃, D⁻¹, the gain-scaled coupling U,
    P = Uᵀ D⁻¹ U + feedthrough + static correction, and the prewarp gain and feed."""
    if prewarped:
        omega, zeta, gain, feed = prewarp(omega_rad_s, zeta, dt_s)
    else:
        omega, gain, feed = omega_rad_s, np.ones(len(omega_rad_s)), np.zeros(len(omega_rad_s))
    damping = 2.0 * zeta * omega
    d_inv = 1.0 / (4.0 / dt_s ** 2 + (2.0 / dt_s) * damping + omega ** 2)
    u = np.ascontiguousarray(u_raw * np.sqrt(gain)[:, None])
    p = u.T @ (d_inv[:, None] * u)
    p += u_raw.T @ (feed[:, None] * u_raw)  # static feedthrough of the prewarped modes
    p += p_static
    return damping, d_inv, u, np.ascontiguousarray(p), gain, feed


def prepare(system: sysmod.System, recipe: Recipe, faults: FaultInputs,
            prewarped: bool = True) -> tuple[newmark.KernelModel, OutputLayout]:
    """The kernel inputs of one scenario (the decimation filter included).

    Parameters
    ----------
    system : System
    recipe : Recipe
        The scenario (speed, solver settings; its System must be ``system``).
    faults : FaultInputs
        Waviness terms, spall parameters, slip and jitter of every bearing
        (:func:`faultgen.model.faults.fault_inputs`).
    prewarped : bool
        False gives the plain modal equations (for comparisons with a
        continuous-time integrator).
    """
    from ..model.bearing import ball_spin_frequency_hz, cage_frequency_hz
    from . import newmark

    sim = recipe.section("simulation")
    cutoff, static_correction = mode_cutoff_hz(recipe), bool(sim["static_correction"])
    k = steps_per_sample(recipe)
    dt = 1.0 / (sim["fs_hz"] * k)
    sub_k = int(sim["retry_substeps"])
    damping_ratio = float(sim["damping_ratio"])
    sp = _per_system(system, ("system", cutoff, static_correction),
                     lambda: _system_part(system, cutoff, static_correction))
    st = _per_system(system, ("steps", cutoff, static_correction, float(dt), int(k), damping_ratio, sub_k,
                              bool(prewarped)),
                     lambda: _step_part(system, sp, dt, k, damping_ratio, sub_k, prewarped), bound=MAX_STEP_SETS)
    layout = sp.layout
    static = system.static
    nb = len(system.bearings)
    f_in = recipe["operating.input_speed_hz"]
    cage_rate = np.array([2 * np.pi * float(cage_frequency_hz(s.geometry, s.speed_ratio * f_in))
                          for s in system.bearings])
    zmax = sp.cos_base.shape[1]
    fault_terms = faults.terms
    offsets = np.cumsum([0] + [t.n_terms for t in fault_terms]).astype(np.int64)

    def padded(a):
        out = np.zeros((a.shape[0], zmax))
        out[:, :a.shape[1]] = a
        return out

    wav_channel = np.concatenate([t.channel for t in fault_terms]).astype(np.int64)
    wav_rate = np.concatenate([t.rate_rad_s for t in fault_terms]).astype(float)
    wav_amp = np.concatenate([padded(t.amplitude_m) for t in fault_terms], axis=0)
    wav_phase = np.concatenate([padded(t.phase_rad) for t in fault_terms], axis=0)
    mesh = system.meshes[0] if system.meshes else None
    # rotating loads: F (cos(Ωt + φ), sin(Ωt + φ)) on (x, y) = cos Ωt (F cos φ, F sin φ) + sin Ωt (−F sin φ, F cos φ)
    rot_rate, rot_cos, rot_sin = [], [], []
    for ld in system.rotating_loads:
        amp = ld.amplitude_n(f_in)
        wx, wy = st.shapes_g[ld.dofs[0]], st.shapes_g[ld.dofs[1]]
        rot_rate.append(ld.rate_rad_s(f_in))
        rot_cos.append(amp * (math.cos(ld.phase_rad) * wx + math.sin(ld.phase_rad) * wy))
        rot_sin.append(amp * (-math.sin(ld.phase_rad) * wx + math.cos(ld.phase_rad) * wy))
    m = len(sp.omega)
    jit_rows = [np.zeros((0, zmax)) if j is None else padded(j) for j in faults.jitter]
    jitter_offsets = np.cumsum([0] + [len(j) for j in jit_rows]).astype(np.int64)
    shaft_rate = np.array([2 * np.pi * s.speed_ratio * f_in for s in system.bearings])
    spin_rate = np.array([2 * np.pi * float(ball_spin_frequency_hz(s.geometry, s.speed_ratio * f_in))
                          for s in system.bearings])
    model = newmark.KernelModel(
        dt=st.dt, damping=st.damping, d_inv=st.d_inv, u=st.u, ut=st.ut, p=st.p, ua=st.ua, pm=st.pm,
        n_disp=3 * len(layout.housings), y_scale=sp.y_scale, hertz=sim["bearing_model"] == "hertz", qs_b=sp.qs_b,
        fb0=np.ascontiguousarray(static.bearing_force_n), kb0=np.ascontiguousarray(static.bearing_stiffness_n_m),
        cage_rate=cage_rate, slip=np.ascontiguousarray(faults.slip, dtype=float),
        jitter=np.ascontiguousarray(np.concatenate(jit_rows, axis=0)), jitter_offsets=jitter_offsets,
        jitter_knot_s=np.ascontiguousarray(faults.jitter_knot_s, dtype=float),
        spall=np.ascontiguousarray(faults.spall, dtype=float), shaft_rate=shaft_rate, spin_rate=spin_rate,
        n_balls=sp.n_balls, cos_base=sp.cos_base, sin_base=sp.sin_base, wav_offsets=offsets,
        wav_channel=wav_channel, wav_rate=wav_rate, wav_amp=wav_amp, wav_phase=wav_phase,
        geom=sp.geom, hand=sp.hand, preload=sp.preload, clearance=sp.clearance, kp=sp.kp,
        n_mesh=len(system.meshes),
        mesh_hz=float(mesh.mesh_order * f_in) if mesh else 0.0,
        mesh_shape=mesh.shape if mesh else np.ones(2),
        k_mean=float(mesh.stiffness_n_m) if mesh else 0.0, static_mesh=float(static.mesh_deflection_m),
        rot_rate=np.array(rot_rate, dtype=float),
        rot_cos=np.array(rot_cos, dtype=float).reshape(len(rot_rate), m),
        rot_sin=np.array(rot_sin, dtype=float).reshape(len(rot_rate), m),
        tol=float(sim["newton_tolerance_m"]), residual_tol=float(sim["newton_residual_tolerance_m"]),
        max_iter=int(sim["max_newton_iterations"]),
        reuse_tangent=True, refresh_ratio=REFRESH_RATIO, taps=st.taps, steps_per_sample=int(k), first_out_step=0,
        sub_k=st.sub_k, dt_f=st.dt_f, damping_f=st.damping_f, d_inv_f=st.d_inv_f, ut_f=st.ut_f,
        p_f=st.p_f, to_fine=st.to_fine)
    return model, layout


def new_state(model: newmark.KernelModel, ntaps: int | None = None) -> newmark.KernelState:
    """A zero kernel state (the static equilibrium) for ``model``."""
    from . import newmark

    m, r = model.u.shape
    ncol = newmark.record_columns(len(model.kp), model.ua.shape[0], model.n_disp)
    return newmark.KernelState(
        eta=np.zeros(m), deta=np.zeros(m), ddeta=np.zeros(m), h_hist=np.zeros((3, r)), jinv=np.zeros((r, r)),
        factored=np.zeros(1, np.int64), ring=np.zeros((ntaps or len(model.taps), ncol)),
        ring_pos=np.zeros(1, np.int64), stats=np.zeros(4, np.int64))


def initial_acceleration(model: newmark.KernelModel, state: newmark.KernelState) -> None:
    """η̈(0) = −U h(0, 0) + g(0): a consistent start from the static equilibrium (at t = 0 the
    mesh is off its mean stiffness, a waviness already deforms the contacts and the rotating
    loads act)."""
    from . import newmark

    h, _ = newmark.nonlinear_terms_at(0.0, np.zeros(model.u.shape[1]), model)
    g = np.zeros(model.u.shape[0])
    newmark.rotating_modal_force(0.0, model, g)
    state.ddeta[:] = -(model.u @ h) + g
    state.h_hist[:] = h


def initial_record(model: newmark.KernelModel) -> np.ndarray:
    """The recorded channels at t = 0 (static equilibrium): the filter's initial history."""
    from . import newmark

    nb = len(model.kp)
    na = model.ua.shape[0]
    rec = np.zeros(newmark.record_columns(nb, na, model.n_disp))
    for b in range(nb):
        base = newmark.N_BEARING_COLUMNS * b
        rec[base:base + 3] = model.qs_b[b, :3]
        rec[base + 3] = np.hypot(model.fb0[b, 0], model.fb0[b, 1])
        rec[base + 4] = model.fb0[b, 2]
    return rec


def anti_alias_filter(steps_per_sample: int) -> np.ndarray:
    """Linear-phase FIR taps for decimation by ``steps_per_sample``.

    Kaiser window, ≥ 80 dB stop band from 0.6 fs_out (what folds into
    0–0.4 fs_out), pass band flat to 0.4 fs_out. An odd number of taps.
    """
    import scipy.signal

    k = steps_per_sample
    if k == 1:
        return np.ones(1)
    # 85 dB asked of the Kaiser estimate, which falls a little short of it: >= 80 dB delivered
    numtaps, beta = scipy.signal.kaiserord(85.0, 0.4 / k)  # transition 0.4..0.6 fs_out, Nyquist units
    half = -(-(numtaps - 1) // 2)
    taps = scipy.signal.firwin(2 * half + 1, 1.0 / k, window=("kaiser", beta))
    taps[np.abs(taps) < 1e-12 * np.abs(taps).max()] = 0.0  # the sinc's zeros (half-band for k = 2): skipped
    return taps


def _cosine_fit(theta: np.ndarray, target: np.ndarray, half_length: int) -> np.ndarray:
    """Symmetric FIR (2·half_length + 1 taps) whose response c0 + 2 Σ c_k cos kθ fits ``target``."""
    basis = np.hstack([np.ones((len(theta), 1)), 2 * np.cos(np.outer(theta, np.arange(1, half_length + 1)))])
    coef = np.linalg.lstsq(basis, target, rcond=None)[0]
    return np.concatenate([coef[:0:-1], coef])


#: half length of the output-rate acceleration filters, samples
ACCELERATION_FILTER_HALF = 16


@functools.lru_cache(maxsize=16)
def acceleration_filters(steps_per_sample: int, fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Output-rate FIRs that complete the acceleration channels (least squares to 0.45 fs).

    * ``correct``: response (x / tan x)², x = ωΔt/2. Average-acceleration
      Newmark gives ü = −ω'² u with ω' = (2/Δt) tan(ωΔt/2) for a signal at ω;
      this restores −ω² u.
    * ``second_derivative``: response −ω², applied to the massless part of the
      displacement (static correction and prewarp feedthrough), which has no
      state, hence no acceleration of its own, in the integrator.

    Both act on signals already low-passed to 0.4 fs (0.6 fs stop band) when
    there are 2 or more steps per sample.
    """
    theta = np.pi * np.linspace(0.0, 0.9, 600)  # output-rate frequency, rad/sample (π = fs/2)
    x = theta / (2 * steps_per_sample)
    correct_target = np.ones_like(x)
    correct_target[1:] = (x[1:] / np.tan(x[1:])) ** 2
    correct = _cosine_fit(theta, correct_target, ACCELERATION_FILTER_HALF)
    second = _cosine_fit(theta, -(theta * fs_hz) ** 2, ACCELERATION_FILTER_HALF)
    return correct, second


class Record(NamedTuple):
    """The decimated output of one run at ``simulation.fs_hz`` (float64)."""

    bearing: np.ndarray         #: (n, nb, 5) x, y, z (m), radial and axial force (N) per bearing
    acceleration: np.ndarray    #: (n, points, 3) x, y, z acceleration of every output point, m/s²
    housing_displacement: np.ndarray  #: (n, housings, 3) m


def integrate_record(recipe: Recipe, model: newmark.KernelModel, layout: OutputLayout,
                     settle_s: float, progress=None, pre_roll_samples: int = 0) -> tuple[Record, dict]:
    """Integrate ``settle_s`` (:func:`settle_time_s`) + duration and return the decimated record and
    solver statistics.

    ``pre_roll_samples`` output samples before the kept window (taken from the end of
    the settling time) are returned too, at the start of every array: the warm-up of
    filters that act on the record afterwards (the sensor chain).

    Raises
    ------
    SimulationError
        Newton failure or divergence (step, time and residual in the message).
    """
    import scipy.ndimage

    from . import newmark

    sim = recipe.section("simulation")
    k = steps_per_sample(recipe)
    dt = model.dt
    pre = int(pre_roll_samples)
    n_out = int(round(sim["duration_s"] * sim["fs_hz"])) + pre
    pad = ACCELERATION_FILTER_HALF  # extra output samples at both ends for the output-rate filters
    settle_steps = int(round(float(settle_s) / dt)) - pre * k
    taps = model.taps
    delay = (len(taps) - 1) // 2  # group delay of the linear-phase filter, internal steps
    first = settle_steps + delay - pad * k  # may be negative: the system rests at q_s before t = 0
    n_rec = n_out + 2 * pad
    total = first + (n_rec - 1) * k
    model = model._replace(first_out_step=int(first))
    state = new_state(model)
    rec0 = initial_record(model)
    state.ring[:] = rec0
    initial_acceleration(model, state)
    record = np.empty((n_rec, state.ring.shape[1]))
    n_before = -(-(1 - first) // k) if first < 1 else 0  # output rows that fall before the first step
    record[:n_before] = rec0  # the static state, as the filter would give it
    step = 0
    t0 = time.perf_counter()
    while step < total:
        n = min(CHUNK_STEPS, total - step)
        status, at, res = newmark.integrate(n, step, model, state, record)
        if status != newmark.OK:
            what = "Newton did not converge" if status == newmark.NOT_CONVERGED else "the solution is not finite"
            raise SimulationError(f"{what} at step {at + 1} (t = {(at + 1) * dt:.6f} s); largest correction "
                                  f"{res:.3e} m (tolerance {model.tol:.1e} m)")
        step += n
        if progress is not None:
            progress(step / total)
    wall = time.perf_counter() - t0
    if not np.all(np.isfinite(record)):
        raise SimulationError("the decimated signals contain non-finite values")
    correct, second = acceleration_filters(k, sim["fs_hz"])
    nb = len(model.kp)
    na = model.ua.shape[0]
    base = newmark.N_BEARING_COLUMNS * nb
    keep = slice(pad, pad + n_out)  # the filters are symmetric, 2 pad + 1 taps: centred, edges dropped
    acc = (scipy.ndimage.convolve1d(record[:, base:base + na], correct, axis=0)[keep]
           + scipy.ndimage.convolve1d(record[:, base + na:base + 2 * na], second, axis=0)[keep])
    nd = model.n_disp
    disp = (layout.static_xyz[na - nd:][None, :] + record[keep, base + 2 * na:base + 2 * na + nd]
            + record[keep, base + 2 * na - nd:base + 2 * na])
    out = Record(bearing=record[keep, :base].reshape(n_out, nb, newmark.N_BEARING_COLUMNS),
                 acceleration=acc.reshape(n_out, na // 3, 3),
                 housing_displacement=disp.reshape(n_out, nd // 3, 3))
    stats = state.stats
    info = {
        "internal_steps": int(total), "time_step_s": dt, "wall_time_s": wall,
        "real_time_factor": total * dt / wall if wall > 0 else math.inf,
        "newton_iterations_per_step": float(stats[0]) / total,
        "factorisations_per_step": float(stats[1]) / total,
        "retried_steps": int(stats[2]), "substeps": int(stats[3]),
        "modes": int(model.u.shape[0]), "static_correction_modes": int(layout.n_corrections),
        "band_limit_hz": band_limit_hz(recipe),
    }
    return out, info
