"""AFT force harmonics against trigonometric identities; exact Jacobian against FD."""

import numpy as np

from texstab.hbm import CubicSprings, FourierBasis, PolynomialForce, aft


def test_cubic_of_a_cosine_gives_three_quarters_and_one_quarter():
    # x = A cos(tau): x^3 = A^3 (3/4 cos tau + 1/4 cos 3 tau)
    amp = 1.7
    basis = FourierBasis(3, 16)
    x = np.zeros((7, 1))
    x[1] = amp
    res = aft(basis, x, 2.0, CubicSprings.grounded([1.0]))
    expected = np.zeros(7)
    expected[1] = -0.75 * amp**3
    expected[5] = -0.25 * amp**3
    np.testing.assert_allclose(res.force[:, 0], expected, atol=1e-13)


def test_aft_jacobian_and_frequency_derivative_match_finite_differences():
    rng = np.random.default_rng(4)
    # force with displacement and velocity dependence on 2 DOFs
    force = PolynomialForce(
        [[-1.0, 0.3], [0.2, -0.5], [0.0, -0.8]],
        [[3, 0], [1, 1], [2, 0]],
        [[0, 0], [0, 1], [0, 1]],
    )
    basis = FourierBasis(4, 24)
    w = 1.3
    x = 0.5 * rng.normal(size=(9, 2))
    res = aft(basis, x, w, force)
    h = 1e-6
    fd = np.empty((18, 18))
    for j in range(18):
        e = np.zeros(18)
        e[j] = h
        fp = aft(basis, x + e.reshape(9, 2), w, force).force
        fm = aft(basis, x - e.reshape(9, 2), w, force).force
        fd[:, j] = (fp - fm).ravel() / (2 * h)
    np.testing.assert_allclose(res.jacobian, fd, atol=1e-8 * np.abs(fd).max())
    fdw = (aft(basis, x, w + h, force).force - aft(basis, x, w - h, force).force) / (2 * h)
    np.testing.assert_allclose(res.d_force_dw, fdw, atol=1e-8 * np.abs(fdw).max())
