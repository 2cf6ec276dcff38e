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


# ---------------------------------------------------------------------------------------
# The normal form fitted to a transient (fit_section_map, transient_criticality)
# ---------------------------------------------------------------------------------------


def ns_map(eps, a, b=0.0, g20=0.0, g11=0.0, g02=0.0, theta=THETA):
    """``z -> mu z + g20/2 z^2 + g11 z zb + g02/2 zb^2 + e^{i theta} (a |z|^2 + b |z|^4) z``
    with ``mu = (1 + eps) e^{i theta}``, on (x, y) points."""
    mu = (1 + eps) * np.exp(1j * theta)

    def step(z):
        zb, r2 = z.conjugate(), abs(z) ** 2
        return (mu * z + g20 / 2 * z * z + g11 * z * zb + g02 / 2 * zb * zb
                + np.exp(1j * theta) * (a * r2 + b * r2 * r2) * z)

    return step


def flip_map(eps, a, b):
    return lambda x: -(1 + eps) * x + a * x * x + b * x**3


def iterate(step, z0, n):
    out = [z0]
    for _ in range(n):
        out.append(step(out[-1]))
    return np.array(out)


def as_trajectory(step, complex_state):
    def trajectory(z0, n):
        z = complex(*z0) if complex_state else float(z0[0])
        pts = iterate(step, z, n)
        coords = np.stack([pts.real, pts.imag], 1) if complex_state else pts[:, None].real
        return coords, coords[-1]

    return trajectory


def test_fitted_normal_form_of_a_neimark_sacker_map_in_closed_form():
    """The first Lyapunov coefficient of z -> e^{i t} z (1 + eps + a |z|^2) is ``a`` and
    its circle ``sqrt(eps / -a)``; with quadratic terms the multilinear formula of the
    fit against Kuznetsov's complex closed form (his eq. for ``c1`` in ``g20, g11, g02,
    g21``: a different expression of the same coefficient)."""
    from texstab.hbm.criticality import fit_section_map

    pts = [iterate(ns_map(0.01, -1.0), 0.01 + 0j, 30), iterate(ns_map(0.01, -1.0), 0.2 + 0j, 10)]
    fit = fit_section_map([np.stack([p.real, p.imag], 1) for p in pts], "neimark-sacker")
    assert fit.coefficient == pytest.approx(-1.0, rel=1e-9)
    assert fit.radius == pytest.approx(0.1, rel=1e-9) and abs(fit.multiplier) == pytest.approx(1.01)
    g20, g11, g02, a = 0.3 + 0.2j, -0.4 + 0.1j, 0.25 - 0.3j, -1.0
    mu = np.exp(1j * THETA)
    g21 = 2 * mu * a
    c1 = (g20 * g11 * (mu.conjugate() - 3 + 2 * mu) / (2 * (mu**2 - mu) * (mu.conjugate() - 1))
          + abs(g11) ** 2 / (1 - mu.conjugate()) + abs(g02) ** 2 / (2 * (mu**2 - mu.conjugate()))
          + g21 / 2)
    exact = (c1 * np.exp(-1j * THETA)).real
    step = ns_map(0.0, a, 0.0, g20, g11, g02)
    pts = [iterate(step, z0, 40) for z0 in (0.05 + 0j, 0.1 + 0j)]
    fit = fit_section_map([np.stack([p.real, p.imag], 1) for p in pts], "neimark-sacker")
    print("closed form", exact, "fit", fit.coefficient)
    assert fit.coefficient == pytest.approx(exact, rel=1e-8)  # exact polynomial: round-off
    record_validation(abs(fit.coefficient / exact - 1))


