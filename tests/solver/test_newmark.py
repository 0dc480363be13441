"""The Newmark–Newton kernel on linear modal models with closed-form answers.

The kernel is driven directly, with a hand-built modal model: a mode coupled
to the recorded B1 x coordinate, and forced through the mesh coordinate,
whose term kv(t)(y_g + δs) becomes an external force when the coupling ε is
tiny and δs large (the parametric part ε² kv is then ~1e-12 of ω²).
References: the closed-form response of a damped oscillator to a cosine
force, and the exact discrete energy identity of the trapezoidal rule
(E_{n+1} − E_n = Δt v̄ (f̄ − c v̄), v̄ = (v_n + v_{n+1})/2).
"""
import math

import numpy as np
import pytest

from faultgen.solver import modal, newmark

R = 21  # nonlinear coordinates: 4 bearings x 5 + mesh
EPS = 1e-6  # mesh coupling of the mode
DELTA_S = 1e6  # "static mesh deflection": F(t) = -EPS * kv(t) * DELTA_S


def modal_args(omega, zeta, dt, force_amplitude=0.0, force_hz=1.0, record_gain=None):
    """Kernel arguments of independent modes ``omega`` (rad/s) with damping ``zeta``.

    Mode i is recorded in channel B1 x with gain ``record_gain[i]`` (default 1)
    and forced by -force_amplitude cos(2π force_hz t) (through the mesh term).
    """
    omega = np.asarray(omega, float)
    m = len(omega)
    u = np.zeros((m, R))
    u[:, 0] = 1.0 if record_gain is None else record_gain
    u[:, R - 1] = EPS
    damping = 2 * np.asarray(zeta, float) * omega
    d_inv = 1.0 / (4 / dt ** 2 + 2 / dt * damping + omega ** 2)
    tau = np.arange(4096) / 4096
    k_mean = force_amplitude / (EPS * DELTA_S)
    return newmark.KernelModel(
        dt=dt, damping=damping, d_inv=d_inv, u=u, ut=np.ascontiguousarray(u.T),
        p=np.ascontiguousarray(u.T @ (d_inv[:, None] * u)), ua=np.zeros((12, m)), pm=np.zeros((12, R)),
        n_disp=0, y_scale=np.ones(R), hertz=False, qs_b=np.zeros((4, 5)),
        fb0=np.zeros((4, 5)), kb0=np.zeros((4, 5, 5)), cage_rate=np.zeros(4), slip=np.zeros(4),
        jitter=np.zeros((0, 10)), jitter_offsets=np.zeros(5, np.int64), jitter_knot_s=np.ones(4),
        spall=np.zeros((4, 14)), shaft_rate=np.zeros(4), spin_rate=np.zeros(4), n_balls=np.full(4, 10, np.int64),
        cos_base=np.ones((4, 10)), sin_base=np.zeros((4, 10)), wav_offsets=np.zeros(5, np.int64),
        wav_channel=np.zeros(0, np.int64), wav_rate=np.zeros(0), wav_amp=np.zeros((0, 10)),
        wav_phase=np.zeros((0, 10)), geom=np.tile([4.44e-4, 0.178, 0.035, 3.9e-5], (4, 1)), hand=np.ones(4),
        preload=np.zeros(4), clearance=np.zeros(4), kp=np.full(4, 1e10), n_mesh=1, mesh_hz=float(force_hz),
        mesh_shape=1.0 + np.cos(2 * np.pi * tau), k_mean=float(k_mean), static_mesh=DELTA_S,
        rot_rate=np.zeros(0), rot_cos=np.zeros((0, m)), rot_sin=np.zeros((0, m)), tol=1e-14, residual_tol=1.0, max_iter=20,
        reuse_tangent=True, refresh_ratio=modal.REFRESH_RATIO, taps=np.ones(1), steps_per_sample=1,
        first_out_step=1, sub_k=0, dt_f=dt, damping_f=damping, d_inv_f=d_inv, ut_f=np.ascontiguousarray(u.T),
        p_f=np.ascontiguousarray(u.T @ (d_inv[:, None] * u)), to_fine=np.ones(m))


