"""Newmark (average acceleration) + Newton–Raphson time integration in modal coordinates.

The paper (Fig. 3) projects eq. 12 on a modal basis with constant modal
damping, integrates it with Newmark and solves the equilibrium of every step
with Newton–Raphson. faultgen does the same relative to the static equilibrium
q_s (docs/model.md §9): q = q_s + Φ η + (massless part), with, for the m
dynamic modes,

    η̈ + C̃ η̇ + Ω̃² η = −U h(y, t),     y = Uᵀ η − P_m h(y, t),

U = [Φ_bᵀ, g] (m × r) the rows of the (gain-scaled) modes at the 5 DOFs of each
of the four bearings and the modal mesh vector g = Φᵀ V, and

    h_b = −[F_b(q_s,b + y_b, t) − F_b(q_s,b, 0) + K_b0 y_b]      (Hertz bearings, paper eq. 10)
    h_g = kv(t) (y_g + Vᵀ q_s),  kv = k(t) − k̄                   (mesh, paper eqs. 13–15)

P_m h is the massless (quasi-static) part of the response: the static
correction vectors and the static feedthrough of the prewarped modes
(faultgen.simulation.prewarp). Only the r = 5·4 + 1 = 21 coordinates y are
nonlinear. With the Newmark relations the step equation of the modes is
D η = b − U h with D = a0 + a1 c̃ + ω̃² diagonal and constant, so Newton runs
on y alone:

    y − Uᵀ D⁻¹ b + P h(y) = 0,      P = Uᵀ D⁻¹ U + P_m (r × r, constant),

with tangent I + P ∂h/∂y. Its iterates are exactly those of a dense Newton on
η (a Schur complement). The explicit inverse of the 21 × 21 tangent is kept
from step to step while the iteration contracts (modified Newton) and
refreshed when it does not.

Newmark constants (Bathe, *Finite Element Procedures*, 1996, §9.2.4) for
γ = 1/2, β = 1/4: a0 = 4/Δt², a1 = 2/Δt, a2 = 4/Δt, a3 = 1.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._numba import FASTMATH, borrowing, njit
from ..model.bearing import ball_contact_forces
from ..model.gear import mesh_stiffness_at
from ..model.spall import add_spall_loss, slipped_ball_angles
from ..model.waviness import evaluate_waviness

#: kernel status codes
OK, NOT_CONVERGED, NOT_FINITE = 0, 1, 2

_borrow, _keep_alive = borrowing()

#: per-bearing record columns of the kernel: x, y, z (inner ring relative to the outer ring),
#: radial force, axial force
N_BEARING_COLUMNS = 5


class KernelModel(NamedTuple):
    """Everything the kernel reads and never writes, for one scenario (built by
    :func:`faultgen.solver.modal.prepare`). Units SI; ``nb`` bearings, ``m`` dynamic
    modes, ``r = 5 nb + n_mesh`` nonlinear coordinates, ``na`` output rows."""

    dt: float                   #: time step, s
    damping: np.ndarray         #: (m,) 2 ζ̃ ω̃, 1/s
    d_inv: np.ndarray           #: (m,) 1 / (a0 + a1 c̃ + ω̃²)
    u: np.ndarray               #: (m, r) coupling U (gain-scaled modes at the bearing coordinates, mesh)
    ut: np.ndarray              #: (r, m) Uᵀ, contiguous
    p: np.ndarray               #: (r, r) P = Uᵀ D⁻¹ U + P_m
    ua: np.ndarray              #: (na, m) gain-scaled modes at the output points (x, y, z rows)
    pm: np.ndarray              #: (na, r) massless part at the output points
    n_disp: int                 #: the last n_disp rows of ua also record a displacement
    y_scale: np.ndarray         #: (r,) scale of each coordinate in the convergence test (m per unit)
    hertz: bool                 #: Hertz contacts (False: the linearised "spring" bearings)
    qs_b: np.ndarray            #: (nb, 5) static bearing coordinates
    fb0: np.ndarray             #: (nb, 5) static bearing forces, N
    kb0: np.ndarray             #: (nb, 5, 5) linearised bearing stiffness in the modal basis
    cage_rate: np.ndarray       #: (nb,) signed cage speed without slip, rad/s
    slip: np.ndarray            #: (nb,) mean cage slip fraction s: the cage turns at (1 − s) cage_rate
    jitter: np.ndarray          #: (n_knots_total, zmax) ball-position jitter tables, rad, stacked by bearing
    jitter_offsets: np.ndarray  #: (nb + 1,) int64 rows of bearing b: offsets[b]..offsets[b+1] (empty: none)
    jitter_knot_s: np.ndarray   #: (nb,) time between jitter knots, s
    spall: np.ndarray           #: (nb, spall.N_PARAMS) localized defect of each bearing (kind 0: none)
    shaft_rate: np.ndarray      #: (nb,) signed speed of the inner ring, rad/s (turns an inner-race defect)
    spin_rate: np.ndarray       #: (nb,) ball spin relative to the cage, rad/s (turns a ball defect)
    n_balls: np.ndarray         #: (nb,) int64 ball counts
    cos_base: np.ndarray        #: (nb, zmax) cos 2πj/Z
    sin_base: np.ndarray        #: (nb, zmax)
    wav_offsets: np.ndarray     #: (nb + 1,) int64 waviness terms of bearing b: offsets[b]..offsets[b+1]
    wav_channel: np.ndarray
    wav_rate: np.ndarray
    wav_amp: np.ndarray         #: (n_terms, zmax)
    wav_phase: np.ndarray       #: (n_terms, zmax)
    geom: np.ndarray            #: (nb, 4) d0, α0, Ri, ai
    hand: np.ndarray            #: (nb,)
    preload: np.ndarray         #: (nb,) m
    clearance: np.ndarray       #: (nb,) radial clearance, m
    kp: np.ndarray              #: (nb,) N/m^1.5
    n_mesh: int                 #: 0 or 1
    mesh_hz: float
    mesh_shape: np.ndarray
    k_mean: float
    static_mesh: float
    rot_rate: np.ndarray        #: (nr,) rad/s of the rotating loads
    rot_cos: np.ndarray         #: (nr, m) modal force of cos(Ωt), N per modal unit
    rot_sin: np.ndarray         #: (nr, m) modal force of sin(Ωt)
    tol: float
    residual_tol: float         #: largest accepted residual of the step equation, m (scaled like y)
    max_iter: int
    reuse_tangent: bool
    refresh_ratio: float
    taps: np.ndarray            #: anti-alias FIR
    steps_per_sample: int
    first_out_step: int
    # the retry of a step that does not converge: sub_k sub-steps of dt / sub_k with their own
    # prewarped constants; modal coordinates convert as eta_fine = to_fine * eta
    sub_k: int                  #: sub-steps of a retried step (0: no retry)
    dt_f: float
    damping_f: np.ndarray
    d_inv_f: np.ndarray
    ut_f: np.ndarray
    p_f: np.ndarray
    to_fine: np.ndarray         #: (m,) sqrt(g / g_f), the ratio of the prewarp gains


class KernelState(NamedTuple):
    """What the kernel updates in place between calls."""

    eta: np.ndarray
    deta: np.ndarray
    ddeta: np.ndarray
    h_hist: np.ndarray          #: (3, r) h of the last three steps, for the predictor
    jinv: np.ndarray            #: (r, r) explicit inverse tangent, valid when factored[0] == 1
    factored: np.ndarray        #: (1,) int64
    ring: np.ndarray            #: (len(taps), ncol) filter history
    ring_pos: np.ndarray        #: (1,) int64
    stats: np.ndarray           #: (4,) int64 Newton iterations, factorisations, retried steps, sub-steps


def record_columns(nb: int, na: int, n_disp: int) -> int:
    """Columns of the kernel record: 5 per bearing, na accelerations, na massless displacements, n_disp displacements."""
    return N_BEARING_COLUMNS * nb + 2 * na + n_disp


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _lu_factor(a, piv):
    """In-place LU with partial pivoting of a small dense matrix; returns False if singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        if big == 0.0:
            return False
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _lu_solve(lu, piv, b):
    """Solve in place with the factors of :func:`_lu_factor`."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= lu[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= lu[i, j] * b[j]
        b[i] = s / lu[i, i]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _scaled_max(v, scale):
    """max_k |v_k| scale_k."""
    out = 0.0
    for k in range(v.shape[0]):
        e = abs(v[k]) * scale[k]
        if e > out:
            out = e
    return out


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _matvec(a, x, out):
    """out = a x (a C-contiguous (n, k)), four rows at a time: the four sums share the loads of x
    and overlap their reductions (the rows are short: 10 to 70)."""
    n, k = a.shape
    i = 0
    while i + 4 <= n:
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        for j in range(k):
            xj = x[j]
            s0 += a[i, j] * xj
            s1 += a[i + 1, j] * xj
            s2 += a[i + 2, j] * xj
            s3 += a[i + 3, j] * xj
        out[i] = s0
        out[i + 1] = s1
        out[i + 2] = s2
        out[i + 3] = s3
        i += 4
    while i < n:
        s = 0.0
        for j in range(k):
            s += a[i, j] * x[j]
        out[i] = s
        i += 1


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _bearing_share(p, ph, h, rg, out):
    """out = ph − P[:, rg] h[rg]: of ph = P h, the part of the bearing coordinates of h (the first
    rg; rg = r: no mesh, out = ph)."""
    if rg < ph.shape[0]:
        hg = h[rg]
        for k in range(ph.shape[0]):
            out[k] = ph[k] - p[k, rg] * hg
    else:
        for k in range(ph.shape[0]):
            out[k] = ph[k]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _constant_history(p, v, rg, h_hist, ph_hist, ph):
    """The predictor's history at rest at v: the three rows of h_hist = v, those of ph_hist the
    bearing share of P v (ph: scratch, left = P v)."""
    for k in range(v.shape[0]):
        h_hist[0, k] = v[k]
        h_hist[1, k] = v[k]
        h_hist[2, k] = v[k]
    _matvec(p, v, ph)
    _bearing_share(p, ph, v, rg, ph_hist[0])
    for k in range(v.shape[0]):
        ph_hist[1, k] = ph_hist[0, k]
        ph_hist[2, k] = ph_hist[0, k]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _ball_kinematics(t, cage_rate, slip, n_balls, cos_base, sin_base, jitter, jitter_offsets, jitter_knot_s,
                     wav_offsets, wav_channel, wav_rate, wav_amp, wav_phase, spall, shaft_rate, spin_rate,
                     cpsi, spsi, wav):
    """Ball angles ψj(t) (cos, sin), waviness and localized-defect losses of every bearing at
    time t (once per step; docs/model.md §14, §L.6). The arrays are the fields of
    :class:`KernelModel` of the same names, bound once per kernel call as borrowed views
    (:func:`faultgen._numba.borrowing`): a tuple member taken inside the step loop, and any
    array slice or inlined-function argument of a counted array, costs a reference count
    each time (measured: 2× the step time)."""
    nb = cage_rate.shape[0]
    last_ang = math.nan  # the bearings of one shaft share their cage angle: one cos/sin for them
    ca = 1.0
    sa = 0.0
    for b in range(nb):
        z = n_balls[b]
        j0 = jitter_offsets[b]
        j1 = jitter_offsets[b + 1]
        if j1 > j0:
            slipped_ball_angles(t, cage_rate[b], slip[b], 0.0, jitter[j0:j1, :z], jitter_knot_s[b],
                                cpsi[b, :z], spsi[b, :z])
        else:
            ang = (1.0 - slip[b]) * cage_rate[b] * t
            if ang != last_ang:
                ca = math.cos(ang)
                sa = math.sin(ang)
                last_ang = ang
            for j in range(z):
                cpsi[b, j] = ca * cos_base[b, j] - sa * sin_base[b, j]
                spsi[b, j] = sa * cos_base[b, j] + ca * sin_base[b, j]
        k0 = wav_offsets[b]
        k1 = wav_offsets[b + 1]
        if k1 > k0:
            evaluate_waviness(wav_channel[k0:k1], wav_rate[k0:k1], wav_amp[k0:k1], wav_phase[k0:k1], t, wav[b])
        if spall[b, 0] != 0.0:
            if k1 == k0:  # no waviness wrote the row: start from zero every step
                for j in range(z):
                    wav[b, 4, j] = 0.0
            add_spall_loss(spall[b], cpsi[b, :z], spsi[b, :z], shaft_rate[b] * t,
                           (1.0 - slip[b]) * spin_rate[b] * t, wav[b, 4, :z])


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _nonlinear_terms(y, kv, hertz, qs_b, fb0, kb0, n_balls, geom, hand, preload, clearance, kp, n_mesh,
                     static_mesh, cpsi, spsi, wav, h, hmat, want_stiffness, forces, q5, fb, kb):
    """h(y) at the current time and, if asked, its Jacobian blocks; bearing forces into ``forces``
    (arrays: the :class:`KernelModel` fields of the same names)."""
    nb = qs_b.shape[0]
    for b in range(nb):
        if hertz:
            for i in range(5):
                q5[i] = qs_b[b, i] + y[5 * b + i]
            z = n_balls[b]
            ball_contact_forces(q5, cpsi[b, :z], spsi[b, :z], wav[b], geom[b, 0], geom[b, 1], geom[b, 2],
                                geom[b, 3], hand[b], preload[b], clearance[b], kp[b], fb, kb, want_stiffness)
            for i in range(5):
                s = fb[i] - fb0[b, i]
                for j in range(5):
                    s += kb0[b, i, j] * y[5 * b + j]
                h[5 * b + i] = -s
                forces[b, i] = fb[i]
            if want_stiffness:
                for i in range(5):
                    for j in range(5):
                        hmat[b, i, j] = kb[i, j] - kb0[b, i, j]
        else:
            for i in range(5):
                s = fb0[b, i]
                for j in range(5):
                    s -= kb0[b, i, j] * y[5 * b + j]
                forces[b, i] = s
                h[5 * b + i] = 0.0
                if want_stiffness:
                    for j in range(5):
                        hmat[b, i, j] = 0.0
    if n_mesh:
        r = 5 * nb
        h[r] = kv * (y[r] + static_mesh)


@njit(cache=True, fastmath=FASTMATH)
def nonlinear_terms_at(t, y, model):
    """h(y, t) (r,) and the bearing forces (nb, 5) at time t: the kernel's own terms, for its initial state."""
    nb = model.qs_b.shape[0]
    z = model.cos_base.shape[1]
    cpsi = np.empty((nb, z))
    spsi = np.empty((nb, z))
    wav = np.zeros((nb, 5, z))
    _ball_kinematics(t, model.cage_rate, model.slip, model.n_balls, model.cos_base, model.sin_base, model.jitter,
                     model.jitter_offsets, model.jitter_knot_s, model.wav_offsets, model.wav_channel,
                     model.wav_rate, model.wav_amp, model.wav_phase, model.spall, model.shaft_rate,
                     model.spin_rate, cpsi, spsi, wav)
    kv = model.k_mean * mesh_stiffness_at(t, model.mesh_hz, model.mesh_shape) if model.n_mesh else 0.0
    h = np.empty(5 * nb + model.n_mesh)
    forces = np.zeros((nb, 5))
    _nonlinear_terms(y, kv, model.hertz, model.qs_b, model.fb0, model.kb0, model.n_balls, model.geom, model.hand,
                     model.preload, model.clearance, model.kp, model.n_mesh, model.static_mesh, cpsi, spsi, wav, h,
                     np.zeros((nb, 5, 5)), False, forces, np.empty(5), np.empty(5), np.empty((5, 5)))
    return h, forces


