"""Transient mass-conserving (JFO) film: one implicit time step and its exact derivatives.

Unsteady homogenized Reynolds equation with the void fraction ``r = 1 - theta_f``
(DESIGN §10; operator and face fluxes of :mod:`~texstab.film.reynolds`)::

    div(A grad p) = 1/2 d/dtheta((1 - r) B1) + d/dtau((1 - r) h0),
    p >= 0,   r >= 0,   p r = 0.

The liquid content is written ``(1 - r) h0 = h0 - v`` with the *void content*
``v = r h0`` (gas volume per unit area, units of C), the film state carried from step
to step. Its rate splits into the squeeze of the plain film, taken exactly from the
journal rate (``dh0/dtau = dh0/de . edot``, as in the Reynolds film), and the rate of
the void content, time-stepped implicitly and conservatively::

    d v/dtau ~ (alpha_0 v^{n+1} + alpha_1 v^n + alpha_2 v^{n-1}) / dtau,

backward Euler ``(1, -1, 0)`` (first order) or BDF2 ``(3/2, -2, 1/2)`` (second order,
:data:`SCHEMES`). Each step is the mixed complementarity problem of
:func:`~texstab.film.jfo.solve_mixed` with the implicit storage
``c = alpha_0 dtheta dzeta h0 / dtau`` and the history
``g = dtheta dzeta (alpha_1 v^n + alpha_2 v^{n-1}) / dtau``, warm-started from the
previous partition. Consequences, each tested:

* a full film (``r = 0`` throughout) is *exactly* the Reynolds film of the same journal
  state and rate, forces and Jacobians;
* the balance of every control volume, ``sum of face outflows + dtheta dzeta (dh0/dtau
  - dv/dtau) = 0``, holds to round-off; over one period of a periodic motion the void
  terms telescope and the squeeze terms sum to zero (uniform samples of a band-limited
  rate), so what enters through the edges leaves through them;
* a static journal relaxes to the steady JFO film of :func:`~texstab.film.jfo.solve_jfo`
  (the steady states of the scheme are exactly its solutions).

Exact derivatives: with the partition held fixed the step is smooth; tangents (and the
dense Jacobians of :class:`JfoStep`) reuse the LU factors of the final mixed matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.errors import FilmConvergenceError
from texstab.film.jfo import MixedSolve, mixed_solve_again, solve_mixed
from texstab.film.jfo_kernels import next_partition
from texstab.film.reynolds import (
    FaceCoefficients,
    flux_sensitivity,
    node_balance,
    node_film,
)

#: ``(alpha_0, alpha_1, alpha_2)`` of the implicit schemes for the void content.
SCHEMES: dict[str, tuple[float, float, float]] = {
    "euler": (1.0, -1.0, 0.0),
    "bdf2": (1.5, -2.0, 0.5),
}


class StepData(NamedTuple):
    """One solved step in band order (dimensionless), with what its tangents need."""

    e: NDArray[np.float64]  # (4,)
    h: NDArray[np.float64]  # (n,) plain film at the nodes
    coef: FaceCoefficients  # S = 1, with derivatives
    solved: MixedSolve
    alpha: tuple[float, float, float]
    dtau: float
    void: NDArray[np.float64]  # (n,) new void content v = r h0
    fint: NDArray[np.float64]  # (4,) pressure integrals
    dres_ddtau: NDArray[np.float64]  # (n,) d(balance)/d(dtau) at fixed unknowns


def step(
    bearing: FilmBearing,
    omega: float,
    dtau: float,
    alpha: tuple[float, float, float],
    e: NDArray[np.float64],
    edot: NDArray[np.float64],
    v1: NDArray[np.float64],
    v2: NDArray[np.float64] | None,
    active: NDArray[np.bool_],
    max_iter: int = 100,
    factors: tuple[NDArray[np.float64], NDArray[np.int32]] | None = None,
    factored: bool = False,
    nearby: MixedSolve | None = None,
) -> StepData:
    """One step at the new journal state ``e`` (4,) with rate ``edot = de/dtau`` (4,)
    from the void contents ``v1 = v^n``, ``v2 = v^{n-1}`` (n,) (``v2`` unused when
    ``alpha_2 = 0``), starting partition ``active`` (n,); ``factors``: buffers for the
    LU factors, holding those of the step's matrix with ``active`` if ``factored``
    (:func:`~texstab.film.jfo.solve_mixed`). ``nearby``: the solve of a nearby state
    whose final partition is ``active`` (the same sample of the previous Newton
    iterate's film): one back-substitution with its factors and the active-set test
    move the start on before the first factorisation (a partition predictor: only
    the start changes). Band order, dimensionless;
    raises :class:`FilmConvergenceError` (contact is the caller's check)."""
    op = bearing.operator
    coef = bearing.coefficients(e[None], edot[None], omega, derivatives=True)
    h = node_film(op, e[None])[0]
    a0, a1, a2 = alpha
    vol = op.volume / dtau
    rhs = coef.rhs[0] + (vol * a1) * v1
    if a2 != 0.0:
        rhs += (vol * a2) * v2
    if nearby is not None:
        active = next_partition(mixed_solve_again(op, nearby, rhs), active)[0]
    solved = solve_mixed(op, coef, rhs, (vol * a0) * h, active, max_iter, factors, factored)
    if not solved.converged:
        raise FilmConvergenceError(f"transient JFO step: {solved.message}")
    p, r = solved.p, solved.r
    fint = op.forces @ p + coef.p_a * op.forces_edge
    # the void storage -(V / dtau) (a0 v^{n+1} + a1 v^n + a2 v^{n-1}) of the balance
    storage = a0 * (r * h) + a1 * v1
    if a2 != 0.0:
        storage += a2 * v2
    dres_ddtau = (vol / dtau) * storage
    return StepData(e, h, coef, solved, alpha, dtau, r * h, fint, dres_ddtau)


def balance_sensitivity(bearing: FilmBearing, st: StepData) -> NDArray[np.float64]:
    """``d(balance)/de`` (n, 4) of a solved step at fixed unknowns: the face fluxes
    through ``h0_f(e)`` and the implicit void storage through ``h0_i(e)``."""
    op = bearing.operator
    p, r = st.solved.p, st.solved.r
    w = flux_sensitivity(op, st.coef, p[None], r[None])[0]
    out = node_balance(op, op.dh_face * w[None, :]).T
    out -= (op.volume / st.dtau * st.alpha[0]) * r[:, None] * op.dh_node.T
    return out


def tangent(
    bearing: FilmBearing,
    st: StepData,
    dv1: NDArray[np.float64] | None,
    dv2: NDArray[np.float64] | None,
    k: int,
    de: NDArray[np.float64] | None = None,
    dedot: NDArray[np.float64] | None = None,
    ddtau: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Tangents of one step for ``k`` directions: the previous void contents ``dv1``,
    ``dv2`` (n, k) (``None`` = zero) and the journal state ``de``, ``dedot`` (4, k);
    ``ddtau`` (k,) perturbs the time step. Returns the
    tangents of the pressure integrals (4, k) and of the new void content (n, k)."""
    op = bearing.operator
    _, a1, a2 = st.alpha
    vol = op.volume / st.dtau
    rhs = np.multiply(dv1, vol * a1) if dv1 is not None else np.zeros((op.n, k))
    if dv2 is not None and a2 != 0.0:
        rhs += (vol * a2) * dv2
    # the motion and time-step directions in one product: [dres/de | dres/dedot |
    # dres/ddtau] (n, <= 9) times the stacked directions
    cols, rows = [], []
    if de is not None:
        cols.append(balance_sensitivity(bearing, st))
        rows.append(de)
    if dedot is not None:
        cols.append(op.rate.T)
        rows.append(dedot)
    if ddtau is not None:
        cols.append(st.dres_ddtau[:, None])
        rows.append(ddtau[None, :])
    if cols:
        rhs -= np.hstack(cols) @ np.vstack(rows)
    dy = mixed_solve_again(op, st.solved, rhs)
    act = st.solved.active
    dfint = (op.forces * act) @ dy
    dv = dy * (st.h * ~act)[:, None]
    if de is not None:
        dv += (st.solved.r[:, None] * op.dh_node.T) @ de  # r dh0/de (n, 4)
    return dfint, dv


@dataclass(frozen=True, eq=False)
class JfoStep:
    """One time step of the transient JFO film (grid arrays, SI forces).

    Attributes
    ----------
    content:
        Void content ``v = r h0`` after the step (units of C), ``(n_zeta-1, n_theta)``:
        the film state to pass to the next step.
    fill_fraction:
        Liquid fraction ``1 - r`` of the gap, same shape (1 where pressurised).
    pressure:
        ``(n_zeta+1, n_theta)`` in units of ``P`` (edges hold ``p_a``).
    active:
        Pressurised interior nodes.
    force:
        Generalised force ``(F_x, F_y, M_sx, M_sy)`` (N, N, N m, N m), shape (4,).
    iterations:
        Linear solves of the mixed complementarity problem.
    dF_dq, dF_dqdot:
        Exact ``dF/dq`` and ``dF/dqdot`` (4, 4) at the new time (SI), with the partition
        fixed; ``None`` unless ``derivatives=True``.
    dF_dcontent, dF_dcontent_prev:
        ``dF/dv^n`` and ``dF/dv^{n-1}`` (4, n_zeta-1, n_theta) (N and N m per unit of the
        dimensionless void content).
    dcontent_dq, dcontent_dqdot:
        ``dv^{n+1}/dq`` and ``dv^{n+1}/dqdot`` (n_zeta-1, n_theta, 4).
    dcontent_dcontent, dcontent_dcontent_prev:
        ``dv^{n+1}/dv^n`` and ``dv^{n+1}/dv^{n-1}``
        (n_zeta-1, n_theta, n_zeta-1, n_theta).
    """

    content: NDArray[np.float64]
    fill_fraction: NDArray[np.float64]
    pressure: NDArray[np.float64]
    active: NDArray[np.bool_]
    force: NDArray[np.float64]
    iterations: int
    dF_dq: NDArray[np.float64] | None = None
    dF_dqdot: NDArray[np.float64] | None = None
    dF_dcontent: NDArray[np.float64] | None = None
    dF_dcontent_prev: NDArray[np.float64] | None = None
    dcontent_dq: NDArray[np.float64] | None = None
    dcontent_dqdot: NDArray[np.float64] | None = None
    dcontent_dcontent: NDArray[np.float64] | None = None
    dcontent_dcontent_prev: NDArray[np.float64] | None = None


def _grid_field(bearing: FilmBearing, name: str, value: ArrayLike) -> NDArray[np.float64]:
    shape = (bearing.n_zeta - 1, bearing.n_theta)
    a = np.asarray(value, dtype=float)
    if a.shape != shape or not np.isfinite(a).all() or (a < 0.0).any():
        raise ValueError(f"{name} must be a finite non-negative array of shape {shape}")
    return a


def journal_state(
    bearing: FilmBearing, q: ArrayLike, qdot: ArrayLike, omega: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Checked dimensionless ``e`` (4,) and ``edot = de/dtau`` (4,) of ``q``, ``qdot``."""
    om = float(omega)
    if not (np.isfinite(om) and om != 0.0):
        raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
    e = bearing.eccentricity_state(q)
    qd = np.asarray(qdot, dtype=float)
    if qd.shape != (4,) or not np.isfinite(qd).all():
        raise ValueError(f"qdot must be a finite array of shape (4,), got {qd!r}")
    bearing.check_contact(e[None])
    return e, qd * bearing.state_scale / abs(om)


def jfo_step(
    bearing: FilmBearing,
    omega: float,
    dt: float,
    q: ArrayLike,
    qdot: ArrayLike,
    content: ArrayLike,
    content_prev: ArrayLike | None = None,
    active: NDArray[np.bool_] | None = None,
    derivatives: bool = False,
    max_iter: int = 100,
) -> JfoStep:
    """Advance the JFO film by ``dt`` (s) to the journal state ``q`` (4,), ``qdot`` (4,)
    (m, rad; m/s, rad/s) at the new time, speed ``omega`` (rad/s).

    ``content`` is the void content ``v^n`` (n_zeta-1, n_theta) of the previous step
    (``np.zeros`` for a full film); with ``content_prev`` (``v^{n-1}``) the step is BDF2,
    without it backward Euler. ``active`` (n_zeta-1, n_theta) starts the partition
    (default: the nodes without void). ``derivatives`` also returns the exact
    derivatives of the force and of the new content w.r.t. ``q``, ``qdot`` and the
    previous contents. Raises :class:`FilmContactError` on contact and
    :class:`FilmConvergenceError` if the complementarity problem does not converge.
    """
    om = float(omega)
    tstep = float(dt)
    if not (np.isfinite(tstep) and tstep > 0.0):
        raise ValueError(f"dt must be a positive finite time step (s), got {dt!r}")
    e, edot = journal_state(bearing, q, qdot, om)
    mesh = bearing.mesh
    v1 = mesh.to_vector(_grid_field(bearing, "content", content))
    v2 = None
    scheme = "euler"
    if content_prev is not None:
        v2 = mesh.to_vector(_grid_field(bearing, "content_prev", content_prev))
        scheme = "bdf2"
    if active is None:
        act = v1 <= 0.0
    else:
        act = mesh.to_vector(np.asarray(active, dtype=bool))
    st = step(bearing, om, abs(om) * tstep, SCHEMES[scheme], e, edot, v1, v2, act, max_iter)
    unit = bearing.force_unit(om)
    pressure = np.empty((mesh.n_zeta + 1, mesh.n_theta))
    pressure[0] = pressure[-1] = st.coef.p_a
    pressure[1:-1] = mesh.to_grid(st.solved.p)
    out = dict(
        content=mesh.to_grid(st.void),
        fill_fraction=1.0 - mesh.to_grid(st.solved.r),
        pressure=pressure,
        active=mesh.to_grid(st.solved.active),
        force=unit * st.fint,
        iterations=st.solved.iterations,
    )
    if derivatives:
        n = mesh.n_unknowns
        sq = bearing.state_scale
        eye4 = np.eye(4)
        df_e, dv_e = tangent(bearing, st, None, None, 4, de=eye4)
        df_ed, dv_ed = tangent(bearing, st, None, None, 4, dedot=eye4)
        eye = np.eye(n)
        df_v1, dv_v1 = tangent(bearing, st, eye, None, n)
        rate = sq / abs(om)
        grid = (mesh.n_zeta - 1, mesh.n_theta)

        def field_cols(a: NDArray) -> NDArray:  # (n, k) band rows -> (*grid, k)
            return a[mesh.pos]

        def field_rows(a: NDArray) -> NDArray:  # (k, n) band columns -> (k, *grid)
            return a[:, mesh.pos]

        out.update(
            dF_dq=unit[:, None] * df_e * sq[None, :],
            dF_dqdot=unit[:, None] * df_ed * rate[None, :],
            dF_dcontent=field_rows(unit[:, None] * df_v1),
            dcontent_dq=field_cols(dv_e * sq[None, :]),
            dcontent_dqdot=field_cols(dv_ed * rate[None, :]),
            dcontent_dcontent=field_rows(field_cols(dv_v1).reshape(-1, n)).reshape(*grid, *grid),
        )
        if v2 is not None:
            df_v2, dv_v2 = tangent(bearing, st, None, eye, n)
            out.update(
                dF_dcontent_prev=field_rows(unit[:, None] * df_v2),
                dcontent_dcontent_prev=field_rows(field_cols(dv_v2).reshape(-1, n)).reshape(
                    *grid, *grid
                ),
            )
    return JfoStep(**out)