@pytest.mark.parametrize(("a", "b"), [(0.5, -0.1), (0.2, -0.1), (0.0, 1.0), (0.0, -1.0)])
def test_fitted_flip_coefficient_is_the_second_iterate(a, b):
    """f(x) = -(1 + eps) x + a x^2 + b x^3: f(f(x)) = (1 + eps)^2 x - 2 (a^2 + b) x^3 + ...:
    supercritical iff a^2 + b > 0 (the quadratic term can make a softening cubic
    supercritical), period-2 amplitude ``sqrt(eps / (a^2 + b))`` to leading order."""
    from texstab.hbm.criticality import fit_section_map

    step = flip_map(0.01, a, b)
    fit = fit_section_map([iterate(step, 0.01, 40)[:, None], iterate(step, 0.1, 10)[:, None]],
                          "flip")
    kappa = a * a + b
    assert fit.criticality == ("supercritical" if kappa > 0 else "subcritical")
    assert fit.multiplier.real == pytest.approx(-1.01, rel=1e-3)  # at the shifted fixed point
    assert -fit.coefficient == pytest.approx(kappa, rel=0.05, abs=0.02 * abs(a))


def test_transient_verdicts_on_normal_forms():
    """Supercritical: the check run settles on the predicted circle / period-2 orbit
    (closed form ``sqrt(eps / -a)``); subcritical: a positive coefficient."""
    from texstab.hbm.criticality import transient_criticality

    sup = transient_criticality(as_trajectory(ns_map(0.02, -1.0), True), np.zeros(2),
                                np.array([0.05, 0.0]), "neimark-sacker")
    assert sup.criticality == "supercritical"
    assert sup.settled == pytest.approx(np.sqrt(0.02), rel=0.01)
    assert sup.fit.radius == pytest.approx(np.sqrt(0.02), rel=1e-6)
    sub = transient_criticality(as_trajectory(ns_map(0.02, 0.5, -1.0), True), np.zeros(2),
                                np.array([0.02, 0.0]), "neimark-sacker")
    assert sub.criticality == "subcritical"  # the quintic term shifts the cubic fit: sign only
    flip = transient_criticality(as_trajectory(flip_map(0.02, 0.5, -0.1), False), np.zeros(1),
                                 np.array([0.05]), "flip")
    assert flip.criticality == "supercritical"
    assert flip.settled == pytest.approx(np.sqrt(0.02 / 0.15), rel=0.1)
    flip_sub = transient_criticality(as_trajectory(flip_map(0.02, 0.2, -0.1), False),
                                     np.zeros(1), np.array([0.05]), "flip")
    assert flip_sub.criticality == "subcritical"


def ivp_trajectory(fixed, poincare, p):
    z = fixed(p)

    def trajectory(z0, n):
        pts = poincare(p, z0, n)
        return pts - z, pts[-1]

    return z, trajectory


def test_transient_verdicts_on_the_forced_oscillators():
    """The forced van der Pol (supercritical Neimark-Sacker, the torus radius growing like
    ``sqrt(delta)``) and the bistable oscillator (subcritical) of
    :func:`test_forced_oscillators_supercritical_and_subcritical`, integrated by
    ``solve_ivp``: the fitted normal form gives the same verdicts as following the
    motion to the small torus or the distant cycle."""
    from texstab.hbm.criticality import transient_criticality

    mu = 0.2
    fixed, pm = forced(-mu, [[-mu]], [[2]], [[1]], lambda x: -mu * (1 - x * x), 0.8)
    radii = []
    for delta in (0.005, 0.02):
        z, traj = ivp_trajectory(fixed, pm, 0.519602 - delta)
        res = transient_criticality(traj, z, np.array([0.05, 0.0]), "neimark-sacker")
        print("van der Pol", delta, res.criticality, res.fit.coefficient, res.predicted,
              res.settled, res.fit.multiplier)
        assert res.criticality == "supercritical"
        radii.append(res.settled)
    assert radii[1] / radii[0] == pytest.approx(2.0, rel=0.05)  # sqrt(4)
    a, b = 0.1, 0.05
    fixed, pm = forced(mu * a, [[mu], [-mu * b]], [[2], [4]], [[1], [1]],
                       lambda x: mu * (a - x * x + b * x**4), 0.9)
    for delta, kick in ((0.004, 0.05), (0.01, 0.2)):
        z, traj = ivp_trajectory(fixed, pm, 0.085383 + delta)
        res = transient_criticality(traj, z, np.array([kick, 0.0]), "neimark-sacker")
        print("bistable", delta, res.criticality, res.fit.coefficient, res.note)
        assert res.criticality == "subcritical"


