"""Sparse LU without pivoting of the mixed (JFO) film matrix on the nested-dissection
analysis of the sparse Cholesky, compiled by numba.

The mixed matrix of one state (:func:`texstab.film.reynolds.mixed_band`,
``H p - (D + diag(c)) r = rhs``) has the five-point pattern of the Reynolds film matrix
(structurally symmetric): a pressurised column is the column of ``H`` (diagonal
``sum_f T_f``, ``-T_f`` in the rows of the neighbours across the inner faces ``f``), a
ruptured column is a transport column (diagonal ``-(|B| + c)``, ``+|B|`` in the row of
the downstream neighbour), and a coupling is zero in one direction only where one of its
two nodes is ruptured. So the symbolic analysis of :mod:`~texstab.film.sparse_cholesky`
(:func:`~texstab.film.sparse_cholesky.mesh_analysis`: ordering, elimination tree,
supernodes, extend-add maps) is that of its LU: ``L`` has the pattern of the Cholesky
factor and ``U`` its transpose.

**Why no pivoting** (checked on the matrices of real JFO steps by
tests/film/test_sparse_lu.py). Let ``S`` be the diagonal matrix with ``-1`` on the
ruptured nodes, ``+1`` on the pressurised ones. Every column of ``M S`` has a positive
diagonal and non-positive off-diagonals, and its diagonal is at least the sum of the
off-diagonal magnitudes: a pressurised column's excess is the transmissibility of its
edge faces (positive on the rows next to the Dirichlet edges ``zeta = 0, 1``, zero
elsewhere), a ruptured column's is the storage ``c = alpha_0 h0 dtheta dzeta / dtau``
(positive in every time step; zero for a steady film). So ``(M S)^T`` is a Z-matrix,
weakly diagonally dominant by rows, and every row of it reaches a strictly dominant one
through its nonzeros (a pressurised column couples to all its neighbours, the grid is
connected to the edges, and with storage every ruptured column is strict): a weakly
chained diagonally dominant Z-matrix, hence a nonsingular M-matrix, and so is ``M S``.
Any symmetric permutation ``P M S P^T`` (the nested-dissection order) keeps all of
this. Gaussian elimination of a column diagonally dominant matrix keeps every Schur
complement column diagonally dominant (Wilkinson), so it needs no pivoting: the
multipliers are ``|l_ij| <= 1``, the growth factor at most 2, and partial pivoting
would choose the diagonal anyway (LAPACK's ``dgbtrf`` on these matrices returns the
identity permutation; a tie ``|l_ij| = 1`` goes to the first entry, the diagonal). The
LU of ``M`` itself is that of ``M S`` with the columns of ``U`` multiplied by ``S``:
``M = L (U' S)``, the same ``L`` and the same stability. A steady film (``c = 0``)
keeps the M-matrix property except for a ruptured ring (a whole circumference ruptured
and closed on itself), whose matrix is singular: that pivot (exactly or nearly zero) is
reported, never passed on.

Storage (:class:`MixedLU`, ``2 nnz`` doubles, ``nnz`` of the Cholesky analysis): the
first ``nnz`` hold ``L`` (unit diagonal implied) in the Cholesky's supernodal layout
with ``U``'s diagonal on its diagonal (and ``U11`` of a large front in the otherwise
unused upper triangle of its diagonal block); the second ``nnz`` hold ``U^T`` in the
same layout (its diagonal included), so entry ``(i, j)``, ``i > j`` in factor order, of
``A`` is at ``lo[k]`` and entry ``(j, i)`` at ``up[k]`` for the same ``k``. Solves:
``A x = b`` is :func:`forward` on ``L`` (unit) then :func:`backward` on ``U^T``,
``A^T x = b`` :func:`forward` on ``U^T`` then :func:`backward` on ``L`` (unit).

Numeric factorisation (:func:`factorise`): multifrontal on the Cholesky's supernodes in
postorder, fronts unsymmetric (the children's full update matrices extended-added with
the Cholesky's relative indices, on its stack of ``mu^2`` blocks): a front with a large
pivot block (:data:`BLOCKED` columns) gathered into a dense array and factorised by
panels (:data:`PANEL` columns in a compiled loop, then BLAS ``dtrsm`` and ``dgemm``),
another large front (:data:`BLAS_BLOCK`) by a compiled LU of its pivot block, then
``dtrsm`` for ``L21`` and ``U12`` and ``dgemm`` for the update, small ones in compiled
loops. A zero or tiny pivot (:data:`PIVOT_TOL`) stops it with its row (no pivoting
to fall back on, and none is needed: above). Solves with many right-hand sides
(:data:`BLAS_RHS`) use ``dtrsm``/``dgemm`` on the large supernodes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from texstab.film.lapack import external
from texstab.film.mesh import FilmMesh
from texstab.film.reynolds import FaceOperator
from texstab.film.sparse_cholesky import (
    _CPTR,
    _DIAG,
    _KIDS,
    _PERM,
    _REL,
    _ROWS,
    _RPTR,
    _SN,
    _UOFF,
    _UWORK,
    _VPTR,
    SPARSE_KD,
    SparseCholesky,
    entry_index,
    mesh_analysis,
)

_DTRSM = external("dtrsm", 11, "blas")  # side, uplo, transa, diag, m, n, alpha, a, lda, b, ldb
_DGEMM = external("dgemm", 13, "blas")  # ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc

#: fronts with at least this many entries in their L21 block go to BLAS
BLAS_BLOCK = 128
#: solves with at least this many right-hand sides use BLAS on the large supernodes
BLAS_RHS = 8
#: fronts with at least this many pivot columns are factorised blocked (:data:`PANEL`)
BLOCKED = 32
#: columns of a panel of the blocked LU of a large front
PANEL = 8
#: a pivot of magnitude at most this multiple of the largest diagonal entry is an error
PIVOT_TOL = 1e-13


@dataclass(frozen=True, eq=False)
class MixedLU:
    """The sparse LU's analysis of the mixed matrices of one mesh.

    ``chol``: the Cholesky analysis (:func:`~texstab.film.sparse_cholesky.mesh_analysis`)
    of the ``n_theta x n_zeta`` mesh;
    ``diag`` (n,), ``ab``, ``ba`` (Fi,): the index in the ``2 nnz`` storage of the
    diagonal and of the entries (row ``inner_a``, column ``inner_b``) and (row
    ``inner_b``, column ``inner_a``) of the inner faces (band positions; the same roles
    as ``FaceOperator.gb_diag``, ``gb_ab``, ``gb_ba`` in the band). Read-only."""

    chol: SparseCholesky
    diag: NDArray[np.intp]
    ab: NDArray[np.intp]
    ba: NDArray[np.intp]
    n_theta: int
    n_zeta: int

    @property
    def indices(self) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
        """``(diag, ab, ba)``."""
        return self.diag, self.ab, self.ba

    @property
    def size(self) -> int:
        """Doubles of the factor storage (``2 nnz``)."""
        return 2 * self.chol.nnz


def analyse(chol: SparseCholesky, inner_a: NDArray[np.intp], inner_b: NDArray[np.intp],
            n_theta: int, n_zeta: int) -> MixedLU:  # fmt: skip
    """The LU storage map of the mixed matrix on the Cholesky analysis ``chol`` of its
    pattern (the ``n_theta x n_zeta`` mesh), with the inner faces ``inner_a``,
    ``inner_b`` (band positions, (Fi,))."""
    k = entry_index(chol, inner_a, inner_b)
    a_below = chol.iperm[inner_a] > chol.iperm[inner_b]  # (a, b) in the lower triangle
    nnz = chol.nnz
    ab = np.where(a_below, k, k + nnz)
    ba = np.where(a_below, k + nnz, k)
    diag = chol.arrays[_DIAG].copy()
    for v in (diag, ab, ba):
        v.setflags(write=False)
    return MixedLU(chol, diag, ab, ba, n_theta, n_zeta)


@functools.lru_cache(maxsize=8)
def mesh_lu(n_theta: int, n_zeta: int) -> MixedLU:
    """:func:`analyse` for the ``n_theta x n_zeta`` :class:`~texstab.film.mesh.FilmMesh`
    (its inner faces as :class:`~texstab.film.reynolds.FaceOperator` numbers them).
    Cached per mesh."""
    op = FaceOperator.build(FilmMesh.build(n_theta, n_zeta), 1.0)
    return analyse(mesh_analysis(n_theta, n_zeta), op.inner_a, op.inner_b, n_theta, n_zeta)


#: the mixed LU's rule: sparse from this half bandwidth on (and with at least this many
#: times fewer flops than the band, as ``SPARSE_FLOPS`` for the Cholesky)
MIXED_KD = SPARSE_KD
MIXED_FLOPS = 1.7


@functools.lru_cache(maxsize=16)
def mixed_factor(n_theta: int, n_zeta: int) -> MixedLU | None:
    """The JFO kernels' linear solver on the ``n_theta x n_zeta`` mesh: None (the band
    LU, LAPACK ``dgbtrf``) when its half bandwidth ``kd < MIXED_KD`` or the band
    Cholesky's ``n kd^2`` flops are fewer than ``MIXED_FLOPS`` times the sparse factor's,
    else :func:`mesh_lu` (whose ``2 nnz`` doubles fit the band's ``n (3 kd + 1)``, the
    buffers the factors are kept in)."""
    mesh = FilmMesh.build(n_theta, n_zeta)
    n, kd = mesh.n_unknowns, mesh.kd
    if kd < MIXED_KD:
        return None
    lu = mesh_lu(n_theta, n_zeta)
    if n * kd**2 < MIXED_FLOPS * lu.chol.flops or lu.size > n * (3 * kd + 1):
        return None
    return lu


def operator_factor(op: FaceOperator) -> MixedLU | None:
    """:func:`mixed_factor` of the mesh of ``op``."""
    n_theta = op.edge_faces.shape[1]
    return mixed_factor(n_theta, op.n // n_theta + 1)


#: the first pivot of sparse factors (LAPACK's, 1-based, are >= 1)
SPARSE_MARK = 0


def mark(piv: NDArray[np.int32], lu: MixedLU) -> None:
    """Record in the pivot buffer ``piv`` (n,) (1-based) that its factors are the sparse
    LU ``lu``'s: ``[SPARSE_MARK, n_theta, n_zeta]`` (the buffers of a period's steps
    carry no mesh otherwise; ``linear_period`` and the solves read it back,
    :func:`stored_factor`)."""
    piv[:3] = (SPARSE_MARK, lu.n_theta, lu.n_zeta)


def stored_factor(piv: NDArray[np.int32]) -> MixedLU | None:
    """The sparse LU whose factors the buffers with the pivots ``piv`` (n,) (1-based)
    hold (:func:`mark`), or None: LAPACK's band factors."""
    if piv[0] != SPARSE_MARK:
        return None
    return mesh_lu(int(piv[1]), int(piv[2]))


