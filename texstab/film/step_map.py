"""Compressed linear map of one solved transient JFO step on the ruptured nodes.

With its partition fixed, a step of :mod:`~texstab.film.transient` is affine in the
previous void contents ``v^n``, ``v^{n-1}`` and the journal motion ``(e, de/dtau)`` and
the time step ``dtau`` (the 9 motion entries ``mo``)::

    dy = A^-1 (vol a1 dv^n + vol a2 dv^{n-1} - C mo),
    dF = F_act dy,      dv^{n+1} = h0 (1 - act) dy + r dh0/de de,

(:func:`~texstab.film.transient.tangent`: ``A`` the final mixed matrix, ``C = [dres/de |
dres/dedot | dres/ddtau]``, ``F_act`` the pressure integrals of the pressurised nodes).
The new void content vanishes on the pressurised nodes, so a tangent lives on the
``m_k`` ruptured nodes ``R_k`` of its step; only the ``m_k + 4`` outputs (the new void on
``R_k``, the four pressure integrals) are needed.  :func:`step_map` forms them,
``L = [diag(h0) E_R ; F_act] A^-1`` (``(m_k + 4, n)``), by one *transposed* solve for
the rows of the ``b_k`` pressurised neighbours of ``R_k`` and the force rows (the
ruptured rows follow from those by the transport along the ruptured chains),
independently of how many directions are later carried: a period of tangents with ``K``
columns is then small dense products on the ruptured nodes (``(m_k + 4) x u_k`` times
``u_k x K``, ``u_k`` the nodes ruptured at either previous step) instead of ``K``
banded back-substitutions per step, and the same
maps serve the harmonic balance's tangent period, the periodic closure and the Floquet
analysis (:mod:`texstab.system.jfo`).  ``L`` itself is never formed on all ``n``
columns: a map keeps the solve's ``y`` (the ``b_k + 4`` columns of ``A^-T``) and the
ruptured block, and the tangents ask only for the columns of the previous steps'
ruptured nodes (:meth:`StepMap.columns`: the chain march on those columns, the same
operations as on all of them) and for ``L C`` (the march on ``y^T C``, 9 columns).
Exact: the same linear algebra re-associated (round-off only).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.jfo import mixed_solve_again
from texstab.film.jfo_kernels import (
    chain_solve,
    map_structure,
    motion_columns,
    neighbour_rhs,
    unit_block,
)
from texstab.film.transient import StepData

#: :attr:`StepMap.prior`: the previous steps' ruptured nodes, their union, the columns
Prior = tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]


class RupturedBlock(NamedTuple):
    """The ruptured rows of a step's mixed matrix (:func:`~texstab.film.jfo_kernels.map_structure`):
    ``up`` (m,) each ruptured node's upstream ruptured node (local index, -1 none),
    ``c``, ``d`` (m,) the transport and diagonal entries, ``nbr``, ``nbr_val`` (m, 4)
    the couplings to the pressurised neighbours (rows of ``StepMap.y``, -1 none) and
    their entries, ``h`` (m,) the plain film at the ruptured nodes."""

    up: NDArray[np.intp]
    c: NDArray[np.float64]
    d: NDArray[np.float64]
    nbr: NDArray[np.intp]
    nbr_val: NDArray[np.float64]
    h: NDArray[np.float64]

    def rows_of(self, y_b: NDArray[np.float64], g: NDArray[np.float64]) -> NDArray[np.float64]:
        """``diag(h) M_RR^-1 (g - M_RB y_b)`` (m, k) for the neighbours' rows ``y_b``
        (nb, k) and the ruptured rows ``g`` (m, k) of a right-hand side
        (:func:`~texstab.film.jfo_kernels.chain_solve`)."""
        z = np.array(g, dtype=float, order="C")
        chain_solve(self.up, self.c, self.d, self.nbr, self.nbr_val,
                    np.ascontiguousarray(y_b), self.h, z)  # fmt: skip
        return z


class StepMap(NamedTuple):
    """The outputs of one solved step as linear functionals (band order, dimensionless).

    ``rows`` (m_k,): the ruptured nodes of the step (where its new void content can be
    nonzero); ``y`` (n, b_k + 4): the columns ``A^-T`` of the step's ``b_k``
    pressurised neighbours of ``rows`` and of the 4 pressure integrals (``F_act``):
    with ``block`` (the ruptured rows of ``A``) they give :attr:`out`, ``[diag(h0) E_R
    ; F_act] A^-1``, the new void on ``rows`` and the pressure integrals per unit of
    the right-hand side of the step, on any columns (:meth:`columns`); ``motion``
    ((m_k + 4), 9): their response to ``[de; dedot; ddtau]`` (the ``r dh0/de`` term
    of the void included); ``scale`` ``(vol a1, vol a2)``: the right-hand side per
    unit of ``dv^n`` and of ``dv^{n-1}``; ``prior``: :meth:`on_previous` of the
    ruptured nodes of the two previous steps of its period, ``(prev1, prev2, union,
    G)``, when the map was formed with them (:func:`step_maps`; the tangents of the
    period read them at every march), else ``None``.
    """

    rows: NDArray[np.intp]
    y: NDArray[np.float64]
    block: RupturedBlock
    motion: NDArray[np.float64]
    scale: tuple[float, float]
    prior: Prior | None = None

    def columns(self, cols: NDArray[np.intp]) -> NDArray[np.float64]:
        """The columns ``cols`` (k,) (distinct nodes) of :attr:`out`: ((m_k + 4), k)."""
        nb = self.y.shape[1] - 4
        yc = self.y[cols]  # (k, b_k + 4)
        mk = self.rows.size
        out = np.empty((mk + 4, cols.size))
        out[mk:] = yc[:, nb:].T
        if mk:
            g = unit_block(self.rows, cols, self.y.shape[0])
            out[:mk] = self.block.rows_of(yc[:, :nb].T, g)
        return out

    @property
    def out(self) -> NDArray[np.float64]:
        """``[diag(h0) E_R ; F_act] A^-1`` ((m_k + 4), n), every column (for tests and
        inspection: the tangents need only :meth:`columns` of the previous steps')."""
        return self.columns(np.arange(self.y.shape[0]))

    def previous(
        self, prev1: NDArray[np.intp], prev2: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Response ((m_k + 4), |prev|) to ``dv^n`` on ``prev1`` and ``dv^{n-1}`` on
        ``prev2`` (the ruptured nodes of the two previous steps)."""
        return self.columns(prev1) * self.scale[0], self.columns(prev2) * self.scale[1]

    def on_previous(
        self, prev1: NDArray[np.intp], prev2: NDArray[np.intp]
    ) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """``(union, G)``: the nodes ruptured at either previous step (``prev1`` or
        ``prev2``; the zones overlap, ~86 nodes against 2 x 74 at 48 x 24) and the
        columns ``G`` ((m_k + 4), |union|) of :attr:`out` there: the response to the
        step's right-hand side ``vol (a1 dv^n + a2 dv^{n-1})`` on them, one product for
        both previous contents (what :meth:`previous` gives as two)."""
        prior = self.prior
        if prior is not None and np.array_equal(prior[0], prev1):
            if np.array_equal(prior[1], prev2):
                return prior[2], prior[3]
        union = np.union1d(prev1, prev2)
        return union, self.columns(union)


def step_map(
    bearing: FilmBearing,
    st: StepData,
    previous: tuple[NDArray[np.intp], NDArray[np.intp]] | None = None,
) -> StepMap:
    """The compressed map of the solved step ``st``: one transposed solve with the
    rows of ``A^-1`` of the ``b_k`` pressurised neighbours of the ruptured nodes and
    the 4 pressure integrals as right-hand sides; the ruptured rows follow from the
    neighbours' by the ruptured rows of ``A A^-1 = I`` (:class:`RupturedBlock`, on the
    columns asked for: :meth:`StepMap.columns`; ``b_k`` ~ 31 against ``m_k`` ~ 67 at
    48 x 24: half the right-hand sides).  ``previous``: the ruptured nodes of the two
    previous steps of the period, whose columns are then formed once
    (:attr:`StepMap.prior`)."""
    op = bearing.operator
    act = st.solved.active
    coef = st.coef
    b_abs = np.abs(coef.b[0])
    out_face, in_face = (op.east, op.west) if coef.sign > 0 else (op.west, op.east)
    storage = op.volume / st.dtau * st.alpha[0]
    rows, nbr, nbr_val, b_nodes, up, c, d = map_structure(
        act, op.node_nbrs, op.node_faces, coef.t[0], b_abs, out_face, in_face,
        op.upstream(coef.sign), storage, st.h,
    )  # fmt: skip
    y = mixed_solve_again(op, st.solved, neighbour_rhs(b_nodes, op.forces, act), transpose=True)
    block = RupturedBlock(up, c, d, nbr, nbr_val, st.h[rows])
    _, a1, a2 = st.alpha
    vol = op.volume / st.dtau
    mp = StepMap(rows, y, block, _motion(bearing, st, rows, y, block), (vol * a1, vol * a2))
    if previous is None:
        return mp
    return mp._replace(prior=(*previous, *mp.on_previous(*previous)))


def _motion(
    bearing: FilmBearing,
    st: StepData,
    rows: NDArray[np.intp],
    y: NDArray[np.float64],
    block: RupturedBlock,
) -> NDArray[np.float64]:
    """``-out C`` ((m_k + 4), 9) with ``C = [dres/de | dres/dedot | dres/ddtau]`` (n, 9)
    (:func:`~texstab.film.jfo_kernels.motion_columns`),
    the ruptured rows by the chain march on the neighbours' ``y_B C`` (b_k, 9) (the
    products on ``b_k + 4`` rows instead of ``m_k + 4``), plus the ``r dh0/de`` term."""
    op = bearing.operator
    coef, solved = st.coef, st.solved
    c = motion_columns(
        solved.p, solved.r, coef.p_a, coef.dt[0], coef.db[0], op.face_a, op.face_b,
        op.upstream(coef.sign), op.node_faces, op.dh_face, op.volume / st.dtau * st.alpha[0],
        op.dh_node, op.rate, st.dres_ddtau,
    )  # fmt: skip
    yc = y.T @ c  # (b_k + 4, 9)
    mk = rows.size
    nb = yc.shape[0] - 4
    motion = np.empty((mk + 4, 9))
    motion[mk:] = -yc[nb:]
    if mk:
        motion[:mk] = block.rows_of(yc[:nb], c[rows])
        np.negative(motion[:mk], out=motion[:mk])
        motion[:mk, :4] += st.solved.r[rows, None] * op.dh_node.T[rows]
    return motion


def with_state(bearing: FilmBearing, mp: StepMap, st: StepData) -> StepMap:
    """The map of ``st``, a step with the same matrix (partition, journal state and time
    step) as ``mp``'s but another solution (the same period marched from another state
    by linearity): only the motion response changes, no solve."""
    return mp._replace(motion=_motion(bearing, st, mp.rows, mp.y, mp.block))


def step_maps(bearing: FilmBearing, steps: list[StepData] | tuple[StepData, ...]) -> list[StepMap]:
    """:func:`step_map` of every step of a period, each with the columns its tangents
    read (the ruptured nodes of the two previous steps, cyclically); one map per
    distinct step object (the period of a static journal repeats one step)."""
    rows = [np.flatnonzero(~st.solved.active) for st in steps]
    nt = len(steps)
    done: dict[int, StepMap] = {}
    for k, st in enumerate(steps):
        if id(st) not in done:
            done[id(st)] = step_map(bearing, st, (rows[k - 1], rows[(k - 2) % nt]))
    return [done[id(st)] for st in steps]


def march_maps(
    maps: list[StepMap],
    w1: NDArray[np.float64],
    w2: NDArray[np.float64],
    motion: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[NDArray[np.float64]]]:
    """Carry ``K`` tangent columns through one periodic period of steps.

    ``w1``, ``w2`` (m, K): the tangents of the void contents entering the period on the
    ruptured nodes of its last and second-to-last steps (``maps[-1].rows``,
    ``maps[-2].rows``); ``motion`` (Nt, 9, K) or ``None``: the motion entries ``[de;
    dedot; ddtau]`` of every step. Returns the leaving tangents (on the same nodes) and
    the pressure-integral tangents (4, K) of every step.
    """
    nt = len(maps)
    forces = []
    for k, mp in enumerate(maps):
        prev1, prev2 = maps[k - 1].rows, maps[(k - 2) % nt].rows
        union, g = mp.on_previous(prev1, prev2)
        rhs = np.zeros((union.size, w1.shape[1]))
        rhs[np.searchsorted(union, prev1)] = w1 * mp.scale[0]
        if mp.scale[1] != 0.0:
            rhs[np.searchsorted(union, prev2)] += w2 * mp.scale[1]
        y = g @ rhs
        if motion is not None:
            y += mp.motion @ motion[k]
        mk = mp.rows.size
        forces.append(y[mk:])
        w2, w1 = w1, y[:mk]
    return w1, w2, forces
