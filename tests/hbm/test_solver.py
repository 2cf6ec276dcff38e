"""Newton solver and residual: exact derivatives, condensation, failures, period doubling."""

import subprocess
import sys

import numpy as np
import pytest

from texstab.hbm import (
    CallableForce,
    CubicSprings,
    Excitation,
    ForceEvaluationError,
    LinearSystem,
    PolynomialForce,
    build_problem,
    floquet_hbm,
    linear_parameter_derivative,
    residual,
    solve_hbm,
)

NL = np.array([1, 4])


def chain_problem(chain):
    system = chain(6, alpha=0.05, beta=0.02)
    # cubic spring between DOFs 1 and 4 plus a grounded cubic spring on DOF 4
    force = CubicSprings(np.array([[1.0, -1.0], [0.0, 1.0]]), np.array([0.8, 0.5]))
    exc = Excitation.from_components(
        6,
        static=np.r_[0.0, 0.0, 0.2, 0.0, 0.0, 0.0],
        cos={1: np.r_[0, 0, 0, 0, 0, 0.6]},
        sin={2: np.r_[0.1, 0, 0, 0, 0, 0]},
    )
    return system, exc, force


def test_condensed_and_full_hbm_give_the_same_harmonics(chain):
    system, exc, force = chain_problem(chain)
    kw = {"nl_dofs": NL, "tol": 1e-12}
    cond = solve_hbm(system, exc, force, 0.9, 9, 40, **kw)
    full = solve_hbm(system, exc, force, 0.9, 9, 40, condense_linear=False, **kw)
    assert cond.success and full.success
    assert cond.jacobian.shape == (19 * 2, 19 * 2) and full.jacobian.shape == (19 * 6, 19 * 6)
    scale = np.abs(full.harmonics).max()
    np.testing.assert_allclose(cond.harmonics, full.harmonics, atol=1e-10 * scale)
    np.testing.assert_allclose(cond.harmonics_nl, full.harmonics[:, NL], atol=1e-10 * scale)
    assert np.abs(cond.harmonics[3:5]).max() > 1e-3  # harmonic 2 present (static + sin 2)


def fd_residual(problem, x, h=1e-6):
    n = x.size
    jac = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        rp = residual(x.ravel() + e, problem).value.ravel()
        rm = residual(x.ravel() - e, problem).value.ravel()
        jac[:, j] = (rp - rm) / (2 * h)
    return jac


@pytest.mark.parametrize("condense_linear", [True, False])
def test_exact_jacobian_matches_finite_differences(chain, condense_linear):
    system, exc, _ = chain_problem(chain)
    # displacement and velocity dependent force on the 2 nonlinear DOFs
    force = PolynomialForce(
        [[-0.8, 0.8], [0.3, -0.1], [0.0, -0.4]],
        [[3, 0], [1, 1], [2, 0]],
        [[0, 0], [0, 1], [0, 1]],
    )
    problem = build_problem(
        system, exc, force, 1.1, 4, 20, nl_dofs=NL, condense_linear=condense_linear
    )
    rng = np.random.default_rng(7)
    x = 0.4 * rng.normal(size=problem.shape)
    res = residual(x, problem)
    fd = fd_residual(problem, x)
    np.testing.assert_allclose(res.jacobian, fd, atol=1e-8 * np.abs(fd).max())
    h = 1e-6
    rp = residual(
        x,
        build_problem(
            system, exc, force, 1.1 + h, 4, 20, nl_dofs=NL, condense_linear=condense_linear
        ),
    ).value
    rm = residual(
        x,
        build_problem(
            system, exc, force, 1.1 - h, 4, 20, nl_dofs=NL, condense_linear=condense_linear
        ),
    ).value
    np.testing.assert_allclose(res.d_dw, (rp - rm) / (2 * h), atol=1e-7 * np.abs(rp).max())


def test_failing_force_gives_a_failed_result_with_the_reason(chain):
    system, exc, _ = chain_problem(chain)

    def contact(x, v):
        if np.any(np.abs(x) > 1e-3):
            raise ForceEvaluationError("solid contact: gap closed")
        return -(x**3)

    force = CallableForce(contact, n_dofs=2)
    res = solve_hbm(system, exc, force, 0.9, 3, 16, nl_dofs=NL)
    assert not res.success
    assert "solid contact" in res.message
    assert res.jacobian is None and np.all(np.isfinite(res.harmonics))

    nan_force = CallableForce(lambda x, v: np.full_like(x, np.nan), n_dofs=2)
    res = solve_hbm(system, exc, nan_force, 0.9, 3, 16, nl_dofs=NL)
    assert not res.success and "non-finite" in res.message


