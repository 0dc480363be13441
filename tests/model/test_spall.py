"""Tests of faultgen.model.spall: localized-defect geometry, the loss kernel, cage slip and jitter.

References are independent of the code: the circle geometry of a sphere bridging a gap on a
curved race (derived in the test), the Hertz rolling-direction curvatures of
Harris & Kotzalas, scipy's Tukey window, the published CWRU 6205
fault frequencies (BPFO 107.36, BPFI 162.19, 2 fb 141.17 Hz at 29.95 Hz), the pure-rolling
contact speed v = omega_i Dm (1 - gamma^2) / 4, and the interval statistics of a jittered
impact train (Randall & Antoni 2011).
"""
import math

import numpy as np
import pytest
from scipy.signal.windows import tukey

from faultgen.errors import InputError
from faultgen.model import bearing as B
from faultgen.model.bearing import BearingGeometry, bearing_frequencies
from faultgen.model.spall import (
    JITTER_BOUND_FRACTION, Spall, add_spall_loss, angular_half_width_rad, edge_pivot_drop_m,
    effective_drop_m, effective_radius_m, jitter_history, jitter_table, no_spall_parameters,
    ball_turns_hit, race_contact_radius_m, round_pit_drop_m, slipped_ball_angles, spall_loss_history,
    spall_parameters, support_loss_fraction,
)

DB, DM = 7.94e-3, 39.04e-3                      # CWRU drive-end 6205-2RS JEM SKF
CWRU = BearingGeometry(9, DB, DM, 0.52 * DB, 0.53 * DB, 0.0)
Z = 9
R_BALL = DB / 2
FR = 29.95                                       # 1797 rpm
FREQ = bearing_frequencies(CWRU, FR)
FC, FB = FREQ["cage_hz"], FREQ["ball_spin_hz"]
LOAD = -0.5 * math.pi                            # static load along -y


def test_cwru_fault_frequencies_are_the_published_ones():
    # the kinematics that drive the timing tests below (Harris; CWRU data center: 3.5848,
    # 5.4152, 4.7135 x shaft speed)
    assert FREQ["ball_pass_outer_hz"] == pytest.approx(107.36, abs=0.01)
    assert FREQ["ball_pass_inner_hz"] == pytest.approx(162.19, abs=0.01)
    assert 2 * FB == pytest.approx(141.17, abs=0.01)
    assert FREQ["ball_pass_outer_hz"] / FR == pytest.approx(3.5848, abs=2e-4)
    assert FREQ["ball_pass_inner_hz"] / FR == pytest.approx(5.4152, abs=2e-4)
    assert 2 * FB / FR == pytest.approx(4.7135, abs=2e-4)


# --------------------------------------------------------------------------- geometry
def test_race_radii_and_effective_radii():
    assert race_contact_radius_m(CWRU, "inner") == pytest.approx((DM - DB) / 2, rel=1e-12)
    assert race_contact_radius_m(CWRU, "outer") == pytest.approx((DM + DB) / 2, rel=1e-12)
    # R_eff is the Hertz rolling-direction radius 1 / (rho_I1 + rho_II1), with Harris &
    # Kotzalas' curvatures rho_I1 = 2/Db, rho_II1 = +-(2/Db) gamma / (1 -+ gamma)
    gamma = DB / DM
    for race, rho_ii1 in (("inner", (2 / DB) * gamma / (1 - gamma)),
                          ("outer", -(2 / DB) * gamma / (1 + gamma))):
        assert effective_radius_m(CWRU, race) == pytest.approx(1.0 / (2 / DB + rho_ii1), rel=1e-12)
    assert effective_radius_m(CWRU, "inner") < R_BALL < effective_radius_m(CWRU, "outer")


def test_angular_half_widths():
    size = 0.533e-3
    assert angular_half_width_rad(CWRU, "inner", size) == pytest.approx(size / (DM - DB), rel=1e-12)
    assert angular_half_width_rad(CWRU, "outer", size) == pytest.approx(size / (DM + DB), rel=1e-12)
    assert angular_half_width_rad(CWRU, "ball", size) == pytest.approx(size / DB, rel=1e-12)


