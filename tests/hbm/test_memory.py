"""Forces with memory in the harmonic balance and the Floquet analysis (texstab.hbm.memory).

Independent references:

* the dense time-coupled Jacobian and the explicit frequency derivative against
  central finite differences of the periodic evaluation;
* the harmonic response of the backward-Euler lag against the closed-form transfer
  function of its discrete recursion (exact) and of the continuous lag (first order);
* the HBM of a linear oscillator with a lag force against the closed-form complex
  amplitude of the continuous system;
* the hybrid monodromy without memory against the exponential midpoint product of
  texstab.hbm.floquet, and with memory against the exact multipliers of the
  continuous augmented linear system ``[x, x', y]``, converging at first order.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from texstab.hbm.floquet import monodromy_exponential
from texstab.hbm.fourier import FourierBasis
from texstab.hbm.memory import (
    HybridMonodromy,
    LinearLag,
    StepLinearization,
    aft_memory,
    floquet_memory,
    harmonic_directions,
    monodromy_memory,
    sample_directions,
)
from texstab.hbm.solver import solve_hbm
from texstab.hbm.system import Excitation, LinearSystem
from texstab.testing import record_validation

# one-DOF oscillator with a lagged restoring force f = c y, y' = -a y + b x
M, C, K = 1.0, 0.4, 25.0
A, B, CC = 3.0, 2.0, -6.0


def _lag(n: int = 1) -> LinearLag:
    if n == 1:
        return LinearLag(a=[A], b=[[B]], c=[[CC]])
    rng = np.random.default_rng(3)
    return LinearLag(a=rng.uniform(1, 4, n), b=rng.normal(size=(n, n)), c=rng.normal(size=(n, n)))


def test_dense_jacobian_and_frequency_derivative_match_finite_differences():
    lag = _lag(2)
    rng = np.random.default_rng(0)
    nt, w = 12, 3.7
    x, v = rng.normal(size=(nt, 2)), rng.normal(size=(nt, 2))
    out = lag.evaluate_periodic(x, v, w, sample_directions(nt, 2))
    dfdx = out.dfdd[:, :, : nt * 2].reshape(nt, 2, nt, 2)
    assert np.all(out.dfdd[:, :, nt * 2 :] == 0.0)  # no dependence on v
    h = 1e-6
    fd = np.empty_like(dfdx)
    for k in range(nt):
        for b in range(2):
            dx = np.zeros_like(x)
            dx[k, b] = h
            plus = lag.evaluate_periodic(x + dx, v, w).force
            minus = lag.evaluate_periodic(x - dx, v, w).force
            fd[:, :, k, b] = (plus - minus) / (2 * h)
    err_x = np.max(np.abs(fd - dfdx)) / np.max(np.abs(dfdx))
    fd_w = (lag.evaluate_periodic(x, v, w + h).force - lag.evaluate_periodic(x, v, w - h).force) / (
        2 * h
    )
    err_w = np.max(np.abs(fd_w - out.dfdw)) / np.max(np.abs(out.dfdw))
    assert err_x < 1e-8 and err_w < 1e-7
    # memory: the force at one sample depends on earlier samples
    assert np.abs(dfdx[5, :, 2, :]).max() > 1e-3 * np.abs(dfdx[5, :, 5, :]).max()


def test_harmonic_directions_are_the_harmonic_motions():
    """Each harmonic direction, synthesised, is the motion of a unit harmonic: its
    displacement samples and (exactly) their time derivative; the last one is dv/dw."""
    basis = FourierBasis(2, 8)
    w = 1.7
    harm = np.random.default_rng(1).normal(size=(5, 2))
    dx, dv = harmonic_directions(basis, harm, w)
    assert dx.shape == dv.shape == (8, 2, 11)
    for g in range(5):
        for b in range(2):
            unit = np.zeros((5, 2))
            unit[g, b] = 1.0
            np.testing.assert_allclose(dx[:, :, 2 * g + b], basis.to_time(unit), atol=1e-14)
            np.testing.assert_allclose(
                dv[:, :, 2 * g + b], basis.to_time_derivative(unit, w), atol=1e-13
            )
    np.testing.assert_allclose(dx[:, :, -1], 0.0)
    np.testing.assert_allclose(dv[:, :, -1], basis.to_time_derivative(harm, 1.0), atol=1e-13)


def test_lag_harmonic_response_is_the_discrete_transfer_function():
    lag = _lag()
    w = 2.0
    errors = []
    for nt in (16, 64, 256):
        basis = FourierBasis(1, nt)
        harm = np.zeros((3, 1))
        harm[1, 0] = 1.0  # x = cos(w t)
        res = aft_memory(basis, harm, w, lag)
        f_complex = res.force[1, 0] - 1j * res.force[2, 0]  # f = Re(F e^{i w t})
        dt = 2 * np.pi / (w * nt)
        d = 1 / (1 + A * dt)
        discrete = CC * d * dt * B / (1 - d * np.exp(-1j * w * dt))
        assert f_complex == pytest.approx(discrete, rel=1e-12)
        errors.append(abs(f_complex - CC * B / (A + 1j * w)) / abs(CC * B / (A + 1j * w)))
    order = np.log2(errors[0] / errors[1]) / 2, np.log2(errors[1] / errors[2]) / 2
    assert 0.9 < order[0] < 1.1 and 0.9 < order[1] < 1.1


@pytest.mark.parametrize("condense", [True, False])
def test_hbm_with_a_lag_force_matches_the_closed_form_response(condense):
    """Two DOFs (the lag acts on the second); HBM with the dense AFT Jacobian."""
    system = LinearSystem(
        M=np.diag([1.0, M]),
        C=np.array([[0.3, -0.1], [-0.1, C + 0.1]]),
        K=np.array([[40.0, -15.0], [-15.0, K + 15.0]]),
    )
    w, force_amp = 4.0, 1.5
    exc = Excitation.from_components(2, cos={1: np.array([force_amp, 0.0])})
    errs = []
    for nt in (64, 256):
        res = solve_hbm(system, exc, _lag(), w, 1, nt, nl_dofs=np.array([1]),
                        condense_linear=condense, tol=1e-12)
        assert res.success, res.message
        z = system.K - w**2 * system.M + 1j * w * system.C
        z[1, 1] -= CC * B / (A + 1j * w)
        exact = np.linalg.solve(z, np.array([force_amp, 0.0]))
        got = res.harmonics[1] - 1j * res.harmonics[2]
        errs.append(np.max(np.abs(got - exact)) / np.max(np.abs(exact)))
    assert errs[1] < errs[0] / 3.5  # first order in the step
    assert errs[1] < 5e-3
    print(f"lag response error {errs}")
    record_validation(errs[1])


def test_hybrid_monodromy_without_memory_is_the_exponential_product():
    rng = np.random.default_rng(1)
    system = LinearSystem(M=np.diag([1.0, 2.0]), C=0.1 * np.eye(2), K=np.diag([10.0, 30.0]))
    nt = 10
    fx = rng.normal(size=(nt, 1, 1))
    fv = rng.normal(size=(nt, 1, 1)) * 0.1
    none = np.zeros((nt, 1, 0))
    steps = StepLinearization(fx=fx, fv=fv, fy=none, yx=np.zeros((nt, 0, 1)),
                              yv=np.zeros((nt, 0, 1)), yy=np.zeros((nt, 0, 0)))
    phi = monodromy_memory(system, np.array([1]), steps, 1.3)
    ref = monodromy_exponential(system, np.array([1]), fx, fv, 1.3)
    assert np.max(np.abs(phi - ref)) < 1e-12 * np.max(np.abs(ref))


def test_hybrid_multipliers_converge_to_the_continuous_augmented_system():
    """Oscillator + lag: state [x, x', y] with y' = -a y + b x, m x'' = -c x' - k x + cc y."""
    system = LinearSystem(M=np.array([[M]]), C=np.array([[C]]), K=np.array([[K]]))
    w = 3.0
    aug = np.array([[0.0, 1.0, 0.0], [-K / M, -C / M, CC / M], [B, 0.0, -A]])
    exact = np.sort_complex(np.linalg.eigvals(sla.expm(aug * 2 * np.pi / w)))
    harm = np.zeros((3, 1))  # a linear force: the orbit does not matter
    errs = []
    for nt in (32, 128, 512):
        res = floquet_memory(system, _lag(), np.array([0]), harm, w, nt)
        assert res.monodromy.shape == (3, 3)
        mu = np.sort_complex(res.multipliers)
        errs.append(np.max(np.abs(mu - exact)))
    order = np.log2(errs[0] / errs[1]) / 2, np.log2(errs[1] / errs[2]) / 2
    assert 0.8 < order[0] < 1.2 and 0.8 < order[1] < 1.2
    assert errs[-1] < 1e-2
    print(f"multiplier errors {errs}")
    record_validation(errs[-1])


def test_arnoldi_on_the_matrix_free_map_finds_the_dominant_multipliers():
    """A 2-DOF structure with a 150-state memory: ARPACK on the action equals the dense."""
    rng = np.random.default_rng(7)
    system = LinearSystem(M=np.diag([1.0, 1.5]), C=0.2 * np.eye(2),
                          K=np.array([[30.0, -5.0], [-5.0, 20.0]]))
    nt, m, n = 16, 150, 2
    decay = rng.uniform(0.2, 0.9, m)  # a contracting memory, like transported film content
    steps = StepLinearization(
        fx=np.broadcast_to(-np.eye(n) * 3.0, (nt, n, n)).copy(),
        fv=np.zeros((nt, n, n)),
        fy=rng.normal(size=(nt, n, m)) * 0.3,
        yx=rng.normal(size=(nt, m, n)),
        yv=np.zeros((nt, m, n)),
        yy=np.broadcast_to(np.diag(decay), (nt, m, m)).copy(),
    )
    hybrid = HybridMonodromy(system, np.array([0, 1]), steps, 1.1)
    dense = hybrid.multipliers()
    few = hybrid.multipliers(6)
    assert abs(abs(dense[5]) - abs(dense[6])) > 1e-6  # no pair split at the cut
    assert np.sort_complex(few) == pytest.approx(np.sort_complex(dense[:6]), rel=1e-9)