def run(args, n_steps, eta0=None, deta0=None, per_step=False):
    state = modal.new_state(args)
    if eta0 is not None:
        state.eta[:] = eta0
    if deta0 is not None:
        state.deta[:] = deta0
    # consistent initial acceleration: f(0) - c v - w^2 eta
    f0 = -args.k_mean * EPS * DELTA_S * (args.mesh_shape[0] - 1.0)
    omega2 = 1.0 / args.d_inv - 4.0 / args.dt ** 2 - 2.0 / args.dt * args.damping
    state.ddeta[:] = f0 - args.damping * state.deta - omega2 * state.eta
    out = np.zeros((n_steps, state.ring.shape[1]))
    if not per_step:
        status = newmark.integrate(n_steps, 0, args._replace(first_out_step=1), state, out)
        assert status[0] == newmark.OK
        return out[:, 0], state
    eta, vel = [state.eta.copy()], [state.deta.copy()]
    for n in range(n_steps):
        status = newmark.integrate(1, n, args._replace(first_out_step=n + 1), state, out[n:n + 1])
        assert status[0] == newmark.OK
        eta.append(state.eta.copy())
        vel.append(state.deta.copy())
    return np.array(eta), np.array(vel)


def sdof_closed_form(t, omega, zeta, amplitude, force_omega):
    """x'' + 2ζωx' + ω²x = -A cos(Ωt), x(0) = x'(0) = 0."""
    h = -amplitude / (omega ** 2 - force_omega ** 2 + 2j * zeta * omega * force_omega)
    xp = (h * np.exp(1j * force_omega * t)).real
    xp0, vp0 = h.real, (1j * force_omega * h).real
    wd = omega * math.sqrt(1 - zeta ** 2)
    c1 = -xp0
    c2 = (zeta * omega * c1 - vp0) / wd
    return xp + np.exp(-zeta * omega * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.2])
def test_sdof_forced_response_against_closed_form_second_order(zeta):
    omega, force_omega, amplitude = 2 * np.pi * 50.0, 2 * np.pi * 37.0, 3.0
    errors = []
    for dt in (2e-4, 1e-4, 5e-5):
        args = modal_args([omega], [zeta], dt, amplitude, force_omega / (2 * np.pi))
        n = int(round(0.4 / dt))
        x, _ = run(args, n)
        t = dt * np.arange(1, n + 1)
        exact = sdof_closed_form(t, omega, zeta, amplitude, force_omega)
        errors.append(np.max(np.abs(x - exact)) / np.max(np.abs(exact)))
    assert errors[-1] < 2e-3
    rates = [errors[i] / errors[i + 1] for i in range(2)]
    for rate in rates:  # average acceleration is second order
        assert 3.5 < rate < 4.5, (errors, rates)


def test_undamped_free_vibration_conserves_energy_exactly():
    rng = np.random.default_rng(1)
    omega = 2 * np.pi * np.array([12.0, 140.0, 900.0, 4000.0])
    dt = 1e-4  # the 4 kHz mode has ωΔt = 2.5: energy is still conserved
    args = modal_args(omega, np.zeros(4), dt)
    eta0, v0 = rng.normal(size=4), rng.normal(size=4) * omega
    eta, vel = run(args, 3000, eta0, v0, per_step=True)
    energy = 0.5 * (vel ** 2 + omega ** 2 * eta ** 2).sum(axis=1)
    assert np.max(np.abs(energy / energy[0] - 1)) < 1e-10


def test_damped_forced_energy_balance():
    """E_{n+1} - E_n = Δt v̄ (f̄ - c v̄) holds to round-off for average acceleration."""
    omega = 2 * np.pi * np.array([30.0, 75.0])
    zeta = np.array([0.05, 0.01])
    dt, amplitude, f_hz = 2e-4, 2.0, 41.0
    args = modal_args(omega, zeta, dt, amplitude, f_hz, record_gain=np.ones(2))
    eta, vel = run(args, 2000, per_step=True)
    t = dt * np.arange(len(eta))
    energy = 0.5 * (vel ** 2 + omega ** 2 * eta ** 2)
    vbar = 0.5 * (vel[1:] + vel[:-1])
    # the force of each mode is -A (k(t)/k_mean - 1), the kernel interpolating the
    # 4096-point table of 1 + cos(2πτ) linearly: rebuild exactly that force
    tau = (f_hz * t) % 1.0 * 4096
    i = np.floor(tau).astype(int) % 4096
    w = tau - np.floor(tau)
    shape = args.mesh_shape
    f_tab = -amplitude * (shape[i] * (1 - w) + shape[(i + 1) % 4096] * w - 1.0)
    fbar_tab = 0.5 * (f_tab[1:] + f_tab[:-1])[:, None]
    predicted = dt * vbar * (fbar_tab - 2 * zeta * omega * vbar)
    scale = np.abs(np.diff(energy, axis=0)).max()
    assert np.max(np.abs(np.diff(energy, axis=0) - predicted)) < 1e-6 * scale


