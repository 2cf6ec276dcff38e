"""The sparse LU of the mixed (JFO) matrix (texstab/film/sparse_lu.py) against scipy/numpy.

Matrices: the final mixed matrices of the steps of real periodic JFO films (the
elliptic orbit of tests/film/test_periodic.py: 15-45 % of the area ruptured, partitions
changing from step to step) at 48 x 12 and 48 x 24, on odd meshes and on one long in
zeta (the band ordered theta fastest). References
independent of the code under test: the dense matrix assembled by the numpy
``mixed_band`` (LAPACK band layout), ``numpy.linalg.solve`` and SuperLU's ``splu``,
LAPACK's ``dgbtrf`` (its pivots), the dense product ``L U``. Also the stability
argument of the module docstring, checked on the same matrices: with the ruptured
columns negated, an M-matrix pattern with column diagonal dominance; multipliers
``|l_ij| <= 1``; ``dgbtrf``'s partial pivoting chooses the diagonal. Then the JFO
kernels on the sparse LU against the band LU (the rule forced to the band).
"""

from __future__ import annotations

import contextlib
import functools

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.linalg import get_lapack_funcs
from scipy.sparse.linalg import splu

from texstab.film import FilmBearing, jfo, jfo_kernels, periodic_film
from texstab.film import sparse_lu as slu
from texstab.film.jfo import mixed_solve_again, solve_mixed
from texstab.film.reynolds import mixed_band

from .test_periodic import ELLIPSE, OM, orbit

_GBTRF = get_lapack_funcs(("gbtrf",), dtype=np.float64)[0]


@contextlib.contextmanager
def band_solver():
    """The JFO kernels on the band LU whatever the mesh."""
    saved = jfo.operator_factor
    jfo.operator_factor = lambda op: None
    try:
        yield
    finally:
        jfo.operator_factor = saved


def _bearing(n_theta: int, n_zeta: int) -> FilmBearing:
    return FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, n_theta=n_theta, n_zeta=n_zeta)


@functools.lru_cache(maxsize=8)
def _film(n_theta: int, n_zeta: int, nt: int = 8):
    """A periodic JFO film (steps with their final partitions), on the band LU."""
    b = _bearing(n_theta, n_zeta)
    Q, Qd, T = orbit(nt, **ELLIPSE)
    with band_solver():
        return b, periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False)


def _matrices(n_theta: int, n_zeta: int, nt: int = 8):
    """``(bearing, step, band matrix (3 kd + 1, n), dense matrix (n, n))`` of the steps
    of :func:`_film`."""
    b, pf = _film(n_theta, n_zeta, nt)
    op = b.operator
    out = []
    for st in pf.steps:
        storage = (op.volume / st.dtau * st.alpha[0]) * st.h
        out.append((b, st, *_dense(op, st.coef, st.solved.active, storage)))
    return out


def _dense(op, coef, act, storage) -> tuple[np.ndarray, np.ndarray]:
    """The mixed matrix of the partition ``act`` in LAPACK band storage (numpy
    ``mixed_band``) and dense (n, n)."""
    ab = mixed_band(op, coef, act, storage)
    kd = op.kd
    dense = np.zeros((op.n, op.n))
    for j in range(op.n):
        lo, hi = max(0, j - kd), min(op.n, j + kd + 1)
        dense[lo:hi, j] = ab[2 * kd + np.arange(lo, hi) - j, j]
    return ab, dense


def _factor(lu: slu.MixedLU, op, dense: np.ndarray) -> np.ndarray:
    """The sparse LU of ``dense`` (its entries scattered by the storage map)."""
    val = np.zeros(lu.size)
    val[lu.diag] = dense[np.arange(op.n), np.arange(op.n)]
    val[lu.ab] = dense[op.inner_a, op.inner_b]
    val[lu.ba] = dense[op.inner_b, op.inner_a]
    tol = slu.PIVOT_TOL * np.abs(np.diag(dense)).max()
    code = slu.factorise(val, lu.chol.arrays, lu.chol.nnz, np.empty(lu.chol.stack), tol)
    assert code == 0
    return val


MESHES = [(48, 12), (48, 24), (37, 9), (25, 14), (33, 19), (12, 25)]  # the last long in zeta