@njit(cache=True)
def _scratch():
    """int32 scratch for the BLAS arguments: [0:7] sizes, then the characters [7] 'L',
    [8] 'N', [9] 'T', [10] (unused), [11] 'R', [12] 'U'."""
    work = np.zeros(13, dtype=np.int32)
    work[7] = ord("L")
    work[8] = ord("N")
    work[9] = ord("T")
    work[11] = ord("R")
    work[12] = ord("U")
    return work


@njit(cache=True)
def factorise(val, sym, nnz, stack, tol):
    """Multifrontal LU without pivoting, in place on ``val`` (``2 nnz``: the matrix's
    entries at their storage positions, :class:`MixedLU`, zeros elsewhere); ``sym``:
    ``SparseCholesky.arrays``; ``stack`` (``SparseCholesky.stack``,) workspace; ``tol``:
    the smallest acceptable pivot magnitude. Returns 0, or 1 + the factor row of the
    first pivot of magnitude ``<= tol`` (or not finite)."""
    sn, rptr, vptr, cptr, kids, rel, uoff, uwork = (
        sym[_SN], sym[_RPTR], sym[_VPTR], sym[_CPTR], sym[_KIDS], sym[_REL], sym[_UOFF],
        sym[_UWORK],
    )  # fmt: skip
    lo = val[:nnz]
    up = val[nnz : 2 * nnz]
    ns = sn.size - 1
    ints = _scratch()
    reals = np.array([-1.0, 1.0])
    mmax = 0
    for s in range(ns):
        mmax = max(mmax, rptr[s + 1] - rptr[s])
    front = np.empty(mmax * mmax)
    for s in range(ns):
        cs = sn[s + 1] - sn[s]
        m = rptr[s + 1] - rptr[s]
        mu = m - cs
        blk = vptr[s]
        ub = uwork[s]
        for q in range(mu * mu):
            stack[ub + q] = 0.0
        for kq in range(cptr[s], cptr[s + 1]):  # extend-add the children's full updates
            c = kids[kq]
            mc = rptr[c + 1] - rptr[c] - (sn[c + 1] - sn[c])
            uc = uoff[c]
            r0 = rptr[c] - sn[c]
            npiv = 0  # the child's update rows in the parent's pivot columns (ascending)
            while npiv < mc and rel[r0 + npiv] < cs:
                npiv += 1
            for jj in range(mc):
                pj = rel[r0 + jj]
                src = uc + jj * mc
                if jj < npiv:  # a pivot column of the parent: U^T above, L below
                    for ii in range(jj):
                        up[blk + rel[r0 + ii] * m + pj] += stack[src + ii]
                    dst = blk + pj * m
                    for ii in range(jj, mc):
                        lo[dst + rel[r0 + ii]] += stack[src + ii]
                else:
                    for ii in range(npiv):
                        up[blk + rel[r0 + ii] * m + pj] += stack[src + ii]
                    dst = ub + (pj - cs) * mu - cs
                    for ii in range(npiv, mc):
                        stack[dst + rel[r0 + ii]] += stack[src + ii]
        if cs >= BLOCKED:  # a large pivot block: blocked, by BLAS
            code = _blocked_front(lo, up, blk, m, cs, stack, ub, mu, front, ints, reals, tol)
            if code != 0:
                return sn[s] + code
        else:
            big = cs * mu >= BLAS_BLOCK
            rows = cs if big else m  # the compiled loop's rows: the pivot block if BLAS
            for j in range(cs):
                cj = blk + j * m
                d = lo[cj + j]
                if not abs(d) > tol:
                    return sn[s] + j + 1
                up[cj + j] = d
                inv = 1.0 / d
                for i in range(j + 1, rows):
                    lo[cj + i] *= inv
                for jj in range(j + 1, cs):
                    c2 = blk + jj * m
                    u = up[cj + jj]  # U[j, jj]
                    if u != 0.0:
                        for i in range(jj, rows):
                            lo[c2 + i] -= lo[cj + i] * u
                    el = lo[cj + jj]  # L[jj, j]
                    if el != 0.0:
                        for i in range(jj + 1, rows):
                            up[c2 + i] -= el * up[cj + i]
            if big:
                _blas_front(lo, up, blk, m, cs, stack, ub, mu, ints, reals)
            else:
                for jj in range(mu):  # the update matrix, one column at a time
                    dst = ub + jj * mu
                    for j in range(cs):
                        cj = blk + j * m + cs
                        u = up[cj + jj]
                        if u != 0.0:
                            for i in range(mu):
                                stack[dst + i] -= lo[cj + i] * u
        src, dst = uwork[s], uoff[s]
        if src != dst:
            for q in range(mu * mu):
                stack[dst + q] = stack[src + q]
    return 0


