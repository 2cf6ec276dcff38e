"""Threshold search: bracketing, dichotomy vs safeguarded Illinois, failures, warm start.

Synthetic ``rho(u)`` with known roots, then two real harmonic-balance cases:

* the smallest forcing amplitude that stabilises (entrains) the forced van der Pol
  oscillator at a fixed frequency, against ``brentq`` on the spectral radius of the
  monodromy integrated by ``solve_ivp`` along the HBM orbit;
* the minimum unbalance that stabilises a whirling 2-DOF rotor (circulatory
  cross-coupling, radial cubic stiffness), against the eigenvalues of its circular
  orbit in the rotating frame.

Both references use a Floquet computation and a root finder independent of the
code under test.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from texstab.hbm import (
    Excitation,
    ForceEvaluationError,
    LinearSystem,
    PolynomialForce,
    floquet_hbm,
    solve_hbm,
)
from texstab.hbm.threshold import Outcome, find_threshold

ROOT = 0.3137


def smooth(u):
    return 1.0 + (ROOT - u) * (1.0 + u**2)


def synthetic(rho, fail=lambda u: False):
    def evaluate(u, warm):
        if fail(u):
            return Outcome(None, False, None, f"no convergence at {u}")
        return Outcome(rho(u), True, {"u": u})

    return evaluate


@pytest.mark.parametrize("u0", [0.01, 0.2, 1.0, 50.0], ids=["far-below", "below", "above", "far"])
@pytest.mark.parametrize("method", ["bisection", "illinois"])
def test_monotone_threshold_from_a_guess_expanding_both_ways(u0, method):
    res = find_threshold(synthetic(smooth), u0, method=method, rtol=1e-8, stability_tol=0.0)
    assert res.success and res.status == "converged", res.message
    lo, hi = res.bracket
    assert lo < ROOT <= hi and hi - lo <= 1e-8 * hi
    assert res.threshold == hi and res.payload == {"u": hi}
    assert not res.non_monotone
    assert res.nfev == len(res.evaluations)
    stable = [e.stable for e in res.evaluations]
    assert stable == [e.u >= ROOT for e in res.evaluations]


@pytest.mark.parametrize(
    ("name", "rho"),
    [
        ("polynomial", smooth),
        ("exponential", lambda u: math.exp(3.0 * (ROOT - u))),
        ("cubic-flat", lambda u: 1.0 + (ROOT - u) ** 3 + 0.01 * (ROOT - u)),
        ("square-root", lambda u: 1.0 + 0.5 * math.copysign(math.sqrt(abs(ROOT - u)), ROOT - u)),
    ],
)
def test_illinois_agrees_with_dichotomy_using_fewer_evaluations(name, rho):
    counts = {}
    for method in ("bisection", "illinois"):
        res = find_threshold(synthetic(rho), 1.0, method=method, rtol=1e-6, stability_tol=0.0)
        assert res.success, res.message
        assert abs(res.threshold / ROOT - 1) <= 1e-6
        counts[method] = res.nfev
    print(f"{name}: evaluations bisection {counts['bisection']}, illinois {counts['illinois']}")
    assert counts["illinois"] < counts["bisection"]


def test_exact_root_hit_by_the_secant_closes_the_bracket_at_once():
    res = find_threshold(synthetic(lambda u: 1.0 + (ROOT - u)), 1.0, rtol=1e-8, stability_tol=0)
    assert res.success and abs(res.threshold - ROOT) < 1e-15
    assert res.nfev == 5  # 1.0, 0.5, 0.25 (bracket), secant root, root - tol/2


@settings(max_examples=40, deadline=None)
@given(
    root=st.floats(0.05, 20.0),
    slope=st.floats(0.1, 10.0),
    curvature=st.floats(-0.5, 0.5),
    u0=st.floats(0.01, 100.0),
)
def test_both_methods_bracket_the_root_of_random_monotone_functions(root, slope, curvature, u0):
    def rho(u):
        x = (u - root) / root
        return 1.0 - slope * x * (1.0 + curvature * math.tanh(x))

    results = [
        find_threshold(synthetic(rho), u0, method=m, rtol=1e-7, stability_tol=0.0, u_max=1e4)
        for m in ("bisection", "illinois")
    ]
    for res in results:
        assert res.success, res.message
        lo, hi = res.bracket
        assert lo < root <= hi * (1 + 1e-12) and hi - lo <= 1e-7 * hi
    assert abs(results[0].threshold / results[1].threshold - 1) <= 2e-7


def test_initial_bracket_and_warm_payload_are_used():
    seen = []

    def evaluate(u, warm):
        seen.append(warm)
        return Outcome(smooth(u), True, ("payload", u))

    res = find_threshold(evaluate, bracket=(0.25, 0.4), warm_payload="neighbour", rtol=1e-6)
    assert res.success and [e.u for e in res.evaluations[:2]] == [0.25, 0.4]
    assert seen[0] == "neighbour"  # nothing computed yet: the caller's payload
    assert seen[1] == ("payload", 0.25)  # no stable point yet: the nearest successful one
    for i in range(2, res.nfev):
        before = res.evaluations[:i]
        u = res.evaluations[i].u
        nearest = min((e.u for e in before if e.stable), key=lambda s: abs(s - u))
        assert seen[i] == ("payload", nearest)  # nearest stable evaluation so far
    assert res.payload == ("payload", res.threshold)


def test_no_threshold_in_range_is_an_outcome():
    all_stable = find_threshold(synthetic(lambda u: 0.5), 1.0)
    assert all_stable.status == "all stable" and all_stable.threshold is None
    assert not all_stable.success and all_stable.bracket is None
    assert all_stable.evaluations[-1].u == 0.0  # expansion lands on u_min
    all_unstable = find_threshold(synthetic(lambda u: 2.0), 1.0, u_max=100.0)
    assert all_unstable.status == "all unstable" and all_unstable.evaluations[-1].u == 100.0
    limited = find_threshold(synthetic(lambda u: 2.0), 1.0, max_expansions=3)
    assert limited.status == "all unstable" and limited.nfev == 4
    assert "3 expansions" in limited.message
    budget = find_threshold(
        synthetic(smooth), 1.0, rtol=1e-12, max_evaluations=10, stability_tol=0.0
    )
    assert budget.status == "max evaluations" and not budget.success
    assert budget.nfev == 10
    assert budget.bracket[0] < ROOT <= budget.bracket[1] * (1 + 1e-12)


@pytest.mark.parametrize("method", ["bisection", "illinois"])
def test_failed_points_inside_the_bracket_are_skipped(method):
    def fail(u):
        return 0.28 < u < 0.3 or 0.33 < u < 0.36

    res = find_threshold(synthetic(smooth, fail), 1.0, method=method, rtol=1e-6)
    assert res.success, res.message
    assert abs(res.threshold / ROOT - 1) < 1e-5
    failed = [e for e in res.evaluations if not e.success]
    assert all(e.spectral_radius is None and e.stable is None and e.message for e in failed)

    def raises(u, warm):
        if u > 0.3:
            raise ForceEvaluationError("solid contact")
        return Outcome(smooth(u), True)

    res = find_threshold(raises, 0.1, method=method, rtol=1e-6, u_max=4.0)
    assert res.status == "failed" and res.threshold is None and not res.success
    # the search closes in on the failure limit from below instead of expanding past it
    assert "where the evaluations fail" in res.message
    assert max(e.u for e in res.evaluations if e.success) == pytest.approx(0.3, rel=1e-5)
    assert any("solid contact" in e.message for e in res.evaluations if not e.success)


def test_stable_band_below_failing_points_is_found():
    """Unstable below the root, stable above it, failing (contact) above 2 * root."""

    def evaluate(u, warm):
        if u > 2 * ROOT:
            raise ForceEvaluationError("solid contact")
        return Outcome(smooth(u), True)

    res = find_threshold(evaluate, bracket=(0.1 * ROOT, 10 * ROOT), rtol=1e-6)
    assert res.success, res.message
    assert res.threshold == pytest.approx(ROOT, rel=1e-5)


def test_consecutive_failures_stop_with_the_bracket_found():
    res = find_threshold(
        synthetic(smooth, lambda u: 0.26 < u < 0.49), 0.25, factor=2.0, max_failures=3
    )
    assert res.status == "failed" and not res.success
    assert res.bracket == (0.25, 0.5) and res.threshold == 0.5
    assert "3 consecutive failed points" in res.message


def test_non_monotone_stability_is_reported_and_the_lowest_bracket_refined():
    def rho(u):  # unstable below 1, stable on (1, 2), unstable on (2, 3), stable above 3
        return 1.2 if u < 1 or 2 < u < 3 else 0.8

    res = find_threshold(synthetic(rho), bracket=(1.5, 2.5), rtol=1e-6)
    assert res.success and res.non_monotone
    assert res.non_monotone_values == ((1.5, 2.5),)
    assert abs(res.threshold - 1.0) < 1e-6
    assert "non-monotone" in res.message


def test_invalid_arguments_raise():
    ev = synthetic(smooth)
    with pytest.raises(ValueError):
        find_threshold(ev)
    with pytest.raises(ValueError):
        find_threshold(ev, 1.0, method="newton")
    with pytest.raises(ValueError):
        find_threshold(ev, bracket=(2.0, 1.0))
    with pytest.raises(ValueError):
        find_threshold(ev, 1.0, factor=1.0)


# --- real harmonic-balance case: forced van der Pol, threshold in the forcing amplitude

MU, W, NH, NT, NFLO = 0.2, 0.8, 7, 32, 256
VDP = LinearSystem([[1.0]], [[-MU]], [[1.0]])
VDP_FORCE = PolynomialForce([[-MU]], [[2]], [[1]])  # + mu (1 - x^2) x' with C = -mu


def vdp_outcome(f, warm):
    exc = Excitation.from_components(1, cos={1: [f]})
    res = solve_hbm(VDP, exc, VDP_FORCE, W, NH, NT, warm)
    if not res.success:
        return Outcome(None, False, None, res.message)
    flo = floquet_hbm(VDP, VDP_FORCE, [0], res.harmonics_nl, W, NFLO)
    return Outcome(flo.spectral_radius, True, res.harmonics)


def ivp_spectral_radius(f):
    """Monodromy of the variational equation along the HBM orbit by solve_ivp."""
    res = solve_hbm(VDP, Excitation.from_components(1, cos={1: [f]}), VDP_FORCE, W, NH, NT)
    assert res.success
    harm = res.harmonics[:, 0]
    k = np.arange(1, NH + 1)

    def x_of(t):
        return harm[0] + np.sum(harm[1::2] * np.cos(k * W * t) + harm[2::2] * np.sin(k * W * t))

    def v_of(t):
        return np.sum(k * W * (-harm[1::2] * np.sin(k * W * t) + harm[2::2] * np.cos(k * W * t)))

    def rhs(t, z):
        x, v = x_of(t), v_of(t)
        y = z.reshape(2, 2)
        a = np.array([[0.0, 1.0], [-1.0 - 2.0 * MU * x * v, MU * (1.0 - x * x)]])
        return (a @ y).ravel()

    sol = solve_ivp(rhs, (0.0, 2 * np.pi / W), np.eye(2).ravel(), rtol=1e-11, atol=1e-12)
    return float(np.max(np.abs(np.linalg.eigvals(sol.y[:, -1].reshape(2, 2)))))


def test_hbm_orbit_and_ivp_monodromy_helpers_agree():
    rho = vdp_outcome(0.4, None).spectral_radius
    assert abs(ivp_spectral_radius(0.4) / rho - 1) < 1e-4


def test_forced_van_der_pol_stabilising_forcing_matches_ivp_floquet_reference():
    ref = brentq(lambda f: ivp_spectral_radius(f) - 1.0, 0.45, 0.6, xtol=1e-10)
    out = {}
    for method in ("bisection", "illinois"):
        res = find_threshold(vdp_outcome, 0.1, method=method, rtol=1e-7, stability_tol=0.0)
        assert res.success, res.message
        assert not res.non_monotone
        out[method] = res
    err = {m: abs(r.threshold / ref - 1) for m, r in out.items()}
    counts = {m: r.nfev for m, r in out.items()}
    amp = np.hypot(*out["illinois"].payload[1:3, 0])
    print(f"van der Pol threshold F: reference {ref:.9f}, ", end="")
    print({m: f"{r.threshold:.9f}" for m, r in out.items()}, "rel. errors", err)
    print("evaluations", counts, f"boundary amplitude {amp:.6f}")
    # exponentials Floquet (Nt = 256) vs integrated monodromy: ~1e-5 on rho
    assert max(err.values()) < 1e-4
    assert abs(out["bisection"].threshold / out["illinois"].threshold - 1) < 3e-7
    assert counts["illinois"] < counts["bisection"]
    assert 1.4 < amp < 1.5


# --- real harmonic-balance case 2: minimum unbalance stabilising a whirling rotor
#
# Isotropic 2-DOF rotor (x, y) with damping c, stiffness k, circulatory
# cross-coupling q (destabilises the equilibrium: oil-whirl analogue) and a radial
# cubic spring -a r^2 (x, y), driven by an unbalance U W^2 (cos W t, sin W t). The
# synchronous orbit is a circle, exact at Nh = 1, and in the frame rotating at W it
# is an equilibrium: |mu| = exp(Re(lambda) 2 pi / W) with lambda the eigenvalues of
# the autonomous linearisation there, an analytic reference for Floquet.

RC, RK, RQ, RA, RW = 0.1, 1.0, 0.12, 0.5, 0.8
ROTOR = LinearSystem(np.eye(2), RC * np.eye(2), [[RK, RQ], [-RQ, RK]])
RADIAL = PolynomialForce(
    [[-RA, 0.0], [-RA, 0.0], [0.0, -RA], [0.0, -RA]],
    [[3, 0], [1, 2], [2, 1], [0, 3]],
    np.zeros((4, 2), dtype=int),
)


def rotating_frame_growth_rate(u):
    """max Re(lambda) of the circular orbit linearised in the rotating frame."""
    b, d = RK - RW**2, RC * RW - RQ
    roots = np.roots([RA**2, 2 * RA * b, b * b + d * d, -((u * RW**2) ** 2)])
    r2 = roots[(np.abs(roots.imag) < 1e-12) & (roots.real > 0)].real
    assert r2.size == 1  # below the linear resonance: a single orbit
    orbit = u * RW**2 / (b + RA * r2[0] + 1j * d)
    stiff = RK - RW**2 + 1j * (RC * RW - RQ) + 2 * RA * r2[0]
    conj_stiff = RA * orbit**2  # coefficient of conj(eta)
    k_real = np.array([[stiff.real, -stiff.imag], [stiff.imag, stiff.real]]) + np.array(
        [[conj_stiff.real, conj_stiff.imag], [conj_stiff.imag, -conj_stiff.real]]
    )
    damp = RC + 2j * RW
    c_real = np.array([[damp.real, -damp.imag], [damp.imag, damp.real]])
    state = np.block([[np.zeros((2, 2)), np.eye(2)], [-k_real, -c_real]])
    return float(np.max(np.linalg.eigvals(state).real))


def rotor_outcome(u, warm):
    exc = Excitation.from_components(2, cos={1: [u * RW**2, 0.0]}, sin={1: [0.0, u * RW**2]})
    res = solve_hbm(ROTOR, exc, RADIAL, RW, 3, 16, warm)
    if not res.success:
        return Outcome(None, False, None, res.message)
    flo = floquet_hbm(ROTOR, RADIAL, [0, 1], res.harmonics_nl, RW, 256)
    return Outcome(flo.spectral_radius, True, res.harmonics)


def test_minimum_unbalance_of_a_whirling_rotor_matches_the_rotating_frame_eigenvalues():
    ref = brentq(rotating_frame_growth_rate, 0.1, 2.0, xtol=1e-14)
    assert rotating_frame_growth_rate(1e-6) > 0  # the balanced rotor whirls
    out = {
        m: find_threshold(rotor_outcome, 0.05, method=m, rtol=1e-7, stability_tol=0.0)
        for m in ("bisection", "illinois")
    }
    err = {m: abs(r.threshold / ref - 1) for m, r in out.items()}
    counts = {m: r.nfev for m, r in out.items()}
    radius = np.hypot(*out["illinois"].payload[1:3, 0])
    print(f"rotor minimum unbalance: reference {ref:.9f}, ", end="")
    print({m: f"{r.threshold:.9f}" for m, r in out.items()}, "rel. errors", err)
    print("evaluations", counts, f"boundary orbit radius {radius:.6f}")
    assert all(r.success and not r.non_monotone for r in out.values())
    assert max(err.values()) < 1e-4  # Floquet Nt = 256 vs exact eigenvalues
    assert abs(out["bisection"].threshold / out["illinois"].threshold - 1) < 3e-7
    assert counts["illinois"] < counts["bisection"]
