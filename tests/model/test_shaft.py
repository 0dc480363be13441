"""Shaft finite element against closed-form beam, bar and shaft theory.

Every reference frequency is computed here from its textbook formula (Euler-Bernoulli,
Rayleigh and Timoshenko beams, uniform and stepped bars); none comes from the code
under test.
"""

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from faultgen.model.shaft import (
    DOFS_PER_NODE,
    annulus_section,
    assemble_shaft,
    beam_element_matrices,
    cowper_shear_coefficient,
    node_index,
    shaft_node_positions,
)

E = 2.1e11
NU = 0.3
RHO = 7800.0
G = E / (2.0 * (1.0 + NU))
L = 0.85
D = 0.040

U, V, W, PHI, PSI, THETA = range(6)


# ---------------------------------------------------------------- helpers (test-only)


def section(do, di=0.0):
    area = math.pi * (do**2 - di**2) / 4.0
    inertia = math.pi * (do**4 - di**4) / 64.0
    return area, inertia


def cowper(do, di=0.0, nu=NU):
    m2 = (di / do) ** 2
    a = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m2)


def dofs(n_nodes, local):
    return np.array([DOFS_PER_NODE * i + j for i in range(n_nodes) for j in local])


def frequencies_hz(mass, stiffness, keep):
    keep = np.asarray(keep)
    w2 = sla.eigh(stiffness[np.ix_(keep, keep)], mass[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(np.abs(w2)) / (2.0 * math.pi)


def plane_dofs(n_nodes, plane):
    local = (U, PSI) if plane == "xz" else (V, PHI)
    return dofs(n_nodes, local)


def simply_supported_bending_hz(node_z, do, di=0.0, timoshenko=True, plane="xz"):
    mass, stiffness = assemble_shaft(node_z, do, di, E, NU, RHO, timoshenko)
    n = node_z.size
    trans = U if plane == "xz" else V
    pinned = {trans, DOFS_PER_NODE * (n - 1) + trans}
    keep = [k for k in plane_dofs(n, plane) if k not in pinned]
    return frequencies_hz(mass, stiffness, keep)


def euler_bernoulli_ss_hz(n, length, do, di=0.0):
    area, inertia = section(do, di)
    return n**2 * math.pi / (2.0 * length**2) * math.sqrt(E * inertia / (RHO * area))


def rayleigh_ss_hz(n, length, do, di=0.0):
    """Euler-Bernoulli plus rotary inertia: omega^2 = EI k^4 / (rho A (1 + k^2 r^2))."""
    area, inertia = section(do, di)
    k = n * math.pi / length
    r2 = inertia / area
    return euler_bernoulli_ss_hz(n, length, do, di) / math.sqrt(1.0 + k * k * r2)


def timoshenko_ss_hz(n, length, do, di=0.0):
    """Lower root of the simply supported Timoshenko frequency equation."""
    area, inertia = section(do, di)
    kappa = cowper(do, di)
    k = n * math.pi / length
    r2 = inertia / area
    a = RHO * r2 / (kappa * G)
    b = -(1.0 + k * k * r2 * (1.0 + E / (kappa * G)))
    c = E * r2 / RHO * k**4
    w2 = (-b - math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
    return math.sqrt(w2) / (2.0 * math.pi)


def timoshenko_free_free_hz(length, do, di=0.0, count=3):
    """Free-free Timoshenko beam frequencies from the exact continuum solution.

    State y = (w, w', psi, psi') of  kGA (w'' - psi') + rho A om^2 w = 0,
    EI psi'' + kGA (w' - psi) + rho I om^2 psi = 0; free ends: psi' = 0 and
    w' - psi = 0. The 2x2 boundary determinant (the 4x4 boundary-condition
    determinant after eliminating the two conditions at z = 0) is bracketed on a
    grid and refined with brentq.
    """
    area, inertia = section(do, di)
    kga = cowper(do, di) * G * area
    ei = E * inertia

    def det(omega):
        a = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-RHO * area * omega**2 / kga, 0.0, 0.0, 1.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, -kga / ei, (kga - RHO * inertia * omega**2) / ei, 0.0],
            ]
        )
        t = sla.expm(a * length)
        start = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
        end = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 1.0, -1.0, 0.0]])
        return np.linalg.det(end @ t @ start)

    # Euler-Bernoulli first root as a scale for the search grid
    w_eb = 4.73**2 / length**2 * math.sqrt(ei / (RHO * area))
    grid = np.linspace(0.05 * w_eb, 12.0 * w_eb, 4000)
    values = [det(w) for w in grid]
    roots = []
    for (w0, f0), (w1, f1) in zip(zip(grid, values), zip(grid[1:], values[1:])):
        if f0 == 0.0 or f0 * f1 < 0.0:
            roots.append(brentq(det, w0, w1, xtol=1e-10 * w_eb))
            if len(roots) == count:
                break
    assert len(roots) == count
    return np.array(roots) / (2.0 * math.pi)


