"""Predicted starting sets of the film LCP (``ChainStarts``, ``kernels._chain_start``).

A start is only a start: the LCP from it must give the solution of a cold start (a full
film, no prediction) and of the reference lock-step LCP (``reference_solve_states``,
numpy, a factorisation per iteration) to 1e-12 of the largest entry, pressures, sets and
Jacobians, on both linear solvers, with predictions that are not exact (the LCP then
changes the set), from cached sets of a nearby orbit kept or replaced, and on a texture
resolved on the grid (not axisymmetric: the rotated prediction is only approximate).
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.deterministic import DeterministicTexture
from texstab.film.flow_factors import Texture
from texstab.film.reynolds import coefficients, reference_coefficients
from texstab.film.reynolds_lcp import reference_solve_states, solve_states
from texstab.film.sparse_cholesky import mesh_analysis, with_faces

R, L, C, MU, OM = 2.5e-3, 5e-3, 10e-6, 0.002, 2500.0
NT = 16
TEXTURES = {
    "smooth": Texture(),
    "transverse": Texture("transverse", 0.3),
    "resolved": Texture.deterministic(DeterministicTexture("sinusoid_transverse", 0.2, (4, 1))),
}


def close(a, b, rtol=1e-12) -> None:
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def bearing(kind: str) -> FilmBearing:
    return FilmBearing(R, L, C, MU, 1e5, 0.0, texture=TEXTURES[kind], n_theta=24, n_zeta=8)


def orbit(scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """An elliptic whirl about an offset centre with a conical part (Q, Qdot (NT, 4)):
    the film is not a rotated copy from sample to sample."""
    t = 2 * np.pi * np.arange(NT) / NT
    a, b = 4e-6 * scale, 2.5e-6 * scale
    Q = np.stack([1.5e-6 + a * np.cos(t), -1e-6 + b * np.sin(t), 1e-4 * np.cos(t),
                  5e-5 * np.sin(t)], 1)  # fmt: skip
    Qd = OM * np.stack([-a * np.sin(t), b * np.cos(t), -1e-4 * np.sin(t), 5e-5 * np.cos(t)], 1)
    return Q, Qd


def states(b: FilmBearing, Q, Qd, sign: float = 1.0):
    """Dimensionless states, kernel and reference coefficients of the samples."""
    e = Q * b.state_scale
    edot = Qd * (b.state_scale / OM)
    p_a = b.edge_pressure(OM)
    coef = coefficients(b.operator, b.texture, e, edot, sign, p_a, True)
    ref = reference_coefficients(b.operator, b.texture, e, edot, sign, p_a, True)
    return coef, ref


@pytest.fixture(params=["band", "sparse"])
def factor_of(request):
    """The kernel's linear solver for a bearing: band Cholesky (None) or the sparse
    nested-dissection Cholesky."""
    if request.param == "band":
        return lambda b: None
    return lambda b: with_faces(mesh_analysis(24, 8), b.operator.inner_a, b.operator.inner_b)


def cold(b: FilmBearing, coef, factor):
    full = np.ones((coef.diag.shape[0], b.operator.n), dtype=bool)
    return solve_states(b.operator, coef, full, b.tol, b.max_iter, factor=factor)


def same(got, want) -> None:
    assert got.converged.all()
    np.testing.assert_array_equal(got.active, want.active)
    close(got.p, want.p)
    close(got.d_de, want.d_de)
    close(got.d_dedot, want.d_dedot)


@pytest.mark.parametrize("kind", list(TEXTURES))
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_chained_starts_give_the_cold_solution(factor_of, kind, sign):
    b = bearing(kind)
    factor = factor_of(b)
    Q, Qd = orbit()
    coef, ref_coef = states(b, Q, Qd, sign)
    want = cold(b, coef, factor)
    ref = reference_solve_states(b.operator, ref_coef, np.ones_like(want.active), b.tol, 50)
    close(want.p, ref.p)
    np.testing.assert_array_equal(want.active, ref.active)
    warm = np.zeros(NT, dtype=bool)
    start = np.ones_like(want.active)
    chain = b._chain_starts(Q, warm, None)
    got = solve_states(b.operator, coef, start, b.tol, b.max_iter, factor=factor, chain=chain)
    same(got, want)
    # the predictions are close, not exact: some samples still change their sets
    assert got.iterations[1:].max() > 1
    assert got.iterations[1:].mean() < want.iterations[1:].mean()


@pytest.mark.parametrize("keep", [0.0, 0.07, np.inf])
def test_cached_starts_kept_or_replaced_give_the_cold_solution(factor_of, keep):
    b = bearing("transverse")
    factor = factor_of(b)
    Q0, Qd0 = orbit()
    Q, Qd = orbit(1.08)  # the next Newton iterate, say
    c0, _ = states(b, Q0, Qd0)
    prev = cold(b, c0, factor)
    coef, _ = states(b, Q, Qd)
    want = cold(b, coef, factor)
    chain = b._chain_starts(Q, np.ones(NT, dtype=bool), prev.p)._replace(keep=keep)
    got = solve_states(b.operator, coef, prev.active, b.tol, b.max_iter, factor=factor,
                       chain=chain)  # fmt: skip
    same(got, want)
    own = solve_states(b.operator, coef, prev.active, b.tol, b.max_iter, factor=factor)
    same(own, want)
    if keep == np.inf:  # every sample from its own cached set
        np.testing.assert_array_equal(got.iterations, own.iterations)
    else:
        assert not np.array_equal(got.iterations, own.iterations)
    assert (own.iterations > 1).any()  # the cached sets are not the final ones


def test_batch_with_cached_sets_and_pressures_equals_cold_solves():
    b = FilmBearing(R, L, C, MU, 1e5, 0.0, texture=TEXTURES["transverse"])
    Q0, Qd0 = orbit()
    Q, Qd = orbit(1.08)
    first = b.batch_full(Q0, Qd0, OM)
    second = b.batch_full(Q, Qd, OM, active=first.active, pressure=first.pressure)
    assert (second.iterations > 1).any()
    for i in range(NT):
        sol, Jq, Jd = b.linearised(Q[i], Qd[i], OM)
        np.testing.assert_array_equal(second.active[i], sol.active)
        close(second.pressure[i], sol.pressure[1:-1])
        close(second.force[i], sol.force)
        close(second.dF_dq[i], Jq)
        close(second.dF_dqdot[i], Jd)
    with pytest.raises(ValueError, match="pressure must have shape"):
        b.batch_full(Q, Qd, OM, active=first.active, pressure=first.pressure[:, :-1])
    with pytest.raises(ValueError, match="pass both or neither"):
        b.batch_full(Q, Qd, OM, pressure=first.pressure)


def test_chain_starts_must_match_the_states():
    b = bearing("smooth")
    Q, Qd = orbit()
    coef, _ = states(b, Q, Qd)
    act = np.ones((NT, b.operator.n), dtype=bool)
    chain = b._chain_starts(Q, np.zeros(NT, dtype=bool), None)
    bad = chain._replace(step=chain.step[:-1], warm=chain.warm[:-1])
    with pytest.raises(ValueError, match="chain starts do not match"):
        solve_states(b.operator, coef, act, b.tol, b.max_iter, chain=bad)


def test_chain_rotation_moves_each_node_by_the_journal_angle_step():
    """``rotation(s)`` moves every grid node by the change of the journal angle from sample
    s - 1 to s in whole columns (the shifts from sample 0 rounded, then differenced)."""
    b = bearing("smooth")
    mesh = b.mesh
    Q, _ = orbit()
    chain = b._chain_starts(Q, np.zeros(NT, dtype=bool), None)
    phi = np.arctan2(Q[:, 1], Q[:, 0])
    shift = np.rint((phi - phi[0]) / mesh.d_theta).astype(int)
    rows, cols = np.divmod(mesh.perm, mesh.n_theta)
    for s in range(NT):
        step = shift[s] - shift[s - 1] if s else 0
        want = mesh.pos[rows, (cols + step) % mesh.n_theta]
        np.testing.assert_array_equal(chain.rotation(s), want)
    assert len(set(np.diff(shift) % mesh.n_theta)) > 1  # the orbit is not a uniform whirl


def numpy_prediction(b: FilmBearing, coef, s, active, p, tol) -> np.ndarray:
    """The start of state ``s`` predicted from the solved state ``s - 1`` (step 0), in
    numpy: ``p + M(A)^-1 (f - H p)`` on its final set ``A`` (``M(A)`` of state ``s - 1``,
    a dense solve), then the active-set test on state ``s``."""
    import scipy.sparse as sp

    op = b.operator
    n = op.n

    def full(k):
        t = coef.t[k, op.inner]
        rows = np.r_[np.arange(n), op.inner_a, op.inner_b]
        cols = np.r_[np.arange(n), op.inner_b, op.inner_a]
        return sp.coo_matrix((np.r_[coef.diag[k], -t, -t], (rows, cols)), (n, n)).toarray()

    a = active[s - 1]
    h_old, h_new = full(s - 1), full(s)
    m = np.where(np.outer(a, a), h_old, 0.0) + np.diag(~a * 1.0)
    x0 = np.where(a, p[s - 1], 0.0)
    res = np.where(a, coef.rhs[s] - h_new @ x0, 0.0)
    x = np.where(a, x0 + np.linalg.solve(m, res), 0.0)
    thr = -tol * max(x.max(), np.finfo(float).tiny)
    slack = (h_new @ x - coef.rhs[s]) / coef.diag[s]
    return np.where(a, ~(x < thr), slack < thr)


@pytest.mark.parametrize("columns", [0, 1000])
def test_prediction_uses_the_final_set_of_the_state_before(factor_of, columns):
    """The stale step is ``M(A)^-1`` of the final set ``A`` of the state before, also when
    that state ended on a capacitance correction of its factor (``columns`` 1000; 0:
    refactorised): the kernel's chained start of state 1 needs as many LCP systems as a
    solve of state 1 alone from the set predicted in numpy (here that set is exact)."""
    b = bearing("transverse")
    factor = factor_of(b)
    Q, Qd = orbit()
    Q = np.stack([Q[3], 1.01 * Q[3]])  # same angle: step 0
    Qd = np.stack([Qd[3], 0.97 * Qd[3]])
    coef, _ = states(b, Q, Qd)
    want = cold(b, coef, factor)
    start = want.active.copy()
    flip = np.flatnonzero(want.active[0])[::40]  # state 0 from a set a few nodes off
    start[0, flip] = False
    chain = b._chain_starts(Q, np.array([True, False]), None)
    got = solve_states(b.operator, coef, start, b.tol, b.max_iter, columns, factor, chain)
    same(got, want)
    assert got.iterations[0] > 1
    assert got.factorisations[0] == (1 if columns else got.iterations[0])
    guess = numpy_prediction(b, coef, 1, want.active, want.p, b.tol)
    alone = solve_states(b.operator, coef, np.stack([want.active[0], guess]), b.tol,
                         b.max_iter, columns, factor)  # fmt: skip
    assert got.iterations[1] == alone.iterations[1]
    # here the prediction is exact though the set moves by a few nodes
    assert (want.active[0] != want.active[1]).sum() >= 3
    np.testing.assert_array_equal(guess, want.active[1])
    assert got.iterations[1] == 1


def test_batches_call_the_kernel_with_one_signature(monkeypatch):
    """A first batch (no cache: what the warm-up compiles) and a batch from cached sets
    and pressures call the compiled LCP with the same argument types: one compiled
    signature (a gather such as ``p[:, perm]`` is F-ordered; an F-ordered pressure cache
    made every study worker compile the kernel again)."""
    import numba

    from texstab.film import kernels

    seen = set()
    kernel = kernels.solve_lcp

    def spy(*args):
        seen.add(tuple(numba.typeof(a) for a in args))
        return kernel(*args)

    monkeypatch.setattr(kernels, "solve_lcp", spy)
    b = FilmBearing(R, L, C, MU, 1e5, 0.0, texture=TEXTURES["transverse"])
    Q0, Qd0 = orbit()
    first = b.batch_full(Q0, Qd0, OM)
    b.batch_full(1.05 * Q0, Qd0, OM, active=first.active, pressure=first.pressure)
    b.batch_full(np.zeros((NT, 4)), np.zeros((NT, 4)), OM)  # one state, solved once
    assert len(seen) == 1