@pytest.mark.parametrize("mesh", MESHES)
def test_mixed_matrix_is_an_m_matrix_up_to_column_signs(mesh) -> None:
    """The module docstring's stability argument on real step matrices: with the
    ruptured columns negated, positive diagonal, non-positive off-diagonals, column
    diagonal dominance (strict at the edge rows and in every ruptured column), the
    pattern within the five-point one; LAPACK's partial pivoting picks the diagonal."""
    parts = set()
    for b, st, ab, dense in _matrices(*mesh):
        op, act = b.operator, st.solved.active
        parts.add(act.tobytes())
        assert 0 < (~act).sum() < op.n
        a = dense * np.where(act, 1.0, -1.0)[None, :]
        off = a - np.diag(np.diag(a))
        assert (np.diag(a) > 0).all() and (off <= 0).all()
        excess = np.diag(a) + off.sum(axis=0)  # diagonal minus the off-diagonal magnitudes
        scale = np.diag(a)
        assert (excess >= -1e-13 * scale).all()
        edge = (op.edge_low + op.edge_up) > 0
        assert (excess[~act] > 1e-6 * scale[~act]).all()
        assert (excess[act & edge] > 1e-6 * scale[act & edge]).all()
        pattern = np.zeros((op.n, op.n), dtype=bool)
        pattern[op.inner_a, op.inner_b] = pattern[op.inner_b, op.inner_a] = True
        pattern[np.arange(op.n), np.arange(op.n)] = True
        assert not (dense[~pattern] != 0).any()
        _, piv, info = _GBTRF(ab, op.kd, op.kd)
        assert info == 0 and np.array_equal(piv, np.arange(op.n))
    assert len(parts) >= 6  # several partitions


@pytest.mark.parametrize("mesh", MESHES)
def test_sparse_lu_factors_and_solves_equal_dense_ones(mesh) -> None:
    """``L U = P A P^T`` to round-off, multipliers ``|l_ij| <= 1`` (column diagonal
    dominance kept by the elimination), the pivots' signs those of the columns; solves
    (1 and many right-hand sides, transposed) against numpy's dense solve and SuperLU's."""
    lu = slu.mesh_lu(*mesh)
    rng = np.random.default_rng(3)
    worst = 0.0
    for b, st, _, dense in _matrices(*mesh)[::2]:
        op, act = b.operator, st.solved.active
        val = _factor(lu, op, dense)
        low, upp = slu.dense_factors(lu, val)
        perm = lu.chol.perm
        a_f = dense[np.ix_(perm, perm)]
        assert np.abs(low @ upp - a_f).max() <= 1e-13 * np.abs(a_f).max()
        assert np.abs(np.tril(low, -1)).max() <= 1.0 + 1e-12
        assert np.array_equal(np.sign(np.diag(upp)), np.where(act[perm], 1.0, -1.0))
        ref = splu(sp.csc_matrix(dense))
        for k in (1, 5, 35):
            rhs = rng.normal(size=(op.n, k))
            for transpose in (False, True):
                x = slu.solve(val, lu.chol.arrays, lu.chol.nnz, rhs, transpose)
                ex = np.linalg.solve(dense.T if transpose else dense, rhs)
                su = ref.solve(rhs, trans="T" if transpose else "N")
                worst = max(worst, *(np.abs(x - r).max() / np.abs(r).max() for r in (ex, su)))
        x1, work = np.empty(op.n), np.empty(op.n)
        b1 = rng.normal(size=op.n)
        slu.solve1(val, lu.chol.arrays, lu.chol.nnz, b1, x1, work)
        ex = np.linalg.solve(dense, b1)
        worst = max(worst, np.abs(x1 - ex).max() / np.abs(ex).max())
    assert worst < 1e-12


def test_sparse_lu_reports_a_singular_matrix() -> None:
    """A steady film (no storage) with a whole circumference ruptured: the ring's
    transport columns are dependent (each column sums to zero over the ring's rows,
    the only rows it touches), the matrix is singular; the LU reports the pivot and
    the kernel reports the failure (no silent fallback)."""
    b, st, _, _ = _matrices(48, 24)[0]
    op, mesh = b.operator, b.mesh
    grid = np.ones((mesh.n_zeta - 1, mesh.n_theta), dtype=bool)
    grid[5] = False
    act = mesh.to_vector(grid)
    _, dense = _dense(op, st.coef, act, 0.0)
    lu = slu.mesh_lu(48, 24)
    val = np.zeros(lu.size)
    val[lu.diag] = np.diag(dense)
    val[lu.ab] = dense[op.inner_a, op.inner_b]
    val[lu.ba] = dense[op.inner_b, op.inner_a]
    tol = slu.PIVOT_TOL * np.abs(np.diag(dense)).max()
    code = slu.factorise(val, lu.chol.arrays, lu.chol.nnz, np.empty(lu.chol.stack), tol)
    assert code > 0
    assert slu.operator_factor(op) is not None  # the kernel is on the sparse LU
    sol = solve_mixed(op, st.coef, st.coef.rhs[0], 0.0, act, 1)
    assert not sol.converged and "sparse LU failed" in sol.message


