"""Pseudo-arclength continuation: folds, stability changes, bounds, failures.

References, independent of the continuation code:

* Duffing ``x'' + c x' + x + a x^3 = F cos(w t)`` with one harmonic: the HBM at
  ``Nh = 1`` is exactly the classical amplitude equation
  ``A [(1 - w^2 + 3/4 a A)^2 + (c w)^2] = F^2`` (``A`` = squared amplitude), a cubic
  in ``A`` whose folds are the zeros of its discriminant, found by dense sampling in
  ``w`` (or ``F``) and ``brentq``;
* flip and Neimark-Sacker points: a dense sweep of ``solve_hbm`` + ``floquet_hbm``
  solutions (warm-started in the parameter) and ``brentq`` on ``rho - 1``.
"""

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from texstab.hbm import (
    CubicSprings,
    Excitation,
    ForceEvaluationError,
    LinearSystem,
    PolynomialForce,
    build_problem,
    floquet_hbm,
    residual,
    solve_hbm,
)
from texstab.hbm.continuation import (
    classify_crossing,
    continue_branch,
    hbm_floquet_stability,
    hbm_frequency_evaluator,
    hbm_parameter_evaluator,
)
from texstab.testing import record_validation

C, A, F = 0.05, 0.1, 0.1
DUFFING = LinearSystem([[1.0]], [[C]], [[1.0]])
SPRING = CubicSprings.grounded([A])


def cubic_discriminant(w, f):
    """Discriminant of A [(1 - w^2 + 3/4 a A)^2 + (c w)^2] - f^2 as a cubic in A."""
    b, g = 1.0 - w * w, 0.75 * A
    p, q, r, s = g * g, 2 * b * g, b * b + (C * w) ** 2, -(f**2)
    return 18 * p * q * r * s - 4 * q**3 * s + q * q * r * r - 4 * p * r**3 - 27 * p * p * s * s


def sampled_roots(fun, grid):
    vals = fun(grid)
    idx = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
    return np.array([brentq(fun, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15) for i in idx])


def linear_guess(w, nh, f=F):
    x0 = np.zeros(2 * nh + 1)
    x0[1] = f / (1.0 - w * w)
    return x0


def duffing_frequency_branch(nh, nt, stability=None, **kw):
    ev = hbm_frequency_evaluator(
        DUFFING, Excitation.from_components(1, cos={1: [F]}), SPRING, nh, nt
    )
    return continue_branch(
        ev, linear_guess(0.6, nh), 0.6, p_min=0.6, p_max=1.4, x_scale=1.0, stability=stability, **kw
    )


def test_duffing_folds_match_the_one_harmonic_amplitude_equation():
    branch = duffing_frequency_branch(1, 8)
    assert branch.success and branch.p[-1] == 1.4, branch.message
    ref = sampled_roots(lambda w: cubic_discriminant(w, F), np.linspace(0.6, 1.4, 8001))
    assert ref.size == 2
    folds = np.sort([f.p for f in branch.folds])
    assert all(f.kind == "fold" and f.located for f in branch.folds)
    err = np.abs(folds / ref - 1)
    print("fold frequencies", folds, "reference", ref, "relative error", err)
    assert np.all(err < 1e-9)  # required 1e-4; measured ~1e-15
    # every point satisfies the amplitude equation (branch on the right curve)
    amp2 = branch.X[:, 1] ** 2 + branch.X[:, 2] ** 2
    w = branch.p
    lhs = amp2 * ((1 - w**2 + 0.75 * A * amp2) ** 2 + (C * w) ** 2)
    np.testing.assert_allclose(lhs, F**2, rtol=1e-9)
    assert np.all(np.abs(branch.X[:, 0]) < 1e-12)  # no mean for the symmetric spring
    assert branch.n_rejected_steps == 0
    record_validation(float(np.max(err)))


@pytest.fixture(scope="module")
def duffing_with_floquet():
    nh = 5
    stab = hbm_floquet_stability(lambda w: (DUFFING, SPRING, [0], w), nh, 128)
    return duffing_frequency_branch(nh, 24, stability=stab)