def test_edge_pivot_drop_closed_form():
    r = 3.2e-3
    e = np.array([-1e-4, 0.0, 1e-6, 1e-4, 1e-3, 3.1e-3, 3.2e-3, 5e-3])
    ref = np.where(e <= 0, 0.0, np.where(e < r, r - np.sqrt(np.clip(r * r - e * e, 0, None)), r))
    assert np.allclose(edge_pivot_drop_m(e, r), ref, rtol=1e-12, atol=1e-18)
    # small-e limit: the parabola e^2 / 2R
    assert edge_pivot_drop_m(1e-6, r) == pytest.approx(1e-12 / (2 * r), rel=1e-9)


@pytest.mark.parametrize("size", [0.178e-3, 0.356e-3, 0.533e-3, 0.711e-3, 2e-3])
def test_effective_drop_against_the_exact_bridging_geometry(size):
    """A sphere of radius r bridging a gap of arc length L on a race of radius R (circle
    intersection): inner (Ri + r) - [Ri cos phi + sqrt(r^2 - Ri^2 sin^2 phi)], outer
    Ro cos phi - sqrt(r^2 - Ro^2 sin^2 phi) - (Ro - r), phi = L / 2R. The R_eff form agrees
    to a relative (L / 2 R_eff)^2; the ball radius alone would be off by ~20 %."""
    deep = 1.0
    ri, ro = (DM - DB) / 2, (DM + DB) / 2
    phi = size / (2 * ri)
    exact_in = (ri + R_BALL) - (ri * math.cos(phi) + math.sqrt(R_BALL**2 - ri**2 * math.sin(phi) ** 2))
    phi = size / (2 * ro)
    exact_out = ro * math.cos(phi) - math.sqrt(R_BALL**2 - ro**2 * math.sin(phi) ** 2) - (ro - R_BALL)
    for race, exact in (("inner", exact_in), ("outer", exact_out)):
        r_eff = effective_radius_m(CWRU, race)
        got = effective_drop_m(size, deep, r_eff)
        assert abs(got / exact - 1) < (size / (2 * r_eff)) ** 2
        with_ball_radius = effective_drop_m(size, deep, R_BALL)
        assert abs(with_ball_radius / exact - 1) > 0.15


def test_effective_drop_saturates_at_the_depth():
    r_eff = effective_radius_m(CWRU, "inner")
    size = 0.533e-3
    geometric = r_eff - math.sqrt(r_eff**2 - size**2 / 4)
    for depth in (geometric * 1.0001, 0.28e-3, 1.27e-3, 1.0):
        assert effective_drop_m(size, depth, r_eff) == pytest.approx(geometric, rel=1e-12)
    assert effective_drop_m(size, 0.5 * geometric, r_eff) == 0.5 * geometric
    assert effective_drop_m(size, 0.0, r_eff) == 0.0


# --------------------------------------------------------------------------- profile
def _sweep_outer(spall, n=4001, span=1.5):
    """Loss of ball 0 as it is swept across an outer defect at the load angle (other balls
    half a pitch away or more). Returns arc position u (m) and loss (m)."""
    p = spall_parameters(spall, CWRU, LOAD)
    ro = race_contact_radius_m(CWRU, "outer")
    u = np.linspace(-span * spall.size_m / 2, span * spall.size_m / 2, n)
    psi = LOAD + u[:, None] / ro + 2 * np.pi * np.arange(Z) / Z
    loss = spall_loss_history(p, psi, 0.0, 0.0)
    assert np.all(loss[:, 1:] == 0.0)
    return u, loss[:, 0], p


@pytest.mark.parametrize("profile", ["sharp", "smoothed"])
@pytest.mark.parametrize("size", [0.178e-3, 0.533e-3, 2e-3])
def test_profile_continuous_zero_outside_maximal_at_centre(profile, size):
    depth = 0.28e-3
    sp = Spall("outer", size, depth, profile=profile, edge_fraction=0.4)
    u, h, p = _sweep_outer(sp)
    r_eff = effective_radius_m(CWRU, "outer")
    h_eff = effective_drop_m(size, depth, r_eff)
    half = size / 2
    outside = np.abs(u) >= half * (1 + 1e-9)
    assert np.all(h[outside] == 0.0)
    assert np.all(h[np.abs(u) < half * (1 - 1e-9)] > 0.0)
    centre = np.argmin(np.abs(u))
    assert u[centre] == pytest.approx(0.0, abs=1e-15)
    assert h[centre] == pytest.approx(h_eff, rel=1e-9)
    assert h.max() == pytest.approx(h_eff, rel=1e-9)
    assert np.allclose(h, h[::-1], rtol=1e-9, atol=1e-15)          # symmetric
    # continuity: every jump is bounded by the largest slope times the step
    du = u[1] - u[0]
    if profile == "sharp":
        e = min(half, 0.999 * r_eff)
        slope = e / math.sqrt(r_eff**2 - e**2)
    else:
        slope = h_eff * math.pi / (2 * 0.4 * half)
    assert np.max(np.abs(np.diff(h))) <= slope * du * 1.001


