"""Exact condensation against the direct solution of the full linear system."""

import numpy as np
import pytest

from texstab.hbm import Excitation, LinearSystem, SingularDynamicStiffnessError, condense
from texstab.hbm.condensation import complex_to_real_blocks, dynamic_stiffness
from texstab.hbm.fourier import from_complex, to_complex


def random_system(n, rng):
    m = np.diag(rng.uniform(0.5, 2.0, n))
    a = rng.normal(size=(n, n))
    k = a @ a.T + n * np.eye(n) + 0.3 * (a - a.T)  # non-symmetric (circulatory part)
    c = 0.1 * np.eye(n) + 0.05 * (a - a.T)  # damping + gyroscopic-like skew part
    return LinearSystem(m, c, k)


def test_condensed_response_and_recovery_equal_full_linear_solution():
    rng = np.random.default_rng(0)
    n, nh, w = 7, 3, 0.8
    system = random_system(n, rng)
    exc = Excitation(rng.normal(size=(2 * nh + 1, n)))
    retained = np.array([5, 1])
    cond = condense(system, exc, retained, w, nh)
    # reduced linear problem S X_r = G, then recovery
    xr = np.linalg.solve(cond.linear_matrix(), cond.real_excitation().ravel()).reshape(-1, 2)
    full = cond.recover(xr)
    # reference: per-harmonic complex solve of D_k Z = F_k on all DOFs
    fz = to_complex(exc.harmonics)
    z = np.array([np.linalg.solve(dynamic_stiffness(system, k * w), fz[k]) for k in range(nh + 1)])
    np.testing.assert_allclose(full, from_complex(z), rtol=1e-11, atol=1e-12)


def test_real_block_layout_matches_time_domain_operator():
    rng = np.random.default_rng(1)
    system = random_system(3, rng)
    w, nh = 1.1, 2
    exc = Excitation(np.zeros((2 * nh + 1, 3)))
    cond = condense(system, exc, np.arange(3), w, nh)
    x = rng.normal(size=(2 * nh + 1, 3))
    # M x'' + C x' + K x by the nabla operator
    from texstab.hbm.fourier import nabla_matrix

    nab = nabla_matrix(nh) * w
    direct = nab @ nab @ x @ system.M.T + nab @ x @ system.C.T + x @ system.K.T
    np.testing.assert_allclose(
        (cond.linear_matrix() @ x.ravel()).reshape(x.shape), direct, atol=1e-12
    )
    np.testing.assert_allclose(complex_to_real_blocks(cond.stiffness), cond.linear_matrix(), atol=0)


def test_frequency_derivatives_match_finite_differences():
    rng = np.random.default_rng(2)
    system = random_system(6, rng)
    exc = Excitation(rng.normal(size=(5, 6)))
    w, h = 0.9, 1e-6
    c0 = condense(system, exc, [0, 3], w, 2)
    cp, cm = condense(system, exc, [0, 3], w + h, 2), condense(system, exc, [0, 3], w - h, 2)
    np.testing.assert_allclose(c0.stiffness_dw, (cp.stiffness - cm.stiffness) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(
        c0.excitation_dw, (cp.excitation - cm.excitation) / (2 * h), atol=1e-7
    )


def test_singular_linear_part_is_reported():
    # DOF 1 free (no stiffness to ground) once DOF 0 is clamped? Here DOF 1 is unattached.
    m = np.eye(2)
    k = np.array([[1.0, 0.0], [0.0, 0.0]])
    system = LinearSystem(m, np.zeros((2, 2)), k)
    exc = Excitation(np.zeros((3, 2)))
    with pytest.raises(SingularDynamicStiffnessError, match="harmonic 0"):
        condense(system, exc, [0], 1.0, 1)
    # undamped resonance of the clamped part at k w = 1 -> harmonic 1 singular
    k2 = np.array([[2.0, 0.0], [0.0, 1.0]])
    with pytest.raises(SingularDynamicStiffnessError, match="harmonic 1"):
        condense(LinearSystem(m, np.zeros((2, 2)), k2), exc, [0], 1.0, 1)


def test_operator_reused_across_excitations_is_exact():
    """The excitation-independent part is computed once per content of the matrices
    (``_condensed_operator``): a second excitation on the same system (a cache hit) gives
    what a fresh condensation gives, and both the full linear solution (per-harmonic
    complex solve on all DOFs); a changed matrix is a new operator."""
    import texstab.hbm.condensation as condensation

    rng = np.random.default_rng(5)
    n, nh, w = 8, 3, 0.7
    system = random_system(n, rng)
    retained = np.array([2, 6, 7])
    condense(system, Excitation(rng.normal(size=(2 * nh + 1, n))), retained, w, nh)
    exc = Excitation(rng.normal(size=(2 * nh + 1, n)))
    hit = condense(system, exc, retained, w, nh)
    condensation._OPERATORS.clear()
    fresh = condense(system, exc, retained, w, nh)
    for name in ("stiffness", "stiffness_dw", "excitation", "excitation_dw", "recovery_matrix",
                 "recovery_offset", "left_factor"):  # fmt: skip
        np.testing.assert_array_equal(getattr(hit, name), getattr(fresh, name), name)
    xr = np.linalg.solve(hit.linear_matrix(), hit.real_excitation().ravel()).reshape(-1, 3)
    fz = to_complex(exc.harmonics)
    z = np.array([np.linalg.solve(dynamic_stiffness(system, k * w), fz[k]) for k in range(nh + 1)])
    np.testing.assert_allclose(hit.recover(xr), from_complex(z), rtol=1e-11, atol=1e-12)
    stiffer = LinearSystem(system.M, system.C, system.K + 0.5 * np.eye(n))
    other = condense(stiffer, exc, retained, w, nh)
    assert not np.allclose(other.stiffness, hit.stiffness)
    assert len(condensation._OPERATORS) == 2