# ---------------------------------------------------------------- reference numbers


def test_reference_formulas_reproduce_physics_numbers():
    """The test's closed forms give the numbers listed in docs/model.md §7.4."""
    eb = [euler_bernoulli_ss_hz(n, L, D) for n in range(1, 5)]
    np.testing.assert_allclose(eb, [112.81, 451.24, 1015.28, 1804.95], atol=0.006)
    ts = [timoshenko_ss_hz(n, L, D) for n in range(1, 5)]
    np.testing.assert_allclose(ts, [112.51, 446.48, 991.79, 1733.06], atol=0.006)
    assert 1.0 / (2 * L) * math.sqrt(E / RHO) == pytest.approx(3052.2, abs=0.05)
    assert 1.0 / (2 * L) * math.sqrt(G / RHO) == pytest.approx(1892.9, abs=0.05)


# ---------------------------------------------------------------- simply supported


@pytest.mark.parametrize("plane", ["xz", "yz"])
def test_simply_supported_timoshenko(plane):
    z = np.linspace(0.0, L, 21)
    f = simply_supported_bending_hz(z, D, timoshenko=True, plane=plane)[:4]
    ref = np.array([timoshenko_ss_hz(n, L, D) for n in range(1, 5)])
    np.testing.assert_allclose(f, ref, rtol=5e-3)
    # and the shear effect is really there: 4th mode 4 % below Euler-Bernoulli
    assert f[3] < 0.97 * euler_bernoulli_ss_hz(4, L, D)


@pytest.mark.parametrize("plane", ["xz", "yz"])
def test_simply_supported_phi_zero_is_rayleigh_beam(plane):
    """timoshenko=False keeps rotary inertia: the reference is the Rayleigh beam."""
    z = np.linspace(0.0, L, 21)
    f = simply_supported_bending_hz(z, D, timoshenko=False, plane=plane)[:4]
    ref = np.array([rayleigh_ss_hz(n, L, D) for n in range(1, 5)])
    np.testing.assert_allclose(f, ref, rtol=5e-4)
    # the first two are within 0.5 % of plain Euler-Bernoulli as well
    eb = np.array([euler_bernoulli_ss_hz(n, L, D) for n in range(1, 3)])
    np.testing.assert_allclose(f[:2], eb, rtol=5e-3)


def test_simply_supported_hollow_shaft():
    do, di = 0.060, 0.045
    z = np.linspace(0.0, L, 21)
    f = simply_supported_bending_hz(z, do, di, timoshenko=True)[:4]
    ref = np.array([timoshenko_ss_hz(n, L, do, di) for n in range(1, 5)])
    np.testing.assert_allclose(f, ref, rtol=5e-3)
    f_r = simply_supported_bending_hz(z, do, di, timoshenko=False)[:4]
    ref_r = np.array([rayleigh_ss_hz(n, L, do, di) for n in range(1, 5)])
    np.testing.assert_allclose(f_r, ref_r, rtol=5e-4)
    # a hollow section with the solid-section kappa would miss the reference
    assert abs(cowper(do, di) - cowper(do)) / cowper(do) > 0.1


# ---------------------------------------------------------------- free-free bending


@pytest.mark.parametrize("timoshenko", [True, False])
def test_free_free_slender_matches_euler_bernoulli(timoshenko):
    length, do = 1.0, 0.010  # L/d = 100
    z = np.linspace(0.0, length, 31)
    mass, stiffness = assemble_shaft(z, do, 0.0, E, NU, RHO, timoshenko)
    f = frequencies_hz(mass, stiffness, plane_dofs(z.size, "xz"))
    area, inertia = section(do)
    beta_l = np.array([4.7300, 7.8532, 10.9956])
    ref = beta_l**2 / length**2 * math.sqrt(E * inertia / (RHO * area)) / (2 * math.pi)
    assert np.all(f[:2] < 1e-3 * ref[0])  # rigid translation and rotation
    np.testing.assert_allclose(f[2:5], ref, rtol=5e-3)


