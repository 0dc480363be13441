"""Rigid disks: gear-body inertias and a disk on a light clamped shaft."""

import math

import numpy as np
import pytest
import scipy.linalg as sla

from faultgen.model.disk import rigid_disk_matrix, solid_disk_inertia
from faultgen.model.shaft import assemble_shaft, shaft_node_positions

E, NU = 2.1e11, 0.3
G = E / (2 * (1 + NU))


@pytest.mark.parametrize(
    "radius_m,mass,ip,idia",
    [
        # pitch radii of the 26/157 and 18/18 pairs (mt = 4.7243 mm), face width 40 mm
        (0.061416, 3.70, 6.97e-3, 3.98e-3),  # pinion, 26 teeth
        (0.042519, 1.77, 1.60e-3, 1.04e-3),  # 18 teeth
        (0.37086, 134.8, 9.27, None),  # wheel, 157 teeth, solid
    ],
)
def test_gear_body_numbers_of_physics_reference(radius_m, mass, ip, idia):
    m, p, d = solid_disk_inertia(radius_m, 0.040, 7800.0)
    # the numbers of docs/model.md §7.3 are rounded to 3-4 significant digits
    assert m == pytest.approx(mass, rel=2e-3)
    assert p == pytest.approx(ip, rel=2e-3)
    if idia is not None:
        assert d == pytest.approx(idia, rel=4e-3)


def test_annulus_is_difference_of_two_solid_disks():
    r, rb, b, rho = 0.2, 0.05, 0.03, 7800.0
    outer = np.array(solid_disk_inertia(r, b, rho))
    inner = np.array(solid_disk_inertia(rb, b, rho))
    ring = np.array(solid_disk_inertia(r, b, rho, bore_radius_m=rb))
    np.testing.assert_allclose(ring, outer - inner, rtol=1e-12)
    # independent closed forms of a solid disk: m r^2/2 and m (3 r^2 + b^2)/12
    m = rho * math.pi * r * r * b
    np.testing.assert_allclose(outer, [m, m * r * r / 2, m * (3 * r * r + b * b) / 12])


def test_body_fraction_scales_and_keeps_radius_of_gyration():
    full = np.array(solid_disk_inertia(0.37086, 0.04))
    part = np.array(solid_disk_inertia(0.37086, 0.04, body_fraction=0.15))
    np.testing.assert_allclose(part, 0.15 * full, rtol=1e-14)
    assert part[1] / part[0] == pytest.approx(0.37086**2 / 2)


def test_rigid_disk_matrix_layout():
    mat = rigid_disk_matrix(3.7, 6.97e-3, 3.98e-3)
    np.testing.assert_array_equal(mat, np.diag([3.7, 3.7, 3.7, 3.98e-3, 3.98e-3, 6.97e-3]))


@pytest.mark.parametrize("timoshenko", [False, True])
def test_disk_on_light_cantilever_matches_two_dof_closed_form(timoshenko):
    """Pinion body at the tip of a clamped, nearly massless shaft.

    Tip flexibility of a cantilever (force, moment) -> (deflection, rotation):
    [[L^3/(3EI) + s L/(kappa G A), L^2/(2EI)], [L^2/(2EI), L/EI]], s = 1 with shear.
    The FE element is exact for this static problem, so the disk's frequencies
    follow from the 2x2 eigenproblem with diag(m, Id); axial sqrt(EA/(L m)),
    torsion sqrt(GJ/(L Ip)).
    """
    length, d = 0.3, 0.04
    area, inertia = math.pi * d * d / 4, math.pi * d**4 / 64
    kappa = 6 * (1 + NU) / (7 + 6 * NU)
    m, ip, idia = solid_disk_inertia(0.061416, 0.040)

    z = shaft_node_positions(length, [], 0.05)
    mass, stiffness = assemble_shaft(z, d, 0.0, E, NU, 1e-3, timoshenko)  # ~1e-9 kg shaft
    tip = slice(6 * (z.size - 1), 6 * z.size)
    mass[tip, tip] += rigid_disk_matrix(m, ip, idia)
    free = np.arange(6, mass.shape[0])  # clamp node 0
    # M is nearly singular (massless shaft DOFs): solve M x = (1/omega^2) K x instead
    inv_w2 = sla.eigh(mass[np.ix_(free, free)], stiffness[np.ix_(free, free)], eigvals_only=True)
    f_fe = np.sort(1.0 / np.sqrt(inv_w2[-6:])) / (2 * math.pi)

    shear = length / (kappa * G * area) if timoshenko else 0.0
    flex = np.array(
        [
            [length**3 / (3 * E * inertia) + shear, length**2 / (2 * E * inertia)],
            [length**2 / (2 * E * inertia), length / (E * inertia)],
        ]
    )
    w2_bend = sla.eigh(np.linalg.inv(flex), np.diag([m, idia]), eigvals_only=True)
    f_bend = np.sqrt(w2_bend) / (2 * math.pi)
    f_axial = math.sqrt(E * area / (length * m)) / (2 * math.pi)
    f_tors = math.sqrt(G * 2 * inertia / (length * ip)) / (2 * math.pi)
    ref = np.sort([f_bend[0], f_bend[0], f_bend[1], f_bend[1], f_axial, f_tors])
    np.testing.assert_allclose(f_fe, ref, rtol=1e-7)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(radius_m=0.0), "radius_m"),
        (dict(width_m=-0.01), "width_m"),
        (dict(density_kg_m3=0.0), "density_kg_m3"),
        (dict(bore_radius_m=0.1), "bore_radius_m"),
        (dict(body_fraction=0.0), "body_fraction"),
        (dict(body_fraction=1.5), "body_fraction"),
    ],
)
def test_solid_disk_validates(kwargs, name):
    args = dict(radius_m=0.1, width_m=0.04)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        solid_disk_inertia(**args)


def test_rigid_disk_matrix_validates():
    with pytest.raises(ValueError, match="mass_kg"):
        rigid_disk_matrix(-1.0, 1e-3, 1e-3)
    with pytest.raises(ValueError, match="polar_inertia_kg_m2"):
        rigid_disk_matrix(1.0, 1e-2, 1e-3)  # Ip > 2 Id is not a rigid body
