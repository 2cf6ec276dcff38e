"""Sparse Cholesky factorisation of the film matrix: a nested-dissection ordering of the
cylinder grid, the symbolic analysis done once per mesh, and a multifrontal numeric
factorisation with triangular solves compiled by numba.

The film matrix of :mod:`~texstab.film.reynolds_lcp` has the five-point pattern of the
``(n_zeta - 1) x n_theta`` grid of interior nodes, periodic in theta. Its band Cholesky
costs ``n kd^2`` with ``kd = 2 (n_zeta - 1)`` (the periodic direction), i.e. cells^2 on
meshes of fixed aspect ratio; with a nested-dissection ordering the factor's fill and
flops grow like ``n log n`` and ``n^1.5``.

* ordering (:func:`nested_dissection`): a cylinder longer than half its circumference
  is cut by a ring (a grid row) into two cylinders, a shorter one is opened into a strip
  by the theta column 0, then the strip is bisected recursively across its longer side
  by a grid line, each separator ordered after the two parts it separates; small
  rectangles are ordered along their shorter side;
* symbolic analysis (:func:`analyse`, once per mesh, cached): elimination tree, its
  postorder (composed into the ordering), the column patterns of ``L``, the
  fundamental supernodes, the relative indices of each supernode's update matrix in its
  parent's rows, the offsets of the update matrices on a stack, and the index in the
  factor storage of every diagonal and off-diagonal entry of the matrix;
* the pattern is that of the full film, fixed: the active-set LCP's restricted matrix
  (cavitated nodes decoupled, 1 on their diagonal) is the same pattern with explicit
  zeros, so the analysis is reused by every set (the rows and columns of a cavitated node
  stay exactly zero in the factor, and the updates skip exact zeros);
* numeric factorisation (:func:`factorise`): multifrontal, supernodes in postorder, the
  children's update matrices extended-added into the parent front, a dense partial
  Cholesky of each front; solves (:func:`forward`, :func:`backward`, one or four
  right-hand sides) sweep the supernodes and skip the columns whose right-hand side is
  exactly zero (a sparse right-hand side touches only its elimination-tree path).

The factor is stored supernode by supernode: the block of supernode ``s`` is a dense
column-major ``m_s x c_s`` array (its ``c_s`` columns, ``m_s`` rows: its own columns
first, then the rows of its update matrix, ascending) at ``val[val_ptr[s]:]``.
Everything is in the factor ordering: row ``i`` of the factor is band position
``perm[i]`` of :mod:`~texstab.film.mesh` (``iperm`` the inverse).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from texstab.film.lapack import external, ints_scratch
from texstab.film.mesh import FilmMesh

_DPOTRF = external("dpotrf", 5)  # uplo, n, a, lda, info
_DTRSM = external("dtrsm", 11, "blas")  # side, uplo, transa, diag, m, n, alpha, a, lda, b, ldb
_DSYRK = external("dsyrk", 10, "blas")  # uplo, trans, n, k, alpha, a, lda, beta, c, ldc
_ints = ints_scratch

#: largest rectangle (nodes) ordered without further dissection
LEAF = 6
#: supernodes of up to this many columns are merged with their parent regardless
RELAX = 4
#: fronts with at least this many entries below their diagonal block go to LAPACK/BLAS
BLAS_BLOCK = 256
#: then merged while (columns <= c and fraction of explicit zeros < z) for a (c, z)
ZRELAX = ((16, 0.8), (48, 0.1), (1 << 30, 0.05))


@dataclass(frozen=True, eq=False)
class SparseCholesky:
    """Symbolic analysis of the film matrix of one mesh (all arrays read-only, int).

    ``ns`` supernodes; ``arrays`` packs, in the order of the ``_*`` index constants of
    this module, the arrays the compiled kernels read (a homogeneous tuple, one numba
    type). ``nnz`` entries stored in the factor (its supernodal blocks, upper
    triangles of the diagonal blocks included), ``flops`` of one factorisation
    (multiplications and additions; the band Cholesky's are ``n kd^2``), ``stack``
    doubles of update-matrix workspace."""

    n: int
    ns: int
    nnz: int
    flops: int
    stack: int
    arrays: tuple[NDArray[np.intp], ...]

    @property
    def perm(self) -> NDArray[np.intp]:
        """(n,) band position of each factor row."""
        return self.arrays[_PERM]

    @property
    def iperm(self) -> NDArray[np.intp]:
        """(n,) factor row of each band position."""
        return self.arrays[_IPERM]


# positions in SparseCholesky.arrays
_SN, _RPTR, _ROWS, _VPTR, _CPTR, _KIDS, _REL, _UOFF, _UWORK = range(9)
_PERM, _IPERM, _DIAG, _FACE, _SIZES = range(9, 14)


def _rectangle(j0: int, j1: int, k0: int, k1: int, n_theta: int, out: list[int]) -> None:
    """Append the nested-dissection order of grid nodes ``(k, j)`` (flat ``k n_theta +
    j``) with ``j0 <= j < j1``, ``k0 <= k < k1`` (a rectangle without wrap) to ``out``."""
    nj, nk = j1 - j0, k1 - k0
    if nj <= 0 or nk <= 0:
        return
    if nj * nk <= LEAF:
        if nj >= nk:  # along the shorter side (k) fastest
            out.extend(k * n_theta + j for j in range(j0, j1) for k in range(k0, k1))
        else:
            out.extend(k * n_theta + j for k in range(k0, k1) for j in range(j0, j1))
        return
    if nj >= nk:
        jm = j0 + nj // 2
        _rectangle(j0, jm, k0, k1, n_theta, out)
        _rectangle(jm + 1, j1, k0, k1, n_theta, out)
        out.extend(k * n_theta + jm for k in range(k0, k1))
    else:
        km = k0 + nk // 2
        _rectangle(j0, j1, k0, km, n_theta, out)
        _rectangle(j0, j1, km + 1, k1, n_theta, out)
        out.extend(km * n_theta + j for j in range(j0, j1))


def _cylinder(k0: int, k1: int, n_theta: int, out: list[int]) -> None:
    """Append the nested-dissection order of the rows ``k0 <= k < k1`` of the cylinder
    (periodic in theta) to ``out``: a cylinder longer than half its circumference is cut
    by a ring (one row, ``n_theta`` nodes) into two cylinders; a shorter one is opened
    into a strip by the column ``j = 0`` (``k1 - k0`` nodes), ordered last."""
    nk = k1 - k0
    if nk <= 0:
        return
    if 2 * nk > n_theta and nk >= 3:
        km = k0 + nk // 2
        _cylinder(k0, km, n_theta, out)
        _cylinder(km + 1, k1, n_theta, out)
        out.extend(km * n_theta + j for j in range(n_theta))
        return
    _rectangle(1, n_theta, k0, k1, n_theta, out)
    out.extend(k * n_theta for k in range(k0, k1))


def nested_dissection(n_theta: int, n_rows: int) -> NDArray[np.intp]:
    """Nested-dissection order (n,) of the ``n_rows x n_theta`` cylinder grid (periodic
    in theta; flat index ``k n_theta + j`` of row ``k``, column ``j``): the position of
    each node in elimination order is ``argsort`` of the result."""
    out: list[int] = []
    _cylinder(0, n_rows, n_theta, out)
    return np.array(out, dtype=np.intp)


def _etree(n: int, lower: list[NDArray[np.intp]]) -> NDArray[np.intp]:
    """Elimination tree (parent of each column, -1 at a root) from the strictly lower
    pattern of each column (rows ``> j``), by Liu's algorithm on the row patterns."""
    parent = np.full(n, -1, dtype=np.intp)
    ancestor = np.full(n, -1, dtype=np.intp)
    upper: list[list[int]] = [[] for _ in range(n)]  # columns < i of row i
    for j in range(n):
        for i in lower[j]:
            upper[int(i)].append(j)
    for i in range(n):
        for k in upper[i]:
            while k != -1 and k < i:
                nxt = ancestor[k]
                ancestor[k] = i
                if nxt == -1:
                    parent[k] = i
                k = nxt
    return parent


def _postorder(parent: NDArray[np.intp]) -> NDArray[np.intp]:
    """Postorder (n,) of the forest ``parent``: children in increasing order."""
    n = parent.size
    kids: list[list[int]] = [[] for _ in range(n)]
    roots = []
    for j in range(n):
        (kids[parent[j]] if parent[j] >= 0 else roots).append(j)
    order: list[int] = []
    for r in roots:
        stack = [(r, 0)]
        while stack:
            node, k = stack.pop()
            if k < len(kids[node]):
                stack.append((node, k + 1))
                stack.append((kids[node][k], 0))
            else:
                order.append(node)
    return np.array(order, dtype=np.intp)


def _lower_patterns(nbrs: NDArray[np.intp], rank: NDArray[np.intp]) -> list[NDArray[np.intp]]:
    """Strictly lower pattern of each column of the matrix in the order ``rank`` (factor
    row of each node) from the node neighbours ``nbrs`` (4, n) (n = none)."""
    n = rank.size
    out: list[NDArray[np.intp]] = [np.empty(0, dtype=np.intp)] * n
    for node in range(n):
        nb = nbrs[:, node]
        r = rank[nb[nb < n]]
        j = rank[node]
        out[j] = np.unique(r[r > j])
    return out


def _amalgamate(sn: NDArray[np.intp], parent: NDArray[np.intp],
                count: NDArray[np.intp]) -> NDArray[np.intp]:
    """Relaxed supernodes: a supernode is merged into the next one when that one is its
    parent and the merged block stays mostly nonzero (the rule of CHOLMOD's
    ``nrelax``/``zrelax`` defaults: always up to :data:`RELAX` columns, then with at most
    80 %, 10 %, 5 % explicit zeros up to 16, 48 and more columns). ``count``: strictly
    lower column counts of ``L``. Merging keeps the pattern a superset of ``L``'s."""
    ns = sn.size - 1
    sn_of = np.repeat(np.arange(ns), np.diff(sn))
    out = [0]
    first = 0  # first column of the current group
    for s in range(ns - 1):
        last = sn[s + 1] - 1
        nxt_first, nxt_end = sn[s + 1], sn[s + 2]
        if parent[last] >= 0 and sn_of[parent[last]] == s + 1:
            cs = nxt_end - first
            m = (nxt_end - first) + count[nxt_end - 1]
            stored = cs * m - cs * (cs - 1) // 2
            true = int(np.sum(count[first:nxt_end] + 1))
            z = 1.0 - true / stored
            if cs <= RELAX or any(cs <= c and z < zmax for c, zmax in ZRELAX):
                continue
        first = nxt_first
        out.append(first)
    out.append(sn[-1])
    return np.array(out, dtype=np.intp)


def analyse(nbrs: NDArray[np.intp], order: NDArray[np.intp]) -> SparseCholesky:
    """Symbolic analysis of the matrix with the neighbours ``nbrs`` (4, n) of each band
    position (``n`` = none: an edge) in the elimination order ``order`` (n,) (band
    positions); the elimination tree's postorder is composed into the order."""
    n = order.size
    rank = np.empty(n, dtype=np.intp)
    rank[order] = np.arange(n)
    parent = _etree(n, _lower_patterns(nbrs, rank))
    order = order[_postorder(parent)]
    rank[order] = np.arange(n)
    lower = _lower_patterns(nbrs, rank)
    parent = _etree(n, lower)
    # column patterns of L (rows > j): A's and the children's, less the column itself
    struct: list[NDArray[np.intp]] = [np.empty(0, dtype=np.intp)] * n
    kids: list[list[int]] = [[] for _ in range(n)]
    for j in range(n):
        parts = [lower[j]] + [struct[c][struct[c] > j] for c in kids[j]]
        struct[j] = np.unique(np.concatenate(parts))
        if parent[j] >= 0:
            kids[parent[j]].append(j)
    # fundamental supernodes
    start = [0]
    for j in range(1, n):
        merge = (
            parent[j - 1] == j and len(kids[j]) == 1 and struct[j - 1].size == struct[j].size + 1
        )
        if not merge:
            start.append(j)
    start.append(n)
    sn = _amalgamate(np.array(start, dtype=np.intp), parent, np.array([x.size for x in struct]))
    ns = sn.size - 1
    sn_of = np.repeat(np.arange(ns), np.diff(sn))
    rows = [np.concatenate([np.arange(sn[s], sn[s + 1]), struct[sn[s + 1] - 1]]) for s in range(ns)]
    m = np.array([r.size for r in rows], dtype=np.intp)
    cs = np.diff(sn)
    mu = m - cs
    vptr = np.concatenate([[0], np.cumsum(m * cs)]).astype(np.intp)
    sparent = np.array([sn_of[parent[sn[s + 1] - 1]] if parent[sn[s + 1] - 1] >= 0 else -1
                        for s in range(ns)], dtype=np.intp)  # fmt: skip
    skids: list[list[int]] = [[] for _ in range(ns)]
    for s in range(ns):
        if sparent[s] >= 0:
            skids[sparent[s]].append(s)
    cptr = np.concatenate([[0], np.cumsum([len(k) for k in skids])]).astype(np.intp)
    kid_arr = np.array([c for k in skids for c in k], dtype=np.intp)
    # update rows of each supernode located in its parent's rows (ascending in both)
    rel = [np.empty(0, dtype=np.intp)] * ns
    for s in range(ns):
        if sparent[s] >= 0:
            upd, prow = rows[s][cs[s] :], rows[sparent[s]]
            rel[s] = np.searchsorted(prow, upd)
            if not np.array_equal(prow[np.minimum(rel[s], prow.size - 1)], upd):
                raise AssertionError("an update row is missing from the parent's rows")
    # the update matrices on a stack (postorder: a front's children are its top blocks)
    uoff = np.zeros(ns, dtype=np.intp)
    uwork = np.zeros(ns, dtype=np.intp)
    top = 0
    size = 0
    for s in range(ns):
        base = top - int(sum(mu[c] ** 2 for c in skids[s]))
        if skids[s] and base != uoff[skids[s][0]]:
            raise AssertionError("supernodes not in postorder")
        uwork[s] = top
        size = max(size, top + int(mu[s] ** 2))
        uoff[s] = base
        top = base + int(mu[s] ** 2)
    # factor-storage index of each entry of the matrix
    diag = np.empty(n, dtype=np.intp)
    for node in range(n):
        j = rank[node]
        s = sn_of[j]
        diag[node] = vptr[s] + (j - sn[s]) * m[s] + (j - sn[s])
    flops = int(sum(cs[s] * m[s] ** 2 - cs[s] ** 2 * m[s] + cs[s] ** 3 // 3 for s in range(ns)))
    arrays = [
        sn, np.concatenate([[0], np.cumsum(m)]).astype(np.intp), np.concatenate(rows),
        vptr, cptr, kid_arr, np.concatenate(rel).astype(np.intp), uoff, uwork, order,
        rank.copy(), diag,
    ]  # fmt: skip
    size = max(size, 1)
    arrays += [np.empty(0, dtype=np.intp), np.array([vptr[-1], size], dtype=np.intp)]
    for a in arrays:
        a.setflags(write=False)
    return SparseCholesky(n, ns, int(vptr[-1]), flops, size, tuple(arrays))


def entry_index(sym: SparseCholesky, a: NDArray[np.intp], b: NDArray[np.intp]) -> NDArray:
    """Index in the factor storage of the matrix entries coupling band positions ``a``
    and ``b`` (arrays of equal shape, ``a != b``; the entry in the lower triangle)."""
    sn, rptr, rows, vptr = (sym.arrays[k] for k in (_SN, _RPTR, _ROWS, _VPTR))
    ra, rb = sym.iperm[a], sym.iperm[b]
    row, col = np.maximum(ra, rb), np.minimum(ra, rb)
    s = np.searchsorted(sn, col, side="right") - 1
    # the rows of each supernode ascend, and the supernodes too: one sorted key
    key = np.repeat(np.arange(sym.ns), np.diff(rptr)) * sym.n + rows
    loc = np.searchsorted(key, s * sym.n + row)
    if np.any(loc >= key.size) or np.any(key[np.minimum(loc, key.size - 1)] != s * sym.n + row):
        raise AssertionError("matrix entry outside the symbolic pattern")
    m = np.diff(rptr)[s]
    return vptr[s] + (col - sn[s]) * m + (loc - rptr[s])


@functools.lru_cache(maxsize=8)
def mesh_analysis(n_theta: int, n_zeta: int) -> SparseCholesky:
    """:func:`analyse` of the film matrix of the ``n_theta x n_zeta``
    :class:`~texstab.film.mesh.FilmMesh` (band positions ``mesh.pos``) in its
    :func:`nested_dissection` order. Cached per mesh."""
    pos = FilmMesh.build(n_theta, n_zeta).pos  # (n_zeta - 1, n_theta)
    nz = n_zeta - 1
    n = n_theta * nz
    nbrs = np.full((4, n), n, dtype=np.intp)
    p = pos.ravel()
    nbrs[0, p] = np.roll(pos, -1, axis=1).ravel()
    nbrs[1, p] = np.roll(pos, 1, axis=1).ravel()
    nbrs[2, pos[1:].ravel()] = pos[:-1].ravel()
    nbrs[3, pos[:-1].ravel()] = pos[1:].ravel()
    return analyse(nbrs, p[nested_dissection(n_theta, nz)])


def with_faces(sym: SparseCholesky, face_a: NDArray[np.intp], face_b: NDArray[np.intp]
               ) -> SparseCholesky:  # fmt: skip
    """``sym`` with the factor index of the couplings of the faces ``face_a``, ``face_b``
    (band positions, (F,): ``FaceOperator.inner_a``, ``inner_b``), the map the kernels
    assemble the matrix with."""
    face = entry_index(sym, face_a, face_b)
    face.setflags(write=False)
    arrays = list(sym.arrays)
    arrays[_FACE] = face
    return SparseCholesky(sym.n, sym.ns, sym.nnz, sym.flops, sym.stack, tuple(arrays))


#: half bandwidth below which the film's linear solver is always the band Cholesky
SPARSE_KD = 32
#: from it, the sparse factor when the band's flops ``n kd^2`` are at least this multiple
#: of the sparse factor's (the measured crossover of one factorisation, where the band's
#: LAPACK runs at a higher flop rate: docs/performance.md)
SPARSE_FLOPS = 1.7


def film_factor(mesh: FilmMesh, face_a: NDArray[np.intp], face_b: NDArray[np.intp]
                ) -> SparseCholesky | None:  # fmt: skip
    """The film LCP's linear solver for ``mesh``: None (the band Cholesky, half bandwidth
    ``mesh.kd``) when ``mesh.kd < SPARSE_KD`` or the band's ``n kd^2`` flops are fewer
    than ``SPARSE_FLOPS`` times the sparse factor's (grids long in zeta, whose band is
    one ring wide), else the sparse factor's analysis (:func:`mesh_analysis`) with the
    coupling map of the inner faces ``face_a``, ``face_b`` (``FaceOperator.inner_a``,
    ``inner_b``)."""
    if mesh.kd < SPARSE_KD:
        return None
    sym = mesh_analysis(mesh.n_theta, mesh.n_zeta)
    if mesh.n_unknowns * mesh.kd**2 < SPARSE_FLOPS * sym.flops:
        return None
    return with_faces(sym, face_a, face_b)


#: empty arrays: the kernels' band Cholesky (no sparse factor)
NO_FACTOR = tuple(np.empty(0, dtype=np.intp) for _ in range(_SIZES + 1))


@njit(cache=True)
def factorise(val, sym, stack):
    """Multifrontal Cholesky ``A = L L^T`` in place on ``val`` (the matrix's entries at
    their factor-storage positions, zeros elsewhere); ``sym``: ``SparseCholesky.arrays``,
    ``stack`` (``SparseCholesky.stack``,) workspace. Returns 0, or 1 + the factor row of
    the first non-positive pivot."""
    sn, rptr, vptr, cptr, kids, rel, uoff, uwork = (
        sym[_SN], sym[_RPTR], sym[_VPTR], sym[_CPTR], sym[_KIDS], sym[_REL], sym[_UOFF],
        sym[_UWORK],
    )  # fmt: skip
    ns = sn.size - 1
    ints = _ints()
    reals = np.array([-1.0, 1.0])
    for s in range(ns):
        cs = sn[s + 1] - sn[s]
        m = rptr[s + 1] - rptr[s]
        mu = m - cs
        blk = vptr[s]
        ub = uwork[s]
        for q in range(mu * mu):
            stack[ub + q] = 0.0
        for kq in range(cptr[s], cptr[s + 1]):  # extend-add the children's updates
            c = kids[kq]
            mc = rptr[c + 1] - rptr[c] - (sn[c + 1] - sn[c])
            uc = uoff[c]
            r0 = rptr[c] - sn[c]  # its update rows in rel: those of the supernodes before
            for jj in range(mc):
                col = rel[r0 + jj]
                src = uc + jj * mc
                if col < cs:
                    dst = blk + col * m
                    for ii in range(jj, mc):
                        val[dst + rel[r0 + ii]] += stack[src + ii]
                else:
                    dst = ub + (col - cs) * mu - cs
                    for ii in range(jj, mc):
                        stack[dst + rel[r0 + ii]] += stack[src + ii]
        if cs * mu >= BLAS_BLOCK:  # a large front: LAPACK dpotrf, BLAS dtrsm and dsyrk
            code = _dense_front(val, blk, m, cs, stack, ub, mu, ints, reals)
            if code != 0:
                return sn[s] + code
            mu = 0  # the update matrix is done
        for j in range(cs if mu > 0 or cs * (m - cs) < BLAS_BLOCK else 0):
            cj = blk + j * m
            d = val[cj + j]
            if not d > 0.0:
                return sn[s] + j + 1
            d = np.sqrt(d)
            val[cj + j] = d
            inv = 1.0 / d
            for i in range(j + 1, m):
                val[cj + i] *= inv
            for jj in range(j + 1, cs):
                a = val[cj + jj]
                if a != 0.0:
                    c2 = blk + jj * m
                    for i in range(jj, m):
                        val[c2 + i] -= a * val[cj + i]
        for jj in range(mu):  # the update matrix, one column at a time (in cache)
            dst = ub + jj * mu
            for j in range(cs):
                cj = blk + j * m + cs
                a = val[cj + jj]
                if a != 0.0:
                    for i in range(jj, mu):
                        stack[dst + i] -= a * val[cj + i]
        mu = m - cs
        src, dst = uwork[s], uoff[s]
        if src != dst:
            for q in range(mu * mu):
                stack[dst + q] = stack[src + q]
    return 0


@njit(cache=True)
def _dense_front(val, blk, m, cs, stack, ub, mu, ints, reals):
    """Partial Cholesky of the front at ``val[blk:]`` (m x cs, lda m): ``L11`` by
    ``dpotrf``, ``L21 = A21 L11^-T`` by ``dtrsm``, the update ``U -= L21 L21^T`` by
    ``dsyrk`` on ``stack[ub:]`` (mu x mu). Returns 0 or 1 + the failing local column."""
    ints[0] = cs
    ints[1] = m
    ints[2] = mu
    ints[3] = 0
    a = val[blk:]
    _DPOTRF(ints[7:].ctypes, ints[0:].ctypes, a.ctypes, ints[1:].ctypes, ints[3:].ctypes)
    if ints[3] != 0:
        return ints[3]
    if mu == 0:
        return 0
    b = val[blk + cs:]
    # side R, uplo L, trans T, diag N: B := B L11^-T
    _DTRSM(ints[11:].ctypes, ints[7:].ctypes, ints[9:].ctypes, ints[8:].ctypes,
           ints[2:].ctypes, ints[0:].ctypes, reals[1:].ctypes, a.ctypes, ints[1:].ctypes,
           b.ctypes, ints[1:].ctypes)  # fmt: skip
    u = stack[ub:]
    # uplo L, trans N: U := U - B B^T
    _DSYRK(ints[7:].ctypes, ints[8:].ctypes, ints[2:].ctypes, ints[0:].ctypes,
           reals[0:].ctypes, b.ctypes, ints[1:].ctypes, reals[1:].ctypes, u.ctypes,
           ints[2:].ctypes)  # fmt: skip
    return 0


@njit(cache=True)
def forward(val, sym, x):
    """Solve ``L y = x`` in place for ``x`` (n, k) (factor order, C order; k = 4 and 5
    in one pass over each column), with the factor of :func:`factorise`, supernode by
    supernode: the dense triangle of its
    columns, then its update rows in one dense product, scattered once. A supernode whose
    right-hand side is exactly zero is skipped (a sparse right-hand side touches its
    elimination-tree path only)."""
    sn, rptr, rows, vptr = sym[_SN], sym[_RPTR], sym[_ROWS], sym[_VPTR]
    n, k = x.shape
    tmp = np.empty((n, k))
    for s in range(sn.size - 1):
        c0 = sn[s]
        cs = sn[s + 1] - c0
        r0 = rptr[s]
        m = rptr[s + 1] - r0
        blk = vptr[s]
        nz = False
        for j in range(cs):
            cj = blk + j * m
            inv = 1.0 / val[cj + j]
            if k == 4:  # one pass over the column for the four
                v0 = x[c0 + j, 0] * inv
                v1 = x[c0 + j, 1] * inv
                v2 = x[c0 + j, 2] * inv
                v3 = x[c0 + j, 3] * inv
                x[c0 + j, 0] = v0
                x[c0 + j, 1] = v1
                x[c0 + j, 2] = v2
                x[c0 + j, 3] = v3
                if v0 != 0.0 or v1 != 0.0 or v2 != 0.0 or v3 != 0.0:
                    nz = True
                    for i in range(j + 1, cs):
                        a = val[cj + i]
                        x[c0 + i, 0] -= a * v0
                        x[c0 + i, 1] -= a * v1
                        x[c0 + i, 2] -= a * v2
                        x[c0 + i, 3] -= a * v3
                continue
            if k == 5:  # the same with a fifth
                v0 = x[c0 + j, 0] * inv
                v1 = x[c0 + j, 1] * inv
                v2 = x[c0 + j, 2] * inv
                v3 = x[c0 + j, 3] * inv
                v4 = x[c0 + j, 4] * inv
                x[c0 + j, 0] = v0
                x[c0 + j, 1] = v1
                x[c0 + j, 2] = v2
                x[c0 + j, 3] = v3
                x[c0 + j, 4] = v4
                if v0 != 0.0 or v1 != 0.0 or v2 != 0.0 or v3 != 0.0 or v4 != 0.0:
                    nz = True
                    for i in range(j + 1, cs):
                        a = val[cj + i]
                        x[c0 + i, 0] -= a * v0
                        x[c0 + i, 1] -= a * v1
                        x[c0 + i, 2] -= a * v2
                        x[c0 + i, 3] -= a * v3
                        x[c0 + i, 4] -= a * v4
                continue
            for q in range(k):
                v = x[c0 + j, q] * inv
                x[c0 + j, q] = v
                if v != 0.0:
                    nz = True
                    for i in range(j + 1, cs):
                        x[c0 + i, q] -= val[cj + i] * v
        mu = m - cs
        if not nz or mu == 0:
            continue
        for i in range(mu):
            for q in range(k):
                tmp[i, q] = 0.0
        for j in range(cs):
            cj = blk + j * m + cs
            if k == 4:
                v0, v1, v2, v3 = x[c0 + j, 0], x[c0 + j, 1], x[c0 + j, 2], x[c0 + j, 3]
                for i in range(mu):
                    a = val[cj + i]
                    tmp[i, 0] += a * v0
                    tmp[i, 1] += a * v1
                    tmp[i, 2] += a * v2
                    tmp[i, 3] += a * v3
            elif k == 5:
                v0, v1, v2, v3 = x[c0 + j, 0], x[c0 + j, 1], x[c0 + j, 2], x[c0 + j, 3]
                v4 = x[c0 + j, 4]
                for i in range(mu):
                    a = val[cj + i]
                    tmp[i, 0] += a * v0
                    tmp[i, 1] += a * v1
                    tmp[i, 2] += a * v2
                    tmp[i, 3] += a * v3
                    tmp[i, 4] += a * v4
            else:
                for q in range(k):
                    v = x[c0 + j, q]
                    if v != 0.0:
                        for i in range(mu):
                            tmp[i, q] += val[cj + i] * v
        for i in range(mu):
            r = rows[r0 + cs + i]
            for q in range(k):
                x[r, q] -= tmp[i, q]


@njit(cache=True, fastmath={"reassoc", "contract"})
def backward(val, sym, x):
    """Solve ``L^T y = x`` in place for ``x`` (n, k) (factor order), supernode by
    supernode: its update rows gathered once, then dense dot products (reassociated)."""
    sn, rptr, rows, vptr = sym[_SN], sym[_RPTR], sym[_ROWS], sym[_VPTR]
    n, k = x.shape
    tmp = np.empty((k, n))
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
                tmp[q, i] = x[r, q]
        for j in range(cs - 1, -1, -1):
            cj = blk + j * m
            inv = 1.0 / val[cj + j]
            if k == 4:  # one pass over the column for the four
                a0, a1, a2, a3 = x[c0 + j, 0], x[c0 + j, 1], x[c0 + j, 2], x[c0 + j, 3]
                for i in range(j + 1, cs):
                    a = val[cj + i]
                    a0 -= a * x[c0 + i, 0]
                    a1 -= a * x[c0 + i, 1]
                    a2 -= a * x[c0 + i, 2]
                    a3 -= a * x[c0 + i, 3]
                for i in range(mu):
                    a = val[cj + cs + i]
                    a0 -= a * tmp[0, i]
                    a1 -= a * tmp[1, i]
                    a2 -= a * tmp[2, i]
                    a3 -= a * tmp[3, i]
                x[c0 + j, 0] = a0 * inv
                x[c0 + j, 1] = a1 * inv
                x[c0 + j, 2] = a2 * inv
                x[c0 + j, 3] = a3 * inv
                continue
            for q in range(k):
                v = x[c0 + j, q]
                for i in range(j + 1, cs):
                    v -= val[cj + i] * x[c0 + i, q]
                acc = 0.0
                for i in range(mu):
                    acc += val[cj + cs + i] * tmp[q, i]
                x[c0 + j, q] = (v - acc) * inv