def test_sharp_profile_is_the_edge_pivot_drop():
    size, depth = 0.533e-3, 0.28e-3
    u, h, _ = _sweep_outer(Spall("outer", size, depth))
    r = effective_radius_m(CWRU, "outer")
    e = np.clip(size / 2 - np.abs(u), 0, None)
    ref = np.minimum(r - np.sqrt(r * r - e * e), depth)
    # u is recovered from the angle through atan2 of rounded cos/sin: ~1e-16 rad * Ro
    assert np.allclose(h, ref, rtol=1e-7, atol=1e-17)
    # the centre kink: slopes +-(L/2)/sqrt(R^2 - L^2/4) on either side (the exit impact)
    i = np.argmin(np.abs(u))
    du = u[1] - u[0]
    expected = (size / 2) / math.sqrt(r * r - size**2 / 4)
    assert (h[i] - h[i - 1]) / du == pytest.approx(expected, rel=2e-3)
    assert (h[i + 1] - h[i]) / du == pytest.approx(-expected, rel=2e-3)


def test_shallow_sharp_spall_has_a_flat_bottom_at_its_depth():
    size = 2e-3
    r = effective_radius_m(CWRU, "outer")
    depth = 0.25 * (r - math.sqrt(r * r - size**2 / 4))
    u, h, _ = _sweep_outer(Spall("outer", size, depth))
    assert h.max() == depth
    e = size / 2 - np.abs(u)
    reach = e ** 2 / (r + np.sqrt(r * r - e * e))
    assert np.all(h[(e > 0) & (reach >= depth * (1 + 1e-9))] == depth)


@pytest.mark.parametrize("fraction", [0.1, 0.5, 1.0])
def test_smoothed_profile_is_a_tukey_window(fraction):
    size, depth = 0.711e-3, 0.3e-3
    p = spall_parameters(Spall("outer", size, depth, profile="smoothed", edge_fraction=fraction),
                         CWRU, LOAD)
    m = 1001
    u = np.linspace(-size / 2, size / 2, m)
    ro = race_contact_radius_m(CWRU, "outer")
    psi = LOAD + u[:, None] / ro + 2 * np.pi * np.arange(Z) / Z
    h = spall_loss_history(p, psi, 0.0, 0.0)[:, 0]
    h_eff = effective_drop_m(size, depth, effective_radius_m(CWRU, "outer"))
    assert np.allclose(h, h_eff * tukey(m, alpha=fraction), rtol=1e-6, atol=1e-9 * h_eff)


def test_deeper_spall_than_the_ball_can_drop_changes_nothing():
    t = np.arange(0, 0.05, 2e-6)
    psi = 2 * np.pi * FC * t[:, None] + 2 * np.pi * np.arange(Z) / Z
    for location in ("inner", "outer", "ball"):
        losses = [spall_loss_history(spall_parameters(Spall(location, 0.533e-3, d, ball_index=4), CWRU),
                                     psi, 2 * np.pi * FR * t, 2 * np.pi * FB * t)
                  for d in (0.28e-3, 1.27e-3)]
        assert losses[0].max() > 0
        assert np.array_equal(losses[0], losses[1])


def test_kernel_adds_and_no_spall_adds_nothing():
    psi = LOAD + 2 * np.pi * np.arange(Z) / Z
    c, s = np.cos(psi), np.sin(psi)
    w = np.linspace(1e-6, 2e-6, Z)
    before = w.copy()
    add_spall_loss(no_spall_parameters(), c, s, 0.3, 0.7, w)
    assert np.array_equal(w, before)
    p = spall_parameters(Spall("outer", 0.533e-3, 0.3e-3), CWRU, LOAD)
    add_spall_loss(p, c, s, 0.0, 0.0, w)
    h_eff = effective_drop_m(0.533e-3, 0.3e-3, effective_radius_m(CWRU, "outer"))
    assert w[0] == pytest.approx(before[0] + h_eff, rel=1e-12)
    assert np.array_equal(w[1:], before[1:])


