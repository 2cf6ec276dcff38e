"""Criticality of a Neimark-Sacker boundary from Poincare sections of time integrations.

A single-frequency harmonic balance cannot follow the torus born at a
Neimark-Sacker point, so its criticality is judged from the dynamics, with the
Poincare map supplied by the caller (any integrator: ``solve_ivp`` for a small
oscillator, :func:`texstab.system.simulate.simulate` for the rotor).

On the unstable side, at two distances ``delta`` and ``4 delta`` from the
boundary ``p*``, the motion is started on the (unstable) periodic orbit, kicked,
and left to settle; the settled distance ``r`` of its Poincare points from the
orbit's fixed point is the median over the last ``n_keep`` periods. Near a
*supercritical* point the motion settles on a small torus around the old
orbit whose radius grows like ``sqrt(|p - p*|)``: ``r(4 delta) / r(delta) ~ 2``.
At a *subcritical* point it leaves for a distant attractor whose size does not
depend on how far past the boundary one is: ``r(4 delta) / r(delta) ~ 1``. The
verdict splits at ``ratio_split`` (default 1.4, the geometric mean of 1 and 2);
a ratio above ``ratio_max`` (4.5: a small torus at ``delta``, a distant
attractor at ``4 delta``) is ``'undetermined'``. Each run is extended until its
settled distance stops changing (the departure from a weakly unstable orbit is
slow: ``|mu| - 1`` per period); a run that has not settled within
``max_periods`` or has not departed from the orbit (``r`` below ``departure`` (10) times the kick)
leaves the verdict ``'undetermined'``.

Hysteresis (subcritical): from the distant attractor reached at ``delta``, the
parameter is stepped back across the boundary into the stable side, each step
starting from the state reached at the previous one, until the motion collapses
onto the stable orbit (``r`` below ``collapse`` times the distant size). The
hysteresis width is the largest distance from ``p*`` at which the distant motion
still persisted (the collapse lies within one step beyond it); where it never
collapsed within ``max_steps`` the width is a lower bound
(``hysteresis_bounded`` false).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: ``poincare(p, z0, n) -> (n + 1, d)``: the Poincare points of ``n`` periods from ``z0``.
PoincareMap = Callable[[float, np.ndarray, int], np.ndarray]


@dataclass(frozen=True, eq=False)
class NSCriticality:
    """Verdict and evidence (parameter in the caller's units, distances in ``scale``).

    Attributes:
        criticality: ``'supercritical'``, ``'subcritical'`` or ``'undetermined'``.
        boundary: ``p*``.
        side: ``+1``/``-1``: the unstable side of ``p*``.
        parameters: (2,) where the two runs were made, ``p* + side (delta, 4 delta)``.
        distances: (2,) settled Poincare distances from the orbit.
        ratio: ``distances[1] / distances[0]``.
        sections: the two runs' Poincare points (n + 1, d) (the evidence).
        hysteresis: width of the coexistence range on the stable side (subcritical), else None.
        hysteresis_bounded: the motion collapsed within the stepped range (else a lower bound).
    """

    criticality: str
    boundary: float
    side: float
    parameters: np.ndarray
    distances: np.ndarray
    ratio: float
    sections: tuple[np.ndarray, np.ndarray]
    hysteresis: float | None
    hysteresis_bounded: bool


def settled_distance(points: np.ndarray, fixed: np.ndarray, scale: np.ndarray, keep: int) -> float:
    """Median over the last ``keep`` Poincare points of ``|(z - z*) / scale|``."""
    d = np.linalg.norm((points[-keep:] - fixed) / scale, axis=1)
    return float(np.median(d))


def ns_criticality(
    poincare: PoincareMap,
    fixed_point: Callable[[float], np.ndarray],
    boundary: float,
    side: float,
    delta: float,
    kick: np.ndarray,
    scale: np.ndarray,
    *,
    n_transient: int = 300,
    n_keep: int = 50,
    ratio_split: float = 1.4,
    ratio_max: float = 4.5,
    settle_tol: float = 0.15,
    max_periods: int = 3000,
    hysteresis_step: float | None = None,
    max_steps: int = 10,
    collapse: float = 0.1,
    departure: float = 10.0,
) -> NSCriticality:
    """Classify the Neimark-Sacker point ``boundary`` (see the module docstring).

    Args:
        poincare: the Poincare map of the system at a parameter.
        fixed_point: ``p -> z*`` (d,), the periodic orbit's Poincare point (e.g. the
            harmonic-balance orbit at the section time), stable or not.
        boundary: ``p*``.
        side: ``+1`` if the orbit is unstable for ``p > p*``, ``-1`` otherwise.
        delta: parameter offset of the first run (> 0).
        kick: (d,) initial offset from the orbit.
        scale: (d,) scale of each state component (distances are in these units).
        n_transient, n_keep: periods dropped, periods over which ``r`` is measured.
        ratio_split: ``r(4 delta) / r(delta)`` above which the verdict is supercritical.
        ratio_max: above this ratio (a small torus at ``delta``, a distant attractor at
            ``4 delta``) the verdict is undetermined.
        settle_tol: a run is extended by ``n_transient`` periods until the median distance
            over its last ``n_keep`` periods is within this fraction of the same median
            ``n_transient / 2`` periods earlier.
        max_periods: longest run; an unsettled run leaves the verdict undetermined.
        hysteresis_step: parameter step into the stable side for the hysteresis
            (default ``delta``); only for a subcritical verdict.
        max_steps: steps of that sweep.
        collapse: the distant attractor has collapsed when ``r`` falls below
            ``collapse`` times its size at ``delta``.
        departure: a run has left the orbit when its settled distance exceeds this
            multiple of the kick (else the verdict is undetermined).
    """
    if side not in (1.0, -1.0) or not delta > 0:
        raise ValueError("side must be +1 or -1 and delta positive")
    kick = np.asarray(kick, dtype=float)
    scale = np.asarray(scale, dtype=float)
    params = boundary + side * np.array([delta, 4.0 * delta])
    sections, dists, finals, settled = [], [], [], []
    for p in params:
        fixed = np.asarray(fixed_point(float(p)), dtype=float)
        points = np.asarray(poincare(float(p), fixed + kick, n_transient + n_keep))
        # extend until the settled distance stops changing (a slow departure)
        while True:
            r_now = settled_distance(points, fixed, scale, n_keep)
            r_before = settled_distance(points[: -(n_transient // 2)], fixed, scale, n_keep)
            done = abs(r_now - r_before) <= settle_tol * max(r_now, r_before)
            if done or points.shape[0] - 1 >= max_periods:
                break
            more = np.asarray(poincare(float(p), points[-1], n_transient))
            points = np.concatenate([points, more[1:]])
        sections.append(points)
        dists.append(r_now)
        finals.append(points[-1])
        settled.append(done)
    dists_arr = np.array(dists)
    noise = departure * float(np.linalg.norm(kick / scale))
    ratio = float(dists_arr[1] / dists_arr[0]) if dists_arr[0] > 0 else np.inf
    if not all(settled) or dists_arr[0] <= noise or dists_arr[1] <= noise:
        kind = "undetermined"
    elif ratio <= ratio_split:
        kind = "subcritical"
    elif ratio <= ratio_max:
        kind = "supercritical"
    else:  # a small torus at delta but a distant attractor at 4 delta
        kind = "undetermined"
    width, bounded = None, False
    if kind == "subcritical":
        step = hysteresis_step if hysteresis_step is not None else delta
        state = finals[0]
        width = 0.0
        for j in range(1, max_steps + 1):
            p = boundary - side * j * step
            fixed = np.asarray(fixed_point(float(p)), dtype=float)
            points = np.asarray(poincare(float(p), state, n_transient + n_keep))
            state = points[-1]
            if settled_distance(points, fixed, scale, n_keep) < collapse * dists_arr[0]:
                bounded = True
                break
            width = j * step
        else:
            width = max_steps * step
    return NSCriticality(
        criticality=kind,
        boundary=float(boundary),
        side=float(side),
        parameters=params,
        distances=dists_arr,
        ratio=ratio,
        sections=(sections[0], sections[1]),
        hysteresis=width,
        hysteresis_bounded=bounded,
    )


# --------------------------------------------------------------------------------------
# Normal form of the section map fitted to a transient (no waiting for the settling)
# --------------------------------------------------------------------------------------
#
# On the centre manifold of the critical multiplier(s) the Poincare map is a smooth map
# of one (flip) or two (Neimark-Sacker) coordinates.  A cubic polynomial fitted by least
# squares to a few tens of section points of a transient gives it; its fixed point, its
# Jacobian and its second and third derivatives there give the normal-form coefficient
# by the multilinear formulas of Kuznetsov (Elements of Applied Bifurcation Theory, 3rd
# ed., 2004, sections 4.4 (flip, eq. 4.20 as the second iterate) and 4.7 / 5.4
# (Neimark-Sacker of maps)):
#
# * Neimark-Sacker, ``A q = mu q``, ``A^T p = conj(mu) p``, ``<p, q> = 1``:
#   ``c1 = 1/2 e^{-i theta} <p, C(q, q, qb) + 2 B(q, (I - A)^-1 B(q, qb))
#   + B(qb, (e^{2 i theta} I - A)^-1 B(q, q))>``, first Lyapunov coefficient
#   ``d = Re c1``; the amplitude ``|xi|`` of ``x = x0 + xi q + conj(xi q)`` obeys
#   ``|xi|' = |xi| (|mu| + d |xi|^2)``: for ``|mu| > 1`` and ``d < 0`` an attracting
#   invariant circle of radius ``sqrt((|mu| - 1) / -d)`` (supercritical).
# * flip, ``f(x) = mu x + a x^2 + b x^3``, ``mu ~ -1``: the second iterate is
#   ``x -> mu^2 x - 2 (a^2 + b) x^3 + ...``; ``kappa = a^2 + b > 0``: a stable period-2
#   orbit of amplitude ``sqrt((|mu| - 1) / kappa)`` on the unstable side (supercritical).
#
# Both are reported as ``coefficient`` with the sign convention "negative: supercritical"
# (``d`` and ``-kappa``).  ``q`` is scaled so that ``x - x0 = 2 Re(xi q)`` at
# ``|xi| = 1`` is an ellipse of semi-major axis 1: the radius is in the fitted
# coordinates' units.

DEGREE = 3


def _exponents(dim: int) -> list[tuple[int, ...]]:
    """Monomial exponents of ``dim`` variables up to :data:`DEGREE`, by degree."""
    if dim == 1:
        return [(k,) for k in range(DEGREE + 1)]
    return [(i, k - i) for k in range(DEGREE + 1) for i in range(k, -1, -1)]


def _design(x: np.ndarray, exps: list[tuple[int, ...]]) -> np.ndarray:
    """Monomials (n, m) of the points ``x`` (n, dim)."""
    return np.stack([np.prod(x ** np.array(e), axis=1) for e in exps], axis=1)


def _derivative(coef: np.ndarray, exps: list[tuple[int, ...]], x0: np.ndarray,
                order: tuple[int, ...]) -> np.ndarray:
    """``d^|order| F / dx^order`` at ``x0`` (dim,) of the polynomial map ``coef`` (m, dim)."""
    out = np.zeros(coef.shape[1])
    for c, e in zip(coef, exps, strict=True):
        term = 1.0
        for xi, ei, oi in zip(x0, e, order, strict=True):
            if oi > ei:
                term = 0.0
                break
            term *= math.perm(ei, oi) * xi ** (ei - oi)
        out += term * c
    return out


def _tensor(coef, exps, x0, rank):
    dim = x0.size
    t = np.zeros((dim,) + (dim,) * rank)
    for idx in np.ndindex(*(dim,) * rank):
        order = tuple(idx.count(i) for i in range(dim))
        t[(slice(None), *idx)] = _derivative(coef, exps, x0, order)
    return t


@dataclass(frozen=True, eq=False)
class SectionMapFit:
    """Normal form of a section map fitted to transients (coordinates of the fit).

    Attributes:
        kind: ``'neimark-sacker'`` (2 coordinates) or ``'flip'`` (1).
        fixed: (dim,) the fitted map's fixed point.
        multiplier: the critical multiplier of its Jacobian there (upper half plane).
        coefficient: first Lyapunov coefficient ``d`` (Neimark-Sacker) or ``-kappa``
            (flip); negative: supercritical.
        radius: predicted invariant circle / period-2 amplitude (``inf`` when
            ``coefficient >= 0`` or ``|multiplier| <= 1``: none on this side).
        residual: rms one-step residual of the fit / rms step.
        points: section points fitted.
        q, p: (dim,) complex eigenvector (scaled as above) and its adjoint.
    """

    kind: str
    fixed: np.ndarray
    multiplier: complex
    coefficient: float
    radius: float
    residual: float
    points: int
    q: np.ndarray
    p: np.ndarray

    @property
    def criticality(self) -> str:
        return "supercritical" if self.coefficient < 0 else "subcritical"

    def amplitude(self, x: np.ndarray) -> np.ndarray:
        """Normal-form amplitude ``|<p, x - x0>|`` of points (n, dim)."""
        return np.abs((np.asarray(x, dtype=float) - self.fixed) @ self.p.conj())


def fit_section_map(runs: list[np.ndarray], kind: str) -> SectionMapFit:
    """Fit a cubic map to consecutive section points and compute its normal form.

    Args:
        runs: section coordinates of one or more runs, each (n_i, dim) with ``dim`` 2
            (Neimark-Sacker) or 1 (flip), in consecutive periods.
        kind: ``'neimark-sacker'`` or ``'flip'``.
    """
    dim = {"neimark-sacker": 2, "flip": 1}.get(kind)
    if dim is None:
        raise ValueError(f"kind must be 'neimark-sacker' or 'flip', got {kind!r}")
    runs = [np.asarray(r, dtype=float).reshape(len(r), -1) for r in runs]
    if any(r.shape[1] != dim for r in runs):
        raise ValueError(f"a {kind} map is fitted in {dim} coordinate(s)")
    if not all(np.all(np.isfinite(r)) for r in runs):
        raise ValueError("the section points to fit are not all finite")
    x = np.concatenate([r[:-1] for r in runs])
    y = np.concatenate([r[1:] for r in runs])
    exps = _exponents(dim)
    if x.shape[0] < 2 * len(exps):
        raise ValueError(f"{x.shape[0]} steps are too few to fit {len(exps)} monomials")
    s = float(np.max(np.abs(x))) or 1.0  # fit in O(1) coordinates
    design = _design(x / s, exps)
    g, *_ = np.linalg.lstsq(design, y / s, rcond=None)
    step = y - x
    residual = float(np.sqrt(np.mean((design @ g - y / s) ** 2)) * s
                     / max(np.sqrt(np.mean(step**2)), 1e-300))
    x0 = np.zeros(dim)  # the fixed point (the coordinates are centred near it)
    for _ in range(50):
        f = _derivative(g, exps, x0, (0,) * dim) - x0
        jac = _tensor(g, exps, x0, 1) - np.eye(dim)
        dx = np.linalg.solve(jac, -f)
        x0 = x0 + dx
        if np.linalg.norm(dx) < 1e-14:
            break
    a = _tensor(g, exps, x0, 1)
    b = _tensor(g, exps, x0, 2)
    c = _tensor(g, exps, x0, 3)
    if kind == "flip":
        mu = complex(a[0, 0])
        kappa = (b[0, 0, 0] / 2) ** 2 + c[0, 0, 0, 0] / 6
        coefficient = -float(kappa)
        q, pv = np.ones(1, complex), np.ones(1, complex)
        grow = abs(mu) - 1.0
    else:
        mus, vecs = np.linalg.eig(a)
        i = int(np.argmax(mus.imag))
        mu = complex(mus[i])
        if abs(mu.imag) < 1e-12:
            raise ValueError(f"the fitted map's multipliers {mus} are real: not a "
                             "Neimark-Sacker point")
        q = vecs[:, i]
        q = q / (2.0 * np.linalg.norm(np.stack([q.real, -q.imag], 1), 2))
        lmu, lvecs = np.linalg.eig(a.T)
        pv = lvecs[:, int(np.argmin(np.abs(lmu - mu.conjugate())))].astype(complex)
        pv = pv / np.conj(np.vdot(pv, q))  # <p, q> = conj(p) . q = 1

        def bil(u, v):
            return np.einsum("kij,i,j->k", b, u, v)

        e = mu / abs(mu)
        eye = np.eye(2)
        h11 = np.linalg.solve(eye - a, bil(q, q.conj()))
        h20 = np.linalg.solve(e**2 * eye - a, bil(q, q))
        inner = (np.einsum("kijl,i,j,l->k", c, q, q, q.conj()) + 2 * bil(q, h11)
                 + bil(q.conj(), h20))
        c1 = 0.5 / e * np.vdot(pv, inner)
        coefficient = float(c1.real)
        grow = abs(mu) - 1.0
    radius = float(np.sqrt(grow / -coefficient)) if coefficient < 0 and grow > 0 else np.inf
    return SectionMapFit(kind=kind, fixed=x0 * s, multiplier=mu, coefficient=coefficient / s**2,
                         radius=radius * s, residual=residual, points=int(x.shape[0]),
                         q=q, p=pv)


#: ``trajectory(z0, n) -> (coordinates (n + 1, dim), z_end)``: ``n`` periods from ``z0``,
#: the section points in the centre-manifold coordinates of the caller's projection.
Trajectory = Callable[[np.ndarray, int], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True, eq=False)
class TransientCriticality:
    """Verdict of :func:`transient_criticality` and its evidence (fit coordinates).

    Attributes:
        criticality: ``'supercritical'`` (fit and check agree), ``'subcritical'`` (the
            fitted coefficient is positive: a verdict to be confirmed by following the
            motion to its distant attractor) or ``'undetermined'``.
        fit: the normal form fitted to all runs.
        runs: the section coordinates of the fitting run and of the check run.
        predicted: invariant circle (period-2) radius predicted from the fitting run.
        settled: median amplitude over the check run's last ``n_keep`` points (nan:
            no check run).
        revolutions: periods integrated; note: why, when not supercritical.
    """

    criticality: str
    fit: SectionMapFit
    runs: tuple[np.ndarray, ...]
    predicted: float
    settled: float
    revolutions: int
    note: str = ""


def transient_criticality(
    trajectory: Trajectory,
    z_star: np.ndarray,
    kick: np.ndarray,
    kind: str,
    *,
    n_fit: int = 40,
    n_check: int = 30,
    n_keep: int = 10,
    check_tol: float = 0.2,
    extensions: int = 2,
    max_residual: float = 0.05,
) -> TransientCriticality:
    """Criticality from the normal form of a transient, checked by one short settled run.

    1. From ``z_star + kick`` (the orbit kicked along its critical eigenvector, on the
       unstable side of the boundary) ``n_fit`` periods are integrated and the cubic
       section map fitted (:func:`fit_section_map`). A positive coefficient is
       re-fitted after extending the run by ``n_fit`` periods (at most ``extensions``
       times: a departure still nearly exponential shows no nonlinearity yet), as
       long as the cubic map still fits the longer run (a run that leaves for a
       distant attractor keeps the fit of its part near the orbit); a run whose first
       ``n_fit`` periods do not fit is fitted over its first half.
    2. Supercritical fit: the check run starts at the predicted radius (the kick
       rescaled) for ``n_check`` periods; all runs are fitted together; the verdict is
       supercritical if the final coefficient is negative and the check run's median
       amplitude over its last ``n_keep`` periods is within ``check_tol`` of the final
       predicted radius (an attracting invariant circle (period-2 orbit) where the
       normal form puts it), else undetermined.

    A fit whose rms one-step residual exceeds ``max_residual`` of the rms step (the
    motion went far from the orbit, where a cubic map does not describe it: typically
    a subcritical jump) is undetermined: the caller follows the motion instead.

    Args:
        trajectory: the system's section map in centre-manifold coordinates.
        z_star: (d,) the orbit's section state; kick: (d,) the initial offset.
        kind: ``'neimark-sacker'`` or ``'flip'``.
    """
    coords, z_end = trajectory(np.asarray(z_star) + kick, n_fit)
    revolutions = n_fit
    fit = fit_section_map([coords], kind)
    if fit.residual > max_residual:  # a fast departure: its first half, nearer the orbit
        fit = fit_section_map([coords[: n_fit // 2 + 1]], kind)
    else:
        for _ in range(extensions):
            if fit.coefficient < 0:
                break
            more, z_end = trajectory(z_end, n_fit)
            revolutions += n_fit
            longer = fit_section_map([np.concatenate([coords, more[1:]])], kind)
            if longer.residual > max_residual:  # it ran away beyond a cubic map
                break
            coords, fit = np.concatenate([coords, more[1:]]), longer
    if fit.residual > max_residual:  # the motion went where a cubic map does not hold
        return TransientCriticality(
            "undetermined", fit, (coords,), fit.radius, np.nan, revolutions,
            f"the cubic map does not fit the transient (residual {fit.residual:.3g} > "
            f"{max_residual:.3g}): it left the neighbourhood of the orbit")
    if fit.coefficient >= 0:
        return TransientCriticality(
            "subcritical" if abs(fit.multiplier) > 1 else "undetermined", fit, (coords,),
            fit.radius, np.nan, revolutions,
            f"fitted coefficient {fit.coefficient:.4g} >= 0 ({fit.points} steps fitted, "
            f"{revolutions} periods integrated)")
    predicted = fit.radius
    scale = predicted / float(fit.amplitude(coords[:1])[0])
    check, _ = trajectory(np.asarray(z_star) + scale * kick, n_check)
    revolutions += n_check
    runs = (coords, check)
    try:
        final = fit_section_map([coords, check], kind)
    except ValueError as err:
        return TransientCriticality("undetermined", fit, runs, predicted, np.nan, revolutions,
                                    f"the check run does not fit with the transient: {err}")
    settled = float(np.median(final.amplitude(check[-n_keep:])))
    ok = (final.coefficient < 0 and final.residual <= max_residual
          and abs(settled / final.radius - 1.0) <= check_tol)
    note = "" if ok else (
        f"check run settled at {settled:.4g}, predicted {final.radius:.4g} (coefficient "
        f"{final.coefficient:.4g}, residual {final.residual:.3g}): outside {check_tol:.0%}")
    return TransientCriticality("supercritical" if ok else "undetermined", final, runs,
                                predicted, settled, revolutions, note)