def test_duffing_middle_branch_unstable_and_folds_are_stability_changes(duffing_with_floquet):
    branch = duffing_with_floquet
    assert branch.success, branch.message
    folds = sorted(branch.folds, key=lambda f: f.arclength)
    assert len(folds) == 2
    # the upper fold comes first along the branch (w rises, then falls back)
    assert folds[0].p > folds[1].p
    s = branch.arclength
    inside = (s > folds[0].arclength) & (s < folds[1].arclength)
    assert inside.sum() > 5
    assert not branch.stable[inside].any()
    assert branch.stable[~inside].all()
    assert np.all(branch.spectral_radius[inside] > 1)
    assert set(branch.bifurcation[i] for i in np.nonzero(inside)[0]) == {"fold"}
    bifs = branch.bifurcations
    assert [b.kind for b in bifs] == ["fold", "fold"]
    for bif, fold in zip(bifs, folds, strict=True):
        assert bif.located and abs(bif.spectral_radius - 1) < 1e-7
        # Floquet (Nt = 128 exponentials) vs the HBM turning point: O(dt^2) apart
        assert abs(bif.p / fold.p - 1) < 1e-5
        critical = bif.multipliers[np.argmax(np.abs(bif.multipliers))]
        assert abs(critical - 1) < 1e-6
    # the HBM turning points at Nh = 5 lie within the truncation error of Nh = 1
    ref = sampled_roots(lambda w: cubic_discriminant(w, F), np.linspace(0.6, 1.4, 8001))
    np.testing.assert_allclose(sorted(f.p for f in folds), ref, rtol=2e-3)
    print(
        "Nh=5 folds",
        [f.p for f in folds],
        "stability changes",
        [b.p for b in bifs],
        "points",
        branch.n_points,
        "evaluations",
        branch.nfev,
        branch.n_stability_evaluations,
    )


def test_upper_branch_matches_the_documented_solution(duffing_with_floquet):
    # docs/theory/hbm.md: Nh = 7 upper-branch amplitude 1.6138 at w = 1.08
    branch = duffing_with_floquet
    amp = np.hypot(branch.X[:, 1], branch.X[:, 2])
    first_fold = min(branch.folds, key=lambda f: f.arclength).arclength
    upper = branch.arclength < first_fold
    assert abs(np.interp(1.08, branch.p[upper], amp[upper]) - 1.6138) < 2e-3


def test_general_parameter_adapter_finds_folds_in_the_forcing_amplitude():
    """Continuation in F at fixed w = 1.08 with dR/dF by central differences."""
    w = 1.08

    def problem_at(f):
        exc = Excitation.from_components(1, cos={1: [f]})
        return build_problem(DUFFING, exc, SPRING, w, 1, 8)

    ev = hbm_parameter_evaluator(problem_at)
    x = np.array([0.0, 0.3, 0.1])
    _, jx, dp = ev(x, 0.1)
    np.testing.assert_allclose(dp, [0.0, -1.0, 0.0], atol=1e-9)  # R = ... - F cos
    exact = hbm_parameter_evaluator(problem_at, d_residual_dp=lambda x, p, pr: [0.0, -1.0, 0.0])
    np.testing.assert_allclose(exact(x, 0.1)[1], jx)
    branch = continue_branch(
        ev, linear_guess(w, 1, 0.01), 0.01, p_min=0.01, p_max=0.2, p_scale=0.1, x_scale=1.0
    )
    assert branch.success, branch.message
    ref = sampled_roots(lambda f: cubic_discriminant(w, f), np.linspace(0.01, 0.2, 4001))
    got = np.sort([f.p for f in branch.folds])
    print("fold forcing amplitudes", got, "reference", ref)
    np.testing.assert_allclose(got, ref, rtol=1e-8)


