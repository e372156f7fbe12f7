"""Element matrices: 3D Euler-Bernoulli beam-column (12 DOF), stay-cable bar, zero-length spring.

Beam-column (Yau et al., section 4, assumption (1)): local axes follow the OpenSees
convention. Local x runs from end i to end j; the orientation vector ``vecxz`` lies in the
local x-z plane; local y = vecxz x x and local z = x x y. DOF order at each end is
(u, v, w, theta_x, theta_y, theta_z). Bending in the x-y plane (v, theta_z) uses ``iz_m4``,
bending in the x-z plane (w, theta_y) uses ``iy_m4``. Matrices follow Przemieniecki,
*Theory of Matrix Structural Analysis* (1968), sections 5.6, 11.3 and 15.3:

* elastic stiffness k_e (exact for the cubic Hermite field),
* consistent mass m_c (cubic Hermite for bending, linear for axial and torsion, with the
  polar mass moment per length for torsion), or lumped mass (half to each end),
* geometric stiffness k_g of an axial force N (tension positive): the 6/5, L/10, 2L^2/15,
  -L^2/30 pattern in both bending planes plus the torsional term N I_p / (A L).

Rigid end offsets: the element ends sit at ``node + offset`` (map axes); end displacements
are u_end = u_node + theta_node x r, so the global matrices are T^T k T with
T = [[I, -[r]x], [0, I]] per end. A load path through an offset couples torsion and bending.

Stay cable: a two-node bar with Ernst's equivalent modulus (Yau et al., eq. 11; Ernst 1965)
and the string (geometric) stiffness of its tension N: k = (E_eq A / L) e e^T +
(N / L)(I - e e^T) per node pair. Its mass is lumped, half at each end.

Zero-length spring (OpenSees ``zeroLength`` element, OpenSees command manual, "ZeroLength
Element"; openseespy ``element('zeroLength', tag, i, j, '-mat', ..., '-dir', ..., '-orient',
*x, *yp)``): six uncoupled springs k_d and dashpots c_d (d = ux, uy, uz, rx, ry, rz) acting
on the relative displacement u_j - u_i of two coincident nodes (or u_i alone for a spring
to ground), in a local frame whose x axis is ``x_axis`` and whose x-y plane holds
``yp_axis`` (z = x cross yp, y = z cross x; map axes by default). With R the (3, 3)
direction cosines and T = blockdiag(R, R), the per-node block is B = T^T diag(k) T and the
element matrix [[B, -B], [-B, B]] (force f = k delta, moment m = k_r theta per local
direction); the dashpots give the damping matrix the same way from diag(c). The element
has no mass and no geometric stiffness.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim_core.fe.errors import ModelDefinitionError

GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class BeamSection:
    """Properties of a prismatic beam-column section (SI units).

    Attributes:
        youngs_pa: elastic modulus E, Pa.
        shear_pa: shear modulus G, Pa.
        area_m2: cross-section area A, m^2.
        iy_m4: second moment about local y (bending in the local x-z plane), m^4.
        iz_m4: second moment about local z (bending in the local x-y plane), m^4.
        torsion_m4: St Venant torsion constant J, m^4.
        mass_per_m_kg: translational mass per unit length (structure plus any
            superimposed dead load), kg/m.
        polar_inertia_kg_m: rotary (polar) mass moment about the element axis per unit
            length, kg m^2/m.
    """

    youngs_pa: float
    shear_pa: float
    area_m2: float
    iy_m4: float
    iz_m4: float
    torsion_m4: float
    mass_per_m_kg: float
    polar_inertia_kg_m: float

    def __post_init__(self) -> None:
        for name in ("youngs_pa", "shear_pa", "area_m2", "iy_m4", "iz_m4", "torsion_m4"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ModelDefinitionError(f"BeamSection.{name} = {value!r} must be > 0")
        for name in ("mass_per_m_kg", "polar_inertia_kg_m"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ModelDefinitionError(f"BeamSection.{name} = {value!r} must be >= 0")


_XY = (1, 5, 7, 11)  # v, theta_z at both ends: bending in the local x-y plane
_XZ = (2, 4, 8, 10)  # w, theta_y at both ends: bending in the local x-z plane
_FLIP = np.diag([1.0, -1.0, 1.0, -1.0])  # theta_y = -dw/dx mirrors the x-y pattern


def _place(out: np.ndarray, ids: tuple[int, ...], block: np.ndarray) -> None:
    idx = np.array(ids)
    out[np.ix_(idx, idx)] += block


def _plane_blocks(block_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The x-y plane pattern and its mirror for the x-z plane (rotation sign flipped)."""
    return block_xy, _FLIP @ block_xy @ _FLIP


