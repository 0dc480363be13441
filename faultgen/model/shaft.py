"""Shaft finite elements: 2-node, 6-DOF-per-node Timoshenko beam, and shaft assembly.

The shafts of the gear-bearing model are discretised with straight two-node beam
elements (seed paper, section 2 and eq. 11). Each node carries six DOFs in the
order of the paper's eq. 11::

    q_node = (u, v, w, phi, psi, theta)

* ``u``, ``v``, ``w``: translations along x, y, z (m); z is the shaft axis;
* ``phi``, ``psi``, ``theta``: right-handed small rotations about x, y, z (rad).

Sign conventions (kept everywhere in faultgen):

* bending in the x-z plane uses ``(u, psi)`` with ``psi = +du/dz``;
* bending in the y-z plane uses ``(v, phi)`` with ``phi = -dv/dz`` (a positive
  rotation about x lowers ``v`` ahead of the node);
* ``w`` is axial, ``theta`` is torsion.

The four motions are uncoupled in a straight, non-rotating element. Gyroscopic
matrices are neglected, as in the paper.

References
----------
.. [1] H.D. Nelson, "A finite rotating shaft element using Timoshenko beam theory",
   J. Mech. Des. 102 (1980) 793-803.
.. [2] J.S. Przemieniecki, *Theory of Matrix Structural Analysis*, McGraw-Hill, 1968.
.. [3] M.I. Friswell, J.E.T. Penny, S.D. Garvey, A.W. Lees, *Dynamics of Rotating
   Machines*, Cambridge University Press, 2010, ch. 5.
.. [4] G.R. Cowper, "The shear coefficient in Timoshenko's beam theory",
   J. Appl. Mech. 33 (1966) 335-340.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "DOFS_PER_NODE",
    "DOF_NAMES",
    "NODE_TOLERANCE_M",
    "annulus_section",
    "cowper_shear_coefficient",
    "shear_deformation_parameter",
    "bending_matrices",
    "beam_element_matrices",
    "shaft_node_positions",
    "node_index",
    "assemble_shaft",
]

DOFS_PER_NODE = 6
"""Number of DOFs per shaft node (paper eq. 11)."""

DOF_NAMES = ("u", "v", "w", "phi", "psi", "theta")
"""Names of the nodal DOFs, in their order inside a node."""

NODE_TOLERANCE_M = 1e-9
"""Two axial positions closer than this (m) are the same node."""

# Local DOF indices inside a 12-DOF element (node 1 then node 2).
_U, _V, _W, _PHI, _PSI, _THETA = range(6)
_XZ_PLANE = np.array([_U, _PSI, 6 + _U, 6 + _PSI])  # (u1, psi1, u2, psi2)
_YZ_PLANE = np.array([_V, _PHI, 6 + _V, 6 + _PHI])  # (v1, phi1, v2, phi2)
_AXIAL = np.array([_W, 6 + _W])
_TORSION = np.array([_THETA, 6 + _THETA])
# phi = -dv/dz: the y-z plane sees the standard (v, dv/dz) matrices through T.
_T_YZ = np.diag([1.0, -1.0, 1.0, -1.0])


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _check_material(young_modulus_pa, poisson_ratio, density_kg_m3):
    e = _check_positive("young_modulus_pa", young_modulus_pa)
    nu = float(poisson_ratio)
    if not (math.isfinite(nu) and -1.0 < nu < 0.5):
        raise ValueError(f"poisson_ratio must lie in (-1, 0.5), got {nu!r}")
    rho = _check_positive("density_kg_m3", density_kg_m3)
    return e, nu, rho


def _check_diameters(outer_diameter_m, inner_diameter_m):
    do = _check_positive("outer_diameter_m", outer_diameter_m)
    di = float(inner_diameter_m)
    if not (math.isfinite(di) and 0.0 <= di < do):
        raise ValueError(
            f"inner_diameter_m must satisfy 0 <= inner_diameter_m < outer_diameter_m "
            f"= {do!r}, got {di!r}"
        )
    return do, di


def annulus_section(outer_diameter_m: float, inner_diameter_m: float = 0.0):
    """Area and second moments of a circular (hollow) section.

    Parameters
    ----------
    outer_diameter_m : float
        Outer diameter ``do`` (m), > 0.
    inner_diameter_m : float, default 0.0
        Bore diameter ``di`` (m), ``0 <= di < do``.

    Returns
    -------
    area_m2 : float
        ``A = pi (do^2 - di^2) / 4`` (m^2).
    second_moment_m4 : float
        Diametral second moment ``I = pi (do^4 - di^4) / 64`` (m^4).
    polar_moment_m4 : float
        Polar second moment ``J = 2 I`` (m^4), which is also the torsion constant of
        a circular section.
    """
    do, di = _check_diameters(outer_diameter_m, inner_diameter_m)
    area = math.pi * (do**2 - di**2) / 4.0
    second = math.pi * (do**4 - di**4) / 64.0
    return area, second, 2.0 * second


def cowper_shear_coefficient(
    poisson_ratio: float, outer_diameter_m: float = 1.0, inner_diameter_m: float = 0.0
) -> float:
    """Shear coefficient of a (hollow) circular section, after Cowper (1966) [4]_.

    ``kappa = 6 (1+nu) (1+m^2)^2 / ((7+6 nu)(1+m^2)^2 + (20+12 nu) m^2)`` with
    ``m = di/do``; for a solid section (``m = 0``) it is ``6 (1+nu) / (7+6 nu)``.

    Parameters
    ----------
    poisson_ratio : float
        Poisson's ratio ``nu`` (-).
    outer_diameter_m, inner_diameter_m : float
        Diameters of the section (m); only their ratio matters.

    Returns
    -------
    float
        Shear coefficient ``kappa`` (-).
    """
    do, di = _check_diameters(outer_diameter_m, inner_diameter_m)
    nu = float(poisson_ratio)
    m2 = (di / do) ** 2
    a = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m2)


def shear_deformation_parameter(
    length_m: float,
    outer_diameter_m: float,
    inner_diameter_m: float = 0.0,
    young_modulus_pa: float = 2.1e11,
    poisson_ratio: float = 0.3,
) -> float:
    """Shear deformation parameter ``Phi = 12 E I / (kappa G A Le^2)`` (-).

    ``G = E / (2 (1+nu))`` and ``kappa`` from :func:`cowper_shear_coefficient`.
    """
    le = _check_positive("length_m", length_m)
    e = _check_positive("young_modulus_pa", young_modulus_pa)
    area, second, _ = annulus_section(outer_diameter_m, inner_diameter_m)
    g = e / (2.0 * (1.0 + float(poisson_ratio)))
    kappa = cowper_shear_coefficient(poisson_ratio, outer_diameter_m, inner_diameter_m)
    return 12.0 * e * second / (kappa * g * area * le**2)


def bending_matrices(
    length_m: float,
    area_m2: float,
    second_moment_m4: float,
    young_modulus_pa: float,
    density_kg_m3: float,
    phi: float,
):
    """Bending mass and stiffness of one plane, DOFs ``(v1, theta1, v2, theta2)``.

    Standard plane with ``theta = +dv/dz`` (Przemieniecki [2]_, Friswell et al. [3]_
    eqs. 5.103-5.106): stiffness ``K_b`` with shear parameter ``Phi``, consistent
    mass ``M_b = M_t + M_r`` (translational plus rotary inertia).

    Parameters
    ----------
    length_m : float
        Element length ``Le`` (m).
    area_m2, second_moment_m4 : float
        Section area ``A`` (m^2) and second moment ``I`` (m^4).
    young_modulus_pa, density_kg_m3 : float
        ``E`` (Pa) and ``rho`` (kg/m^3).
    phi : float
        Shear deformation parameter ``Phi`` (-); 0 for an Euler-Bernoulli element.

    Returns
    -------
    mass : ndarray, shape (4, 4)
        ``M_b`` (kg, kg m, kg m^2 entries).
    stiffness : ndarray, shape (4, 4)
        ``K_b`` (N/m, N, N m entries).
    """
    le, a, i, e, rho, p = (float(x) for x in (length_m, area_m2, second_moment_m4,
                                               young_modulus_pa, density_kg_m3, phi))
    l2 = le * le
    k = e * i / ((1.0 + p) * le**3) * np.array(
        [
            [12.0, 6.0 * le, -12.0, 6.0 * le],
            [6.0 * le, (4.0 + p) * l2, -6.0 * le, (2.0 - p) * l2],
            [-12.0, -6.0 * le, 12.0, -6.0 * le],
            [6.0 * le, (2.0 - p) * l2, -6.0 * le, (4.0 + p) * l2],
        ]
    )
    p2 = p * p
    m1 = 13.0 / 35.0 + 7.0 * p / 10.0 + p2 / 3.0
    m2 = 11.0 / 210.0 + 11.0 * p / 120.0 + p2 / 24.0
    m3 = 9.0 / 70.0 + 3.0 * p / 10.0 + p2 / 6.0
    m4 = 13.0 / 420.0 + 3.0 * p / 40.0 + p2 / 24.0
    m5 = 1.0 / 105.0 + p / 60.0 + p2 / 120.0
    m6 = 1.0 / 140.0 + p / 60.0 + p2 / 120.0
    mt = rho * a * le / (1.0 + p) ** 2 * np.array(
        [
            [m1, m2 * le, m3, -m4 * le],
            [m2 * le, m5 * l2, m4 * le, -m6 * l2],
            [m3, m4 * le, m1, -m2 * le],
            [-m4 * le, -m6 * l2, -m2 * le, m5 * l2],
        ]
    )
    m7 = 6.0 / 5.0
    m8 = 1.0 / 10.0 - p / 2.0
    m9 = 2.0 / 15.0 + p / 6.0 + p2 / 3.0
    m10 = 1.0 / 30.0 + p / 6.0 - p2 / 6.0
    mr = rho * i / (le * (1.0 + p) ** 2) * np.array(
        [
            [m7, m8 * le, -m7, m8 * le],
            [m8 * le, m9 * l2, -m8 * le, -m10 * l2],
            [-m7, -m8 * le, m7, -m8 * le],
            [m8 * le, -m10 * l2, -m8 * le, m9 * l2],
        ]
    )
    return mt + mr, k


def beam_element_matrices(
    length_m: float,
    outer_diameter_m: float,
    inner_diameter_m: float = 0.0,
    young_modulus_pa: float = 2.1e11,
    poisson_ratio: float = 0.3,
    density_kg_m3: float = 7800.0,
    timoshenko: bool = True,
):
    """Mass and stiffness matrices of a 2-node, 6-DOF-per-node shaft element.

    DOF order: node 1 then node 2, each ``(u, v, w, phi, psi, theta)`` (paper
    eq. 11), see the module docstring for the sign conventions.

    * Bending x-z, DOFs ``(u1, psi1, u2, psi2)``: :func:`bending_matrices` as is,
      because ``psi = +du/dz``.
    * Bending y-z, DOFs ``(v1, phi1, v2, phi2)``: ``T K_b T`` and ``T M_b T`` with
      ``T = diag(1, -1, 1, -1)``, because ``phi = -dv/dz``.
    * Axial ``w``: ``EA/Le [[1, -1], [-1, 1]]``, consistent mass
      ``rho A Le / 6 [[2, 1], [1, 2]]``.
    * Torsion ``theta``: ``GJ/Le [[1, -1], [-1, 1]]``, consistent mass
      ``rho J Le / 6 [[2, 1], [1, 2]]``, ``J = 2 I``.

    Parameters
    ----------
    length_m : float
        Element length ``Le`` (m), > 0.
    outer_diameter_m : float
        Outer diameter (m), > 0.
    inner_diameter_m : float, default 0.0
        Bore diameter (m), ``0 <= inner < outer``.
    young_modulus_pa : float, default 2.1e11
        Young's modulus ``E`` (Pa).
    poisson_ratio : float, default 0.3
        Poisson's ratio ``nu`` (-); ``G = E / (2 (1+nu))``.
    density_kg_m3 : float, default 7800.0
        Density ``rho`` (kg/m^3).
    timoshenko : bool, default True
        True: Timoshenko element (shear deformation with Cowper's ``kappa`` for a
        hollow circle [4]_, ``Phi = 12 E I / (kappa G A Le^2)``, and rotary
        inertia), as Nelson [1]_ and the paper. False: ``Phi = 0``, i.e. no shear
        deformation, **but rotary inertia is kept** (the ``M_r`` term): this is a
        Rayleigh beam rather than the textbook Euler-Bernoulli beam. Its
        frequencies lie below the Euler-Bernoulli ones by the factor
        ``1 / sqrt(1 + (k r_g)^2)`` (``k`` wavenumber, ``r_g^2 = I/A``), 1 % for
        the 4th simply supported mode of a 40 mm x 0.85 m shaft.

    Returns
    -------
    mass : ndarray, shape (12, 12)
        Consistent mass matrix (SI: kg, kg m, kg m^2 entries), symmetric positive
        definite.
    stiffness : ndarray, shape (12, 12)
        Stiffness matrix (SI: N/m, N, N m entries), symmetric positive
        semidefinite with the six rigid-body motions as null space.

    Raises
    ------
    ValueError
        If an argument is out of range; the message names the argument and value.

    Notes
    -----
    Gyroscopic and axial-load (geometric stiffness) matrices are not included;
    the paper neglects them too.
    """
    le = _check_positive("length_m", length_m)
    do, di = _check_diameters(outer_diameter_m, inner_diameter_m)
    e, nu, rho = _check_material(young_modulus_pa, poisson_ratio, density_kg_m3)
    area, second, polar = annulus_section(do, di)
    g = e / (2.0 * (1.0 + nu))
    phi = shear_deformation_parameter(le, do, di, e, nu) if timoshenko else 0.0

    mb, kb = bending_matrices(le, area, second, e, rho, phi)
    mass = np.zeros((12, 12))
    stiffness = np.zeros((12, 12))

    xz = np.ix_(_XZ_PLANE, _XZ_PLANE)
    mass[xz] = mb
    stiffness[xz] = kb

    yz = np.ix_(_YZ_PLANE, _YZ_PLANE)
    mass[yz] = _T_YZ @ mb @ _T_YZ
    stiffness[yz] = _T_YZ @ kb @ _T_YZ

    bar_k = np.array([[1.0, -1.0], [-1.0, 1.0]]) / le
    bar_m = np.array([[2.0, 1.0], [1.0, 2.0]]) * le / 6.0
    ax = np.ix_(_AXIAL, _AXIAL)
    mass[ax] = rho * area * bar_m
    stiffness[ax] = e * area * bar_k
    to = np.ix_(_TORSION, _TORSION)
    mass[to] = rho * polar * bar_m
    stiffness[to] = g * polar * bar_k
    return mass, stiffness


def shaft_node_positions(length_m: float, stations_m, max_element_length_m: float):
    """Axial node coordinates of a shaft mesh that contains given stations.

    Parameters
    ----------
    length_m : float
        Shaft length ``L`` (m); nodes run from ``z = 0`` to ``z = L``.
    stations_m : array_like of float
        Positions that must be nodes (bearings, gears, torque inputs), each in
        ``[0, L]`` (m). Positions closer than :data:`NODE_TOLERANCE_M` are merged;
        0 and ``L`` are always nodes.
    max_element_length_m : float
        Largest allowed element length (m). Each interval between consecutive
        stations is split into the fewest equal elements not longer than this.

    Returns
    -------
    ndarray of float, shape (N,)
        Increasing node positions (m), ``N >= 2``.
    """
    length = _check_positive("length_m", length_m)
    hmax = _check_positive("max_element_length_m", max_element_length_m)
    stations = np.atleast_1d(np.asarray(stations_m, dtype=float)).ravel()
    for z in stations:
        if not (math.isfinite(z) and -NODE_TOLERANCE_M <= z <= length + NODE_TOLERANCE_M):
            raise ValueError(
                f"stations_m must lie in [0, length_m = {length!r}], got {float(z)!r}"
            )
    points = np.sort(np.concatenate([[0.0, length], np.clip(stations, 0.0, length)]))
    keys = [points[0]]
    for z in points[1:]:
        if z - keys[-1] > NODE_TOLERANCE_M:
            keys.append(z)
    keys[0], keys[-1] = 0.0, length  # merged end stations snap exactly to the ends
    nodes = [0.0]
    for a, b in zip(keys[:-1], keys[1:]):
        n = max(1, math.ceil((b - a) / hmax * (1.0 - 1e-12)))
        nodes.extend(np.linspace(a, b, n + 1)[1:])
    return np.asarray(nodes)


def node_index(node_z_m, z_m: float, tolerance_m: float = NODE_TOLERANCE_M) -> int:
    """Index of the node at axial position ``z_m``.

    Parameters
    ----------
    node_z_m : array_like of float
        Node positions (m), as from :func:`shaft_node_positions`.
    z_m : float
        Wanted position (m).
    tolerance_m : float, default :data:`NODE_TOLERANCE_M`
        Largest accepted distance between ``z_m`` and the node (m).

    Returns
    -------
    int
        Index ``i`` with ``|node_z_m[i] - z_m| <= tolerance_m``.

    Raises
    ------
    ValueError
        If no node lies within the tolerance.
    """
    nodes = np.asarray(node_z_m, dtype=float)
    i = int(np.argmin(np.abs(nodes - float(z_m))))
    if abs(nodes[i] - float(z_m)) > tolerance_m:
        raise ValueError(
            f"z_m = {float(z_m)!r} is not a node (nearest node at {nodes[i]!r} m); "
            "add it to the stations of shaft_node_positions"
        )
    return i


def _per_element(name: str, value, n_elements: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n_elements, float(arr))
    if arr.shape != (n_elements,):
        raise ValueError(
            f"{name} must be a scalar or have one value per element ({n_elements}), "
            f"got shape {arr.shape}"
        )
    return arr


def assemble_shaft(
    node_z_m,
    outer_diameter_m,
    inner_diameter_m=0.0,
    young_modulus_pa: float = 2.1e11,
    poisson_ratio: float = 0.3,
    density_kg_m3: float = 7800.0,
    timoshenko: bool = True,
):
    """Global mass and stiffness matrices of one free-free shaft.

    Parameters
    ----------
    node_z_m : array_like of float, shape (N,)
        Strictly increasing node positions (m), ``N >= 2``.
    outer_diameter_m, inner_diameter_m : float or array_like, shape (N-1,)
        Diameters (m), one scalar for a uniform shaft or one value per element for
        a stepped shaft.
    young_modulus_pa, poisson_ratio, density_kg_m3, timoshenko
        As in :func:`beam_element_matrices`.

    Returns
    -------
    mass, stiffness : ndarray, shape (6N, 6N)
        Dense symmetric matrices; global DOF ``6 i + j`` is DOF ``j`` of
        :data:`DOF_NAMES` at node ``i``. No boundary conditions are applied.
    """
    nodes = np.asarray(node_z_m, dtype=float)
    if nodes.ndim != 1 or nodes.size < 2:
        raise ValueError(f"node_z_m must be a 1-D array of >= 2 positions, got {nodes!r}")
    lengths = np.diff(nodes)
    if not np.all(lengths > 0.0):
        raise ValueError(f"node_z_m must be strictly increasing, got {nodes!r}")
    ne = lengths.size
    dout = _per_element("outer_diameter_m", outer_diameter_m, ne)
    din = _per_element("inner_diameter_m", inner_diameter_m, ne)
    ndof = DOFS_PER_NODE * nodes.size
    mass = np.zeros((ndof, ndof))
    stiffness = np.zeros((ndof, ndof))
    for k in range(ne):
        me, ke = beam_element_matrices(
            lengths[k], dout[k], din[k], young_modulus_pa, poisson_ratio, density_kg_m3,
            timoshenko,
        )
        s = slice(DOFS_PER_NODE * k, DOFS_PER_NODE * (k + 2))
        mass[s, s] += me
        stiffness[s, s] += ke
    return mass, stiffness
