"""Simple nonlinear forces: Jacobians against central differences."""

import numpy as np

from texstab.hbm import CallableForce, CubicSprings, NonlinearForce, PolynomialForce


def fd_jacobians(force, x, v, h=1e-6):
    nt, n = x.shape
    jx = np.empty((nt, n, n))
    jv = np.empty((nt, n, n))
    for b in range(n):
        e = np.zeros(n)
        e[b] = h
        jx[:, :, b] = (force.evaluate(x + e, v)[0] - force.evaluate(x - e, v)[0]) / (2 * h)
        jv[:, :, b] = (force.evaluate(x, v + e)[0] - force.evaluate(x, v - e)[0]) / (2 * h)
    return jx, jv


def check(force, n, seed=0):
    rng = np.random.default_rng(seed)
    x, v = rng.normal(size=(7, n)), rng.normal(size=(7, n))
    f, jx, jv = force.evaluate(x, v)
    assert isinstance(force, NonlinearForce)
    assert f.shape == (7, n) and jx.shape == jv.shape == (7, n, n)
    fjx, fjv = fd_jacobians(force, x, v)
    np.testing.assert_allclose(jx, fjx, atol=1e-7)
    np.testing.assert_allclose(jv, fjv, atol=1e-7)
    return x, v, f


def test_cubic_springs_force_and_jacobian():
    springs = CubicSprings(np.array([[1.0, -1.0, 0.0], [0.0, 0.0, 1.0]]), np.array([2.0, 0.5]))
    x, _, f = check(springs, 3)
    d = x[:, 0] - x[:, 1]
    np.testing.assert_allclose(f[:, 0], -2.0 * d**3)
    np.testing.assert_allclose(f[:, 1], 2.0 * d**3)
    np.testing.assert_allclose(f[:, 2], -0.5 * x[:, 2] ** 3)


def test_polynomial_force_van_der_pol_and_cross_terms():
    mu = 0.7
    vdp = PolynomialForce([[-mu], [mu]], [[2], [0]], [[1], [1]])
    x, v, f = check(vdp, 1)
    np.testing.assert_allclose(f[:, 0], -mu * (x[:, 0] ** 2 - 1.0) * v[:, 0])
    mixed = PolynomialForce(
        [[1.0, -2.0], [0.5, 0.0], [0.0, 3.0]],
        [[1, 2], [0, 1], [3, 0]],
        [[0, 1], [2, 0], [0, 1]],
    )
    check(mixed, 2, seed=1)


def test_callable_force_finite_difference_jacobian():
    force = CallableForce(lambda x, v: np.sin(x) * v**2, n_dofs=2)
    x, v, _ = check(force, 2, seed=3)
    _, jx, jv = force.evaluate(x, v)
    np.testing.assert_allclose(jx[:, 0, 0], np.cos(x[:, 0]) * v[:, 0] ** 2, rtol=1e-7)
    np.testing.assert_allclose(jv[:, 1, 1], 2 * np.sin(x[:, 1]) * v[:, 1], rtol=1e-7)
