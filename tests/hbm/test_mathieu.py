"""Exponential-method Floquet analysis against the Mathieu equation.

x'' + (delta + eps cos t) x = 0 (period 2 pi), written as the linear system
K = delta with the time-varying part as a force Jacobian J_x(t) = -eps cos t.
References: the classical transition curves (e.g. Nayfeh & Mook 1979, §5.2;
Rand, "Lecture notes on nonlinear vibrations", ch. 5)

    delta = 1/4 -+ eps/2 - eps^2/8 -+ eps^3/32,
    delta = 1 - eps^2/12,  delta = 1 + 5 eps^2/12  (next terms O(eps^4)),

and the monodromy of the variational equation integrated by solve_ivp.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from texstab.hbm import LinearSystem, floquet_from_jacobians
from texstab.testing import record_validation


def mathieu(delta, eps, nt, damping=0.0):
    system = LinearSystem([[1.0]], [[damping]], [[delta]])
    t = 2 * np.pi * np.arange(nt) / nt
    jx = (-eps * np.cos(t))[:, None, None]
    return floquet_from_jacobians(system, [0], jx, np.zeros_like(jx), 2 * np.pi, tol=1e-9)


@pytest.mark.parametrize(
    ("delta", "eps", "bifurcation"),
    [
        (0.19, 0.1, None),  # below the first tongue (boundary 0.19878)
        (0.205, 0.1, "flip"),  # inside: real multiplier < -1 (period 4 pi)
        (0.29, 0.1, "flip"),
        (0.31, 0.1, None),  # above (boundary 0.29872)
        (0.985, 0.3, None),  # below the second tongue (boundary ~0.9925)
        (1.0, 0.3, "fold"),  # inside: real multiplier > 1 (period 2 pi)
        (1.015, 0.3, "fold"),
        (1.045, 0.3, None),  # above (boundary ~1.036)
    ],
)
def test_stability_chart_points(delta, eps, bifurcation):
    res = mathieu(delta, eps, 512)
    assert res.bifurcation == bifurcation
    assert res.stable == (bifurcation is None)
    if bifurcation is None:  # undamped: on the unit circle (the product keeps det = 1)
        assert abs(res.spectral_radius - 1.0) < 1e-9


def test_small_damping_makes_the_outside_points_strictly_stable():
    res = mathieu(0.31, 0.1, 256, damping=1e-3)
    assert res.stable and res.spectral_radius < 1.0 - 1e-3
    assert mathieu(0.25, 0.1, 256, damping=1e-3).bifurcation == "flip"


def boundary(stable_delta, unstable_delta, eps, nt=512, iterations=24):
    lo, hi = stable_delta, unstable_delta
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if mathieu(mid, eps, nt).stable:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_first_tongue_transition_curves():
    eps = 0.1
    lower = boundary(0.15, 0.25, eps)
    upper = boundary(0.35, 0.25, eps)
    # third-order expansions: measured agreement ~1e-6 (O(eps^4) + O(dt^2))
    assert abs(lower - (0.25 - eps / 2 - eps**2 / 8 + eps**3 / 32)) < 5e-6
    assert abs(upper - (0.25 + eps / 2 - eps**2 / 8 - eps**3 / 32)) < 5e-6


def test_second_tongue_transition_curves():
    eps = 0.1
    lower = boundary(0.95, 1.0, eps)
    upper = boundary(1.05, 1.0, eps)
    assert abs(lower - (1 - eps**2 / 12)) < 0.3 * eps**4
    assert abs(upper - (1 + 5 * eps**2 / 12)) < 0.3 * eps**4


def ivp_monodromy(delta, eps, t0):
    def rhs(t, y):
        a = np.array([[0.0, 1.0], [-(delta + eps * np.cos(t)), 0.0]])
        return (a @ y.reshape(2, 2)).ravel()

    sol = solve_ivp(
        rhs, (t0, t0 + 2 * np.pi), np.eye(2).ravel(), method="DOP853", rtol=1e-12, atol=1e-13
    )
    return sol.y[:, -1].reshape(2, 2)


def test_monodromy_matches_integrated_variational_equation_second_order():
    delta, eps = 0.4, 0.3
    errors = []
    for nt in (64, 128, 256, 512):
        res = mathieu(delta, eps, nt)
        ref = ivp_monodromy(delta, eps, -np.pi / nt)  # product spans [-dt/2, T - dt/2]
        errors.append(np.linalg.norm(res.monodromy - ref) / np.linalg.norm(ref))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(rates, 2.0, atol=0.05)
    assert errors[-1] < 1e-5  # measured 5.6e-6 at Nt = 512 (< 1e-4 from Nt = 128)
    record_validation(float(errors[-1]))
