"""Craig-Bampton reduced Floquet multipliers converge to the full-model ones."""

import itertools

import numpy as np
import pytest

from texstab.hbm import CubicSprings, Excitation, craig_bampton, floquet_hbm, solve_hbm

N_DOFS, NL, W, NT = 30, np.array([6, 7]), 0.1, 128


@pytest.fixture(scope="module")
def orbit(chain):
    system = chain(N_DOFS, alpha=0.001, beta=0.05)
    force = CubicSprings(np.array([[1.0, -1.0], [0.0, 1.0]]), np.array([5.0, 2.0]))
    exc = Excitation.from_components(N_DOFS, cos={1: 0.002 * np.eye(N_DOFS)[20]})
    res = solve_hbm(system, exc, force, W, 5, 32, nl_dofs=NL)
    assert res.success
    # the orbit is nonlinear: the cubic springs create a 5 % third harmonic
    assert res.harmonics_nl[5:7].std() > 1e-3 * np.abs(res.harmonics_nl[1:3]).max()
    full = floquet_hbm(system, force, NL, res.harmonics_nl, W, NT)
    return system, force, res, full


def dominant_error(full, reduced, n=4):
    """Largest distance from each of the n dominant full multipliers to the reduced set."""
    return max(np.min(np.abs(reduced.multipliers - mu)) for mu in full.multipliers[:n])


def test_reduced_multipliers_converge_with_mode_count(orbit):
    system, force, res, full = orbit
    errors = {}
    for m in (4, 8, 16, N_DOFS - NL.size):
        cb = craig_bampton(system, NL, m)
        assert cb.system.n_dofs == NL.size + m
        red = floquet_hbm(cb.system, force, cb.positions(NL), res.harmonics_nl, W, NT)
        errors[m] = dominant_error(full, red)
        assert red.stable == full.stable
    values = list(errors.values())
    assert all(a > b for a, b in itertools.pairwise(values)), errors
    assert errors[16] < 2e-3  # measured 5.8e-4
    assert errors[N_DOFS - NL.size] < 1e-10  # square regular transformation: exact


def test_reduction_keeps_boundary_dofs_and_static_response(orbit):
    system = orbit[0]
    cb = craig_bampton(system, NL, 3)
    t = cb.transformation
    np.testing.assert_array_equal(t[NL][:, :2], np.eye(2))
    np.testing.assert_array_equal(t[NL][:, 2:], 0.0)
    np.testing.assert_array_equal(cb.positions([7, 6]), [1, 0])
    # a static load on the boundary DOFs is reproduced exactly by the constraint modes
    f = np.zeros(N_DOFS)
    f[NL] = [1.0, -0.5]
    q = np.linalg.solve(cb.system.K, t.T @ f)
    np.testing.assert_allclose(cb.expand(q), np.linalg.solve(system.K, f), atol=1e-12)
    assert np.all(np.diff(cb.frequencies) > 0)
