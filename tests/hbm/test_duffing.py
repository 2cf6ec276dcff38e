"""Duffing oscillator x'' + c x' + k x + a x^3 = F cos(w t): HBM vs long time integration.

Inside the hysteresis region (w = 1.08) the one-harmonic amplitude equation has
three roots; each is used only as an initial guess for the HBM. The stable
branches are checked against solve_ivp started from the HBM orbit perturbed by
2 % and run for 80 periods (transients decay as exp(-c t / 2), a factor 1e-6); the
middle branch against the monodromy of the variational equation integrated by
solve_ivp along the HBM orbit.
"""

import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from texstab.hbm import CubicSprings, Excitation, FourierBasis, LinearSystem, floquet_hbm, solve_hbm
from texstab.hbm.fourier import amplitudes, synthesis_matrix
from texstab.testing import record_validation

C, K, A, F, W = 0.05, 1.0, 0.1, 0.1, 1.08
NH, NT = 7, 32
SYSTEM = LinearSystem([[1.0]], [[C]], [[K]])
EXCITATION = Excitation.from_components(1, cos={1: [F]})
FORCE = CubicSprings.grounded([A])


def one_harmonic_guesses() -> list[np.ndarray]:
    """Roots of A^2 [(k - w^2 + 3/4 a A^2)^2 + (c w)^2] = F^2, as initial harmonics."""
    b, g = K - W**2, 0.75 * A
    roots = np.roots([g * g, 2 * b * g, b * b + (C * W) ** 2, -(F**2)])
    amps = np.sqrt(np.sort(roots[np.abs(roots.imag) < 1e-12].real))
    assert amps.size == 3, "w must lie inside the hysteresis region"
    phases = np.arctan2(C * W, b + g * amps**2)
    pairs = zip(amps, phases, strict=True)
    return [np.array([[0.0], [a * np.cos(p)], [a * np.sin(p)]]) for a, p in pairs]


@pytest.fixture(scope="module")
def branches():
    results = [solve_hbm(SYSTEM, EXCITATION, FORCE, W, NH, NT, x0) for x0 in one_harmonic_guesses()]
    assert all(r.success for r in results)
    return results


def rhs(t, y):
    x, v = y
    return [v, F * np.cos(W * t) - C * v - K * x - A * x**3]


def integrated_last_period(x0, v0, n_periods=80):
    period = 2 * np.pi / W
    sol = solve_ivp(
        rhs,
        (0.0, n_periods * period),
        [x0, v0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
        dense_output=True,
    )
    basis = FourierBasis(NH, 64)
    t = (n_periods - 1) * period + basis.phases / W
    return basis.to_harmonics(sol.sol(t)[0])


@pytest.mark.parametrize("branch", [0, 2], ids=["lower", "upper"])
def test_stable_branch_amplitude_matches_time_integration(branches, branch):
    res = branches[branch]
    basis = FourierBasis(NH, 64)
    x0 = basis.to_time(res.harmonics[:, 0])[0]
    v0 = basis.to_time_derivative(res.harmonics[:, 0], W)[0]
    ref = integrated_last_period(1.02 * x0, 0.98 * v0)
    amp_hbm = amplitudes(res.harmonics[:, 0])[0]
    amp_ref = amplitudes(ref)[0]
    assert abs(amp_hbm / amp_ref - 1) < 2e-6
    np.testing.assert_allclose(res.harmonics[:, 0], ref, atol=1e-5 * amp_ref)
    flo = floquet_hbm(SYSTEM, FORCE, [0], res.harmonics_nl, W, 256)
    assert flo.stable and flo.bifurcation is None
    record_validation(abs(amp_hbm / amp_ref - 1))


def variational_monodromy(harmonics, t0, period):
    nh = (harmonics.shape[0] - 1) // 2

    def rhs_var(t, y):
        x = (synthesis_matrix(nh, np.array([W * t])) @ harmonics[:, 0])[0]
        a = np.array([[0.0, 1.0], [-K - 3 * A * x**2, -C]])
        return (a @ y.reshape(2, 2)).ravel()

    sol = solve_ivp(
        rhs_var, (t0, t0 + period), np.eye(2).ravel(), rtol=1e-12, atol=1e-13, method="DOP853"
    )
    return sol.y[:, -1].reshape(2, 2)


def test_middle_branch_is_unstable_fold_type(branches):
    lo, mid, hi = (amplitudes(r.harmonics[:, 0])[0] for r in branches)
    assert lo < mid < hi
    flo = floquet_hbm(SYSTEM, FORCE, [0], branches[1].harmonics_nl, W, 512)
    assert not flo.stable
    assert flo.bifurcation == "fold"  # real multiplier > 1: the branch between the folds
    period = 2 * np.pi / W
    ref = variational_monodromy(branches[1].harmonics_nl, -period / 1024, period)
    mu_ref = np.sort(np.linalg.eigvals(ref).real)[::-1]
    mu = np.sort(flo.multipliers.real)[::-1]
    np.testing.assert_allclose(mu, mu_ref, rtol=5e-5)
    assert mu_ref[0] > 1.05
    record_validation(float(np.max(np.abs(mu / mu_ref - 1))))


def test_multiplier_convergence_in_samples_is_second_order(branches):
    period = 2 * np.pi / W
    errors = []
    for nt in (32, 64, 128, 256):
        flo = floquet_hbm(SYSTEM, FORCE, [0], branches[1].harmonics_nl, W, nt)
        ref = variational_monodromy(branches[1].harmonics_nl, -period / (2 * nt), period)
        errors.append(np.linalg.norm(flo.monodromy - ref) / np.linalg.norm(ref))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.8), (errors, rates)
    assert errors[-1] < 1e-4


def test_convergence_in_harmonics_and_alias_free_sampling(branches):
    ref = solve_hbm(SYSTEM, EXCITATION, FORCE, W, 15, 64, branches[2].harmonics, tol=1e-13)
    errors = []
    for nh in (1, 3, 5, 7):  # odd harmonics only (odd nonlinearity, no static load)
        res = solve_hbm(SYSTEM, EXCITATION, FORCE, W, nh, 4 * nh + 4, ref.harmonics, tol=1e-13)
        errors.append(np.abs(res.harmonics[:, 0] - ref.harmonics[: 2 * nh + 1, 0]).max())
    # measured 7.3e-3, 1.8e-6, 3.6e-9, 1.3e-11: geometric decay
    assert all(a > 100 * b for a, b in itertools.pairwise(errors)), errors
    # a cubic force on Nh harmonics is alias-free for Nt >= 4 Nh + 1 (not below)
    exact = solve_hbm(SYSTEM, EXCITATION, FORCE, W, 5, 21, ref.harmonics, tol=1e-13)
    dense = solve_hbm(SYSTEM, EXCITATION, FORCE, W, 5, 128, ref.harmonics, tol=1e-13)
    aliased = solve_hbm(SYSTEM, EXCITATION, FORCE, W, 5, 12, ref.harmonics, tol=1e-13)
    np.testing.assert_allclose(exact.harmonics, dense.harmonics, atol=1e-12)
    assert np.abs(aliased.harmonics - dense.harmonics).max() > 1e-11
