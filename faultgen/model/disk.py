"""Rigid disks: the gear and pinion bodies lumped at a shaft node.

The seed paper models the gear bodies as rigid disks attached to one node each of
the shaft FE mesh. The disk adds translational mass and rotary inertia to the six
node DOFs ``(u, v, w, phi, psi, theta)`` (paper eq. 11). Gyroscopic coupling
(``Ip * Omega``) is neglected, as in the paper.

References
----------
.. [1] M.I. Friswell, J.E.T. Penny, S.D. Garvey, A.W. Lees, *Dynamics of Rotating
   Machines*, Cambridge University Press, 2010, sec. 5.3 (rigid disks).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["solid_disk_inertia", "rigid_disk_matrix"]


def _finite(name: str, value) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def solid_disk_inertia(
    radius_m: float,
    width_m: float,
    density_kg_m3: float = 7800.0,
    bore_radius_m: float = 0.0,
    body_fraction: float = 1.0,
):
    """Mass and moments of inertia of a uniform disk (annulus) of given width.

    For a full annulus of outer radius ``r``, bore radius ``rb`` and width ``b``:

    * ``m = rho pi (r^2 - rb^2) b``
    * ``Ip = m (r^2 + rb^2) / 2`` (about the shaft axis)
    * ``Id = Ip / 2 + m b^2 / 12`` (about a diameter through the centre of mass)

    Parameters
    ----------
    radius_m : float
        Outer radius ``r`` (m), > 0. For a gear, faultgen uses the reference
        (pitch) radius ``rp = mt z / 2``: teeth above and below the pitch circle
        roughly balance.
    width_m : float
        Axial width ``b`` (m), > 0 (the face width for a gear).
    density_kg_m3 : float, default 7800.0
        Density ``rho`` (kg/m^3), > 0.
    bore_radius_m : float, default 0.0
        Bore radius ``rb`` (m), ``0 <= rb < r``.
    body_fraction : float, default 1.0
        Fraction in ``(0, 1]`` applied to the mass and to both moments of inertia,
        a crude model of a webbed or spoked wheel (paper: unspecified). It keeps
        the radii of gyration of the full disk, ``sqrt(Ip/m)`` and ``sqrt(Id/m)``,
        which is a simplification: a real webbed wheel carries most of its mass in
        the rim and hub, and its polar radius of gyration is larger than the full
        disk's (a thin rim has ``Ip = m r^2`` rather than ``m r^2 / 2``). For a
        given mass, this model therefore underestimates the polar inertia; a rim
        of the same mass would have up to twice as much.

    Returns
    -------
    mass_kg : float
        Mass ``m`` (kg).
    polar_inertia_kg_m2 : float
        Polar moment ``Ip`` (kg m^2).
    diametral_inertia_kg_m2 : float
        Diametral moment ``Id`` (kg m^2).

    Raises
    ------
    ValueError
        If an argument is out of range; the message names the argument and value.
    """
    r = _finite("radius_m", radius_m)
    b = _finite("width_m", width_m)
    rho = _finite("density_kg_m3", density_kg_m3)
    rb = _finite("bore_radius_m", bore_radius_m)
    frac = _finite("body_fraction", body_fraction)
    if r <= 0.0:
        raise ValueError(f"radius_m must be > 0, got {r!r}")
    if b <= 0.0:
        raise ValueError(f"width_m must be > 0, got {b!r}")
    if rho <= 0.0:
        raise ValueError(f"density_kg_m3 must be > 0, got {rho!r}")
    if not 0.0 <= rb < r:
        raise ValueError(f"bore_radius_m must satisfy 0 <= bore_radius_m < radius_m = {r!r}, "
                         f"got {rb!r}")
    if not 0.0 < frac <= 1.0:
        raise ValueError(f"body_fraction must lie in (0, 1], got {frac!r}")
    mass = rho * math.pi * (r * r - rb * rb) * b
    polar = mass * (r * r + rb * rb) / 2.0
    diametral = polar / 2.0 + mass * b * b / 12.0
    return frac * mass, frac * polar, frac * diametral


def rigid_disk_matrix(
    mass_kg: float, polar_inertia_kg_m2: float, diametral_inertia_kg_m2: float
) -> np.ndarray:
    """Mass matrix of a rigid disk at one shaft node.

    ``diag(m, m, m, Id, Id, Ip)`` in the node DOF order ``(u, v, w, phi, psi, theta)``
    (paper eq. 11): the disk's centre of mass is at the node, its principal axes
    are the shaft axes. Add it to the 6x6 diagonal block of that node.

    Parameters
    ----------
    mass_kg : float
        Mass ``m`` (kg), >= 0.
    polar_inertia_kg_m2 : float
        Polar moment ``Ip`` about the shaft axis (kg m^2), >= 0.
    diametral_inertia_kg_m2 : float
        Diametral moment ``Id`` (kg m^2), >= 0 and ``>= Ip / 2`` (a rigid body
        satisfies ``Ix + Iy >= Iz``; equality for a flat disk).

    Returns
    -------
    ndarray, shape (6, 6)
        The disk mass matrix (kg on the translations, kg m^2 on the rotations).
    """
    m = _finite("mass_kg", mass_kg)
    ip = _finite("polar_inertia_kg_m2", polar_inertia_kg_m2)
    idia = _finite("diametral_inertia_kg_m2", diametral_inertia_kg_m2)
    for name, value in (("mass_kg", m), ("polar_inertia_kg_m2", ip),
                        ("diametral_inertia_kg_m2", idia)):
        if value < 0.0:
            raise ValueError(f"{name} must be >= 0, got {value!r}")
    if ip > 2.0 * idia * (1.0 + 1e-12):
        raise ValueError(
            f"polar_inertia_kg_m2 = {ip!r} exceeds 2 * diametral_inertia_kg_m2 = {2 * idia!r}, "
            "impossible for a rigid body (Ix + Iy >= Iz)"
        )
    return np.diag([m, m, m, idia, idia, ip])