@njit(cache=True)
def _blas_front(lo, up, blk, m, cs, stack, ub, mu, ints, reals):
    """The off-diagonal blocks and the update of a front whose pivot block is factorised
    (``L11`` below its diagonal in ``lo``, ``U11^T`` in ``up``): ``L21 = A21 U11^-1``
    and ``U12^T = A12^T L11^-T`` by ``dtrsm``, ``S -= L21 U12`` by ``dgemm`` on
    ``stack[ub:]`` (mu x mu)."""
    for j in range(cs):  # U11 into the unused upper triangle of lo's pivot block
        for jj in range(j + 1, cs):
            lo[blk + jj * m + j] = up[blk + j * m + jj]
    if mu == 0:
        return
    ints[0] = cs
    ints[1] = m
    ints[2] = mu
    a = lo[blk:]
    b = lo[blk + cs :]
    # side R, uplo U, trans N, diag N: L21 := A21 U11^-1
    _DTRSM(ints[11:].ctypes, ints[12:].ctypes, ints[8:].ctypes, ints[8:].ctypes,
           ints[2:].ctypes, ints[0:].ctypes, reals[1:].ctypes, a.ctypes, ints[1:].ctypes,
           b.ctypes, ints[1:].ctypes)  # fmt: skip
    bu = up[blk + cs :]
    # side R, uplo L, trans T, diag U: U12^T := A12^T L11^-T
    _DTRSM(ints[11:].ctypes, ints[7:].ctypes, ints[9:].ctypes, ints[12:].ctypes,
           ints[2:].ctypes, ints[0:].ctypes, reals[1:].ctypes, a.ctypes, ints[1:].ctypes,
           bu.ctypes, ints[1:].ctypes)  # fmt: skip
    u = stack[ub:]
    # S := S - L21 (U12^T)^T
    _DGEMM(ints[8:].ctypes, ints[9:].ctypes, ints[2:].ctypes, ints[2:].ctypes,
           ints[0:].ctypes, reals[0:].ctypes, b.ctypes, ints[1:].ctypes, bu.ctypes,
           ints[1:].ctypes, reals[1:].ctypes, u.ctypes, ints[2:].ctypes)  # fmt: skip


