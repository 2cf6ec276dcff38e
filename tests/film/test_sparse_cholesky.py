"""The sparse nested-dissection Cholesky (texstab/film/sparse_cholesky.py) against scipy.

Independent references: numpy's dense Cholesky of the permuted matrix (the Cholesky
factor is unique), ``numpy.linalg.solve`` and SuperLU's ``splu`` solves, on random
symmetric positive definite matrices with the film's pattern (the five-point stencil of
the cylinder grid, periodic in theta), on grids of several shapes: odd sizes, two rows
(``n_zeta`` = 3), one row (``n_zeta`` = 2) and grids long in zeta (the other band
ordering). The kernels on this factor against the reference LCP: tests/film/test_kernels.py.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from texstab.film import sparse_cholesky as spc
from texstab.film.bearing import FilmBearing
from texstab.film.mesh import FilmMesh
from texstab.film.reynolds import FaceOperator

SHAPES = [(4, 2), (5, 3), (7, 4), (13, 5), (24, 8), (31, 9), (48, 12), (8, 12), (6, 17)]


def film_matrix(n_theta: int, n_zeta: int, rng, cavitated: float = 0.0):
    """A random SPD matrix (n, n) with the film's pattern in band order, the restricted
    matrix of a random cavitated set (its nodes decoupled, 1 on the diagonal), and the
    factor storage holding its entries, for the mesh's sparse analysis."""
    op = FaceOperator.build(FilmMesh.build(n_theta, n_zeta), 0.25)
    sym = spc.with_faces(spc.mesh_analysis(n_theta, n_zeta), op.inner_a, op.inner_b)
    n = op.n
    t = rng.uniform(0.5, 2.0, op.inner.size)
    act = rng.random(n) >= cavitated
    keep = act[op.inner_a] & act[op.inner_b]
    off = np.where(keep, -t, 0.0)
    d = np.zeros(n)
    np.add.at(d, op.inner_a, t)
    np.add.at(d, op.inner_b, t)
    d = np.where(act, d + rng.uniform(0.05, 1.0, n), 1.0)  # diagonally dominant: SPD
    a = np.zeros((n, n))
    a[op.inner_a, op.inner_b] = off
    a[op.inner_b, op.inner_a] = off
    a[np.arange(n), np.arange(n)] = d
    val = np.zeros(sym.nnz)
    val[sym.arrays[spc._DIAG]] = d
    val[sym.arrays[spc._FACE]] = off
    return a, val, sym, act


def dense_factor(val, sym) -> np.ndarray:
    """The factor L (n, n) of the supernodal storage (factor order)."""
    sn, rptr, rows, vptr = (sym.arrays[k] for k in (spc._SN, spc._RPTR, spc._ROWS, spc._VPTR))
    low = np.zeros((sym.n, sym.n))
    for s in range(sym.ns):
        r = rows[rptr[s] : rptr[s + 1]]
        m = r.size
        for j in range(sn[s + 1] - sn[s]):
            col = val[vptr[s] + j * m : vptr[s] + (j + 1) * m]
            low[r[j:], sn[s] + j] = col[j:]
    return low


@pytest.mark.parametrize(("n_theta", "n_rows"), [(4, 1), (5, 2), (7, 3), (13, 4), (48, 11),
                                                 (9, 16), (3, 3)])  # fmt: skip
def test_nested_dissection_is_a_permutation(n_theta, n_rows):
    order = spc.nested_dissection(n_theta, n_rows)
    np.testing.assert_array_equal(np.sort(order), np.arange(n_theta * n_rows))


@pytest.mark.parametrize(("n_theta", "n_zeta"), SHAPES)
def test_analysis_is_a_permutation_and_covers_the_pattern(n_theta, n_zeta):
    sym = spc.mesh_analysis(n_theta, n_zeta)
    n = n_theta * (n_zeta - 1)
    assert sym.n == n
    np.testing.assert_array_equal(np.sort(sym.perm), np.arange(n))
    np.testing.assert_array_equal(sym.iperm[sym.perm], np.arange(n))
    sn = sym.arrays[spc._SN]
    assert sn[0] == 0 and sn[-1] == n and (np.diff(sn) > 0).all()