def test_mesh_rule() -> None:
    """The band below the crossover (48 x 12: ``kd`` 22), the sparse LU from it (48 x 24,
    96 x 24), as the film's Cholesky; the factors fit the band's buffers."""
    for mesh, sparse in (((48, 12), False), ((24, 6), False), ((48, 24), True), ((96, 24), True)):
        op = _bearing(*mesh).operator
        lu = slu.operator_factor(op)
        assert (lu is not None) == sparse
        if lu is not None:
            assert lu.size <= op.n * (3 * op.kd + 1)


def test_kernels_on_the_sparse_lu_equal_the_band_ones() -> None:
    """48 x 24 (the sparse LU): the active-set solve from a perturbed partition, the
    factor reuse (``factored``), the solves again (transposed, many right-hand sides)
    and the linear period equal the band LU's."""
    b, pf = _film(48, 24)
    op = b.operator
    rng = np.random.default_rng(7)
    for st in pf.steps[::3]:
        storage = (op.volume / st.dtau * st.alpha[0]) * st.h
        start = st.solved.active.copy()
        flip = rng.choice(op.n, 30, replace=False)
        start[flip] = ~start[flip]
        rhs = rng.normal(size=op.n) * 0.1 + st.coef.rhs[0]
        new = solve_mixed(op, st.coef, rhs, storage, start, 100)
        with band_solver():
            ref = solve_mixed(op, st.coef, rhs, storage, start, 100)
        assert new.iterations == ref.iterations and np.array_equal(new.active, ref.active)
        for a, r in ((new.p, ref.p), (new.r, ref.r)):
            assert np.abs(a - r).max() <= 1e-12 * max(np.abs(r).max(), 1e-300)
        again = solve_mixed(op, st.coef, rhs, storage, new.active, 100,
                            (new.lu.T.copy(), new.piv + 1), factored=True)  # fmt: skip
        assert again.iterations == 1 and np.array_equal(again.p, new.p)
        many = rng.normal(size=(op.n, 35))
        for transpose in (False, True):
            x = mixed_solve_again(op, new, many, transpose)
            with band_solver():
                xr = mixed_solve_again(op, ref, many, transpose)
            assert np.abs(x - xr).max() <= 1e-12 * np.abs(xr).max()
        one = mixed_solve_again(op, new, many[:, 0])
        ex = np.linalg.solve(_dense(op, st.coef, new.active, storage)[1], many[:, 0])
        assert one.shape == (op.n,) and np.abs(one - ex).max() <= 1e-12 * np.abs(ex).max()
        x1 = mixed_solve_again(op, new, many[:, :1], True)[:, 0]
        assert np.abs(x1 - x[:, 0]).max() <= 1e-12 * np.abs(x1).max()


def test_periodic_film_on_the_sparse_lu_equals_the_band_one() -> None:
    """The periodic JFO film with its dense-in-time Jacobian at 48 x 24 (marched
    periods, linear periods on the stacked factors, step maps' transposed solves):
    forces, Jacobians, partitions equal to the band LU's to 1e-10."""
    b = _bearing(48, 24)
    Q, Qd, T = orbit(16, **ELLIPSE)
    new = periodic_film(b, OM, T, Q, Qd, "jfo")
    with band_solver():
        ref = periodic_film(b, OM, T, Q, Qd, "jfo")
    assert np.array_equal(new.active, ref.active) and new.periods == ref.periods
    for name in ("force", "dF_dq", "dF_dqdot", "dF_dperiod", "content"):
        a, r = getattr(new, name), getattr(ref, name)
        assert np.abs(a - r).max() <= 1e-10 * np.abs(r).max(), name


def test_linear_period_refuses_factors_of_two_kinds() -> None:
    """A period whose step factors mix the sparse LU's and the band's is refused (the
    pivots record the kind), not solved with the wrong one."""
    op = _bearing(48, 24).operator
    nt, n = 2, op.n
    lu = np.zeros((nt, n, 3 * op.kd + 1))
    piv = np.ones((nt, n), dtype=np.int32)
    slu.mark(piv[0], slu.mesh_lu(48, 24))
    z = np.zeros((nt, n))
    with pytest.raises(ValueError, match="different kinds"):
        jfo_kernels.linear_period(op.kd, lu, piv, np.ones((nt, n), dtype=bool), z, z, z, z,
                                  1.0, 1.0, 0.0, z[0], z[0])  # fmt: skip