# ---------------------------------------------------------------------------------------
# A slow second mode: fitted in its own coordinate and eliminated onto the centre manifold
# ---------------------------------------------------------------------------------------


def slow_mode_map(kind, mu, c, d, b, rho):
    """Critical ``z`` and slow ``s`` (multiplier ``rho``, real):
    ``z -> mu z + c |z|^2 z + d z s``, ``s -> rho s + b |z|^2`` (Neimark-Sacker, complex
    ``z``) or ``x -> mu x + c x^3 + d x s``, ``s -> rho s + b x^2`` (flip, real ``x``).

    Closed form of the invariant set: on the circle ``|z| = r`` (the period-2 orbit
    ``x = +-X``) ``s`` is constant, ``s = b r^2 / (1 - rho)``, so ``|mu + K r^2| = 1``
    (``-X = mu X + K X^3``) with ``K = c + d b / (1 - rho)``: the slow mode adds
    ``d b / (1 - rho)`` to the cubic coefficient, and can change its sign."""

    def step(state):
        z, s = state
        r2 = abs(z) ** 2
        return mu * z + c * r2 * z + d * z * s, rho * s + b * r2

    def run(z0, n, s0=0.0):
        out = [(z0, s0)]
        for _ in range(n):
            out.append(step(out[-1]))
        z, s = (np.array(v) for v in zip(*out, strict=True))
        cols = [z.real, z.imag, s.real] if kind == "neimark-sacker" else [z.real, s.real]
        return np.stack(cols, axis=1)

    return run


@pytest.mark.parametrize("kind", ["neimark-sacker", "flip"])
def test_a_slow_mode_is_eliminated_onto_the_centre_manifold(kind):
    """A slow second multiplier (-0.96, next to the critical one as at the rotor's
    longitudinal boundaries) whose coupling turns a subcritical cubic term into a
    supercritical boundary: fitted in the critical coordinates and the slow one, the
    reduced coefficient gives the closed-form invariant circle (period-2 orbit) of
    :func:`slow_mode_map` to the reduction's ``O(|mu| - 1)``, and the multipliers
    exactly (a polynomial map of the fitted form)."""
    from scipy.optimize import brentq

    from texstab.hbm.criticality import fit_section_map

    theta = 2.27 if kind == "neimark-sacker" else np.pi
    rho, b = -0.96, 1.5
    e = np.exp(1j * theta) if kind == "neimark-sacker" else -1.0
    c = 0.3 * e  # subcritical alone
    d = -1.0 * (1 - rho) / b / np.cos(0.3) * e * (np.exp(0.3j) if kind == "neimark-sacker" else
                                                   1.0 / np.cos(0.3))
    mu = 1.02 * e
    k_eff = c + d * b / (1 - rho)
    if kind == "neimark-sacker":
        exact = brentq(lambda r: abs(mu + k_eff * r * r) - 1.0, 1e-6, 1.0)
    else:
        exact = np.sqrt((-1.0 - mu.real) / k_eff.real)
    run = slow_mode_map(kind, mu, c, d, b, rho)
    # from outside the circle, as the rotor's kicks (0.04 C), and a little off the
    # critical eigenvector (its slow part: a tenth of the kick)
    pts = run(2.0 * exact + 0j, 40, 0.2 * exact)
    fit = fit_section_map([pts], kind)
    print(kind, "exact", exact, "fit", fit.radius, fit.multiplier, fit.slow_multipliers)
    assert fit.criticality == "supercritical"
    assert fit.radius == pytest.approx(exact, rel=0.005)  # O(|mu| - 1) of the reduction
    assert abs(fit.multiplier) == pytest.approx(1.02, rel=1e-9)
    assert fit.slow_multipliers.real == pytest.approx([rho], rel=1e-9)
    record_validation(abs(fit.radius / exact - 1))
