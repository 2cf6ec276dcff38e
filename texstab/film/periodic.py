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

Periodic JFO film. One period is marched from a start (a full film, or ``start``); with
the partitions (pressurised / ruptured nodes) of its steps fixed the period map is affine,
``Phi(S) = M S + c``, and the step matrices do not depend on the state (it enters the
right-hand sides only), so the following periods with the same partitions are exact
*linear* updates of the marched one: one back-substitution per step on its LU factors
instead of a marched step (an active-set solve). They are iterated to periodicity
(``tol``), every step's complementarity conditions checked; where one fails the
partitions change and marching resumes from the last state reached. The iteration
converges at the rate of the film's memory, the spectral radius of ``M`` (``memory``):
liquid in a ruptured zone is carried at about half the surface speed and absorbed where
the film reforms, so the memory is short (~0.01) unless the cavitation zone travels with
the liquid (whirl at half the shaft speed); when it is slow the fixed point
``S* = S + (I - M)^-1 (Phi(S) - S)`` is solved for instead, ``M`` built by tangent
marching on the support of the state (the nodes ruptured at the last two steps: a
pressurised node has no void). The first period of a film started without a ruptured
film starts its steps from the Swift-Stieber sets of the samples.

Exact Jacobian of the periodic film (tangent through the periodic problem): one
tangent period from ``S*`` with the state directions and the motion directions ``dx``
(the ``8 Nt`` sample directions for the dense Jacobian, or the ``K`` given
``directions``, e.g. the ``4 (2 Nh + 1)`` harmonics of a harmonic balance, plus the
time step) gives ``dS_end = M dS + Psi dx`` and the force tangents
``dF_k = A_k dS + B_k dx``; the periodic tangent is ``dS = (I - M)^-1 Psi dx`` and
``dF_k/dx = B_k + A_k (I - M)^-1 Psi``. The periodic state's tangent is kept
(:class:`StateSensitivity`): started from this film, the periodic film of a nearby
motion (the next Newton iterate) begins its march from the first-order prediction of
its state, which is periodic to ``O(|change|^2)``, and its partitions: one marched
period and a few linear ones usually settle it (instead of four to seven marched periods).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import striated_fill_fraction
from texstab.film.errors import FilmConvergenceError
from texstab.film.jfo import solve_mixed
from texstab.film.jfo_kernels import linear_period
from texstab.film.reynolds import edge_outflow, face_flux, node_film
from texstab.film.step_map import StepMap, march_maps, step_maps, with_state
from texstab.film.step_start import (
    carried_start,
    journal_advance,
    theta_rolls,
    turned_partition,
)
from texstab.film.transient import SCHEMES, StepData, step
from texstab.film.whirl_start import whirl_start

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
        not requested, or (JFO) when ``directions`` were given.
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
        Periods marched (JFO; 0 for Reynolds); the last ones may follow from a marched
        one by linearity (same partitions, :func:`_settle`) and are not counted.
    periodicity:
        ``max |Phi(S*) - S*| / max(|S*|, 1e-300)`` of the final period (JFO; 0 for
        Reynolds).
    period_map:
        The linearised one-period map of the JFO film state on its support (m, m)
        (``(0, 0)`` for Reynolds or a film that never ruptures; ``None`` when not
        computed: JFO without derivatives); its spectral radius is :attr:`memory`.
    steps:
        JFO only: the solved steps of the periodic period (band order, with their
        factorisations), for tangents through it (the Floquet analysis of
        :mod:`texstab.system.jfo`); ``None`` for Reynolds.
    dF_ddirections:
        ``(Nt, 4, K)``: the derivative of the sample forces along each of the ``K``
        motion ``directions`` requested, ``sum_j dF(t_k)/dq_j dq_j + dF(t_k)/dqdot_j
        dqdot_j``, exact (N, N m per unit of the direction); ``None`` without them.
    sensitivity:
        JFO with derivatives: the tangent of the periodic state along the directions
        (:class:`StateSensitivity`); a later ``start=`` with this film predicts from
        it the periodic state of the new motion.
    step_maps:
        JFO with derivatives: the compressed linear maps of the periodic period's steps
        on their ruptured nodes (:class:`~texstab.film.step_map.StepMap`), for tangents
        through it without further solves (the Floquet analysis); ``None`` otherwise.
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
    period_map: NDArray[np.float64] | None
    steps: tuple[StepData, ...] | None = None
    dF_ddirections: NDArray[np.float64] | None = None
    sensitivity: StateSensitivity | None = None
    step_maps: tuple[StepMap, ...] | None = None

    @cached_property
    def memory(self) -> float | None:
        """Spectral radius of the linearised one-period map of the JFO film state (0 for
        Reynolds, or a film that never ruptures); ``None`` when not computed (JFO
        without derivatives). Computed on first access."""
        if self.period_map is None:
            return None
        if self.period_map.size == 0:
            return 0.0
        return float(np.max(np.abs(np.linalg.eigvals(self.period_map))))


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
    directions: tuple[ArrayLike, ArrayLike] | None = None,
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
        Whether to return the exact derivatives: the Jacobians ``dF_dq``, ``dF_dqdot``
        dense in time, or, with ``directions``, only the derivatives along them
        (``dF_ddirections``; far cheaper for the JFO film when ``K << 8 Nt``: the
        tangent march carries ``K`` columns instead of ``8 Nt``); ``dF_dperiod`` either way.
    start:
        JFO only: the periodic film of a nearby orbit with the same samples (its state
        and partitions start the march: a harmonic-balance Newton iterate; with its
        ``sensitivity`` the state is first moved to first order along the change of
        motion), or a void content ``(n_zeta-1, n_theta)`` (units of C) for the state
        before sample 0; default a full film. Without a film that ruptured, the
        partitions of the first period start from the Swift-Stieber sets.
    directions:
        ``(dQ, dQdot)``, each ``(Nt, 4, K)`` (m, rad; m/s, rad/s per unit): ``K``
        perturbations of the sampled motion (e.g. one harmonic of one DOF with its
        consistent rate) to differentiate along.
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
    dirs = None
    if directions is not None:
        dirs = (np.asarray(directions[0], dtype=float), np.asarray(directions[1], dtype=float))
        shape = dirs[0].shape
        if len(shape) != 3 or shape[:2] != Qa.shape or dirs[1].shape != shape:
            raise ValueError(
                f"directions must be two arrays of shape (Nt, 4, K) = ({Qa.shape[0]}, 4, K), "
                f"got {dirs[0].shape}, {dirs[1].shape}"
            )
    if cavitation == "reynolds":
        return _reynolds(bearing, float(omega), Qa, Qd, derivatives, dirs)
    return _jfo(
        bearing, float(omega), float(period), Qa, Qd, derivatives, dirs, start, max_periods, tol
    )


