"""Compiled kernels of the Reynolds LCP hot path (numba ``@njit(cache=True)``).

They implement, state by state and node by node, the formulas defined once in
:mod:`texstab.film.reynolds` (face coefficients, the full-film balance ``H p - f``, the
flux sensitivities) and in :mod:`texstab.film.reynolds_lcp` (restricted band matrix,
active-set iteration, adjoint Jacobians); ``tests/film/test_kernels.py`` shows they equal
those reference definitions to round-off on random states. What the kernels add is only
speed: no per-operation interpreter overhead, one pass over the data of a state, and a
banded Cholesky factorisation written for the band widths of film meshes.

numba is a runtime dependency: importing this module without it fails (no slow path is
substituted). ``cache=True`` compiles each kernel once per install (into
``__pycache__``, or numba's user cache directory when that is not writable); see
docs/performance.md for the first-use cost.

Band storage throughout: LAPACK lower band layout as a C-ordered ``(n, kd+1)`` array,
``ab[j, i] = L[j+i, j]`` (Fortran ``(kd+1, n)``).
"""

from __future__ import annotations

import math

import llvmlite.binding as llvm
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address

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


def _lapack(name: str, n_args: int) -> types.ExternalFunction:
    """LAPACK routine ``name`` of scipy's own LAPACK (``scipy.linalg.cython_lapack``) as a
    named external symbol, callable from compiled code with pointer arguments (Fortran
    convention). The symbol is bound to the routine's address in every process, so the
    cached machine code stays valid."""
    symbol = f"texstab_{name}"
    llvm.add_symbol(symbol, get_cython_function_address("scipy.linalg.cython_lapack", name))
    return types.ExternalFunction(symbol, types.void(*([types.voidptr] * n_args)))


_DPBTRF = _lapack("dpbtrf", 6)  # uplo, n, kd, ab, ldab, info
_DPBTRS = _lapack("dpbtrs", 9)  # uplo, n, kd, nrhs, ab, ldab, b, ldb, info
_LOWER = ord("L")


@njit(cache=True)
def _scratch():
    """int32 scratch for the LAPACK scalars: [0:6] sizes and info, [7] the 'L' of uplo."""
    work = np.zeros(8, dtype=np.int32)
    work[7] = _LOWER
    return work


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
def band_solve(ab, x, n_rhs, ldx, work):
    """LAPACK ``dpbtrs``: solve ``L L^T y = x`` in place with the factor of
    :func:`band_cholesky` for ``n_rhs`` right-hand sides stored as rows of ``x``
    (Fortran ``(ldx, n_rhs)``, ``ldx >= n``); returns ``info``."""
    n, k1 = ab.shape
    work[0] = n
    work[1] = k1 - 1
    work[2] = n_rhs
    work[3] = k1
    work[4] = ldx
    work[5] = 0
    _DPBTRS(work[7:].ctypes, work[0:].ctypes, work[1:].ctypes, work[2:].ctypes, ab.ctypes,
            work[3:].ctypes, x.ctypes, work[4:].ctypes, work[5:].ctypes)  # fmt: skip
    return work[5]


