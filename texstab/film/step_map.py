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
columns is then small dense products on the ruptured nodes (``(m_k + 4) x m_{k-1}``
times ``m_{k-1} x K``) instead of ``K`` banded back-substitutions per step, and the same
maps serve the harmonic balance's tangent period, the periodic closure and the Floquet
analysis (:mod:`texstab.system.jfo`).
Exact: the same linear algebra re-associated (round-off only).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.jfo import mixed_solve_again
from texstab.film.jfo_kernels import ruptured_rows
from texstab.film.reynolds import FaceOperator
from texstab.film.transient import StepData, balance_sensitivity


class StepMap(NamedTuple):
    """The outputs of one solved step as linear functionals (band order, dimensionless).

    ``rows`` (m_k,): the ruptured nodes of the step (where its new void content can be
    nonzero); ``out`` ((m_k + 4), n): ``[diag(h0) E_R ; F_act] A^-1``, the new void on
    ``rows`` and the pressure integrals per unit of the right-hand side of the step;
    ``motion`` ((m_k + 4), 9): their response to ``[de; dedot; ddtau]`` (the ``r
    dh0/de`` term of the void included); ``scale`` ``(vol a1, vol a2)``: the right-hand
    side per unit of ``dv^n`` and of ``dv^{n-1}``.
    """

    rows: NDArray[np.intp]
    out: NDArray[np.float64]
    motion: NDArray[np.float64]
    scale: tuple[float, float]

    def previous(
        self, prev1: NDArray[np.intp], prev2: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Response ((m_k + 4), |prev|) to ``dv^n`` on ``prev1`` and ``dv^{n-1}`` on
        ``prev2`` (the ruptured nodes of the two previous steps)."""
        return self.out[:, prev1] * self.scale[0], self.out[:, prev2] * self.scale[1]


def step_map(bearing: FilmBearing, st: StepData) -> StepMap:
    """The compressed map of the solved step ``st``: one transposed solve with the
    rows of ``A^-1`` of the ``b_k`` pressurised neighbours of the ruptured nodes and
    the 4 pressure integrals as right-hand sides; the ruptured rows follow from the
    neighbours' by the ruptured rows of ``A A^-1 = I`` (:func:`_ruptured_rows`;
    ``b_k`` ~ 31 against ``m_k`` ~ 67 at 48 x 24: half the right-hand sides)."""
    op = bearing.operator
    act = st.solved.active
    rows = np.flatnonzero(~act)
    mk = rows.size
    nbr, nbr_val, b_nodes = _neighbours(op, st.coef.t[0], act, rows)
    nb = b_nodes.size
    rhs = np.zeros((op.n, nb + 4))
    rhs[b_nodes, np.arange(nb)] = 1.0
    rhs[:, nb:] = (op.forces * act).T
    y = mixed_solve_again(op, st.solved, rhs, transpose=True).T
    out = np.empty((mk + 4, op.n))
    out[mk:] = y[nb:]
    if mk:
        _ruptured_rows(op, st, rows, nbr, nbr_val, y[:nb], out[:mk])
    _, a1, a2 = st.alpha
    vol = op.volume / st.dtau
    return StepMap(rows, out, _motion(bearing, st, rows, out), (vol * a1, vol * a2))


def _neighbours(
    op: FaceOperator, t: NDArray[np.float64], act: NDArray[np.bool_], rows: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.intp]]:
    """The pressurised neighbours of the ruptured ``rows``: ``nbr`` (m, 4) their index
    in ``b_nodes`` (-1: an edge, or a ruptured neighbour), ``nbr_val`` (m, 4) the
    matrix entries ``-T_f`` of those couplings (face transmissibilities ``t`` (F,)),
    and ``b_nodes`` (b,) the neighbours (sorted)."""
    nodes = op.node_nbrs[:, rows].T  # (m, 4), n = edge
    inside = nodes < op.n
    coupled = inside & act[np.minimum(nodes, op.n - 1)]
    b_nodes, idx = np.unique(nodes[coupled], return_inverse=True)
    nbr = np.full(nodes.shape, -1, dtype=np.intp)
    nbr[coupled] = idx
    nbr_val = np.where(coupled, -t[op.node_faces[:, rows].T], 0.0)
    return nbr, nbr_val, b_nodes


def _ruptured_rows(
    op: FaceOperator,
    st: StepData,
    rows: NDArray[np.intp],
    nbr: NDArray[np.intp],
    nbr_val: NDArray[np.float64],
    y_b: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """Fill ``out`` (m, n) with ``diag(h0)`` times the rows ``rows`` (the ruptured
    nodes) of the inverse of the step's mixed matrix
    from the rows ``y_b`` of their pressurised neighbours
    (:func:`~texstab.film.jfo_kernels.ruptured_rows`): the ruptured block of the
    matrix (:func:`~texstab.film.reynolds.mixed_band`) is its diagonal ``-(|B| +
    storage)`` and the upwind transport ``|B_f|`` from the upstream node."""
    coef = st.coef
    b_abs = np.abs(coef.b[0])
    sign = coef.sign
    out_face, in_face = (op.east, op.west) if sign > 0 else (op.west, op.east)
    storage = (op.volume / st.dtau * st.alpha[0]) * st.h[rows]
    d = -(b_abs[out_face[rows]] + storage)
    f_in = in_face[rows]
    local = np.full(op.n, -1, dtype=np.intp)
    local[rows] = np.arange(rows.size)
    up = local[op.upstream(sign)[f_in]]
    c = np.where(up >= 0, b_abs[f_in], 0.0)
    ruptured_rows(rows, up, c, d, nbr, nbr_val, np.ascontiguousarray(y_b), st.h[rows], out)


def _motion(
    bearing: FilmBearing, st: StepData, rows: NDArray[np.intp], out: NDArray[np.float64]
) -> NDArray[np.float64]:
    op = bearing.operator
    c = np.hstack([balance_sensitivity(bearing, st), op.rate.T, st.dres_ddtau[:, None]])
    motion = -(out @ c)
    motion[: rows.size, :4] += st.solved.r[rows, None] * op.dh_node.T[rows]
    return motion


def with_state(bearing: FilmBearing, mp: StepMap, st: StepData) -> StepMap:
    """The map of ``st``, a step with the same matrix (partition, journal state and time
    step) as ``mp``'s but another solution (the same period marched from another state
    by linearity): only the motion response changes, no solve."""
    return mp._replace(motion=_motion(bearing, st, mp.rows, mp.out))


def step_maps(bearing: FilmBearing, steps: list[StepData] | tuple[StepData, ...]) -> list[StepMap]:
    """:func:`step_map` of every step of a period."""
    return [step_map(bearing, st) for st in steps]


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
        g1, g2 = mp.previous(maps[k - 1].rows, maps[(k - 2) % nt].rows)
        y = g1 @ w1
        if mp.scale[1] != 0.0:
            y += g2 @ w2
        if motion is not None:
            y += mp.motion @ motion[k]
        mk = mp.rows.size
        forces.append(y[mk:])
        w2, w1 = w1, y[:mk]
    return w1, w2, forces