# --------------------------------------------------------------------------- position convention
@pytest.mark.parametrize("position, clock_angle", [(0.0, LOAD), (90.0, 0.0), (180.0, 0.5 * math.pi)])
def test_outer_position_is_measured_from_the_load_direction(position, clock_angle):
    p = spall_parameters(Spall("outer", 0.533e-3, 0.3e-3, position_deg=position), CWRU, LOAD)
    psi = clock_angle + 2 * np.pi * np.arange(Z) / Z
    w = np.zeros(Z)
    add_spall_loss(p, np.cos(psi), np.sin(psi), 0.0, 0.0, w)
    assert w[0] > 0 and np.all(w[1:] == 0)


def test_at_6_unloads_the_load_zone_and_at_12_does_not():
    """The static load pushes the inner ring along the load direction: the ball there is the
    most loaded one (Hertz kernel, radial clearance). A defect @6 under it lowers the bearing
    force; @12, outside the load zone, it changes nothing."""
    kp = B.hertz_constant(CWRU)
    clearance = 5e-6
    q = np.array([0.0, -(clearance + 4e-6), 0.0, 0.0, 0.0])     # ring pushed down (-y)
    psi = LOAD + 2 * np.pi * np.arange(Z) / Z                  # ball 0 at the bottom
    f_healthy, _ = B.bearing_force(q, psi, CWRU, kp, radial_clearance_m=clearance)
    results = {}
    for position in (0.0, 180.0):
        p = spall_parameters(Spall("outer", 0.533e-3, 0.3e-3, position_deg=position), CWRU, LOAD)
        wav = np.zeros((5, Z))
        psi_d = psi + (math.pi if position else 0.0)            # ball 0 now over the defect
        add_spall_loss(p, np.cos(psi_d), np.sin(psi_d), 0.0, 0.0, wav[4])
        results[position] = B.bearing_force(q, psi_d, CWRU, kp, waviness=wav, radial_clearance_m=clearance)[0]
    f_healthy_12, _ = B.bearing_force(q, psi + math.pi, CWRU, kp, radial_clearance_m=clearance)
    assert f_healthy[1] > 0
    assert results[0.0][1] < 0.9 * f_healthy[1]                 # @6: load lost
    assert np.array_equal(results[180.0], f_healthy_12)          # @12: unloaded ball anyway


# --------------------------------------------------------------------------- timing from the kinematics
def _passes(loss_any, dt):
    """(centre times, durations) of the runs where some ball is over the defect."""
    on = loss_any > 0
    edges = np.diff(on.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1) + 1
    if on[0]:
        ends = ends[1:]
    starts = starts[: ends.size]
    return 0.5 * (starts + ends - 1) * dt, (ends - starts) * dt


def _history(spall, duration, dt, slip=0.0, table=None, knot=1.0):
    t = np.arange(0.0, duration, dt)
    psi = (1 - slip) * 2 * np.pi * FC * t[:, None] + 2 * np.pi * np.arange(Z) / Z + 0.123
    if table is not None:
        psi = psi + jitter_history(table, knot, t)
    p = spall_parameters(spall, CWRU, LOAD)
    return t, spall_loss_history(p, psi, 2 * np.pi * FR * t, 2 * np.pi * (1 - slip) * FB * t)


@pytest.mark.parametrize("location, rate_hz", [("outer", 107.36), ("inner", 162.19), ("ball", 141.17)])
def test_passes_are_spaced_by_the_fault_period(location, rate_hz):
    dt = 1e-6
    _, loss = _history(Spall(location, 0.178e-3, 0.3e-3, ball_index=2), 0.1, dt)
    centres, _ = _passes(loss.max(axis=1), dt)
    intervals = np.diff(centres)
    assert intervals.size >= 8
    published = 0.006 / rate_hz**2                   # the rates are published to 0.01 Hz
    assert np.all(np.abs(intervals - 1 / rate_hz) < published + 2 * dt)
    assert np.mean(intervals) == pytest.approx(1 / rate_hz, abs=published + 2 * dt / intervals.size)
    if location == "ball":
        assert np.all(loss[:, np.arange(Z) != 2] == 0)            # one ball only