def _cavitated(bearing: FilmBearing, active: NDArray[np.bool_]) -> NDArray[np.float64]:
    w = bearing.mesh.weights
    return np.sum(w[1:-1] * ~active, axis=(-2, -1)) / np.sum(w)


def _reynolds(
    bearing: FilmBearing,
    om: float,
    Q: NDArray,
    Qd: NDArray,
    derivatives: bool,
    directions: tuple[NDArray, NDArray] | None,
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
    jq = jd = jdir = None
    if derivatives and directions is not None:
        jdir = np.einsum("jab,jbk->jak", r.dF_dq, directions[0]) + np.einsum(
            "jab,jbk->jak", r.dF_dqdot, directions[1]
        )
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
        np.zeros((nt, 4)) if derivatives else None,
        pressure,
        r.active,
        fill,
        _cavitated(bearing, r.active),
        outflow,
        np.zeros_like(fill),
        0,
        0.0,
        np.zeros((0, 0)),
        None,
        jdir,
    )


def _periodicity(state: tuple[NDArray, NDArray], end: tuple[NDArray, NDArray]) -> float:
    """``max |end - state| / max |end|`` of the state pair ``(v^{-1}, v^{-2})``."""
    scale = max(float(np.max(end[0])), float(np.max(end[1])), 1e-300)
    return max(
        float(np.max(np.abs(end[0] - state[0]))), float(np.max(np.abs(end[1] - state[1])))
    ) / scale