def parameter_sweep_root(solve, stable_of, grid):
    """Dense sweep of solve(p, guess) -> (harmonics, rho); brentq on rho - 1."""
    guess, rhos, cache = None, [], {}
    for p in grid:
        guess, rho = solve(p, guess)
        cache[p] = guess
        rhos.append(rho - 1)
    rhos = np.array(rhos)
    idx = np.nonzero(np.sign(rhos[:-1]) != np.sign(rhos[1:]))[0]
    roots = []
    for i in idx:
        start = cache[grid[i]]
        roots.append(
            brentq(lambda p, s=start: solve(p, s)[1] - 1, grid[i], grid[i + 1], xtol=1e-13)
        )
    return np.array(roots)


def hbm_sweep_solver(system, force, excitation, nh, nt, n_floquet):
    def solve(w, guess):
        res = solve_hbm(system, excitation, force, w, nh, nt, guess)
        assert res.success, res.message
        flo = floquet_hbm(system, force, [0], res.harmonics_nl, w, n_floquet)
        return res.harmonics, flo.spectral_radius

    return solve


def test_period_doubling_of_a_quadratic_oscillator_near_twice_its_frequency():
    """x'' + 0.02 x' + x + 0.5 x^2 = 0.5 cos(w t): the forced orbit modulates the
    stiffness at w, a parametric resonance near w = 2 with a multiplier through -1."""
    system = LinearSystem([[1.0]], [[0.02]], [[1.0]])
    force = PolynomialForce([[-0.5]], [[2]], [[0]])
    exc = Excitation.from_components(1, cos={1: [0.5]})
    nh, nt, nflo = 6, 32, 128
    ev = hbm_frequency_evaluator(system, exc, force, nh, nt)
    stab = hbm_floquet_stability(lambda w: (system, force, [0], w), nh, nflo)
    x0 = np.zeros(2 * nh + 1)
    x0[1] = 0.5 / (1 - 1.7**2)
    branch = continue_branch(ev, x0, 1.7, stability=stab, p_min=1.7, p_max=2.4, x_scale=1.0)
    assert branch.success, branch.message
    assert not branch.folds
    ref = parameter_sweep_root(
        hbm_sweep_solver(system, force, exc, nh, nt, nflo), None, np.linspace(1.7, 2.4, 36)
    )
    got = [b.p for b in branch.bifurcations]
    print("flip frequencies", got, "relative error vs sweep", np.array(got) / ref - 1)
    assert ref.size == 2 and len(got) == 2
    assert [b.kind for b in branch.bifurcations] == ["flip", "flip"]
    np.testing.assert_allclose(got, ref, rtol=1e-7)
    for b in branch.bifurcations:
        assert abs(b.multipliers[np.argmax(np.abs(b.multipliers))] + 1) < 1e-6
    between = (branch.p > ref[0]) & (branch.p < ref[1])
    assert not branch.stable[between].any() and branch.stable[~between].all()
    assert {branch.bifurcation[i] for i in np.nonzero(between)[0]} == {"flip"}


def test_neimark_sacker_of_the_forced_van_der_pol_oscillator():
    """x'' - 0.2 (1 - x^2) x' + x = 0.3 cos(w t): the forced orbit is unstable away
    from resonance (the limit cycle is not entrained) and stabilised near it."""
    mu = 0.2
    system = LinearSystem([[1.0]], [[-mu]], [[1.0]])
    force = PolynomialForce([[-mu]], [[2]], [[1]])
    exc = Excitation.from_components(1, cos={1: [0.3]})
    nh, nt, nflo = 7, 32, 128
    ev = hbm_frequency_evaluator(system, exc, force, nh, nt)
    stab = hbm_floquet_stability(lambda w: (system, force, [0], w), nh, nflo)
    x0 = np.zeros(2 * nh + 1)
    x0[1] = 0.3 / (1 - 0.7**2)
    branch = continue_branch(ev, x0, 0.7, stability=stab, p_min=0.7, p_max=1.3, x_scale=1.0)
    assert branch.success, branch.message
    ref = parameter_sweep_root(
        hbm_sweep_solver(system, force, exc, nh, nt, nflo), None, np.linspace(0.7, 1.3, 31)
    )
    got = [b.p for b in branch.bifurcations]
    print("Neimark-Sacker frequencies", got, "relative error vs sweep", np.array(got) / ref - 1)
    assert ref.size == 2 and len(got) == 2
    assert [b.kind for b in branch.bifurcations] == ["neimark-sacker"] * 2
    np.testing.assert_allclose(got, ref, rtol=1e-7)
    for b in branch.bifurcations:
        pair = b.multipliers[:2]
        np.testing.assert_allclose(np.abs(pair), 1.0, atol=1e-7)
        assert abs(pair[0].imag) > 0.1 and abs(pair[0] - np.conj(pair[1])) < 1e-8