def test_ball_defect_alternates_races_with_their_own_drops():
    dt = 1e-6
    size = 0.533e-3
    _, loss = _history(Spall("ball", size, 0.3e-3, ball_index=5), 0.05, dt)
    centres, _ = _passes(loss[:, 5], dt)
    peaks = [loss[int(round(c / dt)), 5] for c in centres]
    h_in = effective_drop_m(size, 0.3e-3, effective_radius_m(CWRU, "inner"))
    h_out = effective_drop_m(size, 0.3e-3, effective_radius_m(CWRU, "outer"))
    # spin angle 0 at t = 0: outer-race contact first (its first pass is cut at t = 0)
    kinds = [min((abs(pk - h_in), "in"), (abs(pk - h_out), "out"))[1] for pk in peaks]
    assert all(a != b for a, b in zip(kinds, kinds[1:]))
    for pk in peaks:
        assert min(abs(pk - h_in) / h_in, abs(pk - h_out) / h_out) < 0.02   # peak sampled within 1 µs


def test_ball_defect_misses_the_races_on_the_turns_drawn_and_only_those():
    """With hit probability p the defect meets both races on a turn or on neither, as often as a
    Bernoulli(p) draw per turn says (binomial bound), on the turns :func:`ball_turns_hit` names."""
    dt = 2e-6
    size, p_hit, seed = 0.533e-3, 0.4, 987654321
    t, full = _history(Spall("ball", size, 0.3e-3, ball_index=3), 0.5, dt)
    _, part = _history(Spall("ball", size, 0.3e-3, ball_index=3, hit_probability=p_hit, hit_seed=seed), 0.5, dt)
    spin = 2 * np.pi * FB * t
    turn = np.floor((spin + 0.5 * np.pi) / (2 * np.pi)).astype(np.int64) + (1 << 20)
    hit = ball_turns_hit(p_hit, seed, turn)
    np.testing.assert_array_equal(part[:, 3], np.where(hit, full[:, 3], 0.0))   # same loss on a hit, none on a miss
    turns = np.unique(turn[1:-1])                                               # whole turns
    n, hits = turns.size, ball_turns_hit(p_hit, seed, turns).sum()
    assert n > 30 and abs(hits - p_hit * n) < 4 * math.sqrt(n * p_hit * (1 - p_hit))
    draws = ball_turns_hit(0.25, 42, np.arange(1 << 20, (1 << 20) + 40000))
    assert abs(draws.mean() - 0.25) < 4 * math.sqrt(0.25 * 0.75 / draws.size)
    assert 0.15 < np.mean(draws[1:] & draws[:-1]) / 0.25 < 0.35                # successive turns independent
    assert not np.array_equal(draws, ball_turns_hit(0.25, 43, np.arange(1 << 20, (1 << 20) + 40000)))


@pytest.mark.parametrize("location, size", [("inner", 0.178e-3), ("inner", 0.533e-3), ("outer", 0.533e-3),
                                            ("ball", 0.533e-3)])
def test_pass_duration_is_size_over_contact_speed(location, size):
    """Pure rolling moves the contact over both races and the ball at
    v = omega_i Dm (1 - gamma^2) / 4 (1.761 m/s here); a pass lasts L / v (≈ 0.1 ms for the
    0.18 mm inner pit)."""
    dt = 0.5e-6
    g = DB / DM
    v = 2 * np.pi * FR * DM * (1 - g * g) / 4
    _, loss = _history(Spall(location, size, 0.3e-3, ball_index=0), 0.04, dt)
    _, durations = _passes(loss.max(axis=1), dt)
    assert durations.size >= 3
    assert np.all(np.abs(durations - size / v) <= 2 * dt)
    if location == "inner" and size < 0.2e-3:
        assert size / v == pytest.approx(0.1e-3, rel=0.05)


