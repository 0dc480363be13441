"""Localized bearing defects (spalls, pits) and cage slip: geometry and numba kernels.

A spall or pit is a gap in a rolling surface of circumferential length ``L = size_m``
(the diameter of a round pit) and depth ``depth_m``, on the inner race, the outer race
or one ball. While a ball's contact lies over the gap the ball drops into it and its
contact deformation loses that drop; the loss is added to row 4 (``w``) of the
per-ball waviness array of :func:`faultgen.model.bearing.ball_contact_forces`, whose
deformation is ``D_j = d_j - d0 - w_j`` (docs/model.md §4.4), so a positive entry
unloads ball ``j``. The impacts then come out of the dynamics (Hertz contact, modes),
nothing is drawn into the signal.

Model (docs/model.md §14, refs. [1]-[4])
------------------------------------------------
* **Drop.** Both bodies are curved; to second order in the arc length the gap between
  them is that of a sphere of the *effective rolling-direction radius*
  ``R_eff = (1/r + 1/R_i)^-1`` (inner race) or ``(1/r - 1/R_o)^-1`` (outer race), on a
  flat surface, ``r = Db/2`` and ``R_i, R_o`` the race radii at the contact — the
  Hertz ``R_x`` of the contact, as in Sawalhi & Randall [1]. A sphere of radius ``R``
  pivoting on the edge of a gap, its centre a distance ``e`` (arc length) past the edge,
  drops ``R - sqrt(R^2 - e^2)``; over a gap of length ``L`` at most
  ``R - sqrt(R^2 - L^2/4)`` (the issue's formula with ``R = R_eff``), and never more
  than the depth. Deviation: the issue writes the ball radius ``r``; ``R_eff`` is used
  because it is the radius that governs the gap between the two curved surfaces (for the
  CWRU 6205 ``R_eff`` = 3.16 mm inner, 4.78 mm outer against ``r`` = 3.97 mm: the ball
  radius would understate the inner drop by 20 % and overstate the outer one by 20 %).
  The exact curved-race bridging geometry differs from the ``R_eff`` form by a relative
  ``O(L^2 / R^2)`` (0.1 % for a 0.53 mm pit on the 6205; tested).
* **Profile** (loss against the contact's position ``u``, arc length from the defect
  centre): ``"sharp"`` = the edge-pivot geometry above, capped at the effective drop:
  ``h(u) = min(h_eff, R_eff - sqrt(R_eff^2 - e^2))``, ``e = L/2 - |u|``; it is C1 at
  the edges (slope 0) and has a kink at the centre, where the ball stops pivoting on the
  entry edge and starts climbing the exit edge — the exit impact of [1], [5].
  ``"smoothed"`` = the same maximum loss ``h_eff`` with raised-cosine (Tukey) edges:
  ``h(u) = h_eff (1 - cos(pi e / a)) / 2`` for ``e < a``, ``h_eff`` beyond, with
  ``a = edge_fraction * L/2`` the rounded length at each edge (``edge_fraction = 1``:
  a Hann dip, C1 everywhere, no impact; ``-> 0``: the rectangular defect function).
  It is a phenomenological defect function in the spirit of Patil et al. [3] (half-sine)
  and Tandon & Choudhury (rectangular), meant for randomising the defect shape, not a
  contact geometry.
* **Where.** Inner race: the defect turns with the shaft; ball ``j`` is over it when
  ``wrap(psi_j - theta_shaft - phi_d)`` is within the angular half-width ``L/(2 R_i)``.
  Outer race: fixed at ``phi_d = load angle + position`` (``position_deg`` measured from
  the direction of the static radial load on the shaft in the sense of increasing psi:
  0 = CWRU @6, centred in the load zone; 90 = @3; 180 = @12). Ball: on ball
  ``ball_index`` only, at spin angle ``theta_b``; it meets the outer race when
  ``wrap(theta_b) = 0`` and the inner race when ``wrap(theta_b - pi) = 0`` (half-width
  ``L / Db``), so twice per spin revolution (``2 fb``), each contact with its own
  ``R_eff`` and drop; both losses add (the two contacts are in series).
* **Slip** (Randall & Antoni [4]): ``psi_j(t) = (1 - s) omega_c t + 2 pi j / Z + psi_0
  + eps_j(t)``, mean slip ``s``; ``eps_j`` a seeded random jitter per ball: i.i.d.
  normal knot values of standard deviation ``jitter_fraction * 2 pi / Z`` every
  ``knot_interval_s`` (one ball pass, typically), joined by a variance-preserving
  raised-cosine (C1) interpolation, clamped to ``0.45 * 2 pi / Z`` so that no ball
  overtakes another.

References
----------
[1] Sawalhi N., Randall R.B. (2008) Simulating gear and bearing interactions in the
    presence of faults. Part I. MSSP 22(8) 1924-1951.
[2] Harsha S.P. (2006) Nonlinear dynamic analysis of a high-speed rotor supported by
    rolling element bearings. JSV 290, 65-100.
[3] Patil M.S., Mathew J., Rajendrakumar P.K., Desai S. (2010) A theoretical model to
    predict the effect of localized defect on vibrations associated with ball bearing.
    Int. J. Mech. Sci. 52(9) 1193-1201.
[4] Randall R.B., Antoni J. (2011) Rolling element bearing diagnostics - a tutorial.
    MSSP 25(2) 485-520.
[5] Sawalhi N., Randall R.B. (2011) Vibration response of spalled rolling element
    bearings. MSSP 25(3) 846-870.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._numba import FASTMATH, njit
from ..recipe import _err
from .bearing import BearingGeometry
from .bearing import hertz_contact_ellipse as bearing_hertz_ellipse

__all__ = [
    "LOCATIONS",
    "PROFILES",
    "N_PARAMS",
    "JITTER_BOUND_FRACTION",
    "Spall",
    "race_contact_radius_m",
    "effective_radius_m",
    "edge_pivot_drop_m",
    "effective_drop_m",
    "angular_half_width_rad",
    "spall_parameters",
    "support_loss_fraction",
    "round_pit_drop_m",
    "ball_turns_hit",
    "no_spall_parameters",
    "add_spall_loss",
    "spall_loss_history",
    "jitter_table",
    "evaluate_jitter",
    "jitter_history",
    "slipped_ball_angles",
]

LOCATIONS = ("inner", "outer", "ball")
PROFILES = ("sharp", "smoothed")
SHAPES = ("trench", "round")
_KIND = {"inner": 1, "outer": 2, "ball": 3}

#: Length of the parameter vector of :func:`add_spall_loss`.
N_PARAMS = 15
# layout of the parameter vector (float64)
_P_KIND, _P_PROFILE, _P_FRACTION, _P_ANGLE, _P_COS_HW, _P_HALF_WIDTH, _P_ARC_RADIUS, \
    _P_HALF_LENGTH, _P_REFF_A, _P_HEFF_A, _P_REFF_B, _P_HEFF_B, _P_BALL, _P_HIT, _P_HIT_SEED = range(N_PARAMS)
#: Hit seeds are stored exactly in a float64 slot: below 2**52.
_HIT_SEED_MODULUS = 2 ** 52

#: Bound of the ball jitter, as a fraction of the ball pitch angle 2 pi / Z (< 1/2).
JITTER_BOUND_FRACTION = 0.45
_MAX_JITTER_FRACTION = 0.1


def _finite(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) \
        and math.isfinite(float(x))


# --------------------------------------------------------------------------- geometry
def race_contact_radius_m(geometry: BearingGeometry, race: str) -> float:
    """Radius of a race at the ball contact, m.

    ``R_i = (Dm - Db cos a0) / 2`` (inner), ``R_o = (Dm + Db cos a0) / 2`` (outer),
    nominal contact angle a0 (Harris & Kotzalas, kinematics chapter). CWRU 6205:
    15.55 and 23.49 mm.
    """
    c = geometry.ball_diameter_m * math.cos(geometry.contact_angle_rad)
    if race == "inner":
        return 0.5 * (geometry.pitch_diameter_m - c)
    if race == "outer":
        return 0.5 * (geometry.pitch_diameter_m + c)
    raise ValueError(f"race must be 'inner' or 'outer', got {race!r}")


def effective_radius_m(geometry: BearingGeometry, race: str) -> float:
    """Effective rolling-direction radius of a ball-race contact, m.

    ``R_eff = (1/r + 1/R_i)^-1`` (inner, convex race) or ``(1/r - 1/R_o)^-1`` (outer,
    concave race), ``r = Db/2``: the radius of the sphere whose gap to a plane equals the
    gap between ball and race to second order in the arc length (the Hertz ``R_x``; used
    for the defect drop by Sawalhi & Randall 2008 [1]). CWRU 6205: 3.163 / 4.777 mm.
    A ball defect meeting a race uses that contact's radius.
    """
    r = 0.5 * geometry.ball_diameter_m
    big = race_contact_radius_m(geometry, race)
    return 1.0 / (1.0 / r + 1.0 / big) if race == "inner" else 1.0 / (1.0 / r - 1.0 / big)


def edge_pivot_drop_m(distance_m, radius_m):
    """Drop of a sphere of radius R pivoting on an edge, its centre ``e`` past it, m.

    ``R - sqrt(R^2 - e^2)`` for ``0 <= e < R``; 0 for ``e <= 0`` (not yet over the
    gap); ``R`` for ``e >= R`` (the sphere has fallen past its equator: the cap by the
    depth always applies first in practice). Written as ``e^2 / (R + sqrt(R^2 - e^2))``
    to avoid cancellation for ``e << R``. Works on scalars and arrays.
    """
    e = np.clip(np.asarray(distance_m, dtype=float), 0.0, None)
    r = float(radius_m)
    root = np.sqrt(np.clip(r * r - e * e, 0.0, None))
    out = np.where(e < r, e * e / (r + root), r)
    return out if out.ndim else float(out)


def effective_drop_m(size_m: float, depth_m: float, radius_m: float) -> float:
    """Depth the ball can actually drop into a defect of length L, m.

    ``min(depth, R - sqrt(R^2 - L^2/4))`` (issue #12, item 2; ``R`` = the effective
    radius of :func:`effective_radius_m`, see the module notes for why not the ball
    radius). A deeper defect than the ball can reach gives the same loss.
    """
    return float(min(float(depth_m), edge_pivot_drop_m(0.5 * float(size_m), radius_m)))


def support_loss_fraction(half_width_m: float, contact_half_width_m: float) -> float:
    """Share of a ball's Hertz load that the contact ellipse carries over a strip ``|y| < c``.

    Integrating the Hertz pressure ``p0 sqrt(1 - x^2/b^2 - y^2/a^2)`` along the rolling
    direction ``x`` leaves a line load ``~ (1 - y^2/a^2)`` across it, so a defect of half-width
    ``c`` across the track, centred on it, takes ``f = (3u - u^3)/2`` of the load, ``u =
    min(c/a, 1)`` (``a``: the semi-axis across the track, :func:`faultgen.model.bearing.hertz_contact_ellipse`).
    The pit is taken as at least as long as the ellipse along the rolling direction (``b`` =
    0.05-0.07 mm for the 6205 against CWRU's 0.18-0.71 mm pits).
    """
    u = min(float(half_width_m) / float(contact_half_width_m), 1.0)
    return 0.5 * (3.0 * u - u ** 3)


def round_pit_drop_m(h_eff_m: float, half_width_m: float, contact_half_width_m: float,
                     contact_approach_m: float) -> float:
    """Equivalent drop of a round pit narrower than the contact ellipse, m.

    Over the pit a share ``f`` (:func:`support_loss_fraction`) of the contact is unsupported:
    the contact's stiffness falls to ``(1 - f) K``, and at the reference load ``Q`` the ball
    sinks by ``delta_c [(1 - f)^(-2/3) - 1]`` further (``delta_c = (Q/K)^(2/3)``, the contact's
    own approach) to carry it — the drop entered into the contact law, at most the pit's
    geometric ``h_eff`` (:func:`effective_drop_m`); ``h_eff`` when the pit is as wide as the
    contact (``f = 1``, a trench). A quasi-static, first-order estimate in place of the 2-D
    height map integrated over the ellipse; deviation from that exact treatment: the sinking
    is taken at the reference load, not at each ball's instantaneous load. Typical: SKF 6205
    at 50 N, a 0.18 mm pit on the inner race: f = 0.27, drop 0.36 um against h_eff = 1.25
    um; 0.53 mm: f = 0.74, 2.3 um against 11.2 um.
    """
    f = support_loss_fraction(half_width_m, contact_half_width_m)
    if f >= 1.0:
        return float(h_eff_m)
    return float(min(h_eff_m, contact_approach_m * ((1.0 - f) ** (-2.0 / 3.0) - 1.0)))


def angular_half_width_rad(geometry: BearingGeometry, location: str, size_m: float) -> float:
    """Angular half-width of a defect of length L, rad.

    Race defect, seen from the bearing axis: ``L / (2 R_race)`` with the race radius at
    the contact (:func:`race_contact_radius_m`); ball defect, seen from the ball centre:
    ``L / Db`` (= ``L / (2 r)``). The full angular extent is twice this (the brief's
    "size over the radius").
    """
    if location == "ball":
        return float(size_m) / geometry.ball_diameter_m
    return 0.5 * float(size_m) / race_contact_radius_m(geometry, location)


# --------------------------------------------------------------------------- description
@dataclass(frozen=True)
class Spall:
    """A localized defect (spall, pit) on one bearing.

    Parameters
    ----------
    location : {'inner', 'outer', 'ball'}
        Surface carrying the defect (recipe key ``fault.type``).
    size_m : float
        Circumferential length L (diameter of a round pit), m, > 0.
    depth_m : float
        Depth, m, >= 0.
    profile : {'sharp', 'smoothed'}
        Edge profile (module notes).
    edge_fraction : float
        ``smoothed`` only: rounded length at each edge as a fraction of L/2, (0, 1].
    position_deg : float
        Outer race: angle of the defect centre from the static load direction, deg, in
        [0, 360) (0 = CWRU @6, 90 = @3, 180 = @12). Inner race: the same at t = 0 (shaft
        angle 0). Ignored for a ball.
    ball_index : int
        Ball defect: the ball carrying it, ``0 <= ball_index < Z``.
    hit_probability : float
        Ball defect: probability, in (0, 1], that the defect lies on the ball's rolling
        track during one spin. A ball's spin axis is not fixed (it wanders with the
        load, the cage pocket clearance and skidding), so a defect on a ball meets the
        races on some turns and misses them on others (Randall & Antoni 2011, section
        2.1: ball faults give a less regular, weaker signature; the turns it misses are
        drawn here, not the axis motion). 1: every turn (a defect on the rolling track of
        a fixed axis). Each spin's draw is a hash of the turn count and ``hit_seed``:
        reproducible, independent of the step and of the signal.
    hit_seed : int
        Seed of those draws, ``0 <= hit_seed < 2**52``.
    shape : {'trench', 'round'}
        ``trench``: the defect spans the whole contact track (a spall grown across the
        raceway; the ball drops by the full ``h_eff``). ``round``: a round pit of diameter
        ``size_m`` (CWRU's EDM pits), which a contact ellipse wider than the pit spans, so
        the ball stays partly supported beside it (:func:`round_pit_drop_m`).
    """

    location: str
    size_m: float
    depth_m: float
    profile: str = "sharp"
    edge_fraction: float = 0.5
    position_deg: float = 0.0
    ball_index: int = 0
    hit_probability: float = 1.0
    hit_seed: int = 0
    shape: str = "trench"

    def __post_init__(self) -> None:
        if self.location not in LOCATIONS:
            raise _err("fault.type", self.location, "one of " + ", ".join(LOCATIONS))
        if not (_finite(self.size_m) and self.size_m > 0):
            raise _err("fault.size_m", self.size_m, "a finite length > 0 m")
        if not (_finite(self.depth_m) and self.depth_m >= 0):
            raise _err("fault.depth_m", self.depth_m, "a finite depth >= 0 m")
        if self.profile not in PROFILES:
            raise _err("fault.edge_profile", self.profile, "one of " + ", ".join(PROFILES))
        if not (_finite(self.edge_fraction) and 0.0 < self.edge_fraction <= 1.0):
            raise _err("fault.edge_fraction", self.edge_fraction, "a fraction in (0, 1]")
        if not (_finite(self.position_deg) and 0.0 <= self.position_deg < 360.0):
            raise _err("fault.position_deg", self.position_deg, "an angle in [0, 360) deg")
        if isinstance(self.ball_index, bool) or not isinstance(self.ball_index, (int, np.integer)) \
                or self.ball_index < 0:
            raise _err("fault.ball_index", self.ball_index, "an integer >= 0")
        if self.shape not in SHAPES:
            raise _err("fault.shape", self.shape, "one of " + ", ".join(SHAPES))
        if not (_finite(self.hit_probability) and 0.0 < self.hit_probability <= 1.0):
            raise _err("fault.ball_hit_probability", self.hit_probability, "a probability in (0, 1]")
        if not (isinstance(self.hit_seed, (int, np.integer)) and 0 <= self.hit_seed < _HIT_SEED_MODULUS):
            raise _err("fault.hit_seed", self.hit_seed, f"an integer in [0, 2**52)")


def no_spall_parameters() -> np.ndarray:
    """Parameter vector of :func:`add_spall_loss` for a bearing without a spall (kind 0)."""
    return np.zeros(N_PARAMS)


def spall_parameters(spall: Spall, geometry: BearingGeometry,
                     load_angle_rad: float = -0.5 * math.pi, reference_ball_load_n: float | None = None,
                     young_modulus_pa: float = 2.075e11, poisson_ratio: float = 0.3) -> np.ndarray:
    """Parameter vector (float64, :data:`N_PARAMS`) of :func:`add_spall_loss`.

    Checks the spall against the bearing (``InputError``, one line): a race defect no
    longer than the race circumference at the contact, a ball defect no longer than the
    ball's circumference, ``ball_index < Z``.

    Parameters
    ----------
    spall : Spall
    geometry : BearingGeometry
    load_angle_rad : float
        Direction of the static radial load on the shaft (inner ring) in the psi frame,
        rad: the centre of the load zone. Default -pi/2 (gravity along -y).
    reference_ball_load_n : float, optional
        A round pit (``shape = 'round'``): the ball load at which its contact ellipse and
        drop are evaluated (:func:`round_pit_drop_m`), N — the largest static ball load of
        the bearing (:func:`faultgen.model.system.static_ball_loads_n`). Required then.
    young_modulus_pa, poisson_ratio : float
        Material of balls and rings, for that contact ellipse.

    Returns
    -------
    ndarray (N_PARAMS,)
        [kind (0 none, 1 inner, 2 outer, 3 ball), profile (0 sharp, 1 smoothed),
        edge_fraction, defect angle phi_d (rad; inner: at shaft angle 0), cos(half-width),
        half-width (rad), arc radius (R_i, R_o or Db/2, m), L/2 (m), R_eff and h_eff of
        contact A (the race; for a ball the outer race), R_eff and h_eff of contact B
        (ball on the inner race; 0 for races), ball_index, hit probability (1 for races),
        hit seed], m where lengths.
    """
    p = np.zeros(N_PARAMS)
    p[_P_HIT] = 1.0
    if spall.shape == "round":
        if reference_ball_load_n is None or not reference_ball_load_n > 0:
            raise _err("fault.shape", spall.shape, "\"trench\" for a bearing whose balls carry no static load "
                                                   "(a round pit's support needs the contact ellipse of a loaded ball)")

    def drop(race, r_eff):
        h = effective_drop_m(spall.size_m, spall.depth_m, r_eff)
        if spall.shape == "trench":
            return h
        a, _, approach = bearing_hertz_ellipse(geometry, race, reference_ball_load_n, young_modulus_pa, poisson_ratio)
        return round_pit_drop_m(h, 0.5 * spall.size_m, a, approach)

    p[_P_KIND] = _KIND[spall.location]
    p[_P_PROFILE] = PROFILES.index(spall.profile)
    p[_P_FRACTION] = spall.edge_fraction
    half_length = 0.5 * spall.size_m
    p[_P_HALF_LENGTH] = half_length
    if spall.location == "ball":
        r = 0.5 * geometry.ball_diameter_m
        if not spall.size_m < 2.0 * math.pi * r:
            raise _err("fault.size_m", spall.size_m,
                       f"a ball defect shorter than the ball circumference pi Db = {2 * math.pi * r!r} m")
        if not spall.ball_index < geometry.ball_count:
            raise _err("fault.ball_index", spall.ball_index,
                       f"an integer in [0, {geometry.ball_count - 1}] (Z = {geometry.ball_count})")
        p[_P_ARC_RADIUS] = r
        p[_P_BALL] = spall.ball_index
        p[_P_HIT] = spall.hit_probability
        p[_P_HIT_SEED] = spall.hit_seed
        # contact A = outer race (spin angle 0), contact B = inner race (spin angle pi)
        for ir, race in ((_P_REFF_A, "outer"), (_P_REFF_B, "inner")):
            r_eff = effective_radius_m(geometry, race)
            p[ir] = r_eff
            p[ir + 1] = drop(race, r_eff)
    else:
        big = race_contact_radius_m(geometry, spall.location)
        if not spall.size_m < 2.0 * math.pi * big:
            raise _err("fault.size_m", spall.size_m,
                       f"a defect shorter than the {spall.location} race circumference "
                       f"{2 * math.pi * big!r} m")
        p[_P_ARC_RADIUS] = big
        r_eff = effective_radius_m(geometry, spall.location)
        p[_P_REFF_A] = r_eff
        p[_P_HEFF_A] = drop(spall.location, r_eff)
        p[_P_ANGLE] = float(load_angle_rad) + math.radians(spall.position_deg)
    half_width = angular_half_width_rad(geometry, spall.location, spall.size_m)
    p[_P_HALF_WIDTH] = half_width
    p[_P_COS_HW] = math.cos(half_width)
    return p


# --------------------------------------------------------------------------- kernels
@njit(cache=True, fastmath=FASTMATH, inline="always")
def _profile(u, half_length, r_eff, h_eff, smoothed, fraction):
    """Loss (m) at arc position u (m) from the defect centre; 0 outside the defect."""
    e = half_length - abs(u)
    if e <= 0.0:
        return 0.0
    if smoothed:
        a = fraction * half_length
        if e < a:
            return h_eff * 0.5 * (1.0 - math.cos(math.pi * e / a))
        return h_eff
    if e >= r_eff:
        return h_eff
    drop = e * e / (r_eff + math.sqrt(r_eff * r_eff - e * e))
    return min(drop, h_eff)


@njit(cache=True, inline="always")
def _unit_hash(count, seed):
    """A uniform number in [0, 1) from two non-negative integers: SplitMix64's finaliser
    (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators", OOPSLA)
    applied to ``count * golden + seed``; 53 bits."""
    z = np.uint64(count) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(seed)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


def ball_turns_hit(hit_probability: float, hit_seed: int, turns) -> np.ndarray:
    """Which spins of a ball defect meet the races (bool per turn count ``turns``), as the kernel draws them."""
    turns = np.asarray(turns, dtype=np.int64)
    return np.array([float(hit_probability) >= 1.0 or _unit_hash(int(k), int(hit_seed)) < hit_probability
                     for k in turns.ravel()], dtype=bool).reshape(turns.shape)


#: Spin turns are counted from this offset, so that a (settling) spin angle slightly below 0 keeps a
#: non-negative count.
_TURN_OFFSET = 1 << 20


@njit(cache=True, fastmath=FASTMATH, inline="always")
def add_spall_loss(params, cos_psi, sin_psi, shaft_angle_rad, spin_angle_rad, w):
    """Add each ball's loss of contact deformation over a spall into ``w`` (numba kernel).

    Parameters
    ----------
    params : ndarray (N_PARAMS,)
        From :func:`spall_parameters` (or :func:`no_spall_parameters`: nothing added).
    cos_psi, sin_psi : ndarray (Z,)
        Cosine and sine of the ball angles psi_j (including slip and jitter).
    shaft_angle_rad : float
        Angle of the inner ring relative to the outer ring, rad (``omega_i t``).
    spin_angle_rad : float
        Spin angle of the defective ball about its axis, relative to the cage, rad
        (``omega_b (1 - s) t``); the defect faces the outer race at 0.
    w : ndarray (Z,)
        Row 4 of the bearing's waviness array, m; the loss is *added* (call after the
        waviness has been evaluated, which overwrites the array).

    Notes
    -----
    Cost: race defects one cos/sin pair and Z multiply-adds and compares; a ball that
    is over the defect adds one atan2 and a square root (or a cosine). Ball defects:
    one cos (plus a sin near a contact).
    """
    kind = int(params[_P_KIND])
    if kind == 0:
        return
    smoothed = params[_P_PROFILE] > 0.5
    fraction = params[_P_FRACTION]
    cos_hw = params[_P_COS_HW]
    arc = params[_P_ARC_RADIUS]
    half_length = params[_P_HALF_LENGTH]
    if kind == 3:
        j = int(params[_P_BALL])
        p_hit = params[_P_HIT]
        if p_hit < 1.0:
            # one draw per spin turn (the turn holds the outer contact at 0 and the inner at pi)
            turn = int(math.floor((spin_angle_rad + 0.5 * math.pi) / (2.0 * math.pi))) + _TURN_OFFSET
            if _unit_hash(turn, int(params[_P_HIT_SEED])) >= p_hit:
                return
        c = math.cos(spin_angle_rad)
        if c > cos_hw:            # defect facing the outer race (spin angle ~ 0)
            rel = math.atan2(math.sin(spin_angle_rad), c)
            w[j] += _profile(arc * rel, half_length, params[_P_REFF_A], params[_P_HEFF_A], smoothed, fraction)
        if -c > cos_hw:           # facing the inner race (spin angle ~ pi)
            rel = math.atan2(-math.sin(spin_angle_rad), -c)
            w[j] += _profile(arc * rel, half_length, params[_P_REFF_B], params[_P_HEFF_B], smoothed, fraction)
        return
    phi = params[_P_ANGLE]
    if kind == 1:
        phi += shaft_angle_rad
    cp = math.cos(phi)
    sp = math.sin(phi)
    for j in range(cos_psi.shape[0]):
        # cos and sin of psi_j - phi
        c = cos_psi[j] * cp + sin_psi[j] * sp
        if c > cos_hw:
            s = sin_psi[j] * cp - cos_psi[j] * sp
            rel = math.atan2(s, c)
            w[j] += _profile(arc * rel, half_length, params[_P_REFF_A], params[_P_HEFF_A], smoothed, fraction)


@njit(cache=True)
def _loss_history(params, psi, shaft_angle, spin_angle, out):
    n, z = psi.shape
    cpsi = np.empty(z)
    spsi = np.empty(z)
    for i in range(n):
        for j in range(z):
            cpsi[j] = math.cos(psi[i, j])
            spsi[j] = math.sin(psi[i, j])
            out[i, j] = 0.0
        add_spall_loss(params, cpsi, spsi, shaft_angle[i], spin_angle[i], out[i])


def spall_loss_history(params, psi_rad, shaft_angle_rad, spin_angle_rad) -> np.ndarray:
    """Loss of every ball (n, Z), m, along a given history of the angles (for checks, plots).

    ``psi_rad`` (n, Z) ball angles; ``shaft_angle_rad``, ``spin_angle_rad`` (n,).
    Calls :func:`add_spall_loss` once per row.
    """
    psi = np.ascontiguousarray(psi_rad, dtype=float)
    n = psi.shape[0]
    shaft = np.ascontiguousarray(np.broadcast_to(np.asarray(shaft_angle_rad, float), (n,)))
    spin = np.ascontiguousarray(np.broadcast_to(np.asarray(spin_angle_rad, float), (n,)))
    out = np.empty_like(psi)
    _loss_history(np.ascontiguousarray(params, dtype=float), psi, shaft, spin, out)
    return out


# --------------------------------------------------------------------------- slip and jitter
def jitter_table(ball_count: int, duration_s: float, knot_interval_s: float,
                 jitter_fraction: float, seed) -> np.ndarray:
    """Seeded random jitter of the ball positions at the knots ``k * knot_interval_s``, rad.

    Knot values are independent normal draws, mean 0, standard deviation
    ``jitter_fraction * 2 pi / Z`` (a fraction of the ball pitch angle); the
    interpolation (:func:`evaluate_jitter`) keeps that standard deviation at every time
    and clamps to ``JITTER_BOUND_FRACTION * 2 pi / Z`` so that no ball overtakes its
    neighbours (|eps| < half a pitch; the clamp is 4.5 sigma or more, since
    jitter_fraction <= 0.1, and changes the statistics by less than 1e-5).
    ``knot_interval_s`` is typically one ball pass ``1 / BPFO``: consecutive impacts of
    different balls then see independent jitter (Randall & Antoni [4]: random 1-2 %
    fluctuation of the impact interval; the interval CV is ``sqrt(2) jitter_fraction``).

    Parameters
    ----------
    ball_count : int
        Z.
    duration_s : float
        Time span to cover, s (the table has ``ceil(duration / knot) + 2`` knots).
    knot_interval_s : float
        Time between knots, s, > 0.
    jitter_fraction : float
        Standard deviation as a fraction of the pitch angle, [0, 0.1]; 0 gives zeros.
    seed : int or numpy.random.SeedSequence
        Seed of ``numpy.random.default_rng``: same seed, same bits.

    Returns
    -------
    ndarray (n_knots, Z)
    """
    if not (_finite(jitter_fraction) and 0.0 <= jitter_fraction <= _MAX_JITTER_FRACTION):
        raise _err("fault.jitter_fraction", jitter_fraction,
                   f"a fraction of the ball pitch in [0, {_MAX_JITTER_FRACTION}]")
    if not (_finite(knot_interval_s) and knot_interval_s > 0):
        raise ValueError(f"knot_interval_s must be > 0, got {knot_interval_s!r}")
    if not (_finite(duration_s) and duration_s >= 0):
        raise ValueError(f"duration_s must be >= 0, got {duration_s!r}")
    z = int(ball_count)
    n = int(math.ceil(duration_s / knot_interval_s)) + 2
    pitch = 2.0 * math.pi / z
    rng = np.random.default_rng(seed)
    table = rng.standard_normal((n, z)) * (jitter_fraction * pitch)
    return table


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _jitter_weights(n, x):
    """Knot k and weights (wa, wb) of the normalised raised-cosine interpolation at x = t/knot."""
    if x <= 0.0:
        return 0, 1.0, 0.0
    if x >= n - 1:
        return n - 2, 0.0, 1.0
    k = int(x)
    g = 0.5 * (1.0 - math.cos(math.pi * (x - k)))
    norm = 1.0 / math.sqrt((1.0 - g) * (1.0 - g) + g * g)
    return k, (1.0 - g) * norm, g * norm


@njit(cache=True, fastmath=FASTMATH, inline="always")
def evaluate_jitter(table, knot_interval_s, t, out):
    """Jitter of every ball at time t (numba kernel), rad, into ``out`` (Z,).

    Normalised raised-cosine interpolation between the knots ``e_k`` of
    :func:`jitter_table`: with ``g = (1 - cos(pi tau)) / 2``, ``tau`` in [0, 1) the
    position between knots k and k + 1,
    ``eps = [(1 - g) e_k + g e_k+1] / sqrt((1 - g)^2 + g^2)``. For independent knots of
    variance sigma^2 the variance is sigma^2 at *every* t (plain interpolation would dip
    to sigma^2 / 2 between knots, so the jitter seen by an impact would depend on its
    phase against the knots); it passes through the knots with zero rate (C1). The
    result is clamped to ``JITTER_BOUND_FRACTION * 2 pi / Z`` so that no ball overtakes
    another. Before 0 and past the last knot the end values are held.
    """
    z = out.shape[0]
    bound = JITTER_BOUND_FRACTION * 2.0 * math.pi / z
    k, wa, wb = _jitter_weights(table.shape[0], t / knot_interval_s)
    for j in range(z):
        out[j] = min(max(wa * table[k, j] + wb * table[k + 1, j], -bound), bound)


@njit(cache=True)
def _jitter_history(table, knot_interval_s, t, out):
    for i in range(t.shape[0]):
        evaluate_jitter(table, knot_interval_s, t[i], out[i])


def jitter_history(table, knot_interval_s: float, t_s) -> np.ndarray:
    """Jitter (n, Z), rad, at the times ``t_s`` (n,): :func:`evaluate_jitter` per time."""
    t = np.ascontiguousarray(np.atleast_1d(np.asarray(t_s, dtype=float)))
    table = np.ascontiguousarray(table, dtype=float)
    out = np.empty((t.shape[0], table.shape[1]))
    _jitter_history(table, float(knot_interval_s), t, out)
    return out


@njit(cache=True, fastmath=FASTMATH, inline="always")
def slipped_ball_angles(t, cage_rate_rad_s, slip_fraction, initial_angle_rad, table,
                        knot_interval_s, cos_psi, sin_psi):
    """cos and sin of ``psi_j = (1 - s) omega_c t + 2 pi j / Z + psi_0 + eps_j(t)`` (numba).

    ``table`` from :func:`jitter_table` (shape (n, Z), n >= 2; all zeros: no jitter),
    interpolated as in :func:`evaluate_jitter`; ``slip_fraction`` s: the cage turns at
    ``omega_c (1 - s)``. Without jitter the cheaper rotation of the existing kernel with
    the cage rate ``(1 - s) omega_c`` gives the same angles.
    """
    z = cos_psi.shape[0]
    base = (1.0 - slip_fraction) * cage_rate_rad_s * t + initial_angle_rad
    pitch = 2.0 * math.pi / z
    bound = JITTER_BOUND_FRACTION * pitch
    k, wa, wb = _jitter_weights(table.shape[0], t / knot_interval_s)
    for j in range(z):
        eps = min(max(wa * table[k, j] + wb * table[k + 1, j], -bound), bound)
        ang = base + pitch * j + eps
        cos_psi[j] = math.cos(ang)
        sin_psi[j] = math.sin(ang)
