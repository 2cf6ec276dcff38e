"""A non-finite residual or reference norm is never a convergence (review issue 12, item 4).

``texstab solve --unbalance 1e160g*mm`` used to report "converged in 0 iterations":
the excitation's norm overflowed to inf, so ``inf <= tol * inf`` passed the test.
"""

import numpy as np

from texstab.hbm import CallableForce, CubicSprings, Excitation, LinearSystem, solve_hbm


def jeffcott_linear() -> LinearSystem:
    return LinearSystem(np.eye(2), 0.08 * np.eye(2), np.diag([1.0, 1.4]))


def test_overflowing_excitation_is_a_failure_not_a_convergence():
    # each entry is finite; the 2-norm of (1e160, 1e160) overflows (its square is 1e320)
    exc = Excitation.from_components(2, cos={1: np.array([1e160, 1e160])})
    res = solve_hbm(
        jeffcott_linear(), exc, CubicSprings.grounded([0.5, 0.5]), 1.0, 3, 16, x0=np.zeros((1, 2))
    )
    assert not res.success
    assert "non-finite residual norm" in res.message and "initial guess" in res.message
    assert res.nit == 0 and res.residual_norms.size == 0  # no NaN recorded


def test_trial_point_with_non_finite_norm_is_a_rejected_step():
    """A force that turns NaN away from the start: the line search must reject those
    steps (never accept them, never stop there as converged) and report the failure.
    A guard: NaN forces were already refused by the AFT; the test pins that no path
    through the line search records a non-finite norm."""
    exc = Excitation.from_components(2, cos={1: np.array([0.5, 0.2])})

    def poisoned(x, v):
        out = -0.3 * x**3
        return np.where(np.abs(x) > 1e-3, np.nan, out)

    res = solve_hbm(
        jeffcott_linear(), exc, CallableForce(poisoned, n_dofs=2), 1.0, 3, 16, x0=np.zeros((1, 2))
    )
    assert not res.success
    assert np.all(np.isfinite(res.residual_norms)) and np.all(np.isfinite(res.harmonics))
    assert np.abs(res.harmonics).max() <= 1e-3  # stayed where the force is finite