@njit(cache=True)
def _blocked_front(lo, up, blk, m, cs, stack, ub, mu, front, ints, reals, tol):
    """Partial LU of a large front (its ``cs`` pivot columns), blocked: the front is
    gathered into the dense column-major ``front`` (m x m) from ``lo``, ``up`` and the
    update matrix ``stack[ub:]`` (mu x mu), each panel of :data:`PANEL` columns
    factorised in a compiled loop, then ``U12 = L11^-1 A12`` by ``dtrsm`` and ``A22 -=
    L21 U12`` by ``dgemm``; scattered back. Returns 0 or 1 + the failing local column."""
    f = front[: m * m]
    for j in range(cs):
        cj = blk + j * m
        f[j * m + j] = lo[cj + j]
        for i in range(j + 1, m):
            f[j * m + i] = lo[cj + i]
            f[i * m + j] = up[cj + i]
    for jj in range(mu):
        for i in range(mu):
            f[(cs + jj) * m + cs + i] = stack[ub + jj * mu + i]
    for j0 in range(0, cs, PANEL):
        jb = min(PANEL, cs - j0)
        j1 = j0 + jb
        for j in range(j0, j1):  # the panel's columns, all rows
            cj = j * m
            d = f[cj + j]
            if not abs(d) > tol:
                return j + 1
            inv = 1.0 / d
            for i in range(j + 1, m):
                f[cj + i] *= inv
            for jj in range(j + 1, j1):
                u = f[jj * m + j]
                if u != 0.0:
                    c2 = jj * m
                    for i in range(j + 1, m):
                        f[c2 + i] -= f[cj + i] * u
        rest = m - j1
        if rest == 0:
            break
        ints[0] = jb
        ints[1] = rest
        ints[2] = m
        a = f[j0 * m + j0 :]
        b = f[j1 * m + j0 :]
        # side L, uplo L, trans N, diag U: U12 := L11^-1 A12 (jb x rest)
        _DTRSM(ints[7:].ctypes, ints[7:].ctypes, ints[8:].ctypes, ints[12:].ctypes,
               ints[0:].ctypes, ints[1:].ctypes, reals[1:].ctypes, a.ctypes, ints[2:].ctypes,
               b.ctypes, ints[2:].ctypes)  # fmt: skip
        # A22 := A22 - L21 U12 (rest x rest)
        _DGEMM(ints[8:].ctypes, ints[8:].ctypes, ints[1:].ctypes, ints[1:].ctypes,
               ints[0:].ctypes, reals[0:].ctypes, f[j0 * m + j1 :].ctypes, ints[2:].ctypes,
               b.ctypes, ints[2:].ctypes, reals[1:].ctypes, f[j1 * m + j1 :].ctypes,
               ints[2:].ctypes)  # fmt: skip
    for j in range(cs):
        cj = blk + j * m
        for i in range(j, m):
            lo[cj + i] = f[j * m + i]
            up[cj + i] = f[i * m + j]
    for jj in range(mu):
        for i in range(mu):
            stack[ub + jj * mu + i] = f[(cs + jj) * m + cs + i]
    return 0