def test_free_free_stubby_matches_timoshenko_continuum():
    length, do = 0.20, 0.040  # L/d = 5
    z = np.linspace(0.0, length, 41)
    mass, stiffness = assemble_shaft(z, do, 0.0, E, NU, RHO, True)
    f = frequencies_hz(mass, stiffness, plane_dofs(z.size, "xz"))[2:5]
    ref = timoshenko_free_free_hz(length, do)
    np.testing.assert_allclose(f, ref, rtol=5e-3)
    # the case is discriminating: Euler-Bernoulli is > 5 % off here
    area, inertia = section(do)
    eb1 = 4.7300**2 / length**2 * math.sqrt(E * inertia / (RHO * area)) / (2 * math.pi)
    assert eb1 > 1.05 * ref[0]


def test_free_free_continuum_reference_reduces_to_euler_bernoulli():
    """Sanity check of the test's own Timoshenko solver on a slender beam."""
    length, do = 2.0, 0.010
    area, inertia = section(do)
    ref = timoshenko_free_free_hz(length, do, count=2)
    eb = np.array([4.7300, 7.8532]) ** 2 / length**2 * math.sqrt(E * inertia / (RHO * area))
    np.testing.assert_allclose(ref, eb / (2 * math.pi), rtol=5e-4)


@pytest.mark.parametrize("timoshenko", [True, False])
def test_free_free_shaft_has_exactly_six_rigid_body_modes(timoshenko):
    z = shaft_node_positions(L, [0.0, 0.425, L], 0.05)
    mass, stiffness = assemble_shaft(z, D, 0.0, E, NU, RHO, timoshenko)
    f = frequencies_hz(mass, stiffness, np.arange(mass.shape[0]))
    assert np.all(f[:6] < 0.05)
    assert f[6] > 200.0  # first free-free bending, about 254 Hz


# ---------------------------------------------------------------- axial and torsion


def _one_dof_family(local, n_el, fixed_ends):
    z = np.linspace(0.0, L, n_el + 1)
    mass, stiffness = assemble_shaft(z, D, 0.0, E, NU, RHO, True)
    family = dofs(z.size, (local,))
    drop = {family[0], family[-1]} if fixed_ends == 2 else {family[0]}
    return frequencies_hz(mass, stiffness, [k for k in family if k not in drop])


def test_axial_fixed_fixed():
    f = _one_dof_family(W, 60, 2)[:4]
    ref = np.arange(1, 5) / (2 * L) * math.sqrt(E / RHO)
    np.testing.assert_allclose(f, ref, rtol=5e-3)
    assert ref[0] == pytest.approx(3052.2, abs=0.1)


def test_axial_fixed_free():
    f = _one_dof_family(W, 60, 1)[:4]
    n = np.arange(1, 5)
    ref = (2 * n - 1) / (4 * L) * math.sqrt(E / RHO)
    np.testing.assert_allclose(f, ref, rtol=5e-3)


def test_torsion_fixed_fixed():
    f = _one_dof_family(THETA, 60, 2)[:4]
    ref = np.arange(1, 5) / (2 * L) * math.sqrt(G / RHO)
    np.testing.assert_allclose(f, ref, rtol=5e-3)
    assert ref[0] == pytest.approx(1892.9, abs=0.1)


def test_stepped_shaft_axial_against_two_segment_bar():
    """Per-element diameters: fixed-fixed bar of two sections, exact frequency equation
    A1 cos(k a) sin(k b) + A2 sin(k a) cos(k b) = 0."""
    a = 0.30
    b = L - a
    d1, d2 = 0.040, 0.070
    z = shaft_node_positions(L, [a], 0.01)
    k_at = node_index(z, a)
    diam = np.where(np.arange(z.size - 1) < k_at, d1, d2)
    mass, stiffness = assemble_shaft(z, diam, 0.0, E, NU, RHO, True)
    family = dofs(z.size, (W,))
    f = frequencies_hz(mass, stiffness, family[1:-1])[:3]
    a1, a2 = section(d1)[0], section(d2)[0]

    def eq(k):
        return a1 * math.cos(k * a) * math.sin(k * b) + a2 * math.sin(k * a) * math.cos(k * b)

    grid = np.linspace(0.1, 4.0 * math.pi / L, 2000)
    roots = [brentq(eq, k0, k1) for k0, k1 in zip(grid, grid[1:]) if eq(k0) * eq(k1) < 0]
    ref = np.array(roots[:3]) * math.sqrt(E / RHO) / (2 * math.pi)
    np.testing.assert_allclose(f, ref, rtol=2e-3)
    # the step matters: uniform-bar frequencies are far off
    assert abs(ref[0] - 1 / (2 * L) * math.sqrt(E / RHO)) / ref[0] > 0.05


