"""Cavitating film solves of ``S`` journal states at once: the hot path of every dynamic
computation (one state per time step of ``simulate``, ``Nt`` states per harmonic-balance
residual).

Same finite-volume operator as :mod:`~texstab.film.reynolds`, written on the *faces* of
the grid in the banded unknown ordering so that assembling one journal state is a
handful of whole-array operations on precomputed index tables
(:class:`FaceOperator`):

* every face ``f`` joins two nodes ``a_f, b_f`` (index ``n`` stands for the Dirichlet
  edge) and carries the transmissibility ``T_f = c_f A(h0_f)`` (``c_f = dzeta/dtheta`` and
  ``A = A11`` on theta faces, ``c_f = beta dtheta/dzeta`` and ``A = A22`` on zeta faces);
* ``diag_i = sum of the T_f of the four faces of node i``, ``H_ab = -T_f`` for a face
  between two interior nodes, ``f_i = B_w - B_e - dtheta dzeta hdot_i + p_a T_edge``
  with ``B = s/2 dzeta B1(h0)`` on theta faces;
* the restricted matrix of the primal-dual active-set LCP (:mod:`~texstab.film.lcp`)
  zeroes the couplings of cavitated nodes and puts 1 on their diagonal, stored directly
  in LAPACK lower band layout (``(n, kd+1)`` C order, i.e. Fortran ``(kd+1, n)``) and
  factorised in place by one ``dpbsv`` per state and iteration;
* forces are the pressure integrals ``G p``; the exact Jacobians come from four adjoint
  solves on the same factor: ``lam = H_AA^-1 G_A^T`` and
  ``dF/de_k = lam^T dr/de_k`` with ``dr/dh0_f = (dT_f/dh0 (p_a - p_b) + dB_f/dh0)
  (lam_a - lam_b)`` summed against ``dh0_f/de_k``.

Shapes: ``S`` states, ``n`` interior unknowns in band order, ``F`` faces (theta faces
first, then zeta faces, as in ``FilmMesh.dh_de``). Everything is dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import get_lapack_funcs

from texstab.film.flow_factors import Texture, flow_factors
from texstab.film.lcp import active_set_lcp
from texstab.film.mesh import FilmMesh

_PBSV, _PBTRS = get_lapack_funcs(("pbsv", "pbtrs"), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class FaceOperator:
    """Position-independent tables of the discrete operator of one bearing.

    Built once per bearing by :meth:`FaceOperator.build`; all arrays read-only.
    """

    n: int  # interior unknowns
    kd: int  # half bandwidth
    n_tf: int  # theta faces (the first n_tf faces)
    dh_face: NDArray[np.float64]  # (4, F) dh0/de at the face midpoints
    c_face: NDArray[np.float64]  # (F,) geometric factor of T_f
    is_theta: NDArray[np.bool_]  # (F,)
    face_a: NDArray[np.intp]  # (F,) first node (band position, n = edge)
    face_b: NDArray[np.intp]  # (F,) second node
    inner: NDArray[np.intp]  # (Fi,) faces joining two interior nodes
    band_idx: NDArray[np.intp]  # (Fi,) their flat index in (n, kd+1) band storage
    diag_idx: NDArray[np.intp]  # (n,) flat index of the diagonal
    node_faces: NDArray[np.intp]  # (4, n) faces of each node
    node_nbrs: NDArray[np.intp]  # (4, n) node across each of them (n = edge)
    west: NDArray[np.intp]  # (n,) theta face j-1/2 of each node (index among theta faces)
    east: NDArray[np.intp]  # (n,) theta face j+1/2
    edge_low: NDArray[np.float64]  # (n,) 1 where the node's lower face is on the edge
    edge_up: NDArray[np.float64]  # (n,) 1 where its upper face is
    rate: NDArray[np.float64]  # (4, n) dtheta dzeta dh0/de at the nodes
    forces: NDArray[np.float64]  # (4, n) pressure-integral weights of the interior nodes
    forces_edge: NDArray[np.float64]  # (4,) the same summed over both edge rows
    half: float  # dzeta / 2

    @classmethod
    def build(cls, mesh: FilmMesh, beta: float) -> FaceOperator:
        """Tables for ``mesh`` and ``beta = (R/L)^2``."""
        N, M = mesh.n_theta, mesh.n_zeta
        n, nt, nz = mesh.n_unknowns, mesh.n_tf, mesh.n_zf
        pos = mesh.pos  # (M-1, N) band position of each interior node
        edge = np.full((1, N), n, dtype=np.intp)
        rows = np.concatenate([edge, pos, edge])  # (M+1, N), edges as node n
        face_a = np.concatenate([pos.ravel(), rows[:-1].ravel()])
        face_b = np.concatenate([np.roll(pos, -1, axis=1).ravel(), rows[1:].ravel()])
        c_theta = mesh.d_zeta / mesh.d_theta
        c_zeta = beta * mesh.d_theta / mesh.d_zeta
        c_face = np.concatenate([np.full(nt, c_theta), np.full(nz, c_zeta)])
        inner = np.flatnonzero((face_a < n) & (face_b < n))
        lo = np.minimum(face_a[inner], face_b[inner])
        off = np.abs(face_a[inner] - face_b[inner])
        if np.any(off > mesh.kd) or np.any(off == 0):
            raise AssertionError("stencil outside the band")
        band_idx = lo * (mesh.kd + 1) + off

        tf = np.arange(nt).reshape(M - 1, N)  # theta face (k, j) is east of node (k, j)
        zf = nt + np.arange(nz).reshape(M, N)  # zeta face k is below interior row k
        node_faces = np.empty((4, n), dtype=np.intp)
        node_nbrs = np.empty((4, n), dtype=np.intp)
        west = np.roll(tf, 1, axis=1)
        for col, (faces, nbrs) in enumerate(
            [
                (tf, np.roll(pos, -1, axis=1)),
                (west, np.roll(pos, 1, axis=1)),
                (zf[:-1], rows[:-2]),
                (zf[1:], rows[2:]),
            ]
        ):
            node_faces[col, pos.ravel()] = faces.ravel()
            node_nbrs[col, pos.ravel()] = nbrs.ravel()
        order = np.argsort(pos.ravel())  # band position -> row-major interior index
        dh_nodes = mesh.dh_de[:, nt + nz :][:, order]
        g = mesh.force_matrix.reshape(4, M + 1, N)
        arrays = dict(
            dh_face=np.ascontiguousarray(mesh.dh_de[:, : nt + nz]),
            c_face=c_face,
            is_theta=np.arange(nt + nz) < nt,
            face_a=face_a,
            face_b=face_b,
            inner=inner,
            band_idx=band_idx,
            diag_idx=np.arange(n) * (mesh.kd + 1),
            node_faces=node_faces,
            node_nbrs=node_nbrs,
            west=west.ravel()[order],
            east=tf.ravel()[order],
            edge_low=(node_nbrs[2] == n).astype(float),
            edge_up=(node_nbrs[3] == n).astype(float),
            rate=(mesh.d_theta * mesh.d_zeta) * dh_nodes,
            forces=g[:, 1:-1].reshape(4, -1)[:, order],
            forces_edge=g[:, [0, -1]].sum(axis=(1, 2)),
        )
        for v in arrays.values():
            v.setflags(write=False)
        return cls(n=n, kd=mesh.kd, n_tf=nt, half=0.5 * mesh.d_zeta, **arrays)


class FaceCoefficients(NamedTuple):
    """Per-state data of the operator, shapes with a leading state axis ``S``."""

    t: NDArray[np.float64]  # (S, F) transmissibilities
    t_nodes: NDArray[np.float64]  # (S, 4, n) T of the four faces of each node
    diag: NDArray[np.float64]  # (S, n)
    rhs: NDArray[np.float64]  # (S, n)
    dt: NDArray[np.float64] | None  # (S, F) dT/dh0 (with derivatives)
    db: NDArray[np.float64] | None  # (S, n_tf) dB/dh0 at theta faces (with derivatives)
    p_a: float


def coefficients(
    op: FaceOperator,
    texture: Texture,
    e: NDArray[np.float64],
    edot: NDArray[np.float64],
    sign: float,
    p_a: float,
    derivatives: bool,
) -> FaceCoefficients:
    """Operator data at states ``e`` (S, 4) with rates ``edot = de/dtau`` (S, 4).

    ``sign = sign(Omega)``, ``p_a`` the dimensionless edge pressure; ``derivatives``
    also returns ``dT/dh0`` and ``dB/dh0`` for :func:`jacobians`. The caller has checked
    that the film does not touch.
    """
    h = e @ op.dh_face
    h += 1.0
    ff = flow_factors(h, texture, check=False)
    if ff.a11 is ff.a22:
        t = ff.a11 * op.c_face
    else:
        t = np.where(op.is_theta, ff.a11, ff.a22)
        t *= op.c_face
    nt = op.n_tf
    half = op.half * sign
    b = ff.b1[:, :nt] * half
    t_nodes = t.take(op.node_faces, axis=1)
    diag = t_nodes[:, 0] + t_nodes[:, 1]
    diag += t_nodes[:, 2]
    diag += t_nodes[:, 3]
    rhs = b.take(op.west, axis=1)
    rhs -= b.take(op.east, axis=1)
    rhs -= edot @ op.rate
    if p_a != 0.0:
        rhs += t_nodes[:, 2] * (p_a * op.edge_low)
        rhs += t_nodes[:, 3] * (p_a * op.edge_up)
    dt = db = None
    if derivatives:
        if ff.da11 is ff.da22:
            dt = ff.da11 * op.c_face
        else:
            dt = np.where(op.is_theta, ff.da11, ff.da22)
            dt *= op.c_face
        db = ff.db1[:, :nt] * half
    return FaceCoefficients(t, t_nodes, diag, rhs, dt, db, float(p_a))


class FilmStates(NamedTuple):
    """Solved LCPs of ``S`` states (band order)."""

    p: NDArray[np.float64]  # (S, n) interior pressure, >= 0
    active: NDArray[np.bool_]  # (S, n) pressurised nodes
    iterations: NDArray[np.intp]  # (S,) linear solves
    converged: NDArray[np.bool_]  # (S,)
    violation: NDArray[np.float64]  # (S,) complementarity violation / max p (unconverged)
    factors: NDArray[np.float64]  # (S, n, kd+1) Cholesky factors of the final H_AA
    coef: FaceCoefficients


def solve_states(
    op: FaceOperator,
    coef: FaceCoefficients,
    active: NDArray[np.bool_],
    tol: float,
    max_iter: int,
) -> FilmStates:
    """Reynolds LCP of every state from the starting sets ``active`` (S, n), in lock step.

    Never raises on non-convergence: check ``converged``.
    """
    s, n = coef.diag.shape
    ab = np.empty((s, n, op.kd + 1))
    inner = op.inner
    a_in, b_in = op.face_a[inner], op.face_b[inner]
    t_inner = coef.t.take(inner, axis=1)
    np.negative(t_inner, out=t_inner)
    t_nodes, nbrs = coef.t_nodes, op.node_nbrs
    p_ext = np.zeros((s, n + 1))

    def solve(rows: NDArray[np.intp], act: NDArray[np.bool_]) -> NDArray[np.float64]:
        full = rows.size == s
        keep = act.take(a_in, axis=1)
        keep &= act.take(b_in, axis=1)
        off = (t_inner if full else t_inner[rows]) * keep
        dg = np.where(act, coef.diag if full else coef.diag[rows], 1.0)
        x = np.where(act, coef.rhs if full else coef.rhs[rows], 0.0)
        for k, r in enumerate(rows):
            band = ab[r]
            flat = band.reshape(-1)
            flat.fill(0.0)
            flat.put(op.diag_idx, dg[k])
            flat.put(op.band_idx, off[k])
            _, _, info = _PBSV(band.T, x[k], lower=1, overwrite_ab=1, overwrite_b=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"banded Cholesky failed (dpbsv info={info})")
        return x

    def slack(rows: NDArray[np.intp], p: NDArray[np.float64]) -> NDArray[np.float64]:
        full = rows.size == s
        pe = p_ext[: rows.size]
        pe[:, :n] = p
        flux = pe.take(nbrs, axis=1)  # (k, 4, n) neighbour pressures
        flux *= t_nodes if full else t_nodes[rows]
        w = (coef.diag if full else coef.diag[rows]) * p
        w -= coef.rhs if full else coef.rhs[rows]
        w -= flux[:, 0]
        w -= flux[:, 1]
        w -= flux[:, 2]
        w -= flux[:, 3]
        return w

    res = active_set_lcp(solve, slack, coef.diag, active, max_iter=max_iter, tol=tol)
    return FilmStates(res.p, res.active, res.iterations, res.converged, res.violation, ab, coef)


def forces(op: FaceOperator, states: FilmStates) -> NDArray[np.float64]:
    """Pressure integrals ``(int p cos, int p sin, int p zeta cos, int p zeta sin)``
    over ``dtheta dzeta``, shape (S, 4)."""
    f = states.p @ op.forces.T
    f += states.coef.p_a * op.forces_edge
    return f


def jacobians(op: FaceOperator, states: FilmStates) -> tuple[NDArray, NDArray]:
    """``d(forces)/de`` and ``d(forces)/dedot``, each (S, 4, 4), exact for the discrete
    problem with the converged active sets held fixed (requires ``derivatives=True``
    coefficients)."""
    coef = states.coef
    if coef.dt is None or coef.db is None:
        raise ValueError("jacobians need coefficients assembled with derivatives=True")
    s, n = states.p.shape
    lam = np.zeros((s, 4, n + 1))
    rhs_all = op.forces * states.active[:, None, :]  # (S, 4, n): G restricted to A
    for k in range(s):
        x, info = _PBTRS(states.factors[k].T, rhs_all[k].T, lower=1, overwrite_b=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"banded solve failed (dpbtrs info={info})")
        lam[k, :, :n] = x.T
    p_ext = np.empty((s, n + 1))
    p_ext[:, :n] = states.p
    p_ext[:, n] = coef.p_a
    weight = p_ext.take(op.face_a, axis=1)
    weight -= p_ext.take(op.face_b, axis=1)
    weight *= coef.dt
    weight[:, : op.n_tf] += coef.db
    dlam = lam.take(op.face_a, axis=2)  # (S, 4, F)
    dlam -= lam.take(op.face_b, axis=2)
    dlam *= weight[:, None, :]
    ds = dlam @ op.dh_face.T
    dr = lam[:, :, :n] @ op.rate.T
    return ds, dr