@njit(cache=True)
def forward(low, unit, sym, x):
    """Solve ``X y = x`` in place for ``x`` (n, k) (factor order, C order): ``X`` the
    lower triangle stored in ``low`` (``nnz``, the supernodal layout), with a unit
    diagonal if ``unit``, else its stored one; supernode by supernode, the dense
    triangle of its columns, then its update rows in one dense product scattered once.
    A supernode whose right-hand side is exactly zero is skipped; with at least
    :data:`BLAS_RHS` right-hand sides, a large supernode (:data:`BLAS_BLOCK`) is solved by
    BLAS ``dtrsm`` and ``dgemm``."""
    sn, rptr, rows, vptr = sym[_SN], sym[_RPTR], sym[_ROWS], sym[_VPTR]
    n, k = x.shape
    tmp = np.empty((n, k))
    ints = _scratch()
    reals = np.array([1.0, 0.0])
    flat = x.ravel()
    for s in range(sn.size - 1):
        c0 = sn[s]
        cs = sn[s + 1] - c0
        r0 = rptr[s]
        m = rptr[s + 1] - r0
        blk = vptr[s]
        mu = m - cs
        if k >= BLAS_RHS and cs * m >= BLAS_BLOCK:
            xs = flat[c0 * k :]  # X_s^T: (k, cs), leading dimension k
            ints[0] = k
            ints[1] = cs
            ints[2] = m
            ints[3] = mu
            # side R, uplo L, trans T: X_s^T := X_s^T L11^-T
            _DTRSM(ints[11:].ctypes, ints[7:].ctypes, ints[9:].ctypes,
                   (ints[12:] if unit else ints[8:]).ctypes, ints[0:].ctypes, ints[1:].ctypes,
                   reals[0:].ctypes, low[blk:].ctypes, ints[2:].ctypes, xs.ctypes,
                   ints[0:].ctypes)  # fmt: skip
            t = tmp.ravel()
            # T^T := X_s^T L21^T (k, mu)
            _DGEMM(ints[8:].ctypes, ints[9:].ctypes, ints[0:].ctypes, ints[3:].ctypes,
                   ints[1:].ctypes, reals[0:].ctypes, xs.ctypes, ints[0:].ctypes,
                   low[blk + cs :].ctypes, ints[2:].ctypes, reals[1:].ctypes, t.ctypes,
                   ints[0:].ctypes)  # fmt: skip
            for i in range(mu):
                r = rows[r0 + cs + i]
                for q in range(k):
                    x[r, q] -= tmp[i, q]
            continue
        nz = False
        for j in range(cs):
            cj = blk + j * m
            r = c0 + j
            if not unit:
                inv = 1.0 / low[cj + j]
                for q in range(k):
                    x[r, q] *= inv
            live = False
            for q in range(k):
                if x[r, q] != 0.0:
                    live = True
                    break
            if not live:
                continue
            nz = True
            for i in range(j + 1, cs):
                a = low[cj + i]
                if a != 0.0:
                    for q in range(k):
                        x[c0 + i, q] -= a * x[r, q]
        if not nz or mu == 0:
            continue
        for i in range(mu):
            for q in range(k):
                tmp[i, q] = 0.0
        for j in range(cs):
            cj = blk + j * m + cs
            r = c0 + j
            for i in range(mu):
                a = low[cj + i]
                if a != 0.0:
                    for q in range(k):
                        tmp[i, q] += a * x[r, q]
        for i in range(mu):
            r = rows[r0 + cs + i]
            for q in range(k):
                x[r, q] -= tmp[i, q]


