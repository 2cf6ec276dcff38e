"""Stiffness and damping versus speed (texstab.film.coefficients, ``bearing --speeds``)."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.config import load_config
from texstab.film.coefficients import COEFFICIENT_NAMES, coefficients_over_speed
from texstab.system.build import film_bearing
from texstab.testing import record_validation


@pytest.fixture(scope="module")
def film():
    # bearing A of the reference rotor on the 48 x 12 grid its tolerances were set for
    return film_bearing(load_config(None, ["bearings[0].mesh={n_theta: 48, n_zeta: 12}"]), 0)


def test_full_film_coefficients_tend_to_the_concentric_identities(film):
    """Light load (e/C = 0.01 and 0.005: no cavitation): a full linear film gives, as
    e -> 0, Kxx = Kyy = Cxy = Cyx = 0, Kyx = -Kxy, Cyy = Cxx and the rotation-squeeze
    identity Kxy = (Omega / 2) Cxx (the wedge of a journal spinning at Omega is the
    squeeze of one translating at Omega/2 times the displacement), independent of L/D.
    The residual 1e-3 is the discretisation of the 48 x 12 grid."""
    table = coefficients_over_speed(film, [1500.0, 3000.0], load=0.108)
    c = table.columns()
    assert np.all(table.eccentricity < 0.011)
    identity = c["kxy"] / (0.5 * table.speeds * c["cxx"]) - 1.0
    assert np.all(np.abs(identity) < 2e-3)
    record_validation(np.abs(identity).max())
    scale_k, scale_c = np.abs(c["kxy"]), np.abs(c["cxx"])
    np.testing.assert_allclose(c["kyx"], -c["kxy"], rtol=1e-3)
    np.testing.assert_allclose(c["cyy"], c["cxx"], rtol=1e-3)
    assert np.all(np.abs(c["kxx"]) < 1e-9 * scale_k) and np.all(np.abs(c["kyy"]) < 1e-9 * scale_k)
    assert np.all(np.abs(c["cxy"]) < 1e-9 * scale_c) and np.all(np.abs(c["cyx"]) < 1e-9 * scale_c)
    np.testing.assert_allclose(table.load, 0.108, rtol=1e-9)
    np.testing.assert_allclose(table.attitude_deg, 90.0, atol=0.1)


def test_table_is_minus_the_finite_difference_derivative_of_the_force(film):
    """Cavitated film at e/C = 0.5: each coefficient is -dF/du (-dF/du_dot) by central
    differences of the film force about the tabulated position, in the documented
    layout (the convention a ROSS BearingElement expects), and the load is vertical."""
    table = coefficients_over_speed(film, [1000.0, 3000.0], eccentricity=0.5)
    c = film.clearance
    h = 1e-7 * c
    worst = 0.0
    for i, omega in enumerate(table.speeds):
        angle = np.radians(table.attitude_deg[i]) - 0.5 * np.pi  # from -y, with rotation
        q = np.array([0.5 * c * np.cos(angle), 0.5 * c * np.sin(angle), 0.0, 0.0])
        f0 = film.force(q, np.zeros(4), omega)
        assert abs(f0[0]) < 1e-8 * abs(f0[1]) and f0[1] > 0  # film pushes up: load along -y
        k_fd, c_fd = np.empty((2, 2)), np.empty((2, 2))
        for j in range(2):
            e = np.zeros(4)
            e[j] = h
            still = np.zeros(4)
            k_fd[:, j] = -(film.force(q + e, still, omega) - film.force(q - e, still, omega))[:2]
            k_fd[:, j] /= 2 * h
            c_fd[:, j] = -(film.force(q, e, omega) - film.force(q, -e, omega))[:2] / (2 * h)
        for fd, tab in ((k_fd, table.stiffness[i]), (c_fd, table.damping[i])):
            err = np.abs(fd - tab).max() / np.abs(fd).max()
            worst = max(worst, err)
            assert err < 1e-5
        names = table.columns()
        assert [names[n][i] for n in COEFFICIENT_NAMES] == [
            *table.stiffness[i].ravel(), *table.damping[i].ravel()
        ]
    record_validation(worst)


def test_bad_arguments_are_named(film):
    with pytest.raises(ValueError, match="exactly one"):
        coefficients_over_speed(film, [1000.0])
    with pytest.raises(ValueError, match="speeds"):
        coefficients_over_speed(film, [0.0, 1000.0], load=1.0)
    with pytest.raises(ValueError, match="eccentricity"):
        coefficients_over_speed(film, [1000.0], eccentricity=1.0)
