"""Criticality of a Neimark-Sacker boundary from Poincare sections.

References, independent of the classifier:

* the normal form of a Neimark-Sacker point of a map, ``z -> e^{i theta} z
  (1 + eps + a |z|^2 + b |z|^4)``: the invariant circles are the roots of
  ``eps + a r^2 + b r^4 = 0`` in closed form: ``a < 0, b = 0`` supercritical
  (radius ``sqrt(eps / -a)``), ``a > 0 > b`` subcritical, with the outer
  circle existing down to ``eps = -a^2 / (4 |b|)`` (hysteresis width);
* forced oscillators integrated by ``solve_ivp`` (slow): the forced van der Pol
  ``x'' - 0.2 (1 - x^2) x' + x = F cos(0.8 t)`` (entrainment lost below
  F* = 0.5196, a small torus is born) and ``x'' + 0.2 (0.1 - x^2 + 0.05 x^4) x' + x
  = F cos(0.9 t)`` (stable rest and a large self-excited cycle coexist: the forced
  orbit loses stability at F* = 0.0854 and the motion jumps to that cycle).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from texstab.hbm import Excitation, LinearSystem, PolynomialForce, solve_hbm
from texstab.hbm.criticality import ns_criticality
from texstab.testing import record_validation

THETA = 0.9


def normal_form(a, b):
    def poincare(eps, z0, n):
        z = complex(*z0)
        out = [z]
        for _ in range(n):
            r2 = abs(z) ** 2
            z = np.exp(1j * THETA) * z * (1 + eps + a * r2 + b * r2 * r2)
            out.append(z)
        out = np.array(out)
        return np.stack([out.real, out.imag], axis=1)

    return poincare


def origin(p):
    return np.zeros(2)


def test_supercritical_normal_form_settles_on_the_small_circle():
    a = -1.0
    res = ns_criticality(normal_form(a, 0.0), origin, 0.0, 1.0, 0.01, np.array([1e-3, 0.0]),
                         np.ones(2), n_transient=2000, n_keep=50)
    exact = np.sqrt(res.parameters / -a)
    err = np.max(np.abs(res.distances / exact - 1))
    print("radii", res.distances, "closed form", exact, "ratio", res.ratio)
    assert res.criticality == "supercritical" and res.hysteresis is None
    assert err < 1e-6  # contraction 1 - 2 eps per step: converged to round-off
    record_validation(err)


def test_subcritical_normal_form_jumps_and_its_hysteresis_width():
    a, b = 0.5, -1.0
    res = ns_criticality(normal_form(a, b), origin, 0.0, 1.0, 0.01, np.array([1e-3, 0.0]),
                         np.ones(2), n_transient=400, n_keep=50, hysteresis_step=0.01,
                         max_steps=12)
    outer = np.sqrt((a + np.sqrt(a * a - 4 * b * res.parameters)) / (-2 * b))
    width = a * a / (4 * -b)  # 0.0625: the outer circle exists for eps >= -a^2 / (4|b|)
    print("radii", res.distances, "closed form", outer, "hysteresis", res.hysteresis,
          "closed form", width)
    assert res.criticality == "subcritical" and res.hysteresis_bounded
    np.testing.assert_allclose(res.distances, outer, rtol=1e-6)
    assert res.hysteresis <= width < res.hysteresis + 0.01  # bracketed by one step


def test_no_departure_is_undetermined():
    res = ns_criticality(normal_form(-1.0, 0.0), origin, 0.0, 1.0, 1e-7, np.array([1e-3, 0.0]),
                         np.ones(2), n_transient=100, n_keep=20, max_periods=200)
    assert res.criticality == "undetermined"


def forced(c_lin, coefs, x_exp, v_exp, damping, w):
    system = LinearSystem([[1.0]], [[c_lin]], [[1.0]])
    force = PolynomialForce(coefs, x_exp, v_exp)
    nh, guess = 7, {}

    def fixed(f):
        exc = Excitation.from_components(1, cos={1: [f]})
        res = solve_hbm(system, exc, force, w, nh, 32, guess.get("x"))
        assert res.success
        guess["x"] = res.harmonics
        h, k = res.harmonics[:, 0], np.arange(1, nh + 1)
        return np.array([h[0] + h[1::2].sum(), w * (k * h[2::2]).sum()])

    def poincare(f, z0, n):
        period = 2 * np.pi / w

        def rhs(t, y):
            return [y[1], f * math.cos(w * t) - damping(y[0]) * y[1] - y[0]]

        sol = solve_ivp(rhs, (0, n * period), z0, method="DOP853", rtol=1e-9, atol=1e-11,
                        t_eval=np.arange(n + 1) * period)
        return sol.y.T

    return fixed, poincare


@pytest.mark.slow
def test_forced_oscillators_supercritical_and_subcritical():
    mu = 0.2
    fixed, pm = forced(-mu, [[-mu]], [[2]], [[1]], lambda x: -mu * (1 - x * x), 0.8)
    sup = ns_criticality(pm, fixed, 0.519602, -1.0, 0.005, np.array([1e-3, 0.0]), np.ones(2))
    print("van der Pol:", sup.criticality, sup.distances, sup.ratio)
    assert sup.criticality == "supercritical"
    a, b = 0.1, 0.05
    fixed, pm = forced(mu * a, [[mu], [-mu * b]], [[2], [4]], [[1], [1]],
                       lambda x: mu * (a - x * x + b * x**4), 0.9)
    sub = ns_criticality(pm, fixed, 0.085383, 1.0, 0.004, np.array([1e-3, 0.0]), np.ones(2),
                         max_steps=1)
    print("bistable:", sub.criticality, sub.distances, sub.ratio, sub.hysteresis)
    assert sub.criticality == "subcritical"
    # the distant attractor is the self-excited cycle of amplitude ~6 (energy balance
    # 0.1 - A^2/4 + 0.05 A^4/8 = 0: A = 6.29), far from the forced orbit (~0.5)
    assert np.all(sub.distances > 4.0) and not sub.hysteresis_bounded