# --------------------------------------------------------------------------- slip and jitter
def test_slip_lowers_the_cage_pass_rates():
    dt = 2e-6
    slip = 0.02
    for location, nominal, slipped in (
            ("outer", Z * FC, Z * FC * (1 - slip)),                       # BPFO (1 - s)
            ("inner", Z * (FR - FC), Z * (FR - FC * (1 - slip)))):       # the shaft does not slip
        _, loss = _history(Spall(location, 0.356e-3, 0.3e-3), 0.2, dt, slip=slip)
        centres, _ = _passes(loss.max(axis=1), dt)
        rate = (centres.size - 1) / (centres[-1] - centres[0])
        assert rate == pytest.approx(slipped, rel=1e-4)
        assert abs(rate / nominal - 1) > 0.5 * slip * (FC / (FR - FC) if location == "inner" else 1)
    _, loss = _history(Spall("outer", 0.356e-3, 0.3e-3), 0.2, dt)
    centres, _ = _passes(loss.max(axis=1), dt)
    assert (centres.size - 1) / (centres[-1] - centres[0]) == pytest.approx(Z * FC, rel=1e-4)


def test_jitter_table_is_reproducible_and_has_the_stated_statistics():
    sigma = 0.01
    a = jitter_table(Z, 20.0, 1 / 107.36, sigma, 1234)
    b = jitter_table(Z, 20.0, 1 / 107.36, sigma, 1234)
    c = jitter_table(Z, 20.0, 1 / 107.36, sigma, 1235)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.shape == (math.ceil(20.0 * 107.36) + 2, Z)
    pitch = 2 * np.pi / Z
    n = a.size
    assert abs(a.mean()) < 4 * sigma * pitch / math.sqrt(n)
    assert a.std() == pytest.approx(sigma * pitch, rel=4 / math.sqrt(2 * n))
    # balls independent of each other
    corr = np.corrcoef(a.T)
    assert np.max(np.abs(corr - np.eye(Z))) < 4 / math.sqrt(a.shape[0])
    assert np.array_equal(jitter_table(Z, 1.0, 0.01, 0.0, 7), np.zeros((102, Z)))


def test_jitter_interpolation_hits_the_knots_and_keeps_the_variance():
    knot = 1e-3
    sigma = 0.05
    pitch = 2 * np.pi / Z
    table = jitter_table(Z, 0.05, knot, sigma, 3)
    assert np.allclose(jitter_history(table, knot, np.arange(table.shape[0]) * knot), table,
                       rtol=0, atol=1e-15)
    t = np.linspace(0, (table.shape[0] - 1) * knot, 20001)
    eps = jitter_history(table, knot, t)
    k = np.minimum((t / knot).astype(int), table.shape[0] - 2)
    reach = np.maximum(np.abs(table[k]), np.abs(table[k + 1]))
    assert np.all(np.abs(eps) <= math.sqrt(2) * reach + 1e-15)
    # C1: the interpolation has zero rate at the knots, so the jump in the discrete
    # slope across a knot vanishes with the sampling step
    d = np.diff(eps, axis=0) / (t[1] - t[0])
    assert np.max(np.abs(np.diff(d, axis=0))) < 0.05 * np.max(np.abs(d))
    # the stated standard deviation holds between the knots too (not only at them)
    big = jitter_table(Z, 40.0, knot, sigma, 4)
    for phase in (0.25, 0.5, 0.8):
        mid = jitter_history(big, knot, (np.arange(big.shape[0] - 1) + phase) * knot)
        assert mid.std() == pytest.approx(sigma * pitch, rel=4 / math.sqrt(2 * mid.size))


def test_balls_never_overtake_even_at_the_largest_jitter():
    pitch = 2 * np.pi / Z
    table = jitter_table(Z, 5.0, 1 / 107.36, 0.1, 99)
    t = np.linspace(0, 5.0, 50001)
    eps = jitter_history(table, 1 / 107.36, t)
    assert np.max(np.abs(eps)) <= JITTER_BOUND_FRACTION * pitch
    gaps = pitch + np.diff(np.concatenate([eps, eps[:, :1]], axis=1), axis=1)
    assert np.all(gaps > 0.05 * pitch)
    # and the numba angle kernel agrees with the jitter history
    c, s = np.empty(Z), np.empty(Z)
    for ti, e in zip(t[::5000], eps[::5000]):
        slipped_ball_angles(ti, 2 * np.pi * FC, 0.015, 0.2, table, 1 / 107.36, c, s)
        ang = (1 - 0.015) * 2 * np.pi * FC * ti + 0.2 + pitch * np.arange(Z) + e
        assert np.allclose(c, np.cos(ang), atol=1e-9) and np.allclose(s, np.sin(ang), atol=1e-9)


