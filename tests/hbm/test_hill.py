"""Hill's method as a second opinion to the exponentials method."""

import numpy as np
import pytest

from texstab.hbm import (
    Excitation,
    LinearSystem,
    floquet_from_jacobians,
    floquet_hbm,
    floquet_hill,
    hill_exponents,
    solve_hbm,
)


def sorted_mu(mu):
    return np.sort_complex(np.round(mu, 9))


@pytest.mark.parametrize(
    ("delta", "eps"), [(0.4, 0.3), (0.25, 0.1), (1.0, 0.3), (0.31, 0.1)], ids=str
)
def test_hill_matches_exponentials_on_mathieu(delta, eps):
    system = LinearSystem([[1.0]], [[0.0]], [[delta]])

    def jac(nt):
        t = 2 * np.pi * np.arange(nt) / nt
        return (-eps * np.cos(t))[:, None, None], np.zeros((nt, 1, 1))

    mu_hill = np.exp(hill_exponents(system, [0], *jac(64), 1.0, 15) * 2 * np.pi)
    ref = floquet_from_jacobians(system, [0], *jac(2048), 2 * np.pi)
    np.testing.assert_allclose(sorted_mu(mu_hill), sorted_mu(ref.multipliers), atol=2e-6)


def test_hill_matches_exponentials_on_a_nonlinear_orbit(jeffcott):
    system, force = jeffcott
    exc = Excitation.from_components(
        2, static=[0.0, -0.2], cos={1: [0.3, 0.0]}, sin={1: [0.0, 0.3]}
    )
    res = solve_hbm(system, exc, force, 1.7, 6, 32)
    assert res.success
    hill = floquet_hill(system, force, [0, 1], res.harmonics_nl, 1.7, 12, 64)
    expo = floquet_hbm(system, force, [0, 1], res.harmonics_nl, 1.7, 1024)
    np.testing.assert_allclose(sorted_mu(hill.multipliers), sorted_mu(expo.multipliers), atol=1e-6)
    assert hill.stable == expo.stable and hill.monodromy is None
