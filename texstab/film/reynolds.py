"""The finite-volume homogenized Reynolds operator: the one definition of the discrete
film equation, its face fluxes and their derivatives, used by every film computation
(the Swift-Stieber LCP of :mod:`~texstab.film.reynolds_lcp`, the steady and transient
mass-conserving films of :mod:`~texstab.film.jfo` and :mod:`~texstab.film.transient`,
the characteristics' side flow).

Dimensionless problem on the grid of :class:`~texstab.film.mesh.FilmMesh`::

    d/dtheta(A11 dp/dtheta) + beta d/dzeta(A22 dp/dzeta) = s/2 d(theta_f B1)/dtheta
                                                           + d(theta_f h0)/dtau,

with ``beta = (R/L)^2``, ``s = sign(Omega)``, ``tau = |Omega| t``, ``p = p_a`` on the
edges, periodicity in theta and the liquid fraction ``theta_f = 1 - r`` (``r = 0`` in a
full film: the Reynolds equation). The journal enters through the dimensionless state
``e = (ex0, ey0, ex1, ey1)`` with ``ex(zeta) = ex0 + zeta ex1`` (same in y) so that
``h0 = 1 - ex(zeta) cos(theta) - ey(zeta) sin(theta)``, and its rate ``edot = de/dtau``.

Discretisation on *faces*, in the banded unknown ordering (:class:`FaceOperator`):

* every face ``f`` joins two nodes ``a_f, b_f`` (index ``n`` stands for the Dirichlet
  edge) and carries the transmissibility ``T_f = c_f A(h0_f)`` (``c_f = dzeta/dtheta``
  and ``A = A11`` on theta faces, ``c_f = beta dtheta/dzeta`` and ``A = A22`` on zeta
  faces), the flow factor evaluated at the exact plain film of the face midpoint;
* the volume flux from ``a_f`` to ``b_f`` is (:func:`face_flux`)
  ``q_f = T_f (p_a - p_b) + B_f (1 - r_up(f))`` with the Couette term
  ``B_f = s/2 dzeta B1(h0_f)`` on theta faces only (``b_f`` is the east node), carried by
  the upstream node ``up(f)`` of the face (``a_f`` for ``s > 0``, ``b_f`` for ``s < 0``);
* the balance of the control volume of node ``i`` (:func:`node_balance`) is
  ``sum_{a_f = i} q_f - sum_{b_f = i} q_f + dtheta dzeta d(theta_f h0)_i/dtau = 0``.

With ``r = 0`` and the squeeze ``dtheta dzeta hdot_i`` the balance is ``H p - f = 0``
with ``diag_i = sum of the T_f of the four faces of node i``, ``H_ab = -T_f`` for a face
between two interior nodes, ``f_i = B_w - B_e - dtheta dzeta hdot_i + p_a T_edge``
(:func:`coefficients`, :func:`residual`): ``H`` is a symmetric positive definite M-matrix
for every film ``h0 > hr``. The void terms give the upwind transport ``(D r)_i =
B_e r_up(e) - B_w r_up(w)`` of the mass-conserving films (:func:`mixed_band`).

Shapes: ``S`` states, ``n`` interior unknowns in band order, ``F`` faces (theta faces
first, then zeta faces, as in ``FilmMesh.dh_de``). Everything is dimensionless. Hot parts
are whole-array operations on the precomputed index tables of :class:`FaceOperator`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from texstab.film import kernels
from texstab.film.flow_factors import Texture, flow_factors
from texstab.film.mesh import FilmMesh


@dataclass(frozen=True, eq=False)
class FaceOperator:
    """Position-independent tables of the discrete operator of one bearing.

    Built once per bearing by :meth:`FaceOperator.build`; all arrays read-only.
    """

    n: int  # interior unknowns
    kd: int  # half bandwidth
    n_tf: int  # theta faces (the first n_tf faces)
    dh_face: NDArray[np.float64]  # (4, F) dh0/de at the face midpoints
    dh_node: NDArray[np.float64]  # (4, n) dh0/de at the interior nodes
    c_face: NDArray[np.float64]  # (F,) geometric factor of T_f
    is_theta: NDArray[np.bool_]  # (F,)
    face_a: NDArray[np.intp]  # (F,) first node (band position, n = edge)
    face_b: NDArray[np.intp]  # (F,) second node
    inner: NDArray[np.intp]  # (Fi,) faces joining two interior nodes
    inner_a: NDArray[np.intp]  # (Fi,) their first node
    inner_b: NDArray[np.intp]  # (Fi,) their second node
    band_idx: NDArray[np.intp]  # (Fi,) their flat index in (n, kd+1) band storage
    diag_idx: NDArray[np.intp]  # (n,) flat index of the diagonal
    gb_ab: NDArray[np.intp]  # (Fi,) flat index of (a_f, b_f) in general band storage
    gb_ba: NDArray[np.intp]  # (Fi,) flat index of (b_f, a_f)
    gb_diag: NDArray[np.intp]  # (n,) flat index of the diagonal in general band storage
    node_faces: NDArray[np.intp]  # (4, n) faces of each node
    node_nbrs: NDArray[np.intp]  # (4, n) node across each of them (n = edge)
    west: NDArray[np.intp]  # (n,) theta face j-1/2 of each node (index among theta faces)
    east: NDArray[np.intp]  # (n,) theta face j+1/2
    edge_low: NDArray[np.float64]  # (n,) 1 where the node's lower face is on the edge
    edge_up: NDArray[np.float64]  # (n,) 1 where its upper face is
    edge_faces: NDArray[np.intp]  # (2, N) zeta faces on the lower / upper edge (theta order)
    rate: NDArray[np.float64]  # (4, n) dtheta dzeta dh0/de at the nodes
    forces: NDArray[np.float64]  # (4, n) pressure-integral weights of the interior nodes
    forces_edge: NDArray[np.float64]  # (4,) the same summed over both edge rows
    half: float  # dzeta / 2
    volume: float  # dtheta dzeta, the control volume of an interior node
    # a texture resolved on the grid (texstab.film.deterministic), else None: its gap t
    gap_face: NDArray[np.float64] | None = None  # (F,) at the face midpoints
    gap_node: NDArray[np.float64] | None = None  # (n,) at the interior nodes

    @classmethod
    def build(
        cls,
        mesh: FilmMesh,
        beta: float,
        gap: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]
        | None = None,
    ) -> FaceOperator:
        """Tables for ``mesh`` and ``beta = (R/L)^2``; ``gap(theta, zeta)`` (broadcasting,
        units of C) is a texture resolved on the grid, added to the plain film at every
        face midpoint and node (:mod:`texstab.film.deterministic`)."""
        N, M = mesh.n_theta, mesh.n_zeta
        n, nt, nz = mesh.n_unknowns, mesh.n_tf, mesh.n_zf
        kd = mesh.kd
        pos = mesh.pos  # (M-1, N) band position of each interior node
        edge = np.full((1, N), n, dtype=np.intp)
        rows = np.concatenate([edge, pos, edge])  # (M+1, N), edges as node n
        face_a = np.concatenate([pos.ravel(), rows[:-1].ravel()])
        face_b = np.concatenate([np.roll(pos, -1, axis=1).ravel(), rows[1:].ravel()])
        c_theta = mesh.d_zeta / mesh.d_theta
        c_zeta = beta * mesh.d_theta / mesh.d_zeta
        c_face = np.concatenate([np.full(nt, c_theta), np.full(nz, c_zeta)])
        inner = np.flatnonzero((face_a < n) & (face_b < n))
        if not np.array_equal(inner[:nt], np.arange(nt)):
            raise AssertionError("the theta faces must be the first inner faces")
        a_in, b_in = face_a[inner], face_b[inner]
        lo = np.minimum(a_in, b_in)
        off = np.abs(a_in - b_in)
        if np.any(off > kd) or np.any(off == 0):
            raise AssertionError("stencil outside the band")
        band_idx = lo * (kd + 1) + off

        def general(row: NDArray[np.intp], col: NDArray[np.intp]) -> NDArray[np.intp]:
            # LAPACK general band storage, Fortran (2 kl + ku + 1, n), kl = ku = kd
            return col * (3 * kd + 1) + 2 * kd + row - col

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
            dh_node=np.ascontiguousarray(dh_nodes),
            c_face=c_face,
            is_theta=np.arange(nt + nz) < nt,
            face_a=face_a,
            face_b=face_b,
            inner=inner,
            inner_a=a_in,
            inner_b=b_in,
            band_idx=band_idx,
            diag_idx=np.arange(n) * (kd + 1),
            gb_ab=general(a_in, b_in),
            gb_ba=general(b_in, a_in),
            gb_diag=general(np.arange(n), np.arange(n)),
            node_faces=node_faces,
            node_nbrs=node_nbrs,
            west=west.ravel()[order],
            east=tf.ravel()[order],
            edge_low=(node_nbrs[2] == n).astype(float),
            edge_up=(node_nbrs[3] == n).astype(float),
            edge_faces=np.stack([zf[0], zf[-1]]),
            rate=(mesh.d_theta * mesh.d_zeta) * dh_nodes,
            forces=g[:, 1:-1].reshape(4, -1)[:, order],
            forces_edge=g[:, [0, -1]].sum(axis=(1, 2)),
        )
        if gap is not None:
            zi, thf = mesh.zeta[1:-1], mesh.theta + 0.5 * mesh.d_theta
            arrays["gap_face"] = np.concatenate(
                [
                    np.broadcast_to(gap(thf[None, :], zi[:, None]), (M - 1, N)).ravel(),
                    np.broadcast_to(
                        gap(mesh.theta[None, :], mesh.zeta_face[:, None]), (M, N)
                    ).ravel(),
                ]
            )
            node = np.broadcast_to(gap(mesh.theta[None, :], zi[:, None]), (M - 1, N))
            arrays["gap_node"] = np.ascontiguousarray(mesh.to_vector(node))
        for v in arrays.values():
            v.setflags(write=False)
        return cls(
            n=n,
            kd=kd,
            n_tf=nt,
            half=0.5 * mesh.d_zeta,
            volume=mesh.d_theta * mesh.d_zeta,
            **arrays,
        )

    def upstream(self, sign: float) -> NDArray[np.intp]:
        """Upstream node (n_tf,) of every theta face for the rotation ``sign``."""
        return self.face_a[: self.n_tf] if sign > 0 else self.face_b[: self.n_tf]


class FaceCoefficients(NamedTuple):
    """Per-state data of the operator, shapes with a leading state axis ``S``."""

    t: NDArray[np.float64]  # (S, F) transmissibilities
    t_nodes: NDArray[np.float64]  # (S, 4, n) T of the four faces of each node
    diag: NDArray[np.float64]  # (S, n)
    rhs: NDArray[np.float64]  # (S, n)
    b: NDArray[np.float64]  # (S, n_tf) Couette fluxes B_f of a full film at theta faces
    dt: NDArray[np.float64] | None  # (S, F) dT/dh0 (with derivatives)
    db: NDArray[np.float64] | None  # (S, n_tf) dB/dh0 at theta faces (with derivatives)
    p_a: float
    sign: float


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
    also returns ``dT/dh0`` and ``dB/dh0`` for the Jacobians. The caller has checked
    that the film does not touch. Formulas: the module docstring and
    :func:`reference_coefficients`; computed by the compiled
    :func:`texstab.film.kernels.face_coefficients` (a tabulated texture's factors are
    evaluated by its table first, a resolved texture's smooth factors at the local gap
    ``h0 + t`` of every face, :func:`resolved_factors`).
    """
    e = np.ascontiguousarray(e, dtype=float)
    edot = np.ascontiguousarray(edot, dtype=float)
    if texture.kind == "deterministic":
        kind, table = kernels.TABULATED, resolved_factors(op, e)
    elif texture.table is None:
        kind, table = kernels.CLOSED_FORM[texture.kind], _NO_TABLE
    else:
        h = e @ op.dh_face
        h += 1.0
        kind, table = kernels.TABULATED, np.stack(texture.table.evaluate(h))
    t, t_nodes, diag, rhs, b, dt, db = kernels.face_coefficients(
        kind, texture.amplitude, table, e, edot, float(sign), float(p_a), bool(derivatives),
        op.dh_face, op.c_face, op.n_tf, op.node_faces, op.west, op.east, op.rate,
        op.edge_low, op.edge_up, op.half,
    )  # fmt: skip
    if not derivatives:
        dt = db = None
    return FaceCoefficients(t, t_nodes, diag, rhs, b, dt, db, float(p_a), float(sign))