@njit(cache=True)
def backward(low, unit, sym, x):
    """Solve ``X^T y = x`` in place for ``x`` (n, k) (factor order): ``X`` as in
    :func:`forward`; supernode by supernode, its update rows gathered once (BLAS as in
    :func:`forward`)."""
    sn, rptr, rows, vptr = sym[_SN], sym[_RPTR], sym[_ROWS], sym[_VPTR]
    n, k = x.shape
    tmp = np.empty((n, k))
    acc = np.empty(k)
    ints = _scratch()
    reals = np.array([1.0, -1.0])
    flat = x.ravel()
    for s in range(sn.size - 2, -1, -1):
        c0 = sn[s]
        cs = sn[s + 1] - c0
        r0 = rptr[s]
        m = rptr[s + 1] - r0
        blk = vptr[s]
        mu = m - cs
        for i in range(mu):
            r = rows[r0 + cs + i]
            for q in range(k):
                tmp[i, q] = x[r, q]
        if k >= BLAS_RHS and cs * m >= BLAS_BLOCK:
            xs = flat[c0 * k :]
            ints[0] = k
            ints[1] = cs
            ints[2] = m
            ints[3] = mu
            # X_s^T := X_s^T - T^T L21 (k, cs)
            _DGEMM(ints[8:].ctypes, ints[8:].ctypes, ints[0:].ctypes, ints[1:].ctypes,
                   ints[3:].ctypes, reals[1:].ctypes, tmp.ctypes, ints[0:].ctypes,
                   low[blk + cs :].ctypes, ints[2:].ctypes, reals[0:].ctypes, xs.ctypes,
                   ints[0:].ctypes)  # fmt: skip
            # side R, uplo L, trans N: X_s^T := X_s^T L11^-1
            _DTRSM(ints[11:].ctypes, ints[7:].ctypes, ints[8:].ctypes,
                   (ints[12:] if unit else ints[8:]).ctypes, ints[0:].ctypes, ints[1:].ctypes,
                   reals[0:].ctypes, low[blk:].ctypes, ints[2:].ctypes, xs.ctypes,
                   ints[0:].ctypes)  # fmt: skip
            continue
        for j in range(cs - 1, -1, -1):
            cj = blk + j * m
            r = c0 + j
            for q in range(k):
                acc[q] = x[r, q]
            for i in range(j + 1, cs):
                a = low[cj + i]
                if a != 0.0:
                    for q in range(k):
                        acc[q] -= a * x[c0 + i, q]
            for i in range(mu):
                a = low[cj + cs + i]
                if a != 0.0:
                    for q in range(k):
                        acc[q] -= a * tmp[i, q]
            inv = 1.0 if unit else 1.0 / low[cj + j]
            for q in range(k):
                x[r, q] = acc[q] * inv