@njit(cache=True, fastmath=FASTMATH)
def rotating_modal_force(t, model, out):
    """Σ_k (c_k cos Ω_k t + s_k sin Ω_k t): the modal force of the rotating loads at time t, into ``out`` (m,)."""
    _rotating_force(t, model.rot_rate, model.rot_cos, model.rot_sin, out)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _rotating_force(t, rot_rate, rot_cos, rot_sin, out):
    m = out.shape[0]
    for i in range(m):
        out[i] = 0.0
    for k in range(rot_rate.shape[0]):
        wt = rot_rate[k] * t
        c = math.cos(wt)
        s = math.sin(wt)
        for i in range(m):
            out[i] += rot_cos[k, i] * c + rot_sin[k, i] * s


@njit(cache=True, fastmath=FASTMATH)
def integrate(n_steps, step0, model, state, out):
    """Advance ``n_steps`` Newmark steps from step index ``step0``; ``state`` is updated in place.

    ``model`` (:class:`KernelModel`) holds the m dynamic modes (``damping`` 2 ζ̃ ω̃,
    ``d_inv``, ``u``, ``ut`` = uᵀ for contiguous loops, ``ua`` the modes at the
    output points), ``p`` includes the massless part and ``pm`` gives its share of
    the output points' displacements. ``state`` (:class:`KernelState`): ``eta,
    deta, ddeta`` (modal), ``h_hist`` (h of the last three steps, for the
    predictor), ``jinv`` and ``factored[0]`` (the explicit inverse of the tangent,
    valid when 1; only with ``reuse_tangent``), ``ring`` and ``ring_pos`` (the
    filter's history), ``stats`` [Newton iterations, factorisations, retried
    steps, sub-steps]. Every field is bound to a local once per call, as a borrowed view
    (:func:`faultgen._numba.borrowing`), and so are the scratch arrays: the step loop
    counts no references.

    Newton stops when its last correction is below ``tol`` and the residual it
    removed (of the iterate before it) below ``residual_tol`` (a small correction
    with a large residual means a stale tangent: refreshed). A step that does not
    converge is retried once as ``sub_k`` sub-steps of ``dt / sub_k`` with their own
    prewarped constants (``*_f``; the modal coordinates scaled by ``to_fine`` and
    back), the predictor restarted from the last converged terms.

    Every step records, per bearing, x, y, z of the inner ring relative to the
    outer ring (m), the radial force magnitude √(Fx² + Fy²) and the axial force
    Fz (N) of the balls on the inner ring; then per output row the Newmark
    acceleration of the dynamic modes (m/s², corrected and completed with the
    massless part after decimation), the massless displacement −``pm`` h, and for
    the last ``n_disp`` rows the dynamic displacement; into ``ring``
    (len(taps), :func:`record_columns`). The FIR ``taps`` is applied at every
    ``steps_per_sample``-th step from ``first_out_step`` on and the filtered
    sample written to ``out[i]``, ``i = (step − first_out_step) //
    steps_per_sample`` (decimation without an internal-rate record).

    Returns
    -------
    (status, step, correction)
        :data:`OK`, or :data:`NOT_CONVERGED` / :data:`NOT_FINITE` with the step
        that failed and the size of its last Newton correction.
    """
    # the model and the state, bound once as borrowed views (no reference counts in the loop)
    dt_c = model.dt
    damping_c = _borrow(model.damping)
    d_inv_c = _borrow(model.d_inv)
    ut_c = _borrow(model.ut)
    p_c = _borrow(model.p)
    ua = _borrow(model.ua)
    pm = _borrow(model.pm)
    n_disp = model.n_disp
    y_scale = _borrow(model.y_scale)
    hertz = model.hertz
    qs_b = _borrow(model.qs_b)
    fb0 = _borrow(model.fb0)
    kb0 = _borrow(model.kb0)
    cage_rate = _borrow(model.cage_rate)
    slip = _borrow(model.slip)
    jitter = _borrow(model.jitter)
    jitter_offsets = _borrow(model.jitter_offsets)
    jitter_knot_s = _borrow(model.jitter_knot_s)
    spall = _borrow(model.spall)
    shaft_rate = _borrow(model.shaft_rate)
    spin_rate = _borrow(model.spin_rate)
    n_balls = _borrow(model.n_balls)
    cos_base = _borrow(model.cos_base)
    sin_base = _borrow(model.sin_base)
    wav_offsets = _borrow(model.wav_offsets)
    wav_channel = _borrow(model.wav_channel)
    wav_rate = _borrow(model.wav_rate)
    wav_amp = _borrow(model.wav_amp)
    wav_phase = _borrow(model.wav_phase)
    geom = _borrow(model.geom)
    hand = _borrow(model.hand)
    preload = _borrow(model.preload)
    clearance = _borrow(model.clearance)
    kp = _borrow(model.kp)
    n_mesh = model.n_mesh
    mesh_hz = model.mesh_hz
    mesh_shape = _borrow(model.mesh_shape)
    k_mean = model.k_mean
    static_mesh = model.static_mesh
    rot_rate = _borrow(model.rot_rate)
    rot_cos = _borrow(model.rot_cos)
    rot_sin = _borrow(model.rot_sin)
    tol = model.tol
    residual_tol = model.residual_tol
    max_iter = model.max_iter
    reuse_tangent = model.reuse_tangent
    refresh_ratio = model.refresh_ratio
    taps = _borrow(model.taps)
    steps_per_sample = model.steps_per_sample
    first_out_step = model.first_out_step
    sub_k = model.sub_k
    to_fine = _borrow(model.to_fine)
    eta = _borrow(state.eta)
    deta = _borrow(state.deta)
    ddeta = _borrow(state.ddeta)
    h_hist_c = _borrow(state.h_hist)
    jinv_c = _borrow(state.jinv)
    factored_c = _borrow(state.factored)
    ring = _borrow(state.ring)
    ring_pos = _borrow(state.ring_pos)
    stats = _borrow(state.stats)
    damping_fc = _borrow(model.damping_f)
    d_inv_fc = _borrow(model.d_inv_f)
    ut_fc = _borrow(model.ut_f)
    p_fc = _borrow(model.p_f)
    dt_f = model.dt_f
    m = d_inv_c.shape[0]
    r = ut_c.shape[0]
    nb = qs_b.shape[0]
    na = ua.shape[0]
    zmax = cos_base.shape[1]
    n_rot = rot_rate.shape[0]
    rg = r - n_mesh  # bearing coordinates; the mesh coordinate (if any) is the last
    ncol = ring.shape[1]
    if ncol != N_BEARING_COLUMNS * nb + 2 * na + n_disp or out.shape[1] != ncol or taps.shape[0] != ring.shape[0]:
        raise ValueError("integrate: ring, out, taps and the output rows do not fit together")
    # scratch arrays: each x_own is kept alive to the end (_keep_alive) for its borrowed view x
    bt_own = np.empty(m)
    bt = _borrow(bt_own)
    grot_own = np.zeros(m)
    grot = _borrow(grot_own)
    cvec_own = np.empty(r)
    cvec = _borrow(cvec_own)
    y_own = np.empty(r)
    y = _borrow(y_own)
    lu_own = np.empty((r, r))
    lu = _borrow(lu_own)
    piv_own = np.empty(r, np.int64)
    piv = _borrow(piv_own)
    h_own = np.empty(r)
    h = _borrow(h_own)
    hmat_own = np.zeros((nb, 5, 5))
    hmat = _borrow(hmat_own)
    fvec_own = np.empty(r)
    fvec = _borrow(fvec_own)
    forces_own = np.zeros((nb, 5))
    forces = _borrow(forces_own)
    wav_own = np.zeros((nb, 5, zmax))
    wav = _borrow(wav_own)
    q5_own = np.empty(5)
    q5 = _borrow(q5_own)
    fb_own = np.empty(5)
    fb = _borrow(fb_own)
    kb_own = np.empty((5, 5))
    kb = _borrow(kb_own)
    cpsi_own = np.empty((nb, zmax))
    cpsi = _borrow(cpsi_own)
    spsi_own = np.empty((nb, zmax))
    spsi = _borrow(spsi_own)
    uh_own = np.empty(m)
    uh = _borrow(uh_own)
    phpred_own = np.empty(r)
    phpred = _borrow(phpred_own)
    col_own = np.empty(r)
    col = _borrow(col_own)
    ones_own = np.ones(m)
    ones = _borrow(ones_own)
    back_own = np.ones(m)
    back = _borrow(back_own)
    if sub_k > 1:
        for i in range(m):
            back[i] = 1.0 / to_fine[i]
    h_hist_f_own = np.empty((3, r))
    h_hist_f = _borrow(h_hist_f_own)
    # P h of the last iterate, and the bearing share of P h of the three h in h_hist (the
    # predictor's extrapolation of P h, an r-vector, rather than a product with P every step);
    # rebuilt from the state at every call, exactly as the steps build it
    ph_own = np.empty(r)
    ph = _borrow(ph_own)
    ph_hist_c_own = np.empty((3, r))
    ph_hist_c = _borrow(ph_hist_c_own)
    ph_hist_f_own = np.empty((3, r))
    ph_hist_f = _borrow(ph_hist_f_own)
    for row in range(3):
        _matvec(p_c, h_hist_c[row], ph)
        _bearing_share(p_c, ph, h_hist_c[row], rg, ph_hist_c[row])
    jinv_f_own = np.empty((r, r))
    jinv_f = _borrow(jinv_f_own)
    factored_f_own = np.zeros(1, np.int64)
    factored_f = _borrow(factored_f_own)
    out_own = out
    out = _borrow(out_own)
    ntaps = taps.shape[0]
    n_out = out.shape[0]
    # the nonzero taps (half-band filters, 2 steps per sample, have every other tap zero)
    nz_taps_own = np.empty(ntaps, np.int64)
    nz_taps = _borrow(nz_taps_own)
    n_nz = 0
    for j in range(ntaps):
        if taps[j] != 0.0:
            nz_taps[n_nz] = j
            n_nz += 1
    rec_own = np.empty(ncol)
    rec = _borrow(rec_own)
    base_a = N_BEARING_COLUMNS * nb
    res = 0.0
    for n in range(n_steps):
        t_step = (step0 + n + 1) * dt_c
        # attempt 0: the step; on failure (and with sub_k > 1) attempts 1..sub_k: its
        # sub-steps in the fine model's coordinates
        attempt = 0
        while True:
            if attempt == 0:
                t = t_step
                dt, damping, d_inv, ut, p, fsc = dt_c, damping_c, d_inv_c, ut_c, p_c, ones
                h_hist, ph_hist, jinv, factored = h_hist_c, ph_hist_c, jinv_c, factored_c
            else:
                t = t_step - dt_c + attempt * dt_f
                dt, damping, d_inv, ut, p, fsc = dt_f, damping_fc, d_inv_fc, ut_fc, p_fc, back
                h_hist, ph_hist, jinv, factored = h_hist_f, ph_hist_f, jinv_f, factored_f
            a0 = 4.0 / (dt * dt)
            a1 = 2.0 / dt
            a2 = 4.0 / dt
            # right-hand side of the step equation D η = b − U h (+ the rotating loads)
            if n_rot > 0:
                _rotating_force(t, rot_rate, rot_cos, rot_sin, grot)
                for i in range(m):
                    b_i = a0 * eta[i] + a2 * deta[i] + ddeta[i] + damping[i] * (a1 * eta[i] + deta[i]) \
                        + fsc[i] * grot[i]
                    bt[i] = d_inv[i] * b_i
            else:
                for i in range(m):
                    b_i = a0 * eta[i] + a2 * deta[i] + ddeta[i] + damping[i] * (a1 * eta[i] + deta[i])
                    bt[i] = d_inv[i] * b_i
            _matvec(ut, bt, cvec)
            if hertz:
                _ball_kinematics(t, cage_rate, slip, n_balls, cos_base, sin_base, jitter, jitter_offsets,
                                 jitter_knot_s, wav_offsets, wav_channel, wav_rate, wav_amp, wav_phase, spall,
                                 shaft_rate, spin_rate, cpsi, spsi, wav)
            kv = k_mean * mesh_stiffness_at(t, mesh_hz, mesh_shape) if n_mesh else 0.0
            # predictor: the step equation y = c − P h(y) solved with the bearing terms
            # extrapolated from the last three steps (their share of P h is: an r-vector,
            # no product with P) and the mesh term, which is linear in y_g with the known
            # kv(t), solved exactly
            for k in range(r):
                phpred[k] = 3.0 * ph_hist[0, k] - 3.0 * ph_hist[1, k] + ph_hist[2, k]
            if n_mesh:
                yg = (cvec[rg] - p[rg, rg] * kv * static_mesh - phpred[rg]) / (1.0 + p[rg, rg] * kv)
                hg = kv * (yg + static_mesh)
                for k in range(r):
                    y[k] = cvec[k] - phpred[k] - p[k, rg] * hg
            else:
                for k in range(r):
                    y[k] = cvec[k] - phpred[k]
            status = NOT_CONVERGED
            dy_prev = 0.0
            res = 0.0
            for it in range(max_iter):
                refresh = (factored[0] == 0) or (not reuse_tangent)
                _nonlinear_terms(y, kv, hertz, qs_b, fb0, kb0, n_balls, geom, hand, preload, clearance, kp, n_mesh,
                                 static_mesh, cpsi, spsi, wav, h, hmat, refresh, forces, q5, fb, kb)
                _matvec(p, h, ph)
                for k in range(r):
                    fvec[k] = ph[k] + (y[k] - cvec[k])
                if refresh:
                    stats[1] += 1
                    # tangent I + P H with H = blockdiag(hmat[b], kv)
                    for i in range(r):
                        for b in range(nb):
                            for jj in range(5):
                                s = 0.0
                                for kk in range(5):
                                    s += p[i, 5 * b + kk] * hmat[b, kk, jj]
                                lu[i, 5 * b + jj] = s
                        if n_mesh:
                            lu[i, r - 1] = p[i, r - 1] * kv
                        lu[i, i] += 1.0
                    if not _lu_factor(lu, piv):
                        factored[0] = 0
                        break
                    if reuse_tangent:
                        # explicit inverse: a matrix-vector product per iteration is
                        # several times faster than two triangular solves at this size
                        for j in range(r):
                            for k in range(r):
                                col[k] = 0.0
                            col[j] = 1.0
                            _lu_solve(lu, piv, col)
                            for k in range(r):
                                jinv[k, j] = col[k]
                    factored[0] = 1
                stats[0] += 1
                fres = -1.0  # the residual's size, computed only when the correction is small
                if not reuse_tangent:  # exact Newton: one use of the factors, solve directly
                    fres = _scaled_max(fvec, y_scale)
                    _lu_solve(lu, piv, fvec)
                    for k in range(r):
                        col[k] = fvec[k]
                else:
                    _matvec(jinv, fvec, col)
                res = 0.0
                finite = True
                for k in range(r):
                    y[k] -= col[k]
                    e = abs(col[k]) * y_scale[k]
                    if e > res:
                        res = e
                    if not (e < 1e300):  # NaN compares false: it would never raise the maximum
                        finite = False
                if not finite:
                    factored[0] = 0
                    status = NOT_FINITE
                    res = math.inf
                    break
                if res <= tol and fres < 0.0:
                    fres = _scaled_max(fvec, y_scale)
                if res <= tol and fres <= residual_tol:
                    status = OK
                    break
                if res <= tol:
                    factored[0] = 0  # a small step but a large residual: the tangent is stale
                elif it > 0 and res > refresh_ratio * dy_prev:
                    factored[0] = 0  # poor contraction: refresh the tangent at the next iterate
                dy_prev = res
            if status == OK:
                for k in range(r):
                    h_hist[2, k] = h_hist[1, k]
                    h_hist[1, k] = h_hist[0, k]
                    h_hist[0, k] = h[k]
                    ph_hist[2, k] = ph_hist[1, k]
                    ph_hist[1, k] = ph_hist[0, k]
                _bearing_share(p, ph, h, rg, ph_hist[0])
                # modal update with the converged nonlinear terms
                # U h by columns (axpy over the m modes: no reductions of r-long rows)
                for i in range(m):
                    uh[i] = 0.0
                for k in range(r):
                    hk = h[k]
                    for i in range(m):
                        uh[i] += ut[k, i] * hk
                for i in range(m):
                    e_new = bt[i] - d_inv[i] * uh[i]
                    acc = a0 * (e_new - eta[i]) - a2 * deta[i] - ddeta[i]
                    deta[i] = deta[i] + 0.5 * dt * (ddeta[i] + acc)
                    ddeta[i] = acc
                    eta[i] = e_new
            else:
                factored[0] = 0
            if attempt == 0:
                if status == OK or status == NOT_FINITE or sub_k <= 1:
                    break
                stats[2] += 1  # retry as sub-steps, in the fine model's coordinates
                for i in range(m):
                    eta[i] *= to_fine[i]
                    deta[i] *= to_fine[i]
                    ddeta[i] *= to_fine[i]
                _constant_history(p_fc, h_hist_c[0], rg, h_hist_f, ph_hist_f, ph)
                factored_f[0] = 0
                attempt = 1
                continue
            stats[3] += 1
            if status != OK or attempt == sub_k:
                for i in range(m):
                    eta[i] *= back[i]
                    deta[i] *= back[i]
                    ddeta[i] *= back[i]
                if status == OK:
                    _constant_history(p_c, h, rg, h_hist_c, ph_hist_c, ph)
                factored_c[0] = 0
                break
            attempt += 1
        if status != OK:
            return status, step0 + n, res
        # outputs: record, filter, decimate
        for b in range(nb):
            base = N_BEARING_COLUMNS * b
            for c in range(3):
                rec[base + c] = qs_b[b, c] + y[5 * b + c]
            rec[base + 3] = math.sqrt(forces[b, 0] ** 2 + forces[b, 1] ** 2)
            rec[base + 4] = forces[b, 2]
        _matvec(ua, ddeta, rec[base_a:base_a + na])
        # massless part of the output displacements, −P_m h (its acceleration is
        # added after decimation, by a band-limited second derivative)
        _matvec(pm, h, rec[base_a + na:base_a + 2 * na])
        for row in range(na):
            rec[base_a + na + row] = -rec[base_a + na + row]
        if n_disp > 0:
            _matvec(ua[na - n_disp:], eta, rec[base_a + 2 * na:base_a + 2 * na + n_disp])
        pos = ring_pos[0]
        for c in range(ncol):
            ring[pos, c] = rec[c]
        ring_pos[0] = (pos + 1) % ntaps
        step = step0 + n + 1
        rel = step - first_out_step
        if rel >= 0 and rel % steps_per_sample == 0:
            i_out = rel // steps_per_sample
            if i_out < n_out:
                for c in range(ncol):
                    rec[c] = 0.0
                # the nonzero taps four at a time: one pass over the accumulated row per four
                q = 0
                while q + 4 <= n_nz:
                    i0 = pos - nz_taps[q]
                    i1 = pos - nz_taps[q + 1]
                    i2 = pos - nz_taps[q + 2]
                    i3 = pos - nz_taps[q + 3]
                    i0 += ntaps if i0 < 0 else 0
                    i1 += ntaps if i1 < 0 else 0
                    i2 += ntaps if i2 < 0 else 0
                    i3 += ntaps if i3 < 0 else 0
                    t0 = taps[nz_taps[q]]
                    t1 = taps[nz_taps[q + 1]]
                    t2 = taps[nz_taps[q + 2]]
                    t3 = taps[nz_taps[q + 3]]
                    for c in range(ncol):
                        rec[c] += t0 * ring[i0, c] + t1 * ring[i1, c] + t2 * ring[i2, c] + t3 * ring[i3, c]
                    q += 4
                while q < n_nz:
                    idx = pos - nz_taps[q]
                    idx += ntaps if idx < 0 else 0
                    tj = taps[nz_taps[q]]
                    for c in range(ncol):
                        rec[c] += tj * ring[idx, c]
                    q += 1
                for c in range(ncol):
                    out[i_out, c] = rec[c]
    # the arrays behind the borrowed views live to here
    _keep_alive((bt_own, grot_own, cvec_own, y_own, lu_own, piv_own, h_own, hmat_own, fvec_own, forces_own, wav_own,
                 q5_own, fb_own, kb_own, cpsi_own, spsi_own, uh_own, phpred_own, col_own, ones_own, back_own,
                 h_hist_f_own, ph_own, ph_hist_c_own, ph_hist_f_own, jinv_f_own, factored_f_own, out_own, rec_own,
                 nz_taps_own))
    return OK, step0 + n_steps, 0.0