_NO_TABLE = np.empty((6, 0, 0))


def resolved_factors(op: FaceOperator, e: NDArray[np.float64]) -> NDArray[np.float64]:
    """Smooth-film factors ``(h^3, h^3, h, 3 h^2, 3 h^2, 1)`` (6, S, F) at the local gap
    ``h = h0 + t`` of every face of states ``e`` (S, 4), for a texture resolved on the
    grid (the table of the compiled kernel's tabulated path)."""
    if op.gap_face is None:
        raise ValueError("a deterministic texture needs an operator built with its gap")
    h = e @ op.dh_face
    h += 1.0
    h += op.gap_face
    out = np.empty((6, *h.shape))
    np.multiply(h, h, out=out[3])
    np.multiply(out[3], h, out=out[0])
    out[1] = out[0]
    out[2] = h
    out[3] *= 3.0
    out[4] = out[3]
    out[5] = 1.0
    return out


def reference_coefficients(
    op: FaceOperator,
    texture: Texture,
    e: NDArray[np.float64],
    edot: NDArray[np.float64],
    sign: float,
    p_a: float,
    derivatives: bool,
) -> FaceCoefficients:
    """The definition of :func:`coefficients` in whole-array numpy (the reference the
    compiled kernel is tested against, and today's code path of the benchmarks)."""
    h = e @ op.dh_face
    h += 1.0
    if op.gap_face is not None:
        h += op.gap_face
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
    return FaceCoefficients(t, t_nodes, diag, rhs, b, dt, db, float(p_a), float(sign))