# ---------------------------------------------------------------- matrix properties


@pytest.mark.parametrize("timoshenko", [True, False])
@pytest.mark.parametrize("do,di", [(0.04, 0.0), (0.06, 0.045)])
def test_element_symmetric_and_definite(timoshenko, do, di):
    m, k = beam_element_matrices(0.05, do, di, E, NU, RHO, timoshenko)
    assert m.shape == k.shape == (12, 12)
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-15 * np.abs(m).max())
    np.testing.assert_allclose(k, k.T, rtol=0, atol=1e-15 * np.abs(k).max())
    assert np.linalg.eigvalsh(m).min() > 0.0
    ek = np.linalg.eigvalsh(k)
    scale = ek.max()
    assert ek.min() > -1e-12 * scale
    assert np.sum(ek < 1e-10 * scale) == 6  # exactly the rigid-body motions


def test_element_stiffness_entries_and_signs():
    le = 0.1
    m, k = beam_element_matrices(le, D, 0.0, E, NU, RHO, timoshenko=True)
    area, inertia = section(D)
    phi = 12 * E * inertia / (cowper(D) * G * area * le**2)
    c = E * inertia / ((1 + phi) * le**3)
    assert k[U, U] == pytest.approx(12 * c)
    assert k[V, V] == pytest.approx(12 * c)
    assert k[U, PSI] == pytest.approx(6 * c * le)  # psi = +du/dz
    assert k[V, PHI] == pytest.approx(-6 * c * le)  # phi = -dv/dz
    assert k[PSI, 6 + PSI] == pytest.approx((2 - phi) * c * le**2)
    assert k[PHI, 6 + PHI] == pytest.approx((2 - phi) * c * le**2)
    assert k[W, W] == pytest.approx(E * area / le)
    assert k[THETA, THETA] == pytest.approx(G * 2 * inertia / le)
    # uncoupled planes and families
    for i, j in [(U, V), (U, PHI), (V, PSI), (U, W), (PSI, THETA), (PHI, PSI)]:
        assert k[i, j] == 0.0 and m[i, j] == 0.0
        assert k[i, 6 + j] == 0.0 and m[i, 6 + j] == 0.0


def _rigid(node_z, kind):
    q = np.zeros((node_z.size, 6))
    if kind == "psi":  # rotation about y: u = +psi z
        q[:, PSI] = 1.0
        q[:, U] = node_z
    elif kind == "phi":  # rotation about x: v = -phi z
        q[:, PHI] = 1.0
        q[:, V] = -node_z
    else:
        q[:, {"u": U, "v": V, "w": W, "theta": THETA}[kind]] = 1.0
    return q.ravel()


@pytest.mark.parametrize("timoshenko", [True, False])
def test_rigid_motions_store_no_strain_energy(timoshenko):
    z = shaft_node_positions(L, [0.2, 0.425], 0.05)
    mass, stiffness = assemble_shaft(z, D, 0.01, E, NU, RHO, timoshenko)
    scale = np.abs(stiffness).max()
    for kind in ["u", "v", "w", "theta", "psi", "phi"]:
        q = _rigid(z, kind)
        assert np.abs(stiffness @ q).max() < 1e-9 * scale, kind
    # the wrong sign of the y-z coupling is not a rigid motion
    wrong = np.zeros((z.size, 6))
    wrong[:, PHI] = 1.0
    wrong[:, V] = z
    assert np.abs(stiffness @ wrong.ravel()).max() > 1e-3 * scale
    wrong = np.zeros((z.size, 6))
    wrong[:, PSI] = 1.0
    wrong[:, U] = -z
    assert np.abs(stiffness @ wrong.ravel()).max() > 1e-3 * scale


@pytest.mark.parametrize("timoshenko", [True, False])
def test_mass_conservation(timoshenko):
    do, di = 0.05, 0.02
    z = shaft_node_positions(L, [0.1, 0.425, 0.6], 0.04)
    mass, _ = assemble_shaft(z, do, di, E, NU, RHO, timoshenko)
    area, inertia = section(do, di)
    m_total = RHO * area * L
    for kind in ["u", "v", "w"]:
        q = _rigid(z, kind)
        assert q @ mass @ q == pytest.approx(m_total, rel=1e-12)
    q = _rigid(z, "theta")
    assert q @ mass @ q == pytest.approx(RHO * 2 * inertia * L, rel=1e-12)
    # rotation about an axis through z = 0: rho A L^3/3 + rho I L
    i_end = RHO * area * L**3 / 3 + RHO * inertia * L
    for kind in ["psi", "phi"]:
        q = _rigid(z, kind)
        assert q @ mass @ q == pytest.approx(i_end, rel=1e-12)


