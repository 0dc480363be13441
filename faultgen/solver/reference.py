"""An independent integrator of the same equations, for checking the Newmark kernel.

``scipy.integrate.solve_ivp`` (LSODA, adaptive order and step) integrates the
continuous modal equations of motion — the same modes, bearings and mesh, no
prewarping, no static correction — with a numba-compiled right-hand side built
from the kernel's own force routines. The Newmark kernel (prewarped, as
:func:`faultgen.simulate` runs it) integrates the same model; both start from
the static equilibrium. Used by ``tests/solver/test_reference.py`` and
``benchmarks/bench_simulate.py``.
"""
from __future__ import annotations

import time

import numpy as np

from .. import simulation as sim
from ..recipe import Recipe
from . import newmark

__all__ = ["compare_with_solve_ivp"]


def _rhs(a: dict):
    """dx/dt of the modal state x = (η, η̇) for the model arrays ``a`` of :func:`prepare`."""
    from numba import njit

    damping, u, ut = a["damping"], a["u"], a["ut"]
    omega2 = 1.0 / a["d_inv"] - 4.0 / a["dt"] ** 2 - 2.0 / a["dt"] * damping  # from D = a0 + a1 c + ω²
    qs_b, fb0, kb0 = a["qs_b"], a["fb0"], a["kb0"]
    cage_rate, cos_base, sin_base = a["cage_rate"], a["cos_base"], a["sin_base"]
    wo, wc, wr, wa, wp = a["wav_offsets"], a["wav_channel"], a["wav_rate"], a["wav_amp"], a["wav_phase"]
    geom, hand, preload, kp, hertz = a["geom"], a["hand"], a["preload"], a["kp"], a["hertz"]
    mesh_hz, mesh_shape, k_mean, static_mesh = a["mesh_hz"], a["mesh_shape"], a["k_mean"], a["static_mesh"]
    m = u.shape[0]
    terms_at = newmark.nonlinear_terms_at

    @njit(cache=False)
    def rhs(t, x):
        eta = x[:m]
        deta = x[m:]
        h, _ = terms_at(t, ut @ eta, hertz, qs_b, fb0, kb0, cage_rate, cos_base, sin_base, wo, wc, wr, wa, wp,
                        geom, hand, preload, kp, mesh_hz, mesh_shape, k_mean, static_mesh)
        out = np.empty(2 * m)
        out[:m] = deta
        out[m:] = -damping * deta - omega2 * eta - u @ h
        return out

    return rhs


def compare_with_solve_ivp(recipe: Recipe, duration_s: float, band_hz: float = 2000.0,
                           rtol: float = 1e-6) -> dict:
    """Integrate ``recipe`` (without static correction) by LSODA and by the kernel.

    Returns the wall times, LSODA's number of right-hand-side evaluations, and
    the largest difference of the B1 x displacement below ``band_hz`` (the
    same zero-phase low-pass applied to both), relative to its range.
    """
    from scipy.integrate import solve_ivp
    from scipy.signal import butter, sosfiltfilt

    recipe = recipe.with_overrides({"simulation.static_correction": False, "simulation.settle_s": 0.0,
                                    "simulation.duration_s": duration_s})
    system, recipe = sim._resolve(recipe, None)
    plain = sim.prepare(system, recipe, prewarped=False)
    warped = sim.prepare(system, recipe)
    rhs = _rhs(plain)
    m, r = plain["u"].shape
    x0 = np.zeros(2 * m)
    rhs(0.0, x0)  # compile
    dt = plain["dt"]
    t_eval = dt * np.arange(1, int(round(duration_s / dt)) + 1)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method="LSODA", t_eval=t_eval, rtol=rtol, atol=1e-14)
    wall_ivp = time.perf_counter() - t0
    y_ivp = (plain["ut"] @ sol.y[:m])[0]
    state = sim._State(m, r, 1)
    sim._initial_acceleration(warped, state)
    out = np.zeros((len(t_eval), sim.N_RECORD))
    t0 = time.perf_counter()
    status = sim._kernel_call(dict(warped, taps=np.ones(1), steps_per_sample=1), state, len(t_eval), 0, out,
                              first_out_step=1)
    wall_nm = time.perf_counter() - t0
    assert status[0] == newmark.OK, status
    y_nm = out[:, 0] - warped["qs_b"][0, 0]
    sos = butter(6, band_hz, fs=1.0 / dt, output="sos")
    lp_ivp, lp_nm = sosfiltfilt(sos, y_ivp), sosfiltfilt(sos, y_nm)
    scale = np.abs(lp_ivp - lp_ivp.mean()).max()
    return {"simulated_s": duration_s, "lsoda_wall_s": wall_ivp, "lsoda_rhs_evaluations": int(sol.nfev),
            "newmark_wall_s": wall_nm, "speed_ratio": wall_ivp / wall_nm, "band_limit_hz": band_hz,
            "internal_rate_hz": 1.0 / dt, "modes": m, "lsoda_success": bool(sol.success),
            "max_difference_relative": float(np.abs(lp_ivp - lp_nm).max() / scale)}