def _march(
    bearing: FilmBearing,
    om: float,
    dtau: float,
    E: NDArray,
    Ed: NDArray,
    state: tuple[NDArray, NDArray],
    active: NDArray[np.bool_],
    starts: NDArray[np.bool_] | None,
    cold: bool = False,
    again: tuple[NDArray[np.bool_], _Factors] | None = None,
    nearby: tuple[StepData, ...] | None = None,
    turn: bool = False,
) -> tuple[list[StepData], _Factors]:
    """One period of BDF2 steps from ``state = (v^{-1}, v^{-2})`` (band order); each step
    starts from the partition of the same sample in ``starts`` (Nt, n) (the previous
    period's: exact once periodic) or else from the previous step's (first ``active``).
    ``cold``: ``starts`` are the Swift-Stieber sets of the samples, whose ruptured zones
    are smaller than the film's; a step after the first then starts from the nodes
    pressurised in both its sample's set and the previous step's partition (the
    ruptured zone carried along: 92 instead of 144 solves in the first period of the
    reference point's first cavitating orbit).

    From the third step on, where the partition found at the previous step shows
    that guess to be poor, the step starts instead from the cavitation zone carried
    on from the previous steps (:func:`~texstab.film.step_start.carried_start`: a
    new operating point's first march, a zone that appears or vanishes; 29 % fewer
    active-set solves over a Fig. 5 threshold search at 48 x 24).

    ``again``: the partitions (Nt, n) and factors of an earlier march of the same
    motion and time step (a period marched again from another state: the step
    matrices do not depend on the state); a step starting from its partition there
    reuses its factors (bit-equal: the same matrix), and they are overwritten in
    place by the new ones.  ``nearby``: the steps of a nearby motion's periodic film
    (the previous Newton iterate's, whose partitions are ``starts``): a step starting
    from its partition there first moves it by one active-set test on a solve with
    its factors (:func:`~texstab.film.transient.step`).

    ``turn`` (a cold march from the whirling-frame films of
    :func:`~texstab.film.whirl_start.whirl_start`, whose zone has about its periodic
    size from the start): each step starts instead from the previous step's zone
    (step 0: the state's) turned by the journal's angle advance
    (:func:`~texstab.film.step_start.turned_partition`; 456 -> 425 LUs for the
    reference operating point; ``starts`` is then not read: ``None``).

    Returns the steps and their LU factors, stacked (:class:`_Factors`; each step's
    ``solved.lu`` is a view of its row)."""
    alpha = SCHEMES["bdf2"]
    v1, v2 = state
    act = active
    steps = []
    op = bearing.operator
    nt = E.shape[0]
    if again is None:
        factors = _Factors(
            np.empty((nt, op.n, 3 * op.kd + 1)), np.empty((nt, op.n), dtype=np.int32)
        )
    else:
        factors = again[1]
    rolls = theta_rolls(bearing.mesh) if starts is not None else None
    guess_prev = act
    for k in range(nt):
        if starts is None:
            guess = act
        elif cold and k > 0:
            guess = act & starts[k]
        else:
            guess = starts[k]
        start = guess
        if turn and (k > 0 or np.any(v1)):  # the previous zone turned with the journal
            if k > 0:
                solved = steps[-1].solved
                signed = np.where(solved.active, np.maximum(solved.p, 1e-300), -solved.r)
            else:
                signed = np.where(v1 > 0.0, -v1, 1.0)
            start = turned_partition(bearing.mesh, signed, journal_advance(E[k - 1], E[k]))
        elif rolls is not None and k > 1:
            carried = carried_start(guess_prev, act, steps[-2].solved.active, rolls)
            if carried is not None:
                start = carried
        near = None
        if nearby is not None and start is guess and np.array_equal(start, nearby[k].solved.active):
            near = nearby[k].solved
        st = step(
            bearing, om, dtau, alpha, E[k], Ed[k], v1, v2, start,
            factors=(factors.lu[k], factors.piv[k]),
            factored=again is not None and np.array_equal(start, again[0][k]),
            nearby=near,
        )  # fmt: skip
        steps.append(st)
        v2, v1, act, guess_prev = v1, st.void, st.solved.active, guess
    return steps, factors