@pytest.mark.parametrize(
    ("multipliers", "kind"),
    [
        ([1.02, 0.3], "fold"),
        ([-1.001, 0.5 + 0.1j, 0.5 - 0.1j], "flip"),
        ([0.6 + 0.81j, 0.6 - 0.81j, 0.2], "neimark-sacker"),
        ([0.2, 1.0 + 1e-9j, 1.0 - 1e-9j], "fold"),
        ([-0.3, -1.0 + 2e-3j, -1.0 - 2e-3j], "neimark-sacker"),
    ],
)
def test_classify_crossing_from_the_critical_multiplier(multipliers, kind):
    assert classify_crossing(np.array(multipliers, dtype=complex)) == kind


def circle(x, p):
    """R = x1^2 + x2^2 + p^2 - 1 and x2 = 0.5 x1 p: a closed curve with two folds."""
    r = np.array([x[0] ** 2 + x[1] ** 2 + p**2 - 1.0, x[1] - 0.5 * x[0] * p])
    jx = np.array([[2 * x[0], 2 * x[1]], [-0.5 * p, 1.0]])
    jp = np.array([2 * p, -0.5 * x[0]])
    return r, jx, jp


def test_generic_problem_folds_and_exact_bounds():
    branch = continue_branch(circle, [1.0, 0.0], 0.0, p_min=-0.5, p_max=2.0, direction=1)
    # p rises to the fold p = 1 (x = 0), comes back and ends exactly on p_min
    assert branch.success and branch.p[-1] == -0.5, branch.message
    assert len(branch.folds) == 1
    fold = branch.folds[0]
    assert abs(fold.p - 1.0) < 1e-14 and np.all(np.abs(fold.X) < 1e-7)
    r = np.array([circle(x, p)[0] for x, p in zip(branch.X, branch.p, strict=True)])
    assert np.max(np.abs(r)) < 1e-12
    assert np.all(np.diff(branch.arclength) > 0)
    assert np.all(np.diff(branch.arclength) <= 0.1 + 1e-12)
    assert branch.stable is None and branch.multipliers is None and branch.bifurcations == ()
    down = continue_branch(circle, [1.0, 0.0], 0.0, p_min=-0.5, direction=-1)
    assert down.p[-1] == -0.5 and down.n_points < branch.n_points
    capped = continue_branch(circle, [1.0, 0.0], 0.0, max_points=7)
    assert capped.success and capped.n_points == 7 and "max_points" in capped.message


def test_evaluation_errors_reject_steps_and_end_the_branch_with_the_reason():
    def fragile(x, p):
        if p > 0.6:
            raise ForceEvaluationError("solid contact")
        return circle(x, p)

    branch = continue_branch(fragile, [1.0, 0.0], 0.0, p_max=2.0)
    assert not branch.success
    assert "solid contact" in branch.message and "ds_min" in branch.message
    assert branch.n_rejected_steps > 0
    assert np.all(branch.p <= 0.6) and branch.p[-1] > 0.6 - 1e-4
    assert np.all(np.isfinite(branch.X))

    def nan_at_start(x, p):
        return np.full(2, np.nan), np.eye(2), np.zeros(2)

    failed = continue_branch(nan_at_start, [1.0, 0.0], 0.0)
    assert not failed.success and "non-finite" in failed.message and failed.n_points == 0
    assert failed.X.shape == (0, 2)