def _hermite_stiffness(ei: float, L: float) -> np.ndarray:
    return (
        ei
        / L**3
        * np.array(
            [
                [12.0, 6 * L, -12.0, 6 * L],
                [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                [-12.0, -6 * L, 12.0, -6 * L],
                [6 * L, 2 * L * L, -6 * L, 4 * L * L],
            ]
        )
    )


def local_stiffness(section: BeamSection, length_m: float) -> np.ndarray:
    """Elastic stiffness (12, 12) of the beam-column in local axes, N/m, N, N m."""
    L = length_m
    k = np.zeros((12, 12))
    ea = section.youngs_pa * section.area_m2 / L
    gj = section.shear_pa * section.torsion_m4 / L
    _place(k, (0, 6), ea * np.array([[1.0, -1.0], [-1.0, 1.0]]))
    _place(k, (3, 9), gj * np.array([[1.0, -1.0], [-1.0, 1.0]]))
    _place(k, _XY, _hermite_stiffness(section.youngs_pa * section.iz_m4, L))
    _place(k, _XZ, _plane_blocks(_hermite_stiffness(section.youngs_pa * section.iy_m4, L))[1])
    return k


def local_consistent_mass(section: BeamSection, length_m: float) -> np.ndarray:
    """Consistent mass (12, 12) in local axes, kg and kg m^2 (Przemieniecki 11.3)."""
    m, L = section.mass_per_m_kg, length_m
    out = np.zeros((12, 12))
    pair = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    _place(out, (0, 6), m * L * pair)
    _place(out, (3, 9), section.polar_inertia_kg_m * L * pair)
    bend = (
        m
        * L
        / 420.0
        * np.array(
            [
                [156.0, 22 * L, 54.0, -13 * L],
                [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                [54.0, 13 * L, 156.0, -22 * L],
                [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
            ]
        )
    )
    xy, xz = _plane_blocks(bend)
    _place(out, _XY, xy)
    _place(out, _XZ, xz)
    return out


def local_lumped_mass(section: BeamSection, length_m: float) -> np.ndarray:
    """Lumped mass (12, 12): half the mass and polar inertia at each end, no bending
    rotary inertia (a diagonal, positive semi-definite matrix)."""
    half = 0.5 * section.mass_per_m_kg * length_m
    half_polar = 0.5 * section.polar_inertia_kg_m * length_m
    diag = np.array([half, half, half, half_polar, 0.0, 0.0] * 2)
    return np.diag(diag)


def local_geometric_stiffness(section: BeamSection, length_m: float, axial_n: float) -> np.ndarray:
    """Geometric stiffness (12, 12) of an axial force ``axial_n`` (N, tension > 0)."""
    L = length_m
    c = axial_n / L
    out = np.zeros((12, 12))
    block = c * np.array(
        [
            [6 / 5, L / 10, -6 / 5, L / 10],
            [L / 10, 2 * L * L / 15, -L / 10, -L * L / 30],
            [-6 / 5, -L / 10, 6 / 5, -L / 10],
            [L / 10, -L * L / 30, -L / 10, 2 * L * L / 15],
        ]
    )
    xy, xz = _plane_blocks(block)
    _place(out, _XY, xy)
    _place(out, _XZ, xz)
    polar = (section.iy_m4 + section.iz_m4) / section.area_m2
    _place(out, (3, 9), c * polar * np.array([[1.0, -1.0], [-1.0, 1.0]]))
    return out


def rotation_matrix(xi: np.ndarray, xj: np.ndarray, vecxz: np.ndarray) -> np.ndarray:
    """Direction cosines (3, 3): rows are the local x, y, z axes in map axes.

    Raises:
        ModelDefinitionError: zero length, or ``vecxz`` parallel to the element axis.
    """
    d = np.asarray(xj, float) - np.asarray(xi, float)
    length = float(np.linalg.norm(d))
    if length <= 1e-9:
        raise ModelDefinitionError(f"beam element from {xi} to {xj} has zero length")
    ex = d / length
    ey = np.cross(np.asarray(vecxz, float), ex)
    norm = float(np.linalg.norm(ey))
    if norm <= 1e-9:
        raise ModelDefinitionError(
            f"orientation vector {tuple(vecxz)} is parallel to the element from {xi} to {xj}"
        )
    ey /= norm
    ez = np.cross(ex, ey)
    return np.vstack([ex, ey, ez])


def skew(r: np.ndarray) -> np.ndarray:
    """Cross-product matrix [r]x (3, 3) with [r]x @ a = r x a."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def beam_transformation(rot: np.ndarray, offset_i: np.ndarray, offset_j: np.ndarray) -> np.ndarray:
    """Transformation (12, 12) from global nodal DOFs to local element-end DOFs.

    Local end DOFs = blockdiag(R) @ T_offset @ global nodal DOFs, with the rigid offsets
    ``offset_i``/``offset_j`` (map axes, m) from each node to the element end.
    """
    t = np.zeros((12, 12))
    for end, offset in ((0, offset_i), (1, offset_j)):
        o = 6 * end
        t_off = np.eye(6)
        t_off[0:3, 3:6] = -skew(np.asarray(offset, float))
        r6 = np.zeros((6, 6))
        r6[0:3, 0:3] = rot
        r6[3:6, 3:6] = rot
        t[o : o + 6, o : o + 6] = r6 @ t_off
    return t


def spring_rotation(
    x_axis: Sequence[float] | np.ndarray, yp_axis: Sequence[float] | np.ndarray
) -> np.ndarray:
    """Direction cosines (3, 3) of a zero-length spring (rows: local x, y, z in map axes).

    As OpenSees' ``zeroLength -orient x yp``: local x along ``x_axis``, local z =
    x cross yp, local y = z cross x.

    Raises:
        ModelDefinitionError: not three finite numbers each, a zero ``x_axis``, or
            ``yp_axis`` parallel to ``x_axis``.
    """
    axes = []
    for name, value in (("x_axis", x_axis), ("yp_axis", yp_axis)):
        try:
            vec = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            vec = np.zeros(0)
        if vec.shape != (3,) or not np.all(np.isfinite(vec)):
            raise ModelDefinitionError(f"spring {name} = {value!r} must be 3 finite numbers")
        axes.append(vec)
    x, yp = axes
    norm_x = float(np.linalg.norm(x))
    if norm_x <= 1e-12:
        raise ModelDefinitionError(f"spring x_axis = {x_axis!r} must not be zero")
    ex = x / norm_x
    ez = np.cross(ex, yp)
    norm_z = float(np.linalg.norm(ez))
    if norm_z <= 1e-9 * max(float(np.linalg.norm(yp)), 1e-300):
        raise ModelDefinitionError(
            f"spring yp_axis = {yp_axis!r} must be non-zero and not parallel to "
            f"x_axis = {x_axis!r}"
        )
    ez /= norm_z
    return np.vstack([ex, np.cross(ez, ex), ez])


def spring_block(values: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Per-node block (6, 6) T^T diag(values) T in map axes, T = blockdiag(rot, rot).

    ``values`` (6,) are the local spring stiffnesses (N/m for ux, uy, uz; N m/rad for rx,
    ry, rz) or dashpot coefficients (N s/m; N m s/rad).
    """
    t = np.zeros((6, 6))
    t[0:3, 0:3] = rot
    t[3:6, 3:6] = rot
    return t.T @ np.diag(np.asarray(values, float)) @ t


def ernst_modulus(
    youngs_pa: np.ndarray | float,
    area_m2: np.ndarray | float,
    weight_per_m_n: np.ndarray | float,
    horizontal_length_m: np.ndarray | float,
    tension_initial_n: np.ndarray | float,
    tension_final_n: np.ndarray | float,
) -> np.ndarray:
    """Ernst's equivalent modulus of a sagging cable, Yau et al. eq. 11 (Ernst 1965), Pa.

    E_eq = E_s / (1 + (w_c L_h)^2 (T_i + T_f) E_s A_c / (24 T_i^2 T_f^2)), the secant
    modulus between the dead-load tension T_i and the current tension T_f; with
    T_f = T_i it is the tangent modulus E_s / (1 + (w_c L_h)^2 E_s A_c / (12 T_i^3)).
    Tensions must be positive (a slack cable has no Ernst modulus).
    """
    ti = np.asarray(tension_initial_n, float)
    tf = np.asarray(tension_final_n, float)
    if np.any(ti <= 0.0) or np.any(tf <= 0.0):
        raise ModelDefinitionError(
            f"cable tensions must be > 0 N for Ernst's modulus (min T_i = {ti.min():.4g} N, "
            f"min T_f = {tf.min():.4g} N)"
        )
    wl = np.asarray(weight_per_m_n, float) * np.asarray(horizontal_length_m, float)
    ratio = wl**2 * (ti + tf) * youngs_pa * np.asarray(area_m2, float) / (24.0 * ti**2 * tf**2)
    return youngs_pa / (1.0 + ratio)


def cable_stiffness(xi: np.ndarray, xj: np.ndarray, ea_n: float, tension_n: float) -> np.ndarray:
    """Bar stiffness (6, 6) in map axes for the translations of both ends.

    ``ea_n`` is E_eq A (N); ``tension_n`` the tension N giving the string stiffness N/L.
    """
    d = np.asarray(xj, float) - np.asarray(xi, float)
    return cable_stiffness_many(d[None, :], np.array([ea_n]), np.array([tension_n]))[0]


def cable_stiffness_many(
    chord_m: np.ndarray, ea_n: np.ndarray, tension_n: np.ndarray
) -> np.ndarray:
    """Bar stiffnesses (n, 6, 6) of n cables with chords ``xj - xi`` (n, 3) m, E_eq A (n,)
    N and tensions (n,) N: ``K3 = E_eq A / L e e^T + T / L (I - e e^T)`` and
    ``[[K3, -K3], [-K3, K3]]`` for the translations of both ends."""
    d = np.asarray(chord_m, float)
    length = np.array([float(np.linalg.norm(row)) for row in d])
    e = d / length[:, None]
    ee = e[:, :, None] * e[:, None, :]
    ea = np.asarray(ea_n, float)
    tension = np.asarray(tension_n, float)
    k3 = (ea / length)[:, None, None] * ee + (tension / length)[:, None, None] * (np.eye(3) - ee)
    out = np.empty((d.shape[0], 6, 6))
    out[:, :3, :3] = k3
    out[:, :3, 3:] = -k3
    out[:, 3:, :3] = -k3
    out[:, 3:, 3:] = k3
    return out