def node_film(op: FaceOperator, e: NDArray[np.float64]) -> NDArray[np.float64]:
    """Film (S, n) at the interior nodes of states ``e`` (S, 4): the plain film ``h0``,
    plus the texture's gap when it is resolved on the grid."""
    h = e @ op.dh_node
    h += 1.0
    if op.gap_node is not None:
        h += op.gap_node
    return h


def min_plain_film(e: NDArray[np.float64]) -> NDArray[np.float64]:
    """Exact minimum over the bearing of ``h0`` for states ``e`` (..., 4), shape (...)
    (attained on an edge: h0 is linear in zeta)."""
    e = np.asarray(e, dtype=float)
    lo = np.hypot(e[..., 0] - 0.5 * e[..., 2], e[..., 1] - 0.5 * e[..., 3])
    hi = np.hypot(e[..., 0] + 0.5 * e[..., 2], e[..., 1] + 0.5 * e[..., 3])
    return 1.0 - np.maximum(lo, hi)


def _extended(values: NDArray[np.float64], edge: float) -> NDArray[np.float64]:
    """(S, n) -> (S, n + 1) with ``edge`` at index n."""
    s, n = values.shape
    out = np.empty((s, n + 1))
    out[:, :n] = values
    out[:, n] = edge
    return out


def residual(
    op: FaceOperator,
    coef: FaceCoefficients,
    p: NDArray[np.float64],
    rows: NDArray[np.intp] | None = None,
) -> NDArray[np.float64]:
    """``H p - f`` (k, n) of interior pressures ``p`` (k, n) of the states ``rows`` (k,)
    (default: all): the control-volume balance of a full film in node-gather form (the
    LCP slack)."""
    t_nodes, diag, rhs = coef.t_nodes, coef.diag, coef.rhs
    if rows is not None and rows.size != diag.shape[0]:
        t_nodes, diag, rhs = t_nodes[rows], diag[rows], rhs[rows]
    flux = _extended(p, 0.0).take(op.node_nbrs, axis=1)  # (k, 4, n) neighbour pressures
    flux *= t_nodes
    w = diag * p
    w -= rhs
    w -= flux[:, 0]
    w -= flux[:, 1]
    w -= flux[:, 2]
    w -= flux[:, 3]
    return w