def test_line_search_retreats_from_a_region_where_the_force_fails():
    # Duffing whose force is undefined beyond |x| = 3: the linear guess (x ~ 10 at
    # resonance) fails, so start from zero; Newton's first full step overshoots
    system = LinearSystem([[1.0]], [[0.05]], [[1.0]])
    exc = Excitation.from_components(1, cos={1: [0.5]})

    def guarded(x, v):
        if np.any(np.abs(x) > 3.0):
            raise ForceEvaluationError("outside the clearance")
        return -0.5 * x**3

    def jac(x, v):
        return (-1.5 * x**2)[:, :, None], np.zeros((*x.shape, 1))

    force = CallableForce(guarded, n_dofs=1, jacobian=jac)
    res = solve_hbm(system, exc, force, 1.0, 5, 24, x0=np.zeros((1, 1)))
    assert res.success, res.message
    ref = solve_hbm(system, exc, CubicSprings.grounded([0.5]), 1.0, 5, 24, x0=res.harmonics)
    np.testing.assert_allclose(res.harmonics, ref.harmonics, atol=1e-10)


def test_period_doubled_base_frequency_reproduces_synchronous_orbit(jeffcott):
    system, force = jeffcott
    omega, unbalance, gravity = 1.7, 0.3, np.array([0.0, -0.2])
    sync_exc = Excitation.from_components(
        2, static=gravity, cos={1: [unbalance, 0.0]}, sin={1: [0.0, unbalance]}
    )
    sync = solve_hbm(system, sync_exc, force, omega, 6, 32, tol=1e-12)
    assert sync.success
    half_exc = Excitation.from_components(
        2, static=gravity, cos={2: [unbalance, 0.0]}, sin={2: [0.0, unbalance]}
    )
    x0 = np.zeros((25, 2))  # harmonic k of Omega is harmonic 2k of Omega/2
    x0[0] = sync.harmonics[0]
    x0[3::4] = sync.harmonics[1::2]
    x0[4::4] = sync.harmonics[2::2]
    half = solve_hbm(system, half_exc, force, omega / 2, 12, 64, x0, tol=1e-12)
    assert half.success and half.nit <= 1
    np.testing.assert_allclose(half.harmonics, x0, atol=1e-11)
    # multipliers over 2T are the squares of those over T
    mu_t = floquet_hbm(system, force, [0, 1], sync.harmonics_nl, omega, 256).multipliers
    mu_2t = floquet_hbm(system, force, [0, 1], half.harmonics_nl, omega / 2, 512).multipliers
    np.testing.assert_allclose(np.sort_complex(mu_2t), np.sort_complex(mu_t**2), atol=1e-10)


def test_hbm_imports_no_physics_package():
    code = (
        "import sys, texstab.hbm; "
        "bad = [m for m in sys.modules if m.startswith(('texstab.film', 'texstab.rotor', "
        "'texstab.config', 'texstab.system'))]; print(bad); assert not bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("condense_linear", [True, False])
def test_parameter_derivative_matches_finite_differences(chain, condense_linear):
    system, exc, force = chain_problem(chain)
    rng = np.random.default_rng(11)
    n = system.n_dofs
    skew = rng.normal(size=(n, n))
    d_system = LinearSystem(0.1 * np.eye(n), skew - skew.T, 0.3 * (skew - skew.T) + np.eye(n))
    d_exc = Excitation(rng.normal(size=(5, n)))

    def problem_at(p):
        s = LinearSystem(
            system.M + p * d_system.M, system.C + p * d_system.C, system.K + p * d_system.K
        )
        e = Excitation(exc.truncated(2) + p * d_exc.harmonics)
        return build_problem(s, e, force, 0.9, 4, 20, nl_dofs=NL, condense_linear=condense_linear)

    base = problem_at(0.0)
    x = 0.3 * rng.normal(size=base.shape)
    h = 1e-6
    fd = (residual(x, problem_at(h)).value - residual(x, problem_at(-h)).value) / (2 * h)
    exact = linear_parameter_derivative(x, base, d_system, d_exc)
    np.testing.assert_allclose(exact, fd, atol=1e-7 * np.abs(fd).max())