@njit(cache=True)
def forward1(low, unit, sym, x):
    """:func:`forward` for one right-hand side ``x`` (n,)."""
    sn, rptr, rows, vptr = sym[_SN], sym[_RPTR], sym[_ROWS], sym[_VPTR]
    tmp = np.empty(x.size)
    for s in range(sn.size - 1):
        c0 = sn[s]
        cs = sn[s + 1] - c0
        r0 = rptr[s]
        m = rptr[s + 1] - r0
        blk = vptr[s]
        nz = False
        for j in range(cs):
            cj = blk + j * m
            v = x[c0 + j] if unit else x[c0 + j] / low[cj + j]
            x[c0 + j] = v
            if v != 0.0:
                nz = True
                for i in range(j + 1, cs):
                    x[c0 + i] -= low[cj + i] * v
        mu = m - cs
        if not nz or mu == 0:
            continue
        for i in range(mu):
            tmp[i] = 0.0
        for j in range(cs):
            cj = blk + j * m + cs
            v = x[c0 + j]
            if v != 0.0:
                for i in range(mu):
                    tmp[i] += low[cj + i] * v
        for i in range(mu):
            x[rows[r0 + cs + i]] -= tmp[i]


@njit(cache=True, fastmath={"reassoc", "contract"})
def backward1(low, unit, sym, x):
    """:func:`backward` for one right-hand side ``x`` (n,) (dot products reassociated)."""
    sn, rptr, rows, vptr = sym[_SN], sym[_RPTR], sym[_ROWS], sym[_VPTR]
    tmp = np.empty(x.size)
    for s in range(sn.size - 2, -1, -1):
        c0 = sn[s]
        cs = sn[s + 1] - c0
        r0 = rptr[s]
        m = rptr[s + 1] - r0
        blk = vptr[s]
        mu = m - cs
        for i in range(mu):
            tmp[i] = x[rows[r0 + cs + i]]
        for j in range(cs - 1, -1, -1):
            cj = blk + j * m
            v = x[c0 + j]
            for i in range(j + 1, cs):
                v -= low[cj + i] * x[c0 + i]
            acc = 0.0
            for i in range(mu):
                acc += low[cj + cs + i] * tmp[i]
            v -= acc
            x[c0 + j] = v if unit else v / low[cj + j]