def test_stability_failure_and_synthetic_stability_changes():
    # synthetic "multipliers": a complex pair of modulus 1 + p - 0.3 crossing at p = 0.3
    def stab(x, p):
        r = 1.0 + (p - 0.3)
        mu = r * np.exp(np.array([0.7j, -0.7j]))
        return mu, abs(r), abs(r) <= 1.0 + 1e-6, None if r <= 1 else "neimark-sacker"

    branch = continue_branch(circle, [1.0, 0.0], 0.0, p_max=0.9, stability=stab)
    assert branch.success and len(branch.bifurcations) == 1
    bif = branch.bifurcations[0]
    assert bif.kind == "neimark-sacker" and abs(bif.p - 0.3) < 1e-8 and bif.tolerance < 1e-7
    assert branch.multipliers.shape == (branch.n_points, 2)

    def broken(x, p):
        if p > 0.5:
            raise ForceEvaluationError("film rupture")
        return stab(x, p)

    cut = continue_branch(circle, [1.0, 0.0], 0.0, p_max=0.9, stability=broken)
    assert not cut.success and "film rupture" in cut.message
    assert cut.stable.shape == cut.p.shape and np.all(cut.p <= 0.5)


def test_secondary_crossing_on_an_unstable_branch_and_no_round_off_crossings():
    # one real multiplier 1.5 always outside; a pair of modulus 1 + (p - 0.3) leaves at
    # p = 0.3 (spectral radius stays 1.5); a second pair sits on the unit circle with
    # round-off noise of 1e-12 (conservative part): no spurious crossing from it
    rng = np.random.default_rng(1)

    def stab(x, p):
        r = 1.0 + (p - 0.3)
        noise = 1.0 + 1e-12 * rng.standard_normal()
        mu = np.array([1.5, r * np.exp(0.7j), r * np.exp(-0.7j), noise * 1j, -noise * 1j])
        return mu, max(1.5, abs(r)), False, "fold"

    branch = continue_branch(circle, [1.0, 0.0], 0.0, p_max=0.9, stability=stab)
    assert branch.success and len(branch.bifurcations) == 1, branch.bifurcations
    bif = branch.bifurcations[0]
    # the neutral pair takes rank 1 below p = 0.3: located at |mu| = 1 + crossing_tol / 2
    assert bif.kind == "neimark-sacker" and abs(bif.p - 0.3 - 5e-7) < 1e-8
    assert bif.spectral_radius == 1.5 and not branch.stable.any()


def test_frequency_evaluator_derivative_matches_central_difference():
    nh = 3
    exc = Excitation.from_components(1, cos={1: [F]})
    ev = hbm_frequency_evaluator(DUFFING, exc, SPRING, nh, 16)
    x = np.random.default_rng(0).normal(size=2 * nh + 1) * 0.3
    _, _, dw = ev(x, 1.1)
    h = 1e-6
    fd = (ev(x, 1.1 + h)[0] - ev(x, 1.1 - h)[0]) / (2 * h)
    np.testing.assert_allclose(dw, fd, atol=1e-7)
    direct = residual(x, build_problem(DUFFING, exc, SPRING, 1.1, nh, 16))
    np.testing.assert_allclose(ev(x, 1.1)[0], direct.value.ravel())


def test_continuation_example_in_the_theory_page_runs():
    doc = Path(__file__).resolve().parents[2] / "docs" / "theory" / "hbm.md"
    blocks = re.findall(r"```python\n(.*?)```", doc.read_text(), flags=re.S)
    block = next(b for b in blocks if "continue_branch" in b)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, str(doc), "exec"), {})
    assert out.getvalue().splitlines() == [
        "reached parameter bound p=1.4 64",
        "fold 1.116142",
        "fold 1.076131",
        "converged 0.313700 5",
    ]
