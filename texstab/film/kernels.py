"""Compiled kernels of the Reynolds LCP hot path (numba ``@njit(cache=True)``).

They implement, state by state and node by node, the formulas defined once in
:mod:`texstab.film.reynolds` (face coefficients, the full-film balance ``H p - f``, the
flux sensitivities) and in :mod:`texstab.film.reynolds_lcp` (restricted band matrix,
active-set iteration, adjoint Jacobians); ``tests/film/test_kernels.py`` shows they equal
those reference definitions to round-off on random states. What the kernels add is
speed: no per-operation interpreter overhead, one pass over the data of a state (LCP and
Jacobians together, while its factor is in cache), and one Cholesky factorisation per
state where the reference factorises every LCP iteration (:func:`solve_lcp`: the later
iterations are capacitance corrections on the first factor, exact in exact arithmetic).

numba is a runtime dependency: importing this module without it fails (no slow path is
substituted). ``cache=True`` compiles each kernel once per install (into
``__pycache__``, or numba's user cache directory when that is not writable); see
docs/performance.md for the first-use cost.

Band storage throughout: LAPACK lower band layout as a C-ordered ``(n, kd+1)`` array,
``ab[j, i] = L[j+i, j]`` (Fortran ``(kd+1, n)``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from texstab.film import sparse_cholesky as spc
from texstab.film.lapack import external, ints_scratch

#: texture kinds with closed-form flow factors (others pass tabulated factor arrays)
CLOSED_FORM = {"smooth": 0, "transverse": 1, "longitudinal": 2}
TABULATED = 3

_TINY = np.finfo(np.float64).tiny


@njit(cache=True, inline="always")
def _sinusoid(h: float, r: float, kind: int):
    """Flow factors ``a11, a22, b1`` and their d/dh0 of :mod:`~texstab.film.flow_factors`
    at one plain film ``h`` (same formulas)."""
    if kind == 0:
        h2 = h * h
        cub = h2 * h
        dcub = 3.0 * h2
        return cub, cub, h, dcub, dcub, 1.0
    r2 = r * r
    s = h * h - r2
    den = 2.0 * h * h + r2
    s32 = s * math.sqrt(s)
    harm = 2.0 * s32 * s / den
    dharm = 2.0 * s32 * h * (6.0 * h * h + 9.0 * r2) / (den * den)
    cub = h * h * h + 1.5 * h * r2
    dcub = 3.0 * h * h + 1.5 * r2
    if kind == 1:
        b1 = 2.0 * h * (h * h - r2) / den
        db1 = 2.0 * (2.0 * h**4 + 5.0 * h * h * r2 - r2 * r2) / (den * den)
        return harm, cub, b1, dharm, dcub, db1
    return cub, harm, h, dcub, dharm, 1.0


@njit(cache=True)
def face_coefficients(
    kind, r, table, e, edot, sign, p_a, derivatives,
    dh_face, c_face, n_tf, node_faces, west, east, rate, edge_low, edge_up, half,
):  # fmt: skip
    """:func:`texstab.film.reynolds.coefficients` of states ``e`` (S, 4), ``edot`` (S, 4).

    ``kind``: a :data:`CLOSED_FORM` code, or :data:`TABULATED` with ``table`` (6, S, F)
    the factors ``a11, a22, b1, da11, da22, db1`` at the face films (else an empty
    array). Returns ``t (S, F), t_nodes (S, 4, n), diag, rhs (S, n), b (S, n_tf),
    dt (S, F), db (S, n_tf)`` (``dt``, ``db`` of zero length without derivatives).
    """
    s_n = e.shape[0]
    nf = dh_face.shape[1]
    n = node_faces.shape[1]
    t = np.empty((s_n, nf))
    b = np.empty((s_n, n_tf))
    nd = s_n if derivatives else 0
    dt = np.empty((nd, nf))
    db = np.empty((nd, n_tf))
    t_nodes = np.empty((s_n, 4, n))
    diag = np.empty((s_n, n))
    rhs = np.empty((s_n, n))
    hs = half * sign
    for s in range(s_n):
        e0, e1, e2, e3 = e[s, 0], e[s, 1], e[s, 2], e[s, 3]
        for f in range(nf):
            if kind == TABULATED:
                a11, a22, b1 = table[0, s, f], table[1, s, f], table[2, s, f]
                da11, da22, db1 = table[3, s, f], table[4, s, f], table[5, s, f]
            else:
                h = e0 * dh_face[0, f] + e1 * dh_face[1, f] + e2 * dh_face[2, f]
                h += e3 * dh_face[3, f]
                h += 1.0
                a11, a22, b1, da11, da22, db1 = _sinusoid(h, r, kind)
            if f < n_tf:
                t[s, f] = a11 * c_face[f]
                b[s, f] = b1 * hs
                if derivatives:
                    dt[s, f] = da11 * c_face[f]
                    db[s, f] = db1 * hs
            else:
                t[s, f] = a22 * c_face[f]
                if derivatives:
                    dt[s, f] = da22 * c_face[f]
        d0, d1, d2, d3 = edot[s, 0], edot[s, 1], edot[s, 2], edot[s, 3]
        for i in range(n):
            t0 = t[s, node_faces[0, i]]
            t1 = t[s, node_faces[1, i]]
            t2 = t[s, node_faces[2, i]]
            t3 = t[s, node_faces[3, i]]
            t_nodes[s, 0, i] = t0
            t_nodes[s, 1, i] = t1
            t_nodes[s, 2, i] = t2
            t_nodes[s, 3, i] = t3
            diag[s, i] = t0 + t1 + t2 + t3
            sq = d0 * rate[0, i] + d1 * rate[1, i] + d2 * rate[2, i] + d3 * rate[3, i]
            v = b[s, west[i]] - b[s, east[i]] - sq
            if p_a != 0.0:
                v += t2 * (p_a * edge_low[i])
                v += t3 * (p_a * edge_up[i])
            rhs[s, i] = v
    return t, t_nodes, diag, rhs, b, dt, db


_DPBTRF = external("dpbtrf", 6)  # uplo, n, kd, ab, ldab, info
_DTBSV = external("dtbsv", 9, "blas")  # uplo, trans, diag, n, k, a, lda, x, incx
_scratch = ints_scratch  # [0:6] sizes and info, [7] 'L', [8] 'N', [9] 'T', [10] 1


@njit(cache=True)
def band_cholesky(ab, work):
    """LAPACK ``dpbtrf`` in place on ``ab`` (n, kd+1) (lower band storage); returns its
    ``info`` (0, or the order of the first non-positive leading minor). ``work``:
    :func:`_scratch`."""
    n, k1 = ab.shape
    work[0] = n
    work[1] = k1 - 1
    work[2] = k1
    work[3] = 0
    _DPBTRF(work[7:].ctypes, work[0:].ctypes, work[1:].ctypes, ab.ctypes, work[2:].ctypes,
            work[3:].ctypes)  # fmt: skip
    return work[3]


@njit(cache=True)
def band_forward(ab, x, c0, r0):
    """Solve ``L y = x`` in place for the four right-hand sides ``x[:, c0:c0+4]`` of ``x``
    (n, m) (C order: the values of a node side by side) with the factor of
    :func:`band_cholesky`, in one sweep over the factor for all four. ``r0``: the first
    row where any of them is nonzero (the sweep starts there)."""
    n, k1 = ab.shape
    kd = k1 - 1
    c1, c2, c3 = c0 + 1, c0 + 2, c0 + 3
    for j in range(r0, n):
        inv = 1.0 / ab[j, 0]
        x0 = x[j, c0] * inv
        x1 = x[j, c1] * inv
        x2 = x[j, c2] * inv
        x3 = x[j, c3] * inv
        x[j, c0] = x0
        x[j, c1] = x1
        x[j, c2] = x2
        x[j, c3] = x3
        for i in range(1, min(kd, n - 1 - j) + 1):
            a = ab[j, i]
            x[j + i, c0] -= a * x0
            x[j + i, c1] -= a * x1
            x[j + i, c2] -= a * x2
            x[j + i, c3] -= a * x3


@njit(cache=True)
def band_backward(ab, x, c0):
    """Solve ``L^T y = x`` in place for the four right-hand sides ``x[:, c0:c0+4]``."""
    n, k1 = ab.shape
    kd = k1 - 1
    c1, c2, c3 = c0 + 1, c0 + 2, c0 + 3
    for j in range(n - 1, -1, -1):
        a0 = x[j, c0]
        a1 = x[j, c1]
        a2 = x[j, c2]
        a3 = x[j, c3]
        for i in range(1, min(kd, n - 1 - j) + 1):
            a = ab[j, i]
            a0 -= a * x[j + i, c0]
            a1 -= a * x[j + i, c1]
            a2 -= a * x[j + i, c2]
            a3 -= a * x[j + i, c3]
        inv = 1.0 / ab[j, 0]
        x[j, c0] = a0 * inv
        x[j, c1] = a1 * inv
        x[j, c2] = a2 * inv
        x[j, c3] = a3 * inv


@njit(cache=True)
def band_forward1(ab, x, work):
    """Solve ``L y = x`` in place for one right-hand side ``x`` (n,) (BLAS ``dtbsv``)."""
    n, k1 = ab.shape
    work[0] = n
    work[1] = k1 - 1
    work[2] = k1
    _DTBSV(work[7:].ctypes, work[8:].ctypes, work[8:].ctypes, work[0:].ctypes,
           work[1:].ctypes, ab.ctypes, work[2:].ctypes, x.ctypes, work[10:].ctypes)  # fmt: skip


@njit(cache=True)
def band_backward1(ab, x, work):
    """Solve ``L^T y = x`` in place for one right-hand side ``x`` (n,) (BLAS ``dtbsv``)."""
    n, k1 = ab.shape
    work[0] = n
    work[1] = k1 - 1
    work[2] = k1
    _DTBSV(work[7:].ctypes, work[9:].ctypes, work[8:].ctypes, work[0:].ctypes,
           work[1:].ctypes, ab.ctypes, work[2:].ctypes, x.ctypes, work[10:].ctypes)  # fmt: skip


@njit(cache=True)
def _restricted_band(ab, t, s, diag, act, inner, inner_a, inner_b, band_idx):
    """Band of ``H_AA`` (couplings of cavitated nodes zeroed, 1 on their diagonal)."""
    n, k1 = ab.shape
    flat = ab.reshape(n * k1)
    flat[:] = 0.0
    for i in range(n):
        ab[i, 0] = diag[s, i] if act[i] else 1.0
    for q in range(inner.size):
        if act[inner_a[q]] and act[inner_b[q]]:
            flat[band_idx[q]] = -t[s, inner[q]]


@njit(cache=True)
def _restricted_sparse(val, t, s, diag, act, inner, inner_a, inner_b, sym):
    """:func:`_restricted_band` into the storage of the sparse factor (``sym``:
    :class:`~texstab.film.sparse_cholesky.SparseCholesky` arrays): the full-film pattern
    with explicit zeros."""
    val[:] = 0.0
    dmap, fmap = sym[spc._DIAG], sym[spc._FACE]
    for i in range(dmap.size):
        val[dmap[i]] = diag[s, i] if act[i] else 1.0
    for q in range(inner.size):
        if act[inner_a[q]] and act[inner_b[q]]:
            val[fmap[q]] = -t[s, inner[q]]


@njit(cache=True)
def _forward4(ab, val, sym, x, c0, r0, g):
    """:func:`band_forward` of ``x[:, c0:c0+4]``, or with the sparse factor ``val`` (when
    it is not empty) through the factor ordering (``g`` (n, 4) scratch)."""
    if val.size == 0:
        band_forward(ab, x, c0, r0)
        return
    perm = sym[spc._PERM]
    for i in range(g.shape[0]):
        for q in range(4):
            g[i, q] = x[perm[i], c0 + q]
    spc.forward(val, sym, g)
    for i in range(g.shape[0]):
        for q in range(4):
            x[perm[i], c0 + q] = g[i, q]


@njit(cache=True)
def _backward4(ab, val, sym, x, g):
    """:func:`band_backward` of ``x[:, 0:4]``, or with the sparse factor."""
    if val.size == 0:
        band_backward(ab, x, 0)
        return
    perm = sym[spc._PERM]
    for i in range(g.shape[0]):
        for q in range(4):
            g[i, q] = x[perm[i], q]
    spc.backward(val, sym, g)
    for i in range(g.shape[0]):
        for q in range(4):
            x[perm[i], q] = g[i, q]


@njit(cache=True)
def _solve1(ab, val, sym, x, work, g, forward):
    """:func:`band_forward1` (``forward``) or :func:`band_backward1` of ``x`` (n,), or
    with the sparse factor (``g`` (n, 1) scratch)."""
    if val.size == 0:
        if forward:
            band_forward1(ab, x, work)
        else:
            band_backward1(ab, x, work)
        return
    perm = sym[spc._PERM]
    for i in range(g.shape[0]):
        g[i, 0] = x[perm[i]]
    if forward:
        spc.forward(val, sym, g)
    else:
        spc.backward(val, sym, g)
    for i in range(g.shape[0]):
        x[perm[i]] = g[i, 0]


@njit(cache=True)
def _factor_base(ab, val, sym, stack, g1, g4, g5, f0, x0, t, s, diag, rhs, act, forces,
                 derivatives, inner, inner_a, inner_b, band_idx, work):  # fmt: skip
    """Factorise ``M(A) = L L^T`` (:func:`_restricted_band`) of the set ``act`` into ``ab``
    (or, when ``val`` is not empty, into the sparse factor ``val``: :func:`_restricted_sparse`,
    :func:`texstab.film.sparse_cholesky.factorise`) and forward-solve ``f0 = L^-1 f_A``
    and, with ``derivatives``, ``x0 = L^-1 (-G_A^T)`` (n, 4) (the adjoint right-hand sides,
    in one sweep; on the sparse factor both in one five-column sweep); returns LAPACK's
    ``info`` (or the sparse factor's failing pivot)."""
    n = f0.shape[0]
    if val.size == 0:
        _restricted_band(ab, t, s, diag, act, inner, inner_a, inner_b, band_idx)
        code = band_cholesky(ab, work)
    else:
        _restricted_sparse(val, t, s, diag, act, inner, inner_a, inner_b, sym)
        code = spc.factorise(val, sym, stack)
        if code == 0 and derivatives:  # f_A and -G_A^T in one five-column sweep
            perm = sym[spc._PERM]
            for i in range(n):
                j = perm[i]
                a = act[j]
                g5[i, 0] = rhs[s, j] if a else 0.0
                for k in range(4):
                    g5[i, k + 1] = -forces[k, j] if a else 0.0
            spc.forward(val, sym, g5)
            for i in range(n):
                j = perm[i]
                f0[j] = g5[i, 0]
                for k in range(4):
                    x0[j, k] = g5[i, k + 1]
            return 0
    if code != 0:
        return code
    for i in range(n):
        if act[i]:
            f0[i] = rhs[s, i]
            for k in range(4):
                x0[i, k] = -forces[k, i]
        else:
            f0[i] = 0.0
            for k in range(4):
                x0[i, k] = 0.0
    _solve1(ab, val, sym, f0, work, g1, True)
    if derivatives:
        _forward4(ab, val, sym, x0, 0, 0, g4)
    return 0


@njit(cache=True)
def _lu(c, k, piv):
    """LU factorisation with partial pivoting of ``c[:k, :k]`` in place; returns False
    on an exactly zero pivot."""
    for j in range(k):
        m = j
        for i in range(j + 1, k):
            if abs(c[i, j]) > abs(c[m, j]):
                m = i
        piv[j] = m
        if c[m, j] == 0.0:
            return False
        if m != j:
            for q in range(k):
                c[j, q], c[m, q] = c[m, q], c[j, q]
        inv = 1.0 / c[j, j]
        for i in range(j + 1, k):
            c[i, j] *= inv
            f = c[i, j]
            if f != 0.0:
                for q in range(j + 1, k):
                    c[i, q] -= f * c[j, q]
    return True


@njit(cache=True)
def _lu_solve(c, k, piv, r, n_rhs):
    """Solve with :func:`_lu`'s factor for ``r[:k, :n_rhs]`` in place."""
    for j in range(k):
        m = piv[j]
        if m != j:
            for q in range(n_rhs):
                r[j, q], r[m, q] = r[m, q], r[j, q]
    for j in range(k):
        for i in range(j + 1, k):
            f = c[i, j]
            for q in range(n_rhs):
                r[i, q] -= f * r[j, q]
    for j in range(k - 1, -1, -1):
        inv = 1.0 / c[j, j]
        for q in range(n_rhs):
            r[j, q] *= inv
        for i in range(j):
            f = c[i, j]
            for q in range(n_rhs):
                r[i, q] -= f * r[j, q]


@njit(cache=True)
def _h_entry(t, s, diag, node_faces, node_nbrs, i, j):
    """``H_ij`` of the full-film matrix."""
    if i == j:
        return diag[s, i]
    for q in range(4):
        if node_nbrs[q, i] == j:
            return -t[s, node_faces[q, i]]
    return 0.0


@njit(cache=True)
def _sparse_columns(val, sym, ws, nz_rows, nz_count, gram, wf, wg, f0, x0, derivatives,
                    kset, k, col_of, col_node, base, diag, t, s, node_nbrs, node_faces,
                    ncol):  # fmt: skip
    """The new capacitance columns of :func:`solve_lcp` on the sparse factor: each column
    of ``W`` (the nodes of ``kset[:k]`` without one yet) forward-solved in the factor
    ordering as one contiguous row of ``ws`` (m, n), with its nonzero rows (its
    elimination-tree path), its Gram products with every column and ``W^T f0``,
    ``W^T x0`` over those rows. Returns the new number of columns."""
    n = f0.shape[0]
    perm, iperm = sym[spc._PERM], sym[spc._IPERM]
    c = ncol
    for q in range(k):
        i = kset[q]
        if col_of[i] >= 0:
            continue
        col_of[i] = c
        col_node[c] = i
        col = ws[c]
        col[:] = 0.0
        if base[i]:  # left the set: H_ii e_i
            col[iperm[i]] = diag[s, i]
        else:  # joined: H_A0,i
            for f in range(4):
                nb = node_nbrs[f, i]
                if nb < n and base[nb]:
                    col[iperm[nb]] = -t[s, node_faces[f, i]]
        spc.forward(val, sym, col.reshape((n, 1)))
        cnt = 0
        for j in range(n):
            if col[j] != 0.0:
                nz_rows[c, cnt] = j
                cnt += 1
        nz_count[c] = cnt
        c += 1
    top = c
    for c in range(ncol, top):
        col = ws[c]
        acc = 0.0
        a0 = a1 = a2 = a3 = 0.0
        for q in range(nz_count[c]):
            j = nz_rows[c, q]
            v = col[j]
            pj = perm[j]
            acc += v * f0[pj]
            if derivatives:
                a0 += v * x0[pj, 0]
                a1 += v * x0[pj, 1]
                a2 += v * x0[pj, 2]
                a3 += v * x0[pj, 3]
        wf[c] = acc
        wg[c, 0], wg[c, 1], wg[c, 2], wg[c, 3] = a0, a1, a2, a3
        for c2 in range(c + 1 if c >= ncol else top):
            short, other = (c, c2) if nz_count[c] <= nz_count[c2] else (c2, c)
            acc = 0.0
            for q in range(nz_count[short]):
                j = nz_rows[short, q]
                acc += ws[short, j] * ws[other, j]
            gram[c, c2] = acc
            gram[c2, c] = acc
    return top


@njit(cache=True)
def _balance(t, s, diag, rhs, node_faces, node_nbrs, x, i):
    """``(H x - f)_i`` of state ``s`` (the edges at p = 0: their pressure is in ``f``)."""
    v = diag[s, i] * x[i] - rhs[s, i]
    for c in range(4):
        nb = node_nbrs[c, i]
        if nb < x.size:
            v -= t[s, node_faces[c, i]] * x[nb]
    return v


@njit(cache=True)
def _start_residual(t, s, diag, rhs, node_faces, node_nbrs, x, a, res):
    """The residual ``res_i = f_i - (H x)_i`` of state ``s`` at the pressure ``x`` on the
    set ``a`` (0 elsewhere), and its size ``n max |res_i| / H_ii`` relative to ``max x``
    (``n`` nodes: the residual of a smooth pressure error shrinks like the square of the
    grid spacing)."""
    rmax = 0.0
    xmax = _TINY
    for i in range(x.size):
        if a[i]:
            v = -_balance(t, s, diag, rhs, node_faces, node_nbrs, x, i)
            res[i] = v
            rmax = max(rmax, abs(v) / diag[s, i])
            xmax = max(xmax, x[i])
        else:
            res[i] = 0.0
    return rmax / xmax * x.size


@njit(cache=True)
def _corrected_backward(ab, val, sym, work, g1, x, base, k, kset, kcol, w, ws, nz_rows,
                        nz_count, r):  # fmt: skip
    """The end of a capacitance-corrected solve of one right-hand side: ``x`` (n,)
    forward-solved on the factor of ``M(base)``, ``r[:k, 0]`` the capacitance system's
    solution for the nodes ``kset[:k]`` (their columns ``kcol[:k]`` of ``W``: ``w``, or
    ``ws`` with its nonzero rows on the sparse factor). Subtracts ``W r``, solves
    backward and sets the nodes that joined the set to their entries of ``r``."""
    n = x.size
    sparse = val.size > 0
    perm = sym[spc._PERM]
    for b in range(k):
        c = kcol[b]
        u = r[b, 0]
        if sparse:  # the column's nonzeros only (factor order)
            for q in range(nz_count[c]):
                j = nz_rows[c, q]
                x[perm[j]] -= ws[c, j] * u
        else:
            for i in range(n):
                x[i] -= w[i, c] * u
    _solve1(ab, val, sym, x, work, g1, False)
    for b in range(k):
        j = kset[b]
        if not base[j]:
            x[j] = r[b, 0]


@njit(cache=True)
def _stale_solve(ab, val, sym, work, g1, z, base, k, kset, kcol, w, ws, nz_rows, nz_count,
                 cmat, piv, r):  # fmt: skip
    """``z <- M(A)^-1 z`` on the final set ``A`` of the state just solved by
    :func:`solve_lcp`: its factor of ``M(base)`` with the capacitance correction of its
    last iteration (``kset[:k]`` the nodes of ``A xor base``, ``kcol`` their columns of
    ``W`` (``w``, or ``ws`` on the sparse factor), ``cmat``/``piv`` the LU of its
    capacitance matrix); ``z`` is zero outside ``A`` on return only where the caller
    zeroes it. One forward and one backward solve."""
    n = z.size
    sparse = val.size > 0
    perm = sym[spc._PERM]
    for a in range(k):
        i = kset[a]
        r[a, 0] = 0.0 if base[i] else z[i]
    for j in range(n):
        if not base[j]:
            z[j] = 0.0
    _solve1(ab, val, sym, z, work, g1, True)
    if k > 0:
        for a in range(k):
            c = kcol[a]
            acc = 0.0
            if sparse:
                for q in range(nz_count[c]):
                    j = nz_rows[c, q]
                    acc += ws[c, j] * z[perm[j]]
            else:
                for i in range(n):
                    acc += w[i, c] * z[i]
            r[a, 0] -= acc
        _lu_solve(cmat, k, piv, r, 1)
    _corrected_backward(ab, val, sym, work, g1, z, base, k, kset, kcol, w, ws, nz_rows,
                        nz_count, r)  # fmt: skip


@njit(cache=True)
def _chain_start(ab, val, sym, work, g1, t, s, diag, rhs, node_faces, node_nbrs, active, p,
                 base, step, rot_pos, rot_base, p_prev, warm, keep, tol, r_s, pc, ac, res, z,
                 x, k, kset, kcol, w, ws, nz_rows, nz_count, cmat, piv, r):  # fmt: skip
    """The starting set of state ``s`` (written into ``active[s]``) predicted from the
    solved state ``s - 1`` rotated with the journal (node ``j`` of state ``s - 1`` is at
    position ``rot_pos[rot_base[j] + step[s]]`` of state ``s``, listed in ``r_s``), by
    one stale-factor step: the rotated pressure ``pc`` of ``s - 1`` on its rotated set
    ``ac``, corrected by ``M(A)^-1`` of ``s - 1`` (:func:`_stale_solve`: its factor and
    capacitance correction, still in place) applied to the residual of state ``s``
    (rotated back), and the active-set test of the LCP on the corrected pressure. With a
    warm start of its own (``warm[s]``: ``active[s]`` with its pressure ``p_prev[s]``,
    e.g. the previous Newton iterate's), that start is kept where its residual
    (:func:`_start_residual`) is at most ``keep`` (``p_prev`` empty: always). Only the
    start changes: the LCP from it gives the same solution."""
    n = x.size
    for j in range(n):
        i = rot_pos[rot_base[j] + step[s]]
        r_s[j] = i
        ac[i] = active[s - 1, j]
        pc[i] = p[s - 1, j]
    if warm[s]:
        if p_prev.shape[0] == 0:
            return
        if _start_residual(t, s, diag, rhs, node_faces, node_nbrs, p_prev[s], active[s],
                           z) <= keep:  # fmt: skip
            return
    _start_residual(t, s, diag, rhs, node_faces, node_nbrs, pc, ac, res)
    for j in range(n):
        z[j] = res[r_s[j]]
    _stale_solve(ab, val, sym, work, g1, z, base, k, kset, kcol, w, ws, nz_rows, nz_count,
                 cmat, piv, r)  # fmt: skip
    pmax = _TINY
    for j in range(n):
        i = r_s[j]
        x[i] = pc[i] + z[j] if ac[i] else 0.0
        pmax = max(pmax, x[i])
    thr = -tol * pmax
    act = active[s]
    for i in range(n):
        if ac[i]:
            act[i] = not (x[i] < thr)
        else:
            act[i] = _balance(t, s, diag, rhs, node_faces, node_nbrs, x, i) / diag[s, i] < thr


@njit(cache=True)
def solve_lcp(
    t, diag, rhs, active, tol, max_iter, kd, kmax, forces, derivatives,
    dt, db, p_a, face_a, face_b, n_tf, dh_face, rate,
    inner, inner_a, inner_b, band_idx, node_faces, node_nbrs, sym,
    step, rot_pos, rot_base, p_prev, warm, keep,
):  # fmt: skip
    """Primal-dual active-set LCP of every state (the iteration of
    :func:`texstab.film.lcp.active_set_lcp` on the restricted matrix ``M(A)`` of
    :func:`texstab.film.reynolds_lcp.solve_states`) and, with ``derivatives``, the exact
    adjoint Jacobians of its forces (:func:`texstab.film.reynolds_lcp.jacobians`), one
    state after the other, with one Cholesky factorisation per state where the active set
    moves little.

    ``M0 = M(A0) = L L^T`` of the starting set ``A0`` is factorised once. A later set
    ``A`` differs from it on ``K = A xor A0``: nodes ``D`` that left it (``x_D = 0``) and
    nodes ``N`` that joined it. Its solution is that of the bordered system on ``M0``::

        [M0   B    E_D] [y  ]   [f_A0]
        [B^T  H_NN  0 ] [x_N] = [f_N ]      B = H_A0,N,
        [E_D^T 0    0 ] [mu ]   [0   ]

    i.e. with ``W = L^-1 [B, E_D diag(H_DD)]`` (one forward solve per node of ``K``, done
    when the node first differs from ``A0``; the ``D`` columns scaled so that every block
    is of the size of ``H``) and the Gram matrix ``W^T W`` (kept as columns are added),
    the capacitance system ``(blockdiag(H_NN, 0) - W^T W) u = [f_N; 0] - W^T L^-1 f_A0``
    (``k x k``, LU with partial pivoting), then ``y = L^-T (L^-1 f_A0 - W u)`` (one
    backward solve per iteration) and ``x_N = u_N``: exact in exact arithmetic. When
    ``K`` would need more than ``kmax`` columns, ``M(A)`` is factorised afresh and becomes
    ``M0``. The adjoint ``lam = M(A)^-1 (-G_A^T)`` is the same correction of
    ``L^-1 (-G_A0^T)``, forward-solved with the factorisation, on the same capacitance
    factor, then one four-wide backward solve.

    The factorisation is the band Cholesky (``kd``) when ``sym`` is empty, else the sparse
    Cholesky of its symbolic analysis (``sym``:
    :attr:`texstab.film.sparse_cholesky.SparseCholesky.arrays`).

    ``active`` (S, n) holds the starting sets and is overwritten with the final ones.
    With ``step`` (S,) (not empty) every state after the first starts from the
    prediction of :func:`_chain_start` (from the solved state before it, rotated with the
    journal by ``step``, ``rot_pos``, ``rot_base``), or from its own start ``active[s]``
    where ``warm[s]`` and the residual of its pressure ``p_prev[s]`` is at most ``keep``
    (``p_prev`` empty: its own start wherever ``warm[s]``); the solutions do not depend
    on the starts.
    Returns ``p (S, n), iterations (S,) (linear systems solved), factorisations (S,),
    converged (S,), violation (S,), ds (S, 4, 4), dr (S, 4, 4), info (S,)`` (``ds``,
    ``dr`` the derivatives of the pressure integrals w.r.t. ``e`` and ``edot``, zero for
    unconverged states and without ``derivatives``; ``info`` nonzero where a Cholesky
    factorisation failed (LAPACK's info) or, -1, a capacitance matrix was singular: that
    state stops there).
    """
    s_n, n = diag.shape
    p = np.zeros((s_n, n))
    iterations = np.zeros(s_n, dtype=np.intp)
    factorisations = np.zeros(s_n, dtype=np.intp)
    converged = np.zeros(s_n, dtype=np.bool_)
    violation = np.zeros(s_n)
    info = np.zeros(s_n, dtype=np.intp)
    ds = np.zeros((s_n, 4, 4))
    dr = np.zeros((s_n, 4, 4))
    sparse = sym[spc._SN].size > 0
    ab = np.empty((0 if sparse else n, kd + 1))
    val = np.empty(sym[spc._SIZES][0] if sparse else 0)
    stack = np.empty(sym[spc._SIZES][1] if sparse else 0)
    g1 = np.empty((n if sparse else 0, 1))
    g4 = np.empty((n if sparse else 0, 4))
    g5 = np.empty((n if sparse else 0, 5))
    f0 = np.empty(n)
    x0 = np.empty((n, 4))
    m = kmax + 4  # room for a last group of four
    # W: band order (n, m) on the band, factor order (m, n) with nonzero rows on the sparse
    w = np.empty((0 if sparse else n, m))
    ws = np.empty((m if sparse else 0, n))
    nz_rows = np.empty((m if sparse else 0, n), dtype=np.intp)
    nz_count = np.zeros(m, dtype=np.intp)
    perm = sym[spc._PERM]
    gram = np.empty((m, m))
    wf = np.empty(m)
    wg = np.empty((m, 4))
    col_of = np.full(n, -1, dtype=np.intp)  # column of W of each node, or -1
    col_node = np.empty(m, dtype=np.intp)
    col_start = np.empty(m, dtype=np.intp)  # first nonzero row of each column
    kset = np.empty(n, dtype=np.intp)
    cmat = np.empty((m, m))
    piv = np.empty(m, dtype=np.intp)
    r = np.empty((m, 4))
    x = np.empty(n)
    lam = np.zeros((n + 1, 4))  # row n: the edge (lam = 0)
    base = np.empty(n, dtype=np.bool_)
    work = _scratch()
    chain = step.size > 0
    r_s = np.empty(n if chain else 0, dtype=np.intp)
    pc = np.empty(n if chain else 0)
    ac = np.empty(n if chain else 0, dtype=np.bool_)
    res = np.empty(n if chain else 0)
    z = np.empty(n if chain else 0)
    kcol = np.empty(m, dtype=np.intp)  # the columns of kset[:k_last] of the last state
    k_last = 0
    for s in range(s_n):
        if chain and s > 0 and converged[s - 1] and info[s - 1] == 0:
            _chain_start(ab, val, sym, work, g1, t, s, diag, rhs, node_faces, node_nbrs,
                         active, p, base, step, rot_pos, rot_base, p_prev, warm, keep, tol,
                         r_s, pc, ac, res, z, x, k_last, kset, kcol, w, ws, nz_rows, nz_count,
                         cmat, piv, r)  # fmt: skip
        act = active[s]
        ncol = 0
        k = 0
        code = 0
        for _ in range(max_iter):
            # K = A xor A0 and the nodes of K without a column yet
            k = 0
            fresh = 0
            if factorisations[s] > 0:
                for i in range(n):
                    if act[i] != base[i]:
                        kset[k] = i
                        k += 1
                        if col_of[i] < 0:
                            fresh += 1
            if factorisations[s] == 0 or ncol + fresh > kmax:
                for c in range(ncol):
                    col_of[col_node[c]] = -1
                ncol = 0
                k = 0
                fresh = 0
                for i in range(n):
                    base[i] = act[i]
                code = _factor_base(ab, val, sym, stack, g1, g4, g5, f0, x0, t, s, diag, rhs,
                                    base, forces, derivatives, inner, inner_a, inner_b,
                                    band_idx, work)  # fmt: skip
                factorisations[s] += 1
                if code != 0:
                    break
            if fresh > 0 and sparse:
                ncol = _sparse_columns(val, sym, ws, nz_rows, nz_count, gram, wf, wg, f0, x0,
                                       derivatives, kset, k, col_of, col_node, base, diag, t,
                                       s, node_nbrs, node_faces, ncol)  # fmt: skip
            elif fresh > 0:  # the new columns of W and their Gram products
                top = ncol + (fresh + 3) // 4 * 4
                for i in range(n):
                    for c in range(ncol, top):
                        w[i, c] = 0.0
                c = ncol
                for q in range(k):
                    i = kset[q]
                    if col_of[i] >= 0:
                        continue
                    col_of[i] = c
                    col_node[c] = i
                    if base[i]:  # left the set: H_ii e_i
                        w[i, c] = diag[s, i]
                        col_start[c] = i
                    else:  # joined: H_A0,i
                        col_start[c] = n
                        for f in range(4):
                            nb = node_nbrs[f, i]
                            if nb < n and base[nb]:
                                w[nb, c] = -t[s, node_faces[f, i]]
                                col_start[c] = min(col_start[c], nb)
                    c += 1
                for c in range(ncol + fresh, top):
                    col_start[c] = n  # padding: zero columns
                for c in range(ncol, top, 4):  # forward sweeps from each group's first row
                    r0 = min(col_start[c], col_start[c + 1], col_start[c + 2],
                             col_start[c + 3])  # fmt: skip
                    band_forward(ab, w, c, min(r0, n))
                for c in range(ncol, top):
                    for c2 in range(top):
                        gram[c, c2] = 0.0
                    wf[c] = 0.0
                    for q in range(4):
                        wg[c, q] = 0.0
                    for j in range(col_start[c], n):
                        v = w[j, c]
                        for c2 in range(top):
                            gram[c, c2] += v * w[j, c2]
                        wf[c] += v * f0[j]
                        if derivatives:
                            for q in range(4):
                                wg[c, q] += v * x0[j, q]
                for c in range(ncol, top):
                    for c2 in range(ncol):
                        gram[c2, c] = gram[c, c2]
                ncol += fresh
            for i in range(n):
                x[i] = f0[i]
            if k > 0:  # the capacitance system
                for a in range(k):
                    i = kset[a]
                    ca = col_of[i]
                    for b in range(k):
                        j = kset[b]
                        h = 0.0
                        if not base[i] and not base[j]:
                            h = _h_entry(t, s, diag, node_faces, node_nbrs, i, j)
                        cmat[a, b] = h - gram[ca, col_of[j]]
                    r[a, 0] = (0.0 if base[i] else rhs[s, i]) - wf[ca]
                if not _lu(cmat, k, piv):
                    code = -1
                    break
                _lu_solve(cmat, k, piv, r, 1)
                for b in range(k):
                    kcol[b] = col_of[kset[b]]
            _corrected_backward(ab, val, sym, work, g1, x, base, k, kset, kcol, w, ws,
                                nz_rows, nz_count, r)  # fmt: skip
            for i in range(n):
                if not act[i]:
                    x[i] = 0.0
            iterations[s] += 1
            pmax = x[0]
            for i in range(n):
                p[s, i] = x[i]
                if x[i] > pmax:
                    pmax = x[i]
            thr = -tol * max(pmax, _TINY)
            smin = np.inf
            changed = False
            for i in range(n):
                if act[i]:
                    st = x[i]
                else:  # the slack (H p - f)_i / H_ii, the edges at p = 0 (in f)
                    v = diag[s, i] * x[i] - rhs[s, i]
                    for c in range(4):
                        nb = node_nbrs[c, i]
                        if nb < n:
                            v -= t[s, node_faces[c, i]] * x[nb]
                    st = v / diag[s, i]
                smin = min(smin, st)
                if st < thr:
                    act[i] = not act[i]  # a violated node switches sides
                    changed = True
            if not changed:
                converged[s] = True
                violation[s] = 0.0
                break
            violation[s] = smin / thr * tol
        if code != 0:
            info[s] = code
        for i in range(n):
            p[s, i] = max(p[s, i], 0.0) if act[i] else 0.0
        if derivatives and converged[s]:
            # lam = M(A)^-1 (-G_A^T): x0 corrected on the capacitance factor
            for i in range(n):
                for q in range(4):
                    lam[i, q] = x0[i, q]
            if k > 0:
                for a in range(k):
                    i = kset[a]
                    ca = col_of[i]
                    for q in range(4):
                        r[a, q] = (0.0 if base[i] else -forces[q, i]) - wg[ca, q]
                _lu_solve(cmat, k, piv, r, 4)
                for b in range(k):
                    c = col_of[kset[b]]
                    if sparse:
                        for q in range(nz_count[c]):
                            j = nz_rows[c, q]
                            v = ws[c, j]
                            i = perm[j]
                            for q4 in range(4):
                                lam[i, q4] -= v * r[b, q4]
                    else:
                        for i in range(n):
                            v = w[i, c]
                            for q4 in range(4):
                                lam[i, q4] -= v * r[b, q4]
            _backward4(ab, val, sym, lam, g4)
            for b in range(k):
                j = kset[b]
                if not base[j]:
                    for q in range(4):
                        lam[j, q] = r[b, q]
            for i in range(n):
                if not act[i]:
                    for q in range(4):
                        lam[i, q] = 0.0
            _contract(lam, p[s], p_a, dt, db, s, face_a, face_b, n_tf, dh_face, rate, ds[s],
                      dr[s])  # fmt: skip
        k_last = k if code == 0 else 0  # kcol[:k] holds the columns of its last solve
        for c in range(ncol):
            col_of[col_node[c]] = -1
    return p, iterations, factorisations, converged, violation, ds, dr, info


@njit(cache=True)
def _contract(lam, ps, p_a, dt, db, s, face_a, face_b, n_tf, dh_face, rate, ds, dr):
    """``ds = -dlam . (dq/dh0) dh0/de`` and ``dr = -lam^T rate`` (4, 4) of one state from
    its adjoint ``lam`` (n+1, 4) (``lam`` already carries the minus sign of ``-G^T``);
    ``dh_face`` (4, F), ``rate`` (4, n)."""
    n = ps.size
    acc = np.zeros(16)  # ds row-major
    for f in range(face_a.size):
        a, b = face_a[f], face_b[f]
        w = dt[s, f] * ((ps[a] if a < n else p_a) - (ps[b] if b < n else p_a))
        if f < n_tf:
            w += db[s, f]
        h0, h1, h2, h3 = dh_face[0, f], dh_face[1, f], dh_face[2, f], dh_face[3, f]
        for k in range(4):
            v = (lam[a, k] - lam[b, k]) * w
            acc[4 * k] += v * h0
            acc[4 * k + 1] += v * h1
            acc[4 * k + 2] += v * h2
            acc[4 * k + 3] += v * h3
    for k in range(4):
        for c in range(4):
            ds[k, c] = acc[4 * k + c]
            acc[4 * k + c] = 0.0
    for i in range(n):
        r0, r1, r2, r3 = rate[0, i], rate[1, i], rate[2, i], rate[3, i]
        for k in range(4):
            v = lam[i, k]
            acc[4 * k] += v * r0
            acc[4 * k + 1] += v * r1
            acc[4 * k + 2] += v * r2
            acc[4 * k + 3] += v * r3
    for k in range(4):
        for c in range(4):
            dr[k, c] = acc[4 * k + c]