def test_stepped_shaft_mass_and_uniform_equivalence():
    z = shaft_node_positions(L, [0.3], 0.05)
    ne = z.size - 1
    lengths = np.diff(z)
    diam = np.linspace(0.04, 0.08, ne)
    mass, stiffness = assemble_shaft(z, diam, 0.0, E, NU, RHO, True)
    q = _rigid(z, "u")
    assert q @ mass @ q == pytest.approx(np.sum(RHO * np.pi * diam**2 / 4 * lengths))
    m1, k1 = assemble_shaft(z, np.full(ne, D))
    m2, k2 = assemble_shaft(z, D)
    np.testing.assert_array_equal(m1, m2)
    np.testing.assert_array_equal(k1, k2)
    with pytest.raises(ValueError, match="outer_diameter_m"):
        assemble_shaft(z, np.full(ne + 1, D))


def test_cowper_coefficient_limits():
    assert cowper_shear_coefficient(0.3) == pytest.approx(6 * 1.3 / (7 + 1.8))
    # thin-walled tube limit of Cowper: 2(1+nu)/(4+3nu)
    assert cowper_shear_coefficient(0.3, 1.0, 0.999999) == pytest.approx(
        2 * 1.3 / (4 + 0.9), rel=1e-5
    )
    area, inertia, polar = annulus_section(0.06, 0.04)
    assert area == pytest.approx(math.pi * (0.06**2 - 0.04**2) / 4)
    assert polar == pytest.approx(2 * inertia)


# ---------------------------------------------------------------- mesh helpers


def test_node_positions_contain_stations_and_respect_max_length():
    z = shaft_node_positions(L, [0.0, L], 0.05)
    assert z.size == 18  # 17 elements of exactly 50 mm (no spurious 18th)
    np.testing.assert_allclose(np.diff(z), 0.05, rtol=1e-12)
    z = shaft_node_positions(L, [0.0, 0.425, L], 0.05)
    assert z.size == 19  # 0.425 m = 8.5 x 50 mm: 9 + 9 elements of 47.2 mm
    np.testing.assert_allclose(np.diff(z), 0.425 / 9, rtol=1e-12)
    z = shaft_node_positions(L, [0.13, 0.425, 0.425 + 1e-10, 0.7], 0.06)
    assert z[0] == 0.0 and z[-1] == L
    assert np.all(np.diff(z) > 0) and np.all(np.diff(z) <= 0.06 + 1e-15)
    for s in (0.13, 0.425, 0.7):
        assert abs(z[node_index(z, s)] - s) < 1e-12
    assert np.sum(np.abs(z - 0.425) < 1e-6) == 1  # duplicates merged
    # each interval split into equal parts, the fewest that fit
    seg = z[(z >= 0.13 - 1e-12) & (z <= 0.425 + 1e-12)]
    assert seg.size - 1 == math.ceil(0.295 / 0.06)
    np.testing.assert_allclose(np.diff(seg), 0.295 / 5, rtol=1e-9)


def test_node_helpers_reject_bad_input():
    z = shaft_node_positions(L, [], 0.1)
    with pytest.raises(ValueError, match="not a node"):
        node_index(z, 0.33)
    with pytest.raises(ValueError, match="stations_m"):
        shaft_node_positions(L, [0.9], 0.1)
    with pytest.raises(ValueError, match="max_element_length_m"):
        shaft_node_positions(L, [0.4], 0.0)
    with pytest.raises(ValueError, match="node_z_m"):
        assemble_shaft([0.0, 0.5, 0.4], D)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(length_m=0.0), "length_m"),
        (dict(length_m=-1.0), "length_m"),
        (dict(outer_diameter_m=0.0), "outer_diameter_m"),
        (dict(inner_diameter_m=0.05), "inner_diameter_m"),
        (dict(inner_diameter_m=-0.01), "inner_diameter_m"),
        (dict(young_modulus_pa=-1.0), "young_modulus_pa"),
        (dict(poisson_ratio=0.5), "poisson_ratio"),
        (dict(density_kg_m3=float("nan")), "density_kg_m3"),
    ],
)
def test_element_validates_arguments(kwargs, name):
    args = dict(length_m=0.05, outer_diameter_m=0.04)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        beam_element_matrices(**args)