@njit(cache=True)
def solve(val, sym, nnz, b, transpose):
    """``A^-1 b`` (or ``A^-T b``) for ``b`` (n, k) in band order, with the factors of
    :func:`factorise` in ``val``: a new (n, k) array."""
    perm = sym[_PERM]
    n, k = b.shape
    x = np.empty((n, k))
    for i in range(n):
        for q in range(k):
            x[i, q] = b[perm[i], q]
    lo = val[:nnz]
    up = val[nnz : 2 * nnz]
    if transpose:
        forward(up, False, sym, x)
        backward(lo, True, sym, x)
    else:
        forward(lo, True, sym, x)
        backward(up, False, sym, x)
    out = np.empty((n, k))
    for i in range(n):
        for q in range(k):
            out[perm[i], q] = x[i, q]
    return out


@njit(cache=True)
def solve1(val, sym, nnz, b, x, work):
    """``x = A^-1 b`` for one right-hand side ``b`` (n,) in band order, into ``x`` (n,)
    (``b`` may be ``x``); ``work`` (n,) scratch."""
    perm = sym[_PERM]
    n = b.size
    for i in range(n):
        work[i] = b[perm[i]]
    forward1(val[:nnz], True, sym, work)
    backward1(val[nnz : 2 * nnz], False, sym, work)
    for i in range(n):
        x[perm[i]] = work[i]


def dense_factors(lu: MixedLU, val: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """The factors ``(L, U)`` (n, n) of the storage ``val`` (factor order; ``L`` unit
    lower, ``U`` upper), for tests and inspection."""
    chol = lu.chol
    sn, rptr, rows, vptr = (chol.arrays[k] for k in (_SN, _RPTR, _ROWS, _VPTR))
    nnz = chol.nnz
    n = chol.n
    low = np.eye(n)
    upp = np.zeros((n, n))
    for s in range(chol.ns):
        r = rows[rptr[s] : rptr[s + 1]]
        m = r.size
        for j in range(sn[s + 1] - sn[s]):
            o = vptr[s] + j * m
            low[r[j + 1 :], sn[s] + j] = val[o + j + 1 : o + m]
            upp[sn[s] + j, r[j:]] = val[nnz + o + j : nnz + o + m]
    return low, upp