def _static_step(
    bearing: FilmBearing,
    om: float,
    dtau: float,
    e: NDArray,
    edot: NDArray,
    active: NDArray[np.bool_],
    tol: float,
) -> tuple[StepData, float] | None:
    """The periodic film of a static journal (every sample at ``e``, ``edot`` (4,)):
    the steady JFO film, whose constant void content ``v`` the BDF2 step keeps (its
    storage terms cancel: ``a0 + a1 + a2 = 0``), so that every step of the period is the
    same solved step, with the same factors (one or two LUs instead of a marched
    period; the journals at rest, the first residual of a harmonic balance).

    Starting partition ``active`` (n,) (the Swift-Stieber set, or the start film's):
    all pressurised, one step from a void-free film (a full film is periodic at once,
    bit-equal to the first step of a march); else the steady mixed problem from it
    (:func:`~texstab.film.jfo.solve_mixed`, no storage), then one step from its void
    content. Returns ``(step, periodicity)``, or ``None`` when that step does not
    reproduce the film to ``tol`` (the caller marches)."""
    op = bearing.operator
    alpha = SCHEMES["bdf2"]
    v = np.zeros(op.n)
    if not active.all():
        coef = bearing.coefficients(e[None], edot[None], om, derivatives=False)
        steady = solve_mixed(op, coef, coef.rhs[0], 0.0, active, 100)
        if not steady.converged:
            return None
        v = steady.r * node_film(op, e[None])[0]
        active = steady.active
    st = step(bearing, om, dtau, alpha, e, edot, v, v, active)
    periodicity = _periodicity((v, v), (st.void, st.void)) if np.any(v) else 0.0
    if not np.any(v) and not st.solved.active.all():
        return None  # the full film ruptured: not steady
    return (st, periodicity) if periodicity <= tol else None


def _step_maps(bearing: FilmBearing, steps: list[StepData]) -> list[StepMap]:
    """:func:`~texstab.film.step_map.step_maps` (the benchmarks time the maps of the
    final period under this name)."""
    return step_maps(bearing, steps)


class _Factors(NamedTuple):
    """LU factors of a marched period's steps: ``lu`` (Nt, n, 3 kd + 1) (row ``k`` the
    C-order transpose of step ``k``'s LAPACK band), ``piv`` (Nt, n) LAPACK's 1-based
    pivots (:func:`~texstab.film.jfo_kernels.linear_period`)."""

    lu: NDArray[np.float64]
    piv: NDArray[np.int32]


def _state_tangent(
    maps: list[StepMap],
    state: bool,
    dirs: tuple[NDArray, NDArray] | None,
) -> tuple[NDArray, NDArray, list[NDArray]]:
    """Tangent march over one period (fixed partitions, compressed step maps
    :mod:`~texstab.film.step_map`) with the columns: (``state``) unit perturbations of
    ``v^{-1}`` and ``v^{-2}`` on the support (the ruptured nodes of the last two steps),
    then (``dirs``) the ``K`` journal-motion directions ``dirs = (dE, dEdot)`` (Nt, 4,
    K) (dimensionless ``e`` and ``de/dtau`` at every sample) and a unit change of the
    time step ``dtau`` (last column).

    Returns the end-state tangents ``(dv^{Nt-1}, dv^{Nt-2})`` on the support (m1, K'),
    (m2, K') and the force tangents of every step (4, K')."""
    m1, m2 = maps[-1].rows.size, maps[-2].rows.size
    m = m1 + m2 if state else 0
    k_dirs = 0 if dirs is None else dirs[0].shape[2]
    k_cols = m + (k_dirs + 1 if dirs is not None else 0)
    w1 = np.zeros((m1, k_cols))
    w2 = np.zeros((m2, k_cols))
    if state:
        w1[:, :m1] = np.eye(m1)
        w2[:, m1:m] = np.eye(m2)
    motion = None
    if dirs is not None:
        motion = np.zeros((len(maps), 9, k_cols))
        motion[:, :4, m : m + k_dirs] = dirs[0]
        motion[:, 4:8, m : m + k_dirs] = dirs[1]
        motion[:, 8, -1] = 1.0
    return march_maps(maps, w1, w2, motion)


def _restricted_map(dv1: NDArray, dv2: NDArray) -> NDArray[np.float64]:
    """Rows of the end-state tangent on the support: ``[M | Psi]`` (m, K)."""
    return np.concatenate([dv1, dv2])