def test_prewarp_puts_the_discrete_resonance_at_the_physical_frequency():
    """Forced at resonance with a coarse step (ωΔt = 0.6), the prewarped mode has the
    closed-form steady-state amplitude A/(2ζω²) within 1 %; the plain one does not."""
    omega, zeta, dt, amplitude = 2 * np.pi * 1000.0, 0.02, 0.6 / (2 * np.pi * 1000.0), 1.0
    target = amplitude / (2 * zeta * omega ** 2)
    w, z, g, _ = modal.prewarp(np.array([omega]), zeta, dt)
    results = {}
    for name, (om, ze, gain) in {"plain": ([omega], [zeta], 1.0), "prewarp": (w, z, g[0])}.items():
        args = modal_args(om, ze, dt, amplitude, 1000.0, record_gain=np.sqrt([gain]))
        args.u[:, R - 1] *= np.sqrt(gain)
        args = args._replace(ut=np.ascontiguousarray(args.u.T),
                             p=np.ascontiguousarray(args.u.T @ (args.d_inv[:, None] * args.u)))
        n = int(round(1.0 / dt))  # 1000 periods, 1/(ζω) = 8 ms transient
        x, _ = run(args, n)
        results[name] = np.abs(x[-n // 5:]).max()
    assert results["prewarp"] == pytest.approx(target, rel=0.01)
    assert abs(results["plain"] / target - 1) > 0.2


@pytest.mark.parametrize("recipe, sets, retried", [
    ("unity", {"fault.type": "inner", "fault.order": 9}, False),  # Hertz bearings, waviness, mesh
    ("cwru", {"fault.type": "outer"}, False),                      # spall, slip and jitter, rotating load
    ("cwru", {"fault.type": "outer", "fault.size_m": 5.334e-4,     # steps retried as sub-steps
              "simulation.max_newton_iterations": 2}, True),
])
def test_integration_in_chunks_is_bitwise_the_integration_in_one_call(recipe, sets, retried):
    """The kernel keeps everything between calls in its state (the simulation integrates in
    chunks): any split of the steps into calls gives the same bits, records and state."""
    import faultgen
    from faultgen.model import system as sm
    from faultgen.model.faults import fault_inputs

    r = faultgen.load_recipe(recipe, {**sets, "simulation.duration_s": 0.02, "simulation.settle_s": 0.0})
    s = sm.build_system(r)
    seeds = np.random.SeedSequence(r["simulation.seed"]).spawn(3)
    model, _ = modal.prepare(s, r, fault_inputs(s, r, np.random.default_rng(seeds[0]), seeds[2], 0.0))
    model = model._replace(first_out_step=1)
    n_steps = int(round(0.02 / model.dt))
    runs = []
    for bounds in ([0, n_steps], [0, 1, 2, 37, n_steps // 2 + 1, n_steps]):
        state = modal.new_state(model)
        modal.initial_acceleration(model, state)
        out = np.zeros((n_steps // model.steps_per_sample + 1, state.ring.shape[1]))
        for a, b in zip(bounds[:-1], bounds[1:]):
            status = newmark.integrate(b - a, a, model, state, out)
            assert status[0] == newmark.OK
        runs.append((out, state))
    (out1, st1), (out2, st2) = runs
    assert (st1.stats[2] > 0) == retried
    assert np.array_equal(out1, out2)
    for name in st1._fields:
        assert np.array_equal(getattr(st1, name), getattr(st2, name)), name
