"""Film forces along a prescribed periodic journal motion, with either cavitation model.

Given ``Nt`` uniform samples over one period of the journal state (``q``, ``qdot``) of a
bearing, :func:`periodic_film` returns the periodic film's forces and moments at the
samples, its fill fraction and cavitated fraction, and the Jacobians of the sample forces
with respect to every sample state, ``dF_k/dq_j`` and ``dF_k/dqdot_j``:

* ``cavitation="reynolds"``: the film has no memory; each sample is the Swift-Stieber
  solution of its own state (:meth:`FilmBearing.batch_full`) and the Jacobians are
  block-diagonal in time.
* ``cavitation="jfo"``: the mass-conserving film (:mod:`~texstab.film.transient`,
  one BDF2 step per sample) carries its void content from sample to sample: the force at
  one sample depends on the earlier ones, and the periodic film is the fixed point of the
  one-period map ``S -> Phi(S)`` of the film state ``S = (v^{-1}, v^{-2})``.

Periodic JFO film. The period is marched from a start (a full film, or ``start``) until
the partition of every step (pressurised / ruptured nodes) repeats from one period to the
next; with the partitions fixed the period map is affine, ``Phi(S) = M S + c``, so the
periodic state follows from one linear solve, ``S* = S + (I - M)^-1 (Phi(S) - S)``, and
one more period from ``S*`` checks it (its partitions unchanged, ``Phi(S*) = S*`` to
round-off; otherwise marching resumes). ``M`` is built by tangent marching on the
support of the state (the nodes ruptured at the last two steps: a pressurised node has
no void), reusing every step's LU factors. The spectral radius of ``M`` is the film's
memory over one period (``memory``): liquid in a ruptured zone is carried at about half
the surface speed and absorbed where the film reforms, so the memory is short unless the
cavitation zone travels with the liquid (whirl at half the shaft speed).

Exact Jacobian of the periodic film (tangent through the periodic problem): one
tangent period from ``S*`` with the state directions and the ``8 Nt`` sample directions
gives ``dS_end = M dS + Psi dx`` and the force tangents ``dF_k = A_k dS + B_k dx``; the
periodic tangent is ``dS = (I - M)^-1 Psi dx`` and ``dF_k/dx = B_k + A_k (I - M)^-1 Psi``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import striated_fill_fraction
from texstab.film.errors import FilmConvergenceError
from texstab.film.reynolds import edge_outflow, face_flux, node_film
from texstab.film.transient import SCHEMES, StepData, step, tangent

CAVITATION_MODELS: tuple[str, ...] = ("reynolds", "jfo")


@dataclass(frozen=True, eq=False)
class PeriodicFilm:
    """Periodic film of one bearing at ``Nt`` samples of a periodic journal motion.

    Attributes
    ----------
    cavitation:
        ``"reynolds"`` or ``"jfo"``.
    force:
        ``(Nt, 4)`` generalised forces ``(F_x, F_y, M_sx, M_sy)`` (N, N, N m, N m).
    dF_dq, dF_dqdot:
        ``(Nt, 4, Nt, 4)``: ``[k, i, j, l] = dF_i(t_k) / dq_l(t_j)`` (and w.r.t. ``qdot``),
        exact; block-diagonal in time (``k = j`` only) for ``"reynolds"``. ``None`` when
        not requested.
    dF_dperiod:
        ``(Nt, 4)`` derivative of the forces w.r.t. the period at fixed samples (N/s, N m/s):
        the film's memory makes it depend on the time between samples (0 for
        ``"reynolds"``). ``None`` when not requested.
    pressure:
        ``(Nt, n_zeta+1, n_theta)`` in units of ``P`` (edges hold ``p_a``).
    active:
        ``(Nt, n_zeta-1, n_theta)`` pressurised interior nodes.
    fill_fraction:
        ``(Nt, n_zeta-1, n_theta)`` liquid fraction of the gap: the transported
        ``1 - r`` of the JFO film; for ``"reynolds"`` the striated estimate of a
        Couette flux conserved from the rupture line (as for the friction of the
        characteristics), 1 where pressurised.
    cavitated_fraction:
        ``(Nt,)`` area fraction of the bearing whose nodes are not pressurised.
    edge_outflow:
        ``(Nt,)`` net dimensionless volume flux out through both edges (units of
        ``C |Omega| R L``); its mean over the period vanishes to round-off for the JFO
        film (mass conservation), not for Reynolds.
    content:
        ``(Nt, n_zeta-1, n_theta)`` void content ``r h0`` (units of C) of the JFO film
        (zeros for Reynolds); the film state.
    periods:
        Periods marched (JFO; 0 for Reynolds), including the checking one.
    periodicity:
        ``max |Phi(S*) - S*| / max(|S*|, 1e-300)`` of the final period (JFO; 0 for
        Reynolds).
    memory:
        Spectral radius of the linearised one-period map of the JFO film state (0 for
        Reynolds, or a film that never ruptures); ``None`` when not computed (JFO
        without derivatives).
    steps:
        JFO only: the solved steps of the periodic period (band order, with their
        factorisations), for tangents through it (the Floquet analysis of
        :mod:`texstab.system.jfo`); ``None`` for Reynolds.
    """

    cavitation: str
    force: NDArray[np.float64]
    dF_dq: NDArray[np.float64] | None
    dF_dqdot: NDArray[np.float64] | None
    dF_dperiod: NDArray[np.float64] | None
    pressure: NDArray[np.float64]
    active: NDArray[np.bool_]
    fill_fraction: NDArray[np.float64]
    cavitated_fraction: NDArray[np.float64]
    edge_outflow: NDArray[np.float64]
    content: NDArray[np.float64]
    periods: int
    periodicity: float
    memory: float | None
    steps: tuple[StepData, ...] | None = None


def _check_samples(
    bearing: FilmBearing, omega: float, period: float, Q: ArrayLike, Qdot: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    om, T = float(omega), float(period)
    if not (np.isfinite(om) and om != 0.0):
        raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
    if not (np.isfinite(T) and T > 0.0):
        raise ValueError(f"period must be a positive finite duration (s), got {period!r}")
    Qa = np.asarray(Q, dtype=float)
    Qd = np.asarray(Qdot, dtype=float)
    if Qa.ndim != 2 or Qa.shape[1] != 4 or Qd.shape != Qa.shape or Qa.shape[0] < 2:
        raise ValueError(
            f"Q and Qdot must both have shape (Nt >= 2, 4), got {Qa.shape}, {Qd.shape}"
        )
    if not (np.isfinite(Qa).all() and np.isfinite(Qd).all()):
        raise ValueError("Q and Qdot must be finite")
    bearing.check_contact(Qa * bearing.state_scale)
    return Qa, Qd


def periodic_film(
    bearing: FilmBearing,
    omega: float,
    period: float,
    Q: ArrayLike,
    Qdot: ArrayLike,
    cavitation: str = "jfo",
    derivatives: bool = True,
    start: ArrayLike | PeriodicFilm | None = None,
    max_periods: int = 30,
    tol: float = 1e-10,
) -> PeriodicFilm:
    """Periodic film along the journal motion sampled at ``Q``, ``Qdot`` (Nt, 4).

    Parameters
    ----------
    bearing:
        The bearing.
    omega:
        Shaft speed (rad/s, non-zero).
    period:
        Duration of the motion's period (s); sample ``k`` is at ``t_k = k period / Nt``.
    Q, Qdot:
        Journal states ``(u_x, u_y, s_x, s_y)`` (m, m, rad, rad) and rates (m/s, rad/s)
        at the samples, shape (Nt, 4).
    cavitation:
        ``"reynolds"`` (Swift-Stieber) or ``"jfo"`` (mass-conserving).
    derivatives:
        Whether to return the exact Jacobians ``dF_dq``, ``dF_dqdot``.
    start:
        JFO only: the periodic film of a nearby orbit with the same samples (its state
        and partitions start the march: a harmonic-balance Newton iterate), or a void
        content ``(n_zeta-1, n_theta)`` (units of C) for the state before sample 0;
        default a full film.
    max_periods:
        JFO only: budget of marched periods.
    tol:
        JFO only: relative periodicity required of the final state.

    Raises :class:`FilmContactError` on contact and :class:`FilmConvergenceError` if a
    film solve or the periodic state does not converge.
    """
    if cavitation not in CAVITATION_MODELS:
        raise ValueError(f"cavitation must be one of {CAVITATION_MODELS}, got {cavitation!r}")
    Qa, Qd = _check_samples(bearing, omega, period, Q, Qdot)
    if cavitation == "reynolds":
        return _reynolds(bearing, float(omega), Qa, Qd, derivatives)
    return _jfo(bearing, float(omega), float(period), Qa, Qd, derivatives, start, max_periods, tol)


def _cavitated(bearing: FilmBearing, active: NDArray[np.bool_]) -> NDArray[np.float64]:
    w = bearing.mesh.weights
    return np.sum(w[1:-1] * ~active, axis=(-2, -1)) / np.sum(w)


def _reynolds(
    bearing: FilmBearing, om: float, Q: NDArray, Qd: NDArray, derivatives: bool
) -> PeriodicFilm:
    mesh, op = bearing.mesh, bearing.operator
    nt = Q.shape[0]
    r = bearing.batch_full(Q, Qd, om)
    pressure = np.empty((nt, mesh.n_zeta + 1, mesh.n_theta))
    fill = np.empty((nt, mesh.n_zeta - 1, mesh.n_theta))
    outflow = np.empty(nt)
    e = Q * bearing.state_scale
    h = node_film(op, e)
    for k in range(nt):
        sol = bearing.solve(Q[k], Qd[k], om, r.active[k])  # one solve from its final set
        pressure[k] = sol.pressure
        fill[k] = striated_fill_fraction(mesh.to_grid(h[k]), sol.active, np.sign(om))
    coef = bearing.coefficients(e, Qd * bearing.state_scale / abs(om), om, derivatives=False)
    p = pressure[:, 1:-1].reshape(nt, -1)[:, mesh.perm]
    outflow[:] = edge_outflow(op, face_flux(op, coef, p)).sum(axis=(1, 2))
    jq = jd = None
    if derivatives:
        jq = np.zeros((nt, 4, nt, 4))
        jd = np.zeros((nt, 4, nt, 4))
        idx = np.arange(nt)
        jq[idx, :, idx, :] = r.dF_dq
        jd[idx, :, idx, :] = r.dF_dqdot
    return PeriodicFilm(
        "reynolds",
        r.force,
        jq,
        jd,
        None if jq is None else np.zeros((nt, 4)),
        pressure,
        r.active,
        fill,
        _cavitated(bearing, r.active),
        outflow,
        np.zeros_like(fill),
        0,
        0.0,
        0.0,
    )


def _march(
    bearing: FilmBearing,
    om: float,
    dtau: float,
    E: NDArray,
    Ed: NDArray,
    state: tuple[NDArray, NDArray],
    active: NDArray[np.bool_],
    starts: NDArray[np.bool_] | None,
) -> list[StepData]:
    """One period of BDF2 steps from ``state = (v^{-1}, v^{-2})`` (band order); each step
    starts from the partition of the same sample in ``starts`` (Nt, n) (the previous
    period's: exact once periodic) or else from the previous step's (first ``active``)."""
    alpha = SCHEMES["bdf2"]
    v1, v2 = state
    act = active
    steps = []
    for k in range(E.shape[0]):
        start = act if starts is None else starts[k]
        st = step(bearing, om, dtau, alpha, E[k], Ed[k], v1, v2, start)
        steps.append(st)
        v2, v1, act = v1, st.void, st.solved.active
    return steps


def _state_tangent(
    bearing: FilmBearing,
    steps: list[StepData],
    support: tuple[NDArray[np.intp], NDArray[np.intp]],
    sample_dirs: bool,
) -> tuple[NDArray, NDArray, list[NDArray]]:
    """Tangent march over one period (fixed partitions) with the columns: unit
    perturbations of ``v^{-1}`` on ``support[0]`` and of ``v^{-2}`` on ``support[1]``,
    then (``sample_dirs``) ``e_j``, ``edot_j`` of every sample ``j`` (8 per sample) and
    a unit change of the time step ``dtau`` (last column).

    Returns the end-state tangents ``(dv^{Nt-1}, dv^{Nt-2})`` (n, K) each and the force
    tangents of every step (4, K)."""
    op = bearing.operator
    n, nt = op.n, len(steps)
    s1, s2 = support
    m = s1.size + s2.size
    k_cols = m + (8 * nt + 1 if sample_dirs else 0)
    ddtau = None
    if sample_dirs:
        ddtau = np.zeros(k_cols)
        ddtau[-1] = 1.0
    dv1 = np.zeros((n, k_cols))
    dv2 = np.zeros((n, k_cols))
    dv1[s1, np.arange(s1.size)] = 1.0
    dv2[s2, s1.size + np.arange(s2.size)] = 1.0
    dforces = []
    for k, st in enumerate(steps):
        at = m + 8 * k if sample_dirs else None
        df, dv = tangent(bearing, st, dv1, dv2, k_cols, at=at, ddtau=ddtau)
        dforces.append(df)
        dv2, dv1 = dv1, dv
    return dv1, dv2, dforces


def _restricted_map(
    dv1: NDArray, dv2: NDArray, support: tuple[NDArray[np.intp], NDArray[np.intp]]
) -> NDArray[np.float64]:
    """Rows of the end-state tangent on the support: ``[M | Psi]`` (m, K)."""
    return np.concatenate([dv1[support[0]], dv2[support[1]]])


def _affine_fixed_point(
    bearing: FilmBearing,
    steps: list[StepData],
    parts: NDArray[np.bool_],
    state: tuple[NDArray, NDArray],
    end: tuple[NDArray, NDArray],
) -> tuple[NDArray, NDArray]:
    """Fixed point ``S*`` of the affine period map with the partitions ``parts`` of
    ``steps``, which took ``state`` to ``end`` (both supported on the ruptured nodes of
    the last two steps): ``S* = S + (I - M)^-1 (end - S)``."""
    support = (np.flatnonzero(~parts[-1]), np.flatnonzero(~parts[-2]))
    m1 = support[0].size
    if m1 + support[1].size == 0:
        return end
    dv1, dv2, _ = _state_tangent(bearing, steps, support, False)
    phi = _restricted_map(dv1, dv2, support)
    b = np.concatenate([end[0][support[0]] - state[0][support[0]],
                        end[1][support[1]] - state[1][support[1]]])
    d = np.linalg.solve(np.eye(phi.shape[0]) - phi, b)
    new1, new2 = end[0].copy(), end[1].copy()
    new1[support[0]] = state[0][support[0]] + d[:m1]
    new2[support[1]] = state[1][support[1]] + d[m1:]
    return new1, new2


def _jfo(
    bearing: FilmBearing,
    om: float,
    period: float,
    Q: NDArray,
    Qd: NDArray,
    derivatives: bool,
    start: ArrayLike | PeriodicFilm | None,
    max_periods: int,
    tol: float,
) -> PeriodicFilm:
    mesh, op = bearing.mesh, bearing.operator
    n, nt = op.n, Q.shape[0]
    sq = bearing.state_scale
    E = Q * sq
    Ed = Qd * sq / abs(om)
    dtau = abs(om) * period / nt
    prev_parts: NDArray[np.bool_] | None = None
    if isinstance(start, PeriodicFilm):
        if start.cavitation != "jfo" or start.content.shape != (nt, *mesh.pos.shape):
            raise ValueError(
                "start must be the JFO PeriodicFilm of the same bearing mesh and number of "
                "samples, or a void content field"
            )
        content = start.content.reshape(nt, -1)[:, mesh.perm]
        state = (content[-1], content[-2])
        prev_parts = start.active.reshape(nt, -1)[:, mesh.perm]
        act = prev_parts[-1]
    else:
        if start is None:
            v0 = np.zeros(n)
        else:
            v0 = mesh.to_vector(np.asarray(start, dtype=float))
            if v0.shape != (n,) or not np.isfinite(v0).all() or (v0 < 0).any():
                raise ValueError("start must be a finite non-negative void content field")
        state = (v0, v0)
        act = v0 <= 0.0
    prev_periodicity = np.inf
    memory: float | None = None
    periodicity = np.inf
    steps: list[StepData] = []
    periods = 0
    for periods in range(1, max_periods + 1):  # noqa: B007 (reported)
        steps = _march(bearing, om, dtau, E, Ed, state, act, prev_parts)
        parts = np.array([st.solved.active for st in steps])
        end = (steps[-1].void, steps[-2].void)
        scale = max(float(np.max(end[0])), float(np.max(end[1])), 1e-300)
        periodicity = max(
            float(np.max(np.abs(end[0] - state[0]))), float(np.max(np.abs(end[1] - state[1])))
        ) / scale
        same = prev_parts is not None and np.array_equal(parts, prev_parts)
        if same and periodicity <= tol:
            break
        # with the partitions repeating the period map is affine and the state converges
        # geometrically at the rate of the film's memory; when that would take more than
        # a few periods (a marched period, warm-started, costs far less than the tangent
        # map), jump to the fixed point of the affine map instead
        ratio = periodicity / prev_periodicity
        slow = ratio > 1e-3 and np.log(tol / periodicity) / np.log(min(ratio, 0.999)) > 6
        if same and slow:
            state = _affine_fixed_point(bearing, steps, parts, state, end)
        else:
            state = end
        prev_parts, prev_periodicity = parts, periodicity
        act = parts[-1]
    else:
        raise FilmConvergenceError(
            f"periodic JFO film not converged in {max_periods} periods "
            f"(periodicity {periodicity:.3g}, required {tol:.3g})"
        )
    unit = bearing.force_unit(om)
    force = np.array([st.fint for st in steps]) * unit
    jq = jd = jt = None
    if derivatives:
        parts = [st.solved.active for st in steps]
        # the periodic state entering the final period: the end of the one before, on the
        # nodes ruptured at the last two steps of the (repeating) period
        support = (np.flatnonzero(~parts[-1]), np.flatnonzero(~parts[-2]))
        m = support[0].size + support[1].size
        dv1, dv2, dforces = _state_tangent(bearing, steps, support, True)
        end = _restricted_map(dv1, dv2, support)
        z = np.linalg.solve(np.eye(m) - end[:, :m], end[:, m:]) if m else np.zeros((0, 8 * nt + 1))
        memory = float(np.max(np.abs(np.linalg.eigvals(end[:, :m])))) if m else 0.0
        d = np.array([df[:, m:] + df[:, :m] @ z for df in dforces])  # (Nt, 4, 8 Nt + 1)
        d *= unit[None, :, None]
        jt = d[:, :, -1] * (abs(om) / nt)  # dtau = |Omega| period / Nt
        d = d[:, :, :-1].reshape(nt, 4, nt, 8)
        jq = d[..., :4] * sq
        jd = d[..., 4:] * (sq / abs(om))
    pressure = np.empty((nt, mesh.n_zeta + 1, mesh.n_theta))
    pressure[:, 0] = pressure[:, -1] = steps[0].coef.p_a
    pressure[:, 1:-1] = np.array([st.solved.p for st in steps])[:, mesh.pos]
    active = np.array([st.solved.active for st in steps])[:, mesh.pos]
    fill = 1.0 - np.array([st.solved.r for st in steps])[:, mesh.pos]
    content = np.array([st.void for st in steps])[:, mesh.pos]
    outflow = np.array(
        [
            float(edge_outflow(op, face_flux(op, st.coef, st.solved.p[None])).sum())
            for st in steps
        ]
    )
    return PeriodicFilm(
        "jfo",
        force,
        jq,
        jd,
        jt,
        pressure,
        active,
        fill,
        _cavitated(bearing, active),
        outflow,
        content,
        periods,
        periodicity,
        memory,
        tuple(steps),
    )
