"""Timoshenko element matrices vs the closed forms of Przemieniecki (1968) / Friswell
et al. (2010, ch. 5), typed here independently of the quadrature in the code."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.rotor import Material, ShaftSection, section_properties, shear_coefficient
from texstab.rotor.elements import PLANE_X, PLANE_Y, element_matrices, shape_functions
from texstab.rotor.materials import SectionProperties


def _sym(upper: np.ndarray) -> np.ndarray:
    return np.triu(upper) + np.triu(upper, 1).T


def _closed_forms(p: SectionProperties, L: float) -> tuple[np.ndarray, np.ndarray]:
    f = 12 * p.E * p.inertia / (p.kappa * p.G * p.area * L**2)
    EI = p.E * p.inertia
    K = EI / ((1 + f) * L**3) * _sym(np.array([
        [12, 6 * L, -12, 6 * L],
        [0, (4 + f) * L**2, -6 * L, (2 - f) * L**2],
        [0, 0, 12, -6 * L],
        [0, 0, 0, (4 + f) * L**2]]))
    m = p.rho * p.area * L
    a = 13 / 35 + 7 * f / 10 + f**2 / 3
    b = (11 / 210 + 11 * f / 120 + f**2 / 24) * L
    c = 9 / 70 + 3 * f / 10 + f**2 / 6
    d = (13 / 420 + 3 * f / 40 + f**2 / 24) * L
    e = (1 / 105 + f / 60 + f**2 / 120) * L**2
    g = (1 / 140 + f / 60 + f**2 / 120) * L**2
    MT = m / (1 + f) ** 2 * _sym(np.array([
        [a, b, c, -d], [0, e, d, -g], [0, 0, a, -b], [0, 0, 0, e]]))
    h = (1 / 10 - f / 2) * L
    i = (2 / 15 + f / 6 + f**2 / 3) * L**2
    j = (1 / 30 + f / 6 - f**2 / 6) * L**2
    MR = p.rho * p.inertia / (L * (1 + f) ** 2) * _sym(np.array([
        [6 / 5, h, -6 / 5, h], [0, i, -h, -j], [0, 0, 6 / 5, -h], [0, 0, 0, i]]))
    return K, MT + MR


@pytest.mark.parametrize(("r_in", "L"), [(0.0, 0.05), (4e-3, 0.01), (0.0, 0.5)])
def test_element_matches_closed_forms(r_in: float, L: float) -> None:
    mat = Material(E=2.11e11, nu=0.3, rho=7800.0, eta=2e-7)
    p = section_properties(ShaftSection(1.0, 0.01, r_in, mat, 1.0))
    K_ref, M_ref = _closed_forms(p, L)
    em = element_matrices(p, L)
    for plane in (PLANE_X, PLANE_Y):
        blk = np.ix_(plane, plane)
        np.testing.assert_allclose(em.K[blk], K_ref, rtol=0, atol=1e-12 * np.abs(K_ref).max())
        np.testing.assert_allclose(em.M[blk], M_ref, rtol=0, atol=1e-12 * np.abs(M_ref).max())
    # planes uncoupled in M and K; G = 2 x rotary part, skew; Kb/Kc from K
    np.testing.assert_array_equal(em.K[np.ix_(PLANE_X, PLANE_Y)], 0.0)
    np.testing.assert_array_equal(em.M[np.ix_(PLANE_X, PLANE_Y)], 0.0)
    np.testing.assert_allclose(em.G, -em.G.T, atol=0)
    np.testing.assert_allclose(em.Kc, -em.Kc.T, atol=0)
    np.testing.assert_allclose(em.Kb, mat.eta * em.K, rtol=1e-15)
    np.testing.assert_allclose(em.Kc[np.ix_(PLANE_X, PLANE_Y)], mat.eta * K_ref,
                               rtol=0, atol=1e-12 * mat.eta * np.abs(K_ref).max())
    # consistent load of a unit distributed force: [L/2, L^2/12, L/2, -L^2/12]
    np.testing.assert_allclose(em.load[PLANE_Y], [L / 2, L**2 / 12, L / 2, -L**2 / 12],
                               rtol=1e-13)
    np.testing.assert_array_equal(em.load[PLANE_X], 0.0)


def test_shape_functions_rigid_motions_and_shear() -> None:
    L, phi = 0.02, 0.7
    xi = np.linspace(0, 1, 7)
    Nw, Np, dNp, Ng = shape_functions(xi, L, phi)
    # rigid translation and rigid tilt (u = z, psi = 1) reproduced exactly
    np.testing.assert_allclose(Nw @ [1, 0, 1, 0], 1.0, atol=1e-14)
    np.testing.assert_allclose(Nw @ [0, 1, L, 1], xi * L, atol=1e-14)
    np.testing.assert_allclose(Np @ [0, 1, L, 1], 1.0, atol=1e-12)
    np.testing.assert_allclose(Ng @ [0, 1, L, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(dNp @ [0, 1, L, 1], 0.0, atol=1e-9)
    # nodal interpolation
    np.testing.assert_allclose(Nw[0], [1, 0, 0, 0], atol=1e-14)
    np.testing.assert_allclose(Np[-1], [0, 0, 0, 1], atol=1e-12)


def test_cowper_shear_coefficient() -> None:
    assert shear_coefficient(1.0, 0.0, 0.3) == pytest.approx(6 * 1.3 / (7 + 1.8))
    # thin tube limit m -> 1: 6(1+nu)*4 / ((7+6nu)*4 + 20+12nu) = 2(1+nu)/(4+3nu)
    assert shear_coefficient(1.0, 1 - 1e-9, 0.3) == pytest.approx(2 * 1.3 / (4 + 0.9), rel=1e-6)