class _Closure(NamedTuple):
    """The state part of a period's tangent map with fixed partitions: the end-state
    rows ``M`` (m, m) on the ``support`` and the force tangents (Nt, 4, m) of the unit
    state perturbations, and the compressed step ``maps``. None depends on the state
    (the step matrices depend on the motion and the partitions only, the state enters
    the right-hand sides); the maps' motion responses do (:func:`with_state`)."""

    support: tuple[NDArray[np.intp], NDArray[np.intp]]
    M: NDArray[np.float64]
    forces: NDArray[np.float64]
    maps: list[StepMap]


def _support(parts: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Where the state ``(v^{-1}, v^{-2})`` entering a period can be nonzero: the nodes
    ruptured at the last two steps of the (repeating) period."""
    return np.flatnonzero(~parts[-1]), np.flatnonzero(~parts[-2])


def _closure(bearing: FilmBearing, steps: list[StepData], parts: NDArray[np.bool_]) -> _Closure:
    support = _support(parts)
    maps = step_maps(bearing, steps)
    dv1, dv2, dforces = _state_tangent(maps, True, None)
    m = support[0].size + support[1].size
    forces = np.array(dforces) if m else np.zeros((len(steps), 4, 0))
    return _Closure(support, _restricted_map(dv1, dv2), forces, maps)


def _affine_fixed_point(
    closure: _Closure, state: tuple[NDArray, NDArray], end: tuple[NDArray, NDArray]
) -> tuple[NDArray, NDArray]:
    """Fixed point ``S*`` of the affine period map of ``closure``, whose period took
    ``state`` to ``end`` (both supported on ``closure.support``):
    ``S* = S + (I - M)^-1 (end - S)``."""
    s1, s2 = closure.support
    m1 = s1.size
    if m1 + s2.size == 0:
        return end
    b = np.concatenate([end[0][s1] - state[0][s1], end[1][s2] - state[1][s2]])
    d = np.linalg.solve(np.eye(b.size) - closure.M, b)
    new1, new2 = end[0].copy(), end[1].copy()
    new1[s1] = state[0][s1] + d[:m1]
    new2[s2] = state[1][s2] + d[m1:]
    return new1, new2


class _Stacked(NamedTuple):
    """A marched period's steps stacked as :func:`~texstab.film.jfo_kernels.linear_period`
    reads them (each (Nt, n)): partitions, pressures, void fractions, plain films and
    void contents; formed once per period, whatever the number of linear periods."""

    active: NDArray[np.bool_]
    p: NDArray[np.float64]
    r: NDArray[np.float64]
    h: NDArray[np.float64]
    void: NDArray[np.float64]


def _stacked(steps: list[StepData]) -> _Stacked:
    return _Stacked(
        np.array([st.solved.active for st in steps]),
        np.array([st.solved.p for st in steps]),
        np.array([st.solved.r for st in steps]),
        np.array([st.h for st in steps]),
        np.array([st.void for st in steps]),
    )


def _shifted_period(
    bearing: FilmBearing,
    steps: list[StepData],
    factors: _Factors,
    state: tuple[NDArray, NDArray],
    new_state: tuple[NDArray, NDArray],
    stacked: _Stacked | None = None,
) -> list[StepData] | None:
    """The period of ``steps`` (from ``state``) marched instead from ``new_state`` with
    the same partitions: exact by linearity (same step matrices, one back-substitution
    per step on their LU ``factors``, compiled:
    :func:`~texstab.film.jfo_kernels.linear_period`), or ``None`` where the
    complementarity conditions of :func:`~texstab.film.jfo.solve_mixed` fail (the
    partitions would change). ``stacked``: :func:`_stacked` of ``steps`` if formed."""
    stacked = _stacked(steps) if stacked is None else stacked
    k, p_all, r_all, _ = _linear(bearing, steps, factors, stacked, state, new_state, True)
    if k < len(steps):
        return None
    return _shifted_steps(bearing, steps, p_all, r_all, new_state)


def _shifted_steps(
    bearing: FilmBearing,
    steps: list[StepData],
    p_all: NDArray[np.float64],
    r_all: NDArray[np.float64],
    new_state: tuple[NDArray, NDArray],
) -> list[StepData]:
    """The step records of the period of ``steps`` marched from ``new_state`` by
    linearity, with its unknowns ``p_all``, ``r_all`` (Nt, n) (:func:`_linear`)."""
    op = bearing.operator
    a0, a1, a2 = steps[0].alpha
    dtau = steps[0].dtau
    vol = op.volume / dtau
    v1, v2 = new_state
    out = []
    for st, p, r in zip(steps, p_all, r_all, strict=True):
        void = r * st.h
        storage = a0 * void + a1 * v1 + a2 * v2
        out.append(
            st._replace(
                solved=st.solved._replace(p=p, r=r),
                void=void,
                fint=op.forces @ p + st.coef.p_a * op.forces_edge,
                dres_ddtau=(vol / dtau) * storage,
            )
        )
        v2, v1 = v1, void
    return out


def _linear(
    bearing: FilmBearing,
    steps: list[StepData],
    factors: _Factors,
    stacked: _Stacked,
    state: tuple[NDArray, NDArray],
    new_state: tuple[NDArray, NDArray],
    check: bool,
) -> tuple[int, NDArray, NDArray, NDArray[np.bool_]]:
    """:func:`~texstab.film.jfo_kernels.linear_period` of ``steps`` (stacked:
    ``stacked``) from ``new_state``."""
    _, a1, a2 = steps[0].alpha
    return linear_period(
        bearing.operator.kd,
        factors.lu,
        factors.piv,
        stacked.active,
        stacked.p,
        stacked.r,
        stacked.h,
        stacked.void,
        bearing.operator.volume / steps[0].dtau,
        a1,
        a2,
        new_state[0] - state[0],
        new_state[1] - state[1],
        check,
    )


def _settle(
    bearing: FilmBearing,
    steps: list[StepData],
    factors: _Factors,
    state: tuple[NDArray, NDArray],
    end: tuple[NDArray, NDArray],
    periodicity: float,
    tol: float,
) -> tuple[
    tuple[list[StepData], float] | None,
    tuple[NDArray, NDArray],
    _Closure | None,
    NDArray[np.bool_] | None,
]:
    """Periodic state from a marched period (``steps`` took ``state`` to ``end``): the
    period map with its partitions is affine, so the next periods follow by linearity
    (:func:`_shifted_period`, one back-substitution per step instead of a marched
    step); the fixed-point iteration converges at the rate of the film's memory
    (~0.01), and when it is slow (above 0.3) the fixed point of the affine map is
    solved for directly (its tangent map, also that of the exact derivatives).

    Returns ``((final steps, periodicity), state, closure)`` when periodic to ``tol``
    with these partitions, every step's complementarity conditions checked
    (``closure`` if it was formed; the fourth element ``None``), else ``(None, state
    to march from, None, partitions to start from or None)``: the last state reached
    with these partitions, moved on by one more period of their affine map without
    the checks (clipped to ``0 <= r <= 1``), and the partitions that period's tests
    point to (only starts, closer to the periodic film: the first cavitating orbit of
    the reference point then needs two marched periods instead of three, and the
    second one a third fewer active-set solves)."""
    current, last = end, periodicity
    stacked = _stacked(steps)
    nt = len(steps)
    for _ in range(50):
        k, p_all, r_all, _ = _linear(bearing, steps, factors, stacked, state, current, True)
        if k < nt:
            _, _, r_all, pred = _linear(bearing, steps, factors, stacked, state, current, False)
            return None, (np.minimum(r_all[-1], 1.0) * steps[-1].h,
                          np.minimum(r_all[-2], 1.0) * steps[-2].h), None, pred  # fmt: skip
        # (the step records only for the accepted period: the next state is the voids)
        new_end = (r_all[-1] * steps[-1].h, r_all[-2] * steps[-2].h)
        per = _periodicity(current, new_end)
        if per <= tol:
            return (_shifted_steps(bearing, steps, p_all, r_all, current), per), current, None, None
        if per > 0.3 * last:
            break
        current, last = new_end, per
    closure = _closure(bearing, steps, stacked.active)
    fixed = _affine_fixed_point(closure, state, end)
    shifted = _shifted_period(bearing, steps, factors, state, fixed, stacked)
    if shifted is not None:
        per = _periodicity(fixed, (shifted[-1].void, shifted[-2].void))
        if per <= tol:
            return (shifted, per), fixed, closure, None
    return None, fixed, None, None


@dataclass(frozen=True, eq=False)
class StateSensitivity:
    """Tangent of a periodic JFO film's state w.r.t. the motion directions it was
    differentiated along: what predicts the periodic state of a nearby motion.

    ``e``, ``edot`` (Nt, 4): the dimensionless samples (``e``, ``de/dtau``); ``dtau``:
    the time step; ``directions`` (8 Nt, K): the directions, rows ``[de; dedot]`` of
    every sample; ``support``: the ruptured nodes of the last two steps (band order);
    ``dstate`` (m, K + 1): the periodic state ``(v^{-1}, v^{-2})`` on the support per
    unit of every direction, then per unit of ``dtau``.
    """

    omega: float
    e: NDArray[np.float64]
    edot: NDArray[np.float64]
    dtau: float
    directions: NDArray[np.float64]
    support: tuple[NDArray[np.intp], NDArray[np.intp]]
    dstate: NDArray[np.float64]


def _predicted_state(
    sens: StateSensitivity,
    state: tuple[NDArray, NDArray],
    om: float,
    E: NDArray,
    Ed: NDArray,
    dtau: float,
) -> tuple[NDArray, NDArray]:
    """First-order prediction of the periodic state of the motion ``E, Ed`` at ``dtau``
    from that of the sensitivity's motion (``state``): the change of motion in the span
    of the directions (least squares), clipped to non-negative void contents. Only a
    start for the march, which checks periodicity; the state itself when the speed or
    the number of samples differ."""
    if om != sens.omega or E.shape != sens.e.shape:
        return state
    change = np.concatenate([E - sens.e, Ed - sens.edot], axis=1).ravel()
    coeff = np.linalg.lstsq(sens.directions, change, rcond=None)[0]
    d = sens.dstate[:, :-1] @ coeff + sens.dstate[:, -1] * (dtau - sens.dtau)
    s1, s2 = sens.support
    new1, new2 = state[0].copy(), state[1].copy()
    new1[s1] = np.maximum(new1[s1] + d[: s1.size], 0.0)
    new2[s2] = np.maximum(new2[s2] + d[s1.size :], 0.0)
    return new1, new2


def _jfo(
    bearing: FilmBearing,
    om: float,
    period: float,
    Q: NDArray,
    Qd: NDArray,
    derivatives: bool,
    directions: tuple[NDArray, NDArray] | None,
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
    guess: NDArray[np.bool_] | None = None  # starting partitions of the next period
    nearby: tuple[StepData, ...] | None = None  # the start film's steps (their factors)
    cold = False  # guess: the Swift-Stieber sets (the first period of a film)
    if isinstance(start, PeriodicFilm):
        if start.cavitation != "jfo" or start.content.shape != (nt, *mesh.pos.shape):
            raise ValueError(
                "start must be the JFO PeriodicFilm of the same bearing mesh and number of "
                "samples, or a void content field"
            )
        content = start.content.reshape(nt, -1)[:, mesh.perm]
        state = (content[-1], content[-2])
        if start.sensitivity is not None:
            state = _predicted_state(start.sensitivity, state, om, E, Ed, dtau)
        prev_parts = start.active.reshape(nt, -1)[:, mesh.perm]
        act, guess = prev_parts[-1], prev_parts
        nearby = start.steps
        if prev_parts.all():  # a full film starts this one no better than a cold start
            guess = nearby = None
    else:
        if start is None:
            v0 = np.zeros(n)
        else:
            v0 = mesh.to_vector(np.asarray(start, dtype=float))
            if v0.shape != (n,) or not np.isfinite(v0).all() or (v0 < 0).any():
                raise ValueError("start must be a finite non-negative void content field")
        state = (v0, v0)
        act = v0 <= 0.0
    static = None
    turn = False  # a cold start from the whirling-frame films (see _march)
    if np.all(E == E[0]) and np.all(Ed == Ed[0]):  # a static journal: the steady film
        first = bearing.batch_full(Q[:1], Qd[:1], om).active[0].ravel()[mesh.perm]
        static = _static_step(bearing, om, dtau, E[0], Ed[0], first if guess is None else act, tol)
        # (None where its step does not reproduce it to tol: marched as any motion)
    if guess is None and static is None:
        whirl = None
        if not (np.any(state[0]) or np.any(state[1])):  # a film without void yet
            whirl = whirl_start(bearing, om, Q, E, Ed)
        if whirl is not None:  # the whirling frame's void; its zone turned step by step
            state, turn = whirl, True
        else:
            # the first period's steps start from the Swift-Stieber sets of their samples
            # (a film that has not yet cavitated would otherwise grow its ruptured zone
            # node by node from the previous step's, several factorisations a step)
            guess = bearing.batch_full(Q, Qd, om).active.reshape(nt, -1)[:, mesh.perm]
            cold = True
    mm: NDArray[np.float64] | None = None
    periodicity = np.inf
    steps: list[StepData] = []
    closure: _Closure | None = None  # of the final period, when its partitions were fixed
    periods = 1
    again: tuple[NDArray[np.bool_], _Factors] | None = None
    if static is not None:  # every sample the same step (and its factors)
        steps, periodicity = [static[0]] * nt, static[1]
    else:
        for periods in range(1, max_periods + 1):  # noqa: B007 (reported)
            steps, factors = _march(
                bearing, om, dtau, E, Ed, state, act, guess, cold, again, nearby, turn
            )
            cold, nearby, turn = False, None, False
            parts = np.array([st.solved.active for st in steps])
            end = (steps[-1].void, steps[-2].void)
            periodicity = _periodicity(state, end)
            if periodicity <= tol and (
                (prev_parts is not None and np.array_equal(parts, prev_parts))
                or (parts.all() and not np.any(state))
            ):
                break  # (a full film without void is periodic after one period)
            # whether or not the partitions repeated, the next periods with this period's
            # partitions follow by linearity; that checks the partitions exactly
            settled, state, closure, predicted = _settle(
                bearing, steps, factors, state, end, periodicity, tol
            )
            if settled is not None:
                steps, periodicity = settled
                break
            prev_parts = parts
            guess = parts if predicted is None else predicted
            act = parts[-1]
            again = (parts, factors)  # the next march has the same step matrices
        else:
            raise FilmConvergenceError(
                f"periodic JFO film not converged in {max_periods} periods "
                f"(periodicity {periodicity:.3g}, required {tol:.3g})"
            )
    unit = bearing.force_unit(om)
    force = np.array([st.fint for st in steps]) * unit
    jq = jd = jt = jdir = sens = maps = None
    if derivatives:
        if directions is None:  # every sample state: 8 unit directions per sample
            eye = np.eye(8 * nt).reshape(nt, 8, 8 * nt)
            dirs = (eye[:, :4], eye[:, 4:])
        else:
            dirs = (directions[0] * sq[None, :, None],
                    directions[1] * (sq / abs(om))[None, :, None])
        k_dirs = dirs[0].shape[2]
        if closure is None:  # one tangent period with the state and motion columns
            support = _support(np.array([st.solved.active for st in steps]))
            m = support[0].size + support[1].size
            maps = _step_maps(bearing, steps)
            dv1, dv2, dforces = _state_tangent(maps, True, dirs)
            tan = _restricted_map(dv1, dv2)
            mm, psi = tan[:, :m], tan[:, m:]
            a_state = np.array([df[:, :m] for df in dforces])
            b_dirs = np.array([df[:, m:] for df in dforces])
        else:  # the state part is the jump's: only the motion columns
            support = closure.support
            m = support[0].size + support[1].size
            # same step matrices as the closure's period, another solution
            maps = [with_state(bearing, mp, st) for mp, st in zip(closure.maps, steps, strict=True)]
            dv1, dv2, dforces = _state_tangent(maps, False, dirs)
            mm, psi = closure.M, _restricted_map(dv1, dv2)
            a_state, b_dirs = closure.forces, np.array(dforces)
        z = np.linalg.solve(np.eye(m) - mm, psi) if m else np.zeros((0, k_dirs + 1))
        d = b_dirs + a_state @ z  # (Nt, 4, K + 1)
        d *= unit[None, :, None]
        jt = d[:, :, -1] * (abs(om) / nt)  # dtau = |Omega| period / Nt
        if directions is None:
            d = d[:, :, :-1].reshape(nt, 4, nt, 8)
            jq = d[..., :4] * sq
            jd = d[..., 4:] * (sq / abs(om))
        else:
            jdir = d[:, :, :-1]
        rows = np.concatenate([dirs[0], dirs[1]], axis=1).reshape(8 * nt, k_dirs)
        sens = StateSensitivity(om, E, Ed, dtau, rows, support, z)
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
        mm,
        tuple(steps),
        jdir,
        sens,
        None if maps is None else tuple(maps),
    )
