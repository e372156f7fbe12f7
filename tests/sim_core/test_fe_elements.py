"""Element-level checks: symmetry, rigid-body modes, mass totals, Ernst's modulus."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.fe import BeamSection, ModelDefinitionError, ernst_modulus
from sim_core.fe.elements import (
    beam_transformation,
    cable_stiffness,
    cable_stiffness_many,
    local_consistent_mass,
    local_geometric_stiffness,
    local_stiffness,
    rotation_matrix,
)

SECTION = BeamSection(
    youngs_pa=210e9,
    shear_pa=81e9,
    area_m2=0.5,
    iy_m4=0.2,
    iz_m4=0.7,
    torsion_m4=0.3,
    mass_per_m_kg=4000.0,
    polar_inertia_kg_m=9000.0,
)


def _global(length: float, offset: np.ndarray) -> np.ndarray:
    xi, xj = np.zeros(3), np.array([length, 0.0, 0.0])
    rot = rotation_matrix(xi + offset, xj + offset, np.array([0.3, 0.2, 1.0]))
    t = beam_transformation(rot, offset, offset)
    return t.T @ local_stiffness(SECTION, length) @ t


def test_stiffness_symmetric_with_six_rigid_body_modes() -> None:
    k = _global(7.0, np.array([0.0, 1.5, -0.8]))
    assert np.allclose(k, k.T, rtol=0, atol=1e-6 * np.abs(k).max())
    eig = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(eig) < 1e-9 * eig.max()) == 6


def test_rigid_rotation_with_offset_is_stress_free() -> None:
    # A rigid rotation about x of the nodes moves offset element ends; no force results.
    offset = np.array([0.0, 2.0, 1.0])
    k = _global(5.0, offset)
    theta = np.array([0.01, 0.0, 0.0])
    u = np.zeros(12)
    for end, x in enumerate((0.0, 5.0)):
        u[6 * end : 6 * end + 3] = np.cross(theta, np.array([x, 0.0, 0.0]))
        u[6 * end + 3 : 6 * end + 6] = theta
    assert np.allclose(k @ u, 0.0, atol=1e-6 * np.abs(k).max() * 0.01)


def test_consistent_mass_total_and_positive_definite() -> None:
    m = local_consistent_mass(SECTION, 4.0)
    rigid = np.zeros(12)
    rigid[[2, 8]] = 1.0
    assert rigid @ m @ rigid == pytest.approx(4000.0 * 4.0)
    assert np.all(np.linalg.eigvalsh(m) > 0.0)


def test_geometric_stiffness_string_limit() -> None:
    # A rigid transverse translation costs no geometric energy; a relative one costs N/L*6/5.
    kg = local_geometric_stiffness(SECTION, 3.0, 1.0e6)
    shift = np.zeros(12)
    shift[[1, 7]] = 1.0
    assert np.allclose(kg @ shift, 0.0, atol=1e-6)
    assert kg[1, 1] == pytest.approx(1.0e6 / 3.0 * 6.0 / 5.0)


def test_ernst_modulus_limits() -> None:
    e = 210e9
    high = ernst_modulus(e, 0.01, 800.0, 200.0, 1e9, 1e9)
    assert high == pytest.approx(e, rel=1e-6)
    t = 5e6
    tangent = ernst_modulus(e, 0.01, 800.0, 200.0, t, t)
    expected = e / (1.0 + (800.0 * 200.0) ** 2 * e * 0.01 / (12.0 * t**3))
    assert tangent == pytest.approx(expected)
    assert ernst_modulus(e, 0.01, 800.0, 200.0, t, 2 * t) > tangent
    with pytest.raises(ModelDefinitionError, match="tensions must be > 0"):
        ernst_modulus(e, 0.01, 800.0, 200.0, t, -1.0)


def test_bad_orientation_vector_is_named() -> None:
    with pytest.raises(ModelDefinitionError, match="parallel"):
        rotation_matrix(np.zeros(3), np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, 1.0]))


def test_cable_stiffness_many_is_each_cable_alone() -> None:
    """The batch form gives each cable's (6, 6) block bit for bit: symmetric, the axial
    stiffness E A / L along the chord and the string stiffness T / L across it."""
    rng = np.random.default_rng(4)
    chords = rng.normal(0.0, 50.0, (6, 3))
    ea = rng.uniform(1e9, 3e9, 6)
    tension = rng.uniform(1e6, 5e6, 6)
    many = cable_stiffness_many(chords, ea, tension)
    for k in range(6):
        one = cable_stiffness(np.zeros(3), chords[k], float(ea[k]), float(tension[k]))
        assert np.array_equal(one, many[k])
        length = np.linalg.norm(chords[k])
        e = chords[k] / length
        normal = np.cross(e, [0.0, 0.0, 1.0])
        normal /= np.linalg.norm(normal)
        assert e @ one[:3, :3] @ e == pytest.approx(ea[k] / length, rel=1e-12)
        assert normal @ one[:3, :3] @ normal == pytest.approx(tension[k] / length, rel=1e-12)
        np.testing.assert_allclose(one, one.T, rtol=0, atol=1e-6)
