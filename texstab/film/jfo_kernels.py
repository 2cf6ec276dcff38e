"""Compiled active-set loop of the mixed (JFO) complementarity problem of one film state.

:func:`mixed_active_set` is :func:`texstab.film.jfo.solve_mixed`'s iteration in one
compiled call (numba ``@njit(cache=True)``): per iteration it assembles the mixed band
matrix of the current partition (the scatter of :func:`texstab.film.reynolds.mixed_band`
from its partition-independent parts, which are computed once per state), factorises
it with LAPACK ``dgbtrf``, solves with ``dgbtrs`` (scipy's own LAPACK, called through
its Cython addresses) and applies the same complementarity test; the Python overhead
of an iteration (assembly, the LAPACK wrappers, the tests: about a third of it at
48 x 12) goes. Same operations in the same order as the numpy loop, so the same
factors and iterates. From the crossover mesh size on
(:func:`~texstab.film.sparse_lu.mixed_factor`) the matrix is factorised instead by the
sparse LU of :mod:`~texstab.film.sparse_lu` (nested dissection, no pivoting: the same
solution to round-off), its factors held in the same buffers.

numba is a runtime dependency (as for :mod:`texstab.film.kernels`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .lapack import external
from .sparse_cholesky import _DIAG, _SIZES, NO_FACTOR
from .sparse_lu import PIVOT_TOL, SPARSE_MARK, factorise, solve1, stored_factor

_DGBTRF = external("dgbtrf", 8)  # m, n, kl, ku, ab, ldab, ipiv, info
_DGBTRS = external("dgbtrs", 11)  # trans, n, kl, ku, nrhs, ab, ldab, ipiv, b, ldb, info


@njit(cache=True)
def _gb_ints(n, kd):
    """int32 scalar arguments of ``dgbtrf``/``dgbtrs`` on an ``n`` x ``n`` band with
    ``kl = ku = kd``: [0] n, [1] kd, [2] ldab = 3 kd + 1, [3] info, [4] nrhs = 1, [5] 'N'."""
    ints = np.zeros(6, dtype=np.int32)
    ints[0] = n
    ints[1] = kd
    ints[2] = 3 * kd + 1
    ints[4] = 1
    ints[5] = ord("N")
    return ints


def factorisations(args: tuple, result: tuple) -> int:
    """The LUs computed by the call ``mixed_active_set(*args)`` that returned ``result``
    (instrumentation: one per solve, less the first when the factors were given)."""
    return int(result[2]) - (1 if args[17] else 0)  # args[17]: ``factored``

#: :func:`mixed_active_set` status codes
CONVERGED, NOT_CONVERGED, LU_FAILED, SOLVE_FAILED = 0, 1, 2, 3


@njit(cache=True)
def mixed_active_set(
    kd, gb_diag, gb_ab, gb_ba, target, up, diag_p, diag_r, t_in, a_in, b_in, b_abs, rhs,
    active, max_iter, ab, piv, factored, sym,
):  # fmt: skip
    """Active-set iteration of ``H p - (D + diag(storage)) r = rhs`` (band order).

    ``kd``: half bandwidth; ``gb_diag`` (n,), ``gb_ab``, ``gb_ba`` (Fi,) and ``target``
    (n_tf,): flat indices in the ``(3 kd + 1, n)`` Fortran band of the diagonal, of the
    inner faces' (row a, column b) and (row b, column a) entries and of the theta faces'
    (downstream, upstream) entries; ``up`` (n_tf,) upstream nodes of the theta faces;
    ``diag_p``, ``diag_r`` (n,) the diagonal of a pressurised and of a ruptured node;
    ``t_in``, ``a_in``, ``b_in`` (Fi,) the inner faces' transmissibilities and nodes;
    ``b_abs`` (n_tf,) ``|B_f|``; ``rhs`` (n,); ``active`` (n,) the starting partition;
    ``ab`` (n, 3 kd + 1) (C order: its transpose is LAPACK's Fortran ``(3 kd + 1, n)``
    band) and ``piv`` (n,) int32: filled with the LU factors of the last matrix and its
    pivots (LAPACK's, 1-based); with ``factored`` they already hold those of the
    matrix of ``active`` (the same state's, e.g. an earlier march of the same motion),
    and the first iteration only solves.

    ``sym``: ``SparseCholesky.arrays`` of the sparse LU
    (:func:`~texstab.film.sparse_lu.mixed_factor`; the index arguments are then those
    of its storage, :class:`~texstab.film.sparse_lu.MixedLU`, whose ``2 nnz`` entries
    fill the start of ``ab``; ``piv`` is not used), or ``NO_FACTOR`` (the band).

    Returns ``(x, act, iterations, status, info)``: the unknowns of the last solve
    (``p`` on ``act``, ``r`` elsewhere), the partition (that of the factors when
    converged), the number of solves, a status code and LAPACK's ``info`` (the sparse
    LU's: 1 + the factor row of a pivot below ``PIVOT_TOL`` times the largest diagonal
    entry).
    """
    n = rhs.size
    flat = ab.ravel()
    x = np.empty(n)
    act = active.copy()
    ints = _gb_ints(n, kd)
    sparse = sym[_DIAG].size > 0
    size = 2 * sym[_SIZES][0] if sparse else flat.size
    stack = np.empty(sym[_SIZES][1] if sparse else 0)
    work = np.empty(n if sparse else 0)
    status = NOT_CONVERGED
    it = 0
    for it in range(1, max_iter + 1):
        if it > 1 or not factored:
            flat[:size] = 0.0
            for i in range(n):
                flat[gb_diag[i]] = diag_p[i] if act[i] else diag_r[i]
            for f in range(t_in.size):
                flat[gb_ab[f]] = -t_in[f] * (1.0 if act[b_in[f]] else 0.0)
                flat[gb_ba[f]] = -t_in[f] * (1.0 if act[a_in[f]] else 0.0)
            for f in range(up.size):
                if not act[up[f]]:
                    flat[target[f]] = b_abs[f]
            if sparse:
                dmax = 0.0
                for i in range(n):
                    dmax = max(dmax, abs(flat[gb_diag[i]]))
                ints[3] = factorise(flat, sym, size // 2, stack, PIVOT_TOL * dmax)
            else:
                _DGBTRF(ints[0:].ctypes, ints[0:].ctypes, ints[1:].ctypes, ints[1:].ctypes,
                        ab.ctypes, ints[2:].ctypes, piv.ctypes, ints[3:].ctypes)  # fmt: skip
            if ints[3] != 0:
                status = LU_FAILED
                break
        x[:] = rhs
        if sparse:
            solve1(flat, sym, size // 2, x, x, work)
        else:
            _DGBTRS(ints[5:].ctypes, ints[0:].ctypes, ints[1:].ctypes, ints[1:].ctypes,
                    ints[4:].ctypes, ab.ctypes, ints[2:].ctypes, piv.ctypes, x.ctypes,
                    ints[0:].ctypes, ints[3:].ctypes)  # fmt: skip
        if ints[3] != 0:
            status = SOLVE_FAILED
            break
        new, changed = next_partition(x, act)
        if not changed:
            status = CONVERGED
            break
        act = new
    return x, act, it, status, ints[3]


@njit(cache=True)
def next_partition(x, act):
    """The active-set test of :func:`mixed_active_set`: the partition ``act`` (n,)
    moved by the unknowns ``x`` (n,) of a solve with it (a pressurised node whose
    pressure is negative ruptures, a ruptured node whose void fraction is negative
    fills). Returns ``(new, changed)``."""
    n = x.size
    pmax = 0.0
    for i in range(n):
        if act[i] and abs(x[i]) > pmax:
            pmax = abs(x[i])
    tol = 1e-10 * max(pmax, 1e-300)
    changed = False
    new = act.copy()
    for i in range(n):
        if act[i]:
            if x[i] < -tol:
                new[i] = False
                changed = True
        elif x[i] < -1e-10:
            new[i] = True
            changed = True
    return new, changed


def linear_period(kd, lu, piv, active, p0, r0, h, void0, vol, a1, a2, d1, d2, check=True):
    """A period of solved steps marched from another state with the same partitions
    (:func:`texstab.film.periodic._shifted_period`): step ``k``'s unknowns move by
    ``A_k^-1 vol (a1 d1 + a2 d2)`` with ``d1``, ``d2`` (n,) the changes of its two
    previous void contents (those entering the period, then the steps' own).

    ``lu`` (Nt, n, 3 kd + 1), ``piv`` (Nt, n) (1-based): the steps' factors as filled by
    :func:`mixed_active_set`; ``active``, ``p0``, ``r0``, ``h``, ``void0`` (Nt, n): the
    steps' partitions, solutions, plain films and void contents. Returns ``(k, p, r)``:
    the new pressures and void fractions (Nt, n), clipped as the solver clips them, and
    ``k = Nt`` if every step keeps its complementarity conditions, else the first step
    that does not (its rows and the later ones are not set). With ``check`` false the
    conditions are not tested (every step is taken, clipped; ``k = Nt``): the affine
    map of these partitions, applied where they no longer hold; the fourth output
    ``pred`` (Nt, n) is then the partition each step's test would move to (the
    active-set iteration's next partition), a start for marching that period again.
    The factors are the band's or the sparse LU's, as their pivots record
    (:func:`~texstab.film.sparse_lu.stored_factor`; every step's the same).
    """
    mixed = stored_factor(piv[0])
    sparse = piv[:, 0] == SPARSE_MARK
    if sparse.any() and not sparse.all():
        raise ValueError("linear_period: the steps' factors are of different kinds")
    sym = NO_FACTOR if mixed is None else mixed.chol.arrays
    return _linear_period(kd, lu, piv, active, p0, r0, h, void0, vol, a1, a2, d1, d2, check,
                          sym)  # fmt: skip


@njit(cache=True)
def _linear_period(kd, lu, piv, active, p0, r0, h, void0, vol, a1, a2, d1, d2, check, sym):
    """:func:`linear_period` with ``sym`` the sparse LU's analysis arrays or ``NO_FACTOR``."""
    nt, n = active.shape
    p = np.zeros((nt, n))
    r = np.zeros((nt, n))
    pred = active.copy()
    x = np.empty(n)
    d1 = d1.copy()
    d2 = d2.copy()
    ints = _gb_ints(n, kd)
    sparse = sym[_DIAG].size > 0
    nnz = sym[_SIZES][0] if sparse else 0
    work = np.empty(n)
    for k in range(nt):
        for i in range(n):
            x[i] = vol * (a1 * d1[i] + a2 * d2[i])
        lu_k = lu[k]
        piv_k = piv[k]
        if sparse:
            solve1(lu_k.ravel(), sym, nnz, x, x, work)
        else:
            _DGBTRS(ints[5:].ctypes, ints[0:].ctypes, ints[1:].ctypes, ints[1:].ctypes,
                    ints[4:].ctypes, lu_k.ctypes, ints[2:].ctypes, piv_k.ctypes, x.ctypes,
                    ints[0:].ctypes, ints[3:].ctypes)  # fmt: skip
            if ints[3] != 0:
                return k, p, r, pred
        pmax = 0.0
        for i in range(n):
            if active[k, i]:
                p[k, i] = p0[k, i] + x[i]
                if abs(p[k, i]) > pmax:
                    pmax = abs(p[k, i])
            else:
                r[k, i] = r0[k, i] + x[i]
        tol = 1e-10 * max(pmax, 1e-300)
        for i in range(n if check else 0):
            if active[k, i]:
                if p[k, i] < -tol:
                    return k, p, r, pred
            elif r[k, i] < -1e-10 or r[k, i] > 1.0 + 1e-9:
                return k, p, r, pred
        for i in range(n):
            if active[k, i]:
                pred[k, i] = p[k, i] >= -tol
            else:
                pred[k, i] = r[k, i] < -1e-10
        for i in range(n):
            if p[k, i] < 0.0:
                p[k, i] = 0.0
            if r[k, i] < 0.0:
                r[k, i] = 0.0
            d2[i] = d1[i]
            d1[i] = r[k, i] * h[k, i] - void0[k, i]
    return nt, p, r, pred


@njit(cache=True)
def map_structure(act, node_nbrs, node_faces, t, b_abs, out_face, in_face, upstream, storage, h):
    """The ruptured block of a step's mixed matrix and its coupling to the pressurised
    neighbours (:func:`texstab.film.step_map.step_map`), in one pass.

    ``act`` (n,) the partition; ``node_nbrs``, ``node_faces`` (4, n) the operator's
    neighbours (``n`` = edge) and faces; ``t`` (F,) the face transmissibilities;
    ``b_abs`` (n_tf,) ``|B_f|``; ``out_face``, ``in_face`` (n,) the downstream and
    upstream theta face of every node and ``upstream`` (n_tf,) the upstream node of
    every theta face (for the rotation sense); ``storage`` the implicit storage per
    unit of film (``vol a0 / dtau``); ``h`` (n,) the plain film.

    Returns ``(rows, nbr, nbr_val, b_nodes, up, c, d)``: the ruptured nodes ``rows``
    (m,); ``nbr`` (m, 4) the index in ``b_nodes`` of each one's pressurised neighbours
    (-1: an edge or a ruptured neighbour) and ``nbr_val`` (m, 4) their matrix entries
    ``-T_f`` (0 where ``nbr`` is -1); ``b_nodes`` (b,) those neighbours, sorted; ``up``
    (m,) the local index of each ruptured node's upstream node if it is ruptured, else
    -1; ``c``, ``d`` (m,) the ruptured block's transport entry ``|B_f|`` from it (0
    without) and its diagonal ``-(|B_f| + storage h)`` (``B_f`` of the outflow face).
    """
    n = act.size
    m = 0
    for i in range(n):
        if not act[i]:
            m += 1
    rows = np.empty(m, dtype=np.intp)
    local = np.full(n, -1, dtype=np.intp)
    m = 0
    for i in range(n):
        if not act[i]:
            rows[m] = i
            local[i] = m
            m += 1
    mark = np.zeros(n, dtype=np.bool_)
    for a in range(m):
        for q in range(4):
            j = node_nbrs[q, rows[a]]
            if j < n and act[j]:
                mark[j] = True
    nb = 0
    for i in range(n):
        if mark[i]:
            nb += 1
    b_nodes = np.empty(nb, dtype=np.intp)
    bidx = np.full(n, -1, dtype=np.intp)
    nb = 0
    for i in range(n):
        if mark[i]:
            b_nodes[nb] = i
            bidx[i] = nb
            nb += 1
    nbr = np.full((m, 4), -1, dtype=np.intp)
    nbr_val = np.zeros((m, 4))
    up = np.empty(m, dtype=np.intp)
    c = np.empty(m)
    d = np.empty(m)
    for a in range(m):
        i = rows[a]
        for q in range(4):
            j = node_nbrs[q, i]
            if j < n and act[j]:
                nbr[a, q] = bidx[j]
                nbr_val[a, q] = -t[node_faces[q, i]]
        d[a] = -(b_abs[out_face[i]] + storage * h[i])
        f_in = in_face[i]
        u = upstream[f_in]
        up[a] = local[u] if u < n else -1
        c[a] = b_abs[f_in] if up[a] >= 0 else 0.0
    return rows, nbr, nbr_val, b_nodes, up, c, d


@njit(cache=True)
def unit_block(rows, cols, n):
    """``E_R^T E_C`` (m, k): 1 where the ruptured node ``rows[a]`` is ``cols[q]``
    (``rows`` (m,), ``cols`` (k,) distinct node indices below ``n``)."""
    pos = np.full(n, -1, dtype=np.intp)
    for q in range(cols.size):
        pos[cols[q]] = q
    g = np.zeros((rows.size, cols.size))
    for a in range(rows.size):
        if pos[rows[a]] >= 0:
            g[a, pos[rows[a]]] = 1.0
    return g


@njit(cache=True)
def chain_solve(up, c, d, nbr, nbr_val, w, h, z):
    """``z <- diag(h) M_RR^-1 (z - M_RB w)`` in place: the ruptured rows of a step's
    mixed system from its pressurised neighbours' (:func:`map_structure`'s arrays).

    The ruptured rows of ``A Y = G`` read ``M_RB Y_B + M_RR Y_R = G_R``: ``M_RB``
    couples a ruptured node to its pressurised neighbours (``nbr``, ``nbr_val``),
    ``M_RR`` is the diagonal ``d`` and the upwind transport ``c`` from the upstream
    ruptured node (``up``), so ``Y_R = M_RR^-1 (G_R - M_RB Y_B)`` is a march down
    each chain of ruptured nodes (a closed ring of them: the march with its last
    value left as unknown, then closed; ``|c| < |d|`` with the implicit storage).
    With ``G = I`` and ``Y = A^-1``: the ruptured rows of the inverse from its rows on
    the neighbours (:func:`texstab.film.step_map.step_map`).

    ``w`` (nb, k): ``Y_B``, the rows of the neighbours; ``h`` (m,): the plain film at
    the ruptured nodes; ``z`` (m, k): ``G_R`` on entry, ``diag(h) Y_R`` on return.
    """
    m, k = z.shape
    down = np.full(m, -1)
    for a in range(m):
        if up[a] >= 0:
            down[up[a]] = a
    q_coef = np.zeros(m)  # closed rings: z = p + q x, x the value of the ring's last node
    done = np.zeros(m, dtype=np.bool_)
    for first in range(2 * m):  # the open chains from their upstream end, then the rings
        start = first if first < m else first - m
        if done[start] or (first < m and up[start] >= 0):
            continue
        ring = first >= m
        a = start
        while a >= 0 and not done[a]:
            inv = 1.0 / d[a]
            for col in range(k):
                z[a, col] *= inv
            for q in range(4):
                j = nbr[a, q]
                if j >= 0:
                    v = nbr_val[a, q] * inv
                    for col in range(k):
                        z[a, col] -= v * w[j, col]
            u = up[a]
            if a == start:
                q_coef[a] = -c[a] * inv if ring else 0.0
            else:
                v = c[a] * inv
                for col in range(k):
                    z[a, col] -= v * z[u, col]
                q_coef[a] = -v * q_coef[u]
            done[a] = True
            a = down[a]
        if ring:
            last = up[start]
            scale = 1.0 / (1.0 - q_coef[last])
            x = z[last].copy()
            a = start
            while True:
                v = q_coef[a] * scale
                for col in range(k):
                    z[a, col] += v * x[col]
                if a == last:
                    break
                a = down[a]
    for a in range(m):
        for col in range(k):
            z[a, col] *= h[a]


@njit(cache=True)
def motion_columns(p, r, p_a, dt, db, face_a, face_b, upstream, node_faces, dh_face,
                   storage, dh_node, rate, dres_ddtau):  # fmt: skip
    """``C = [dres/de | dres/dedot | dres/ddtau]`` (n, 9) of a solved step at fixed
    unknowns (:func:`texstab.film.step_map.step_map`'s motion response): the first 4
    columns are :func:`texstab.film.transient.balance_sensitivity` (the face fluxes
    through ``h0_f(e)``, :func:`~texstab.film.reynolds.flux_sensitivity` gathered by
    :func:`~texstab.film.reynolds.node_balance`, and the implicit void storage through
    ``h0_i(e)``), the same operations in the same order, then ``rate^T`` and
    ``dres/ddtau``.

    ``p``, ``r`` (n,) the step's unknowns (the edges hold ``p_a``); ``dt`` (F,),
    ``db`` (n_tf,) ``dT/dh0`` and ``dB/dh0``; ``face_a``, ``face_b`` (F,) the faces'
    nodes (``n`` = edge); ``upstream`` (n_tf,) the theta faces' upstream nodes;
    ``node_faces`` (4, n); ``dh_face`` (4, F), ``dh_node`` (4, n) ``dh0/de``;
    ``storage`` ``vol a0 / dtau``; ``rate`` (4, n); ``dres_ddtau`` (n,).
    """
    n = p.size
    nf = face_a.size
    n_tf = db.size
    w = np.empty(nf)
    for f in range(nf):
        a = face_a[f]
        b = face_b[f]
        pa = p[a] if a < n else p_a
        pb = p[b] if b < n else p_a
        w[f] = (pa - pb) * dt[f]
        if f < n_tf:
            w[f] += db[f] * (1.0 - r[upstream[f]])
    c = np.empty((n, 9))
    for i in range(n):
        f0 = node_faces[0, i]
        f1 = node_faces[1, i]
        f2 = node_faces[2, i]
        f3 = node_faces[3, i]
        sr = storage * r[i]
        for s in range(4):
            v = dh_face[s, f0] * w[f0]
            v -= dh_face[s, f1] * w[f1]
            v -= dh_face[s, f2] * w[f2]
            v += dh_face[s, f3] * w[f3]
            c[i, s] = v - sr * dh_node[s, i]
            c[i, 4 + s] = rate[s, i]
        c[i, 8] = dres_ddtau[i]
    return c


@njit(cache=True)
def neighbour_rhs(b_nodes, forces, act):
    """Right-hand sides (n, b + 4) of a step map's transposed solve: the unit vectors
    of the pressurised neighbours ``b_nodes`` (b,), then the pressure-integral weights
    ``forces`` (4, n) of the pressurised nodes ``act`` (n,) (``(forces * act)^T``)."""
    n = act.size
    nb = b_nodes.size
    rhs = np.zeros((n, nb + 4))
    for q in range(nb):
        rhs[b_nodes[q], q] = 1.0
    for i in range(n):
        if act[i]:
            for s in range(4):
                rhs[i, nb + s] = forces[s, i]
    return rhs