@pytest.mark.parametrize(("n_theta", "n_zeta"), SHAPES)
@pytest.mark.parametrize("cavitated", [0.0, 0.3])
def test_factor_equals_dense_cholesky(n_theta, n_zeta, cavitated):
    """L of the permuted matrix equals numpy's dense Cholesky factor (unique), also with
    a cavitated set's explicit zeros (whose rows and columns stay exactly zero)."""
    rng = np.random.default_rng(n_theta * 100 + n_zeta)
    a, val, sym, act = film_matrix(n_theta, n_zeta, rng, cavitated)
    assert spc.factorise(val, sym.arrays, np.empty(sym.stack)) == 0
    low = dense_factor(val, sym)
    p = sym.perm
    ref = np.linalg.cholesky(a[np.ix_(p, p)])
    np.testing.assert_allclose(low, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    dead = ~act[p]
    off = low - np.diag(np.diag(low))
    assert not off[dead].any() and not off[:, dead].any()


@pytest.mark.parametrize(("n_theta", "n_zeta"), SHAPES)
@pytest.mark.parametrize("k", [1, 3, 4, 5])
def test_solves_equal_scipy(n_theta, n_zeta, k):
    """forward + backward solve A x = b (k right-hand sides, one of them sparse; 4 and 5
    are unrolled) like SuperLU and numpy; forward alone like the triangular solve with
    numpy's factor."""
    rng = np.random.default_rng(7 + n_theta)
    a, val, sym, _ = film_matrix(n_theta, n_zeta, rng, 0.2)
    assert spc.factorise(val, sym.arrays, np.empty(sym.stack)) == 0
    n, p = sym.n, sym.perm
    b = rng.normal(size=(n, k))
    b[:, 0] = 0.0
    b[n // 2, 0] = 1.0  # a capacitance column: one nonzero
    x = np.ascontiguousarray(b[p])
    spc.forward(val, sym.arrays, x)
    low = np.linalg.cholesky(a[np.ix_(p, p)])
    y = np.linalg.solve(low, b[p])
    np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max())
    spc.backward(val, sym.arrays, x)
    got = np.empty_like(x)
    got[p] = x
    ref = splu(sp.csc_matrix(a)).solve(b)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(got, np.linalg.solve(a, b), rtol=0, atol=1e-12 * np.abs(ref).max())


def test_non_positive_pivot_is_reported():
    rng = np.random.default_rng(3)
    _, val, sym, _ = film_matrix(13, 5, rng)
    node = 17  # band position
    val[sym.arrays[spc._DIAG][node]] = -1.0
    code = spc.factorise(val, sym.arrays, np.empty(sym.stack))
    assert 1 <= code <= sym.n  # 1 + the factor row of the first failing pivot
    assert code - 1 <= sym.iperm[node]


def test_solver_is_chosen_by_mesh():
    """The band Cholesky below ``SPARSE_KD`` (the default 48 x 12 mesh included) and on
    grids long in zeta (one ring wide band: 32 x 64, 40 x 80, where the sparse factor
    measured 1.2-1.3 x slower), the sparse factor from it on the others, in every
    bearing built for such a mesh."""
    for (nt, nz), sparse in [((48, 12), False), ((200, 12), False), ((64, 16), False),
                             ((32, 64), False), ((40, 80), False), ((64, 17), True),
                             ((96, 24), True), ((48, 24), True), ((64, 64), True)]:  # fmt: skip
        mesh = FilmMesh.build(nt, nz)
        op = FaceOperator.build(mesh, 0.25)
        assert (spc.film_factor(mesh, op.inner_a, op.inner_b) is not None) == sparse, (nt, nz)
        if mesh.kd >= spc.SPARSE_KD:
            ratio = mesh.n_unknowns * mesh.kd**2 / spc.mesh_analysis(nt, nz).flops
            assert (ratio >= spc.SPARSE_FLOPS) == sparse
    b = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5)
    assert b.factor is None


def test_bearing_on_the_sparse_factor_equals_the_band_kernel():
    """A bearing whose mesh selects the sparse factor gives the band kernel's force and
    Jacobians (the same LCP iterates; round-off of a different elimination order)."""
    b = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, n_theta=64, n_zeta=17)
    assert b.factor is not None
    q = np.array([0.5e-5, -0.3e-5, 1e-4, -2e-4])
    qdot = np.array([0.01, -0.02, 0.1, 0.3])
    sparse = b.linearised(q, qdot, 2500.0)
    object.__setattr__(b, "factor", None)
    band = b.linearised(q, qdot, 2500.0)
    for name, x, y in zip(("pressure", "force", "dF/dq", "dF/dqdot"),
                          (sparse[0].pressure, sparse[0].force, *sparse[1:]),
                          (band[0].pressure, band[0].force, *band[1:]), strict=True):  # fmt: skip
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max(), err_msg=name)
    np.testing.assert_array_equal(sparse[0].active, band[0].active)
    assert sparse[0].iterations == band[0].iterations