@njit(cache=True)
def band_solve4(ab, x):
    """Solve ``L L^T y = x`` in place for four right-hand sides ``x`` (n, 4) (C order:
    the four values of a node side by side) with the factor of :func:`band_cholesky`.
    Same operations as ``dpbtrs`` column by column, but one sweep over the factor for
    all four (LAPACK's ``dpbtrs`` makes eight)."""
    n, k1 = ab.shape
    kd = k1 - 1
    for j in range(n):
        inv = 1.0 / ab[j, 0]
        x0 = x[j, 0] * inv
        x1 = x[j, 1] * inv
        x2 = x[j, 2] * inv
        x3 = x[j, 3] * inv
        x[j, 0] = x0
        x[j, 1] = x1
        x[j, 2] = x2
        x[j, 3] = x3
        for i in range(1, min(kd, n - 1 - j) + 1):
            a = ab[j, i]
            x[j + i, 0] -= a * x0
            x[j + i, 1] -= a * x1
            x[j + i, 2] -= a * x2
            x[j + i, 3] -= a * x3
    for j in range(n - 1, -1, -1):
        a0 = x[j, 0]
        a1 = x[j, 1]
        a2 = x[j, 2]
        a3 = x[j, 3]
        for i in range(1, min(kd, n - 1 - j) + 1):
            a = ab[j, i]
            a0 -= a * x[j + i, 0]
            a1 -= a * x[j + i, 1]
            a2 -= a * x[j + i, 2]
            a3 -= a * x[j + i, 3]
        inv = 1.0 / ab[j, 0]
        x[j, 0] = a0 * inv
        x[j, 1] = a1 * inv
        x[j, 2] = a2 * inv
        x[j, 3] = a3 * inv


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
def solve_lcp(
    t, diag, rhs, active, tol, max_iter, kd,
    inner, inner_a, inner_b, band_idx, node_faces, node_nbrs,
):  # fmt: skip
    """Primal-dual active-set LCP of every state (the iteration of
    :func:`texstab.film.lcp.active_set_lcp` on the restricted matrix of
    :func:`texstab.film.reynolds_lcp.solve_states`), one state after the other.

    ``active`` (S, n) holds the starting sets and is overwritten with the final ones.
    Returns ``p (S, n), iterations (S,), converged (S,), violation (S,), factors
    (S, n, kd+1), info (S,)`` (``info`` nonzero where a Cholesky factorisation failed;
    that state stops there).
    """
    s_n, n = diag.shape
    p = np.zeros((s_n, n))
    iterations = np.zeros(s_n, dtype=np.intp)
    converged = np.zeros(s_n, dtype=np.bool_)
    violation = np.zeros(s_n)
    info = np.zeros(s_n, dtype=np.intp)
    factors = np.empty((s_n, n, kd + 1))
    x = np.empty(n)
    work = _scratch()
    for s in range(s_n):
        act = active[s]
        ab = factors[s]
        for _ in range(max_iter):
            _restricted_band(ab, t, s, diag, act, inner, inner_a, inner_b, band_idx)
            for i in range(n):
                x[i] = rhs[s, i] if act[i] else 0.0
            code = band_cholesky(ab, work)
            if code == 0:
                code = band_solve(ab, x, 1, n, work)
            if code != 0:
                info[s] = code
                break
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
                    w = diag[s, i] * x[i] - rhs[s, i]
                    for c in range(4):
                        nb = node_nbrs[c, i]
                        if nb < n:
                            w -= t[s, node_faces[c, i]] * x[nb]
                    st = w / diag[s, i]
                smin = min(smin, st)
                if st < thr:
                    act[i] = not act[i]  # a violated node switches sides
                    changed = True
            if not changed:
                converged[s] = True
                violation[s] = 0.0
                break
            violation[s] = smin / thr * tol
        for i in range(n):
            p[s, i] = max(p[s, i], 0.0) if act[i] else 0.0
    return p, iterations, converged, violation, factors, info


@njit(cache=True)
def adjoint_jacobians(
    factors, active, p, p_a, dt, db, forces, face_a, face_b, n_tf, dh_face_t, rate_t,
):  # fmt: skip
    """:func:`texstab.film.reynolds_lcp.jacobians`: ``lam = H_AA^-1 G_A^T`` on the
    factors, then ``ds = -dlam . (dq/dh0) dh0/de`` and ``dr = -lam^T rate``, each
    (S, 4, 4). ``dh_face_t`` (F, 4) and ``rate_t`` (n, 4) are the transposed tables."""
    s_n, n = p.shape
    nf = face_a.size
    ds = np.zeros((s_n, 4, 4))
    dr = np.zeros((s_n, 4, 4))
    lam = np.zeros((n + 1, 4))  # row n: the edge (lam = 0)
    g = np.empty(4)
    for s in range(s_n):
        act = active[s]
        for i in range(n):
            for k in range(4):
                lam[i, k] = -forces[k, i] if act[i] else 0.0
        band_solve4(factors[s], lam[:n])
        ps = p[s]
        for f in range(nf):
            a, b = face_a[f], face_b[f]
            w = dt[s, f] * ((ps[a] if a < n else p_a) - (ps[b] if b < n else p_a))
            if f < n_tf:
                w += db[s, f]
            for k in range(4):
                g[k] = (lam[a, k] - lam[b, k]) * w
            for k in range(4):
                for c in range(4):
                    ds[s, k, c] += g[k] * dh_face_t[f, c]
        for i in range(n):
            for k in range(4):
                for c in range(4):
                    dr[s, k, c] += lam[i, k] * rate_t[i, c]
    return ds, dr