def test_jitter_spreads_the_outer_pass_interval_as_expected():
    """Successive outer-defect passes are (pitch + eps_j+1 - eps_j) / omega_c apart, with
    independent eps: the interval CV is sqrt(2) sigma / pitch (the difference of two independent
    normal variables; Antoni & Randall 2003 model the jitter this way)."""
    sigma = 0.01
    dt = 5e-6
    knot = 1 / 107.36
    table = jitter_table(Z, 3.0, knot, sigma, 2024)
    _, loss = _history(Spall("outer", 0.533e-3, 0.3e-3), 3.0, dt, table=table, knot=knot)
    centres, _ = _passes(loss.max(axis=1), dt)
    intervals = np.diff(centres)
    assert intervals.size > 300
    assert np.mean(intervals) == pytest.approx(1 / (Z * FC), rel=0.002)
    cv = np.std(intervals) / np.mean(intervals)
    assert cv == pytest.approx(math.sqrt(2) * sigma, rel=0.2)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, key", [
    (dict(location="cage", size_m=1e-4, depth_m=1e-4), "fault.type"),
    (dict(location="inner", size_m=0.0, depth_m=1e-4), "fault.size_m"),
    (dict(location="inner", size_m=float("nan"), depth_m=1e-4), "fault.size_m"),
    (dict(location="inner", size_m=1e-4, depth_m=-1e-6), "fault.depth_m"),
    (dict(location="outer", size_m=1e-4, depth_m=1e-4, position_deg=360.0), "fault.position_deg"),
    (dict(location="outer", size_m=1e-4, depth_m=1e-4, position_deg=-1.0), "fault.position_deg"),
    (dict(location="outer", size_m=1e-4, depth_m=1e-4, profile="round"), "fault.edge_profile"),
    (dict(location="outer", size_m=1e-4, depth_m=1e-4, edge_fraction=0.0), "fault.edge_fraction"),
    (dict(location="ball", size_m=1e-4, depth_m=1e-4, ball_index=-1), "fault.ball_index"),
    (dict(location="ball", size_m=1e-4, depth_m=1e-4, hit_probability=0.0), "fault.ball_hit_probability"),
    (dict(location="ball", size_m=1e-4, depth_m=1e-4, hit_probability=1.5), "fault.ball_hit_probability"),
])
def test_bad_spall_is_one_line_naming_the_key(kwargs, key):
    with pytest.raises(InputError) as info:
        Spall(**kwargs)
    msg = str(info.value)
    assert key in msg and "allowed" in msg and "\n" not in msg


@pytest.mark.parametrize("spall, key", [
    (Spall("ball", 1e-4, 1e-4, ball_index=Z), "fault.ball_index"),
    (Spall("inner", 2 * math.pi * (DM - DB) / 2 * 1.001, 1e-4), "fault.size_m"),
    (Spall("outer", 2 * math.pi * (DM + DB) / 2, 1e-4), "fault.size_m"),
    (Spall("ball", math.pi * DB, 1e-4), "fault.size_m"),
])
def test_spall_that_does_not_fit_the_bearing(spall, key):
    with pytest.raises(InputError) as info:
        spall_parameters(spall, CWRU)
    msg = str(info.value)
    assert key in msg and repr(spall.size_m if "size" in key else spall.ball_index) in msg
    assert "\n" not in msg


def test_bad_jitter_fraction():
    with pytest.raises(InputError, match="fault.jitter_fraction"):
        jitter_table(Z, 1.0, 0.01, 0.2, 1)
    with pytest.raises(InputError, match="fault.jitter_fraction"):
        jitter_table(Z, 1.0, 0.01, -0.01, 1)