def face_flux(
    op: FaceOperator,
    coef: FaceCoefficients,
    p: NDArray[np.float64],
    void: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Volume flux (S, F) through every face from ``a_f`` to ``b_f``: Poiseuille
    ``T_f (p_a - p_b)`` plus, on theta faces, the Couette ``B_f (1 - r_up(f))``.

    ``p`` (S, n) interior pressures (the edges hold ``p_a``), ``void`` (S, n) void
    fractions ``r`` (default: a full film).
    """
    pe = _extended(p, coef.p_a)
    q = pe.take(op.face_a, axis=1)
    q -= pe.take(op.face_b, axis=1)
    q *= coef.t
    couette = coef.b.copy()
    if void is not None:
        couette *= 1.0 - void.take(op.upstream(coef.sign), axis=1)
    q[:, : op.n_tf] += couette
    return q


def node_balance(op: FaceOperator, flux: NDArray[np.float64]) -> NDArray[np.float64]:
    """Net outflow (S, n) of every control volume from the face values ``flux`` (S, F)
    (:func:`face_flux`, or its derivatives): out through the east and upper faces (the
    node is their ``a_f``), in through the west and lower ones; the storage term is the
    caller's."""
    out = flux.take(op.node_faces[0], axis=1)
    out -= flux.take(op.node_faces[1], axis=1)
    out -= flux.take(op.node_faces[2], axis=1)
    out += flux.take(op.node_faces[3], axis=1)
    return out


def edge_outflow(op: FaceOperator, flux: NDArray[np.float64]) -> NDArray[np.float64]:
    """Outflow (S, 2, N) through the lower and upper edge faces (theta order) from the
    face fluxes ``flux`` (S, F): the lower edge face flows into the film."""
    out = flux[:, op.edge_faces]
    out[:, 0] *= -1.0
    return out


def flux_sensitivity(
    op: FaceOperator,
    coef: FaceCoefficients,
    p: NDArray[np.float64],
    void: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """``d q_f / d h0_f`` (S, F) at fixed pressures and void fractions (requires
    coefficients with derivatives); ``d q_f/de = d q_f/d h0_f dh0_f/de``."""
    if coef.dt is None or coef.db is None:
        raise ValueError("flux sensitivities need coefficients assembled with derivatives=True")
    pe = _extended(p, coef.p_a)
    w = pe.take(op.face_a, axis=1)
    w -= pe.take(op.face_b, axis=1)
    w *= coef.dt
    if void is None:
        w[:, : op.n_tf] += coef.db
    else:
        w[:, : op.n_tf] += coef.db * (1.0 - void.take(op.upstream(coef.sign), axis=1))
    return w


def mixed_band(
    op: FaceOperator,
    coef: FaceCoefficients,
    active: NDArray[np.bool_],
    storage: NDArray[np.float64] | float = 0.0,
) -> NDArray[np.float64]:
    """Matrix of the mass-conserving balance of one state in LAPACK general band storage
    ``(3 kd + 1, n)`` (Fortran order, ``kl = ku = kd``, room for the LU), unknowns ``p`` on the
    pressurised nodes ``active`` (n,) and the void fraction ``r`` elsewhere.

    Balance: ``H p - (D + diag(storage)) r = rhs`` with the upwind void transport ``D`` and
    the implicit void storage ``storage`` (n,) (``alpha_0 dtheta dzeta h0 / dtau`` of the
    time scheme; 0 for a steady film). Columns of pressurised nodes are those of ``H``,
    of ruptured nodes those of ``-(D + diag(storage))``.
    """
    n, nt = op.n, op.n_tf
    ab = np.zeros((3 * op.kd + 1) * n)
    t0, b0 = coef.t[0], coef.b[0]
    sign = coef.sign
    up = op.upstream(sign)
    # D: column up(f) gets +B_f in row a_f and -B_f in row b_f (theta faces): |B_f| on the
    # diagonal of the upstream node (its east face for s > 0, west face for s < 0) and
    # -|B_f| in the downstream row
    d_self = np.abs(b0).take(op.east if sign > 0 else op.west)
    ab[op.gb_diag] = np.where(active, coef.diag[0], -(d_self + storage))
    a_in, b_in = op.face_a[op.inner], op.face_b[op.inner]
    t_in = t0[op.inner]
    ab[op.gb_ab] = -t_in * active[b_in]  # row a, column b
    ab[op.gb_ba] = -t_in * active[a_in]  # row b, column a
    # -D of a ruptured upstream column in the downstream row: +|B_f| (the theta faces are
    # the first nt inner faces)
    rupt_up = ~active[up]
    target = op.gb_ba[:nt] if sign > 0 else op.gb_ab[:nt]  # flat index of (down, up)
    ab[target[rupt_up]] = np.abs(b0[rupt_up])
    return ab.reshape(n, 3 * op.kd + 1).T