# --------------------------------------------------------------------------- round pits narrower than the contact
def _hamrock_brewe_ellipse(race, load_n, e_pa=2.075e11, nu=0.3):
    """Contact ellipse semi-axes by the simplified formulas of Hamrock & Brewe (1983), "Simplified
    solution for stresses and deformations", J. Lubr. Technol. 105, 171-177 (a few % accurate),
    with the 6205's radii written out here: R_x along rolling, R_y across."""
    r = DB / 2
    gamma = DB / DM
    race_r = DM * (1 - gamma) / 2 if race == "inner" else DM * (1 + gamma) / 2
    groove = (0.52 if race == "inner" else 0.53) * DB
    rx = 1 / (1 / r + (1 / race_r if race == "inner" else -1 / race_r))
    ry = 1 / (1 / r - 1 / groove)
    big_r = 1 / (1 / rx + 1 / ry)
    kappa = 1.0339 * (ry / rx) ** 0.6360
    e_bar = 1.0003 + 0.5968 * rx / ry
    e_prime = e_pa / (1 - nu ** 2)
    a = (6 * kappa ** 2 * e_bar * load_n * big_r / (math.pi * e_prime)) ** (1 / 3)
    b = (6 * e_bar * load_n * big_r / (math.pi * kappa * e_prime)) ** (1 / 3)
    return a, b


@pytest.mark.parametrize("race", ["inner", "outer"])
@pytest.mark.parametrize("load_n", [10.0, 50.0, 300.0])
def test_contact_ellipse_against_hamrock_brewe(race, load_n):
    a, b, approach = B.hertz_contact_ellipse(CWRU, race, load_n)
    a_ref, b_ref = _hamrock_brewe_ellipse(race, load_n)
    assert a == pytest.approx(a_ref, rel=0.03) and b == pytest.approx(b_ref, rel=0.03)
    assert a > b                                                       # the long axis lies across the track
    assert load_n == pytest.approx(B.hertz_point_contact_constant(CWRU, race) * approach ** 1.5, rel=1e-12)


@pytest.mark.parametrize("u", [0.05, 0.3, 0.7, 1.0, 1.5])
def test_support_loss_is_the_hertz_pressure_over_the_strip(u):
    """Against the Hertz pressure integrated numerically over the ellipse (scipy dblquad)."""
    from scipy.integrate import dblquad
    a, b = 1.0, 0.1
    p = lambda x, y: math.sqrt(max(0.0, 1 - x * x / b ** 2 - y * y / a ** 2))
    edge = lambda y: b * math.sqrt(max(0.0, 1 - y * y / a ** 2))
    total = dblquad(p, -a, a, lambda y: -edge(y), edge)[0]
    c = min(u, 1.0) * a
    strip = dblquad(p, -c, c, lambda y: -edge(y), edge)[0]
    assert support_loss_fraction(u * a, a) == pytest.approx(strip / total, rel=1e-6)


def test_round_pit_drop_lies_between_nothing_and_the_trench():
    a, _, approach = B.hertz_contact_ellipse(CWRU, "inner", 50.0)
    r_eff = effective_radius_m(CWRU, "inner")
    drops = []
    for size in (0.05e-3, 0.178e-3, 0.356e-3, 0.533e-3, 0.711e-3, 2 * a * 1.01):
        h = effective_drop_m(size, 1e-3, r_eff)
        d = round_pit_drop_m(h, size / 2, a, approach)
        assert 0 < d <= h
        drops.append(d)
        if size >= 2 * a:
            assert d == h                                              # as wide as the contact: a trench
    assert np.all(np.diff(drops) > 0)
    # the 0.007 in pit: a quarter of the support (f = 0.27), well under its geometric drop
    f = support_loss_fraction(0.089e-3, a)
    assert 0.2 < f < 0.35
    assert round_pit_drop_m(effective_drop_m(0.178e-3, 1e-3, r_eff), 0.089e-3, a, approach) \
        < 0.5 * effective_drop_m(0.178e-3, 1e-3, r_eff)


def test_round_pit_parameters_and_bad_shape():
    trench = spall_parameters(Spall("inner", 0.178e-3, 0.3e-3), CWRU)
    pit = spall_parameters(Spall("inner", 0.178e-3, 0.3e-3, shape="round"), CWRU, reference_ball_load_n=50.0)
    assert 0 < pit[9] < trench[9] and np.array_equal(np.delete(pit, 9), np.delete(trench, 9))
    with pytest.raises(InputError, match="fault.shape"):
        spall_parameters(Spall("inner", 0.178e-3, 0.3e-3, shape="round"), CWRU)
    with pytest.raises(InputError, match="fault.shape"):
        Spall("inner", 0.178e-3, 0.3e-3, shape="square")
