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
from dataclasses import dataclass, field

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
#   In more coordinates, ``A q = mu q``, ``A^T p = mu p``, ``<p, q> = 1``: the map on the
#   centre manifold ``x = x0 + z q + w z^2 / 2 + ...`` has ``a = <p, B(q, q)> / 2``,
#   ``b = <p, C(q, q, q) + 3 B(q, w)> / 6`` with ``w = (I - A)^-1 (B(q, q) - 2 a q)``.
#
# Slow modes (coordinates after the critical ones) enter both formulas through the
# ``(. I - A)^-1`` terms: the adiabatic elimination onto the centre manifold.  For
# ``z' = mu z + c |z|^2 z + d z s``, ``s' = rho s + b |z|^2`` it gives the cubic
# coefficient ``c + d b / (1 - rho)``.
#
# Both are reported as ``coefficient`` with the sign convention "negative: supercritical"
# (``d`` and ``-kappa``).  ``q`` is scaled so that ``x - x0 = 2 Re(xi q)`` at
# ``|xi| = 1`` is an ellipse of semi-major axis 1: the radius is in the fitted
# coordinates' units.

DEGREE = 3
#: Critical coordinates of each kind of boundary.
CRITICAL = {"neimark-sacker": 2, "flip": 1}


def _exponents(dim: int) -> list[tuple[int, ...]]:
    """Monomial exponents of ``dim`` variables up to :data:`DEGREE`, by degree."""
    if dim == 1:
        return [(k,) for k in range(DEGREE + 1)]
    if dim == 2:
        return [(i, k - i) for k in range(DEGREE + 1) for i in range(k, -1, -1)]
    return [e for k in range(DEGREE + 1) for e in _compositions(k, dim)]


def _compositions(k: int, dim: int) -> list[tuple[int, ...]]:
    """Exponent tuples of ``dim`` variables of total degree ``k`` (lexicographic, high first)."""
    if dim == 1:
        return [(k,)]
    return [(i, *rest) for i in range(k, -1, -1) for rest in _compositions(k - i, dim - 1)]


def _monomials(dim: int, n_critical: int) -> tuple[list[tuple[int, ...]], np.ndarray]:
    """Monomials of a section map in ``n_critical`` critical and ``dim - n_critical`` slow
    modal coordinates, and which of them (m,) the slow coordinates' equations keep.

    Without slow coordinates: the full cubic.  With them, the terms the centre-manifold
    reduction needs at third order in the critical amplitude ``z`` (the slow
    coordinates ``s`` are ``O(z^2)`` on the manifold, and the coordinates are modal:
    no linear coupling): the critical equations keep ``1``, ``z``, ``z z``, ``z s``
    and ``z z z``; the slow equations ``1``, ``s`` and ``z z``.  (A linear coupling
    would be fitted from a slow coordinate that is nearly a quadratic function of
    ``z`` on the transient: undetermined, and it would move the fitted multipliers.)
    """
    exps = _exponents(dim)
    if dim == n_critical:
        return exps, np.ones(len(exps), dtype=bool)
    slow = np.array([sum(e[n_critical:]) for e in exps])
    degree = np.array([sum(e) for e in exps])
    crit_eq = ((degree == 0) | ((degree == 1) & (slow == 0)) | ((degree == 2) & (slow <= 1))
               | ((degree == 3) & (slow == 0)))
    slow_eq = (degree == 0) | ((degree == 1) & (slow == 1)) | ((degree == 2) & (slow == 0))
    keep = crit_eq | slow_eq
    exps = [e for e, k in zip(exps, keep, strict=True) if k]
    return exps, np.column_stack([crit_eq[keep], slow_eq[keep]])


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
        kind: ``'neimark-sacker'`` (2 critical coordinates) or ``'flip'`` (1), followed
            by ``dim - n_critical`` slow coordinates (eliminated onto the centre manifold).
        fixed: (dim,) the fitted map's fixed point.
        multiplier: the critical multiplier of its Jacobian there (upper half plane).
        coefficient: first Lyapunov coefficient ``d`` (Neimark-Sacker) or ``-kappa``
            (flip) of the map reduced to its centre manifold; negative: supercritical.
        radius: predicted invariant circle / period-2 amplitude (``inf`` when
            ``coefficient >= 0`` or ``|multiplier| <= 1``: none on this side).
        residual: rms one-step residual of the fit / rms step.
        points: section points fitted.
        q, p: (dim,) complex eigenvector (scaled as above) and its adjoint.
        slow_multipliers: the fitted Jacobian's other eigenvalues (the slow modes).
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
    slow_multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def criticality(self) -> str:
        return "supercritical" if self.coefficient < 0 else "subcritical"

    def amplitude(self, x: np.ndarray) -> np.ndarray:
        """Normal-form amplitude ``|<p, x - x0>|`` of points (n, dim)."""
        return np.abs((np.asarray(x, dtype=float) - self.fixed) @ self.p.conj())


def fit_section_map(runs: list[np.ndarray], kind: str,
                    linear: np.ndarray | None = None, centred: bool = False) -> SectionMapFit:
    """Fit a cubic map to consecutive section points and compute its normal form.

    The first 2 (Neimark-Sacker) or 1 (flip) coordinates are critical: they span the
    critical eigenvector(s) of the Jacobian; any further coordinates are slow ones (the
    modes whose multipliers are next in modulus, e.g. left-eigenvector projections of
    the section states), fitted with the terms of :func:`_monomials` and eliminated by
    the multilinear formulas (the centre manifold's second-order terms ``(I - A)^-1
    B(q, qb)``, ``(e^{2 i theta} I - A)^-1 B(q, q)``, ``(I - A)^-1 B(q, q)`` carry them).

    Args:
        runs: section coordinates of one or more runs, each (n_i, dim) with ``dim`` at
            least 2 (Neimark-Sacker) or 1 (flip), in consecutive periods.
        kind: ``'neimark-sacker'`` or ``'flip'``.
        linear: (dim, dim) the linear part of the map about the coordinates' origin where
            it is known (e.g. from a Floquet analysis; a row of NaN: fitted).  The slow
            coordinates are driven at second order by the critical ones on a transient
            started along the critical eigenvector, so their own multipliers are barely
            determined by it: a known linear part for them keeps the reduction exact.
        centred: the origin is the map's fixed point (no constant term fitted).  Points
            that stay near a circle about it (a transient started near the invariant
            circle) determine neither the constant term (collinear with ``|z|^2``) nor,
            with it, the linear and cubic parts apart (``|z|^2 z`` with ``z``): a known
            fixed point and linear part leave the fit well posed.
    """
    n_crit = CRITICAL.get(kind)
    if n_crit is None:
        raise ValueError(f"kind must be 'neimark-sacker' or 'flip', got {kind!r}")
    runs = [np.asarray(r, dtype=float).reshape(len(r), -1) for r in runs]
    dim = runs[0].shape[1]
    if dim < n_crit or any(r.shape[1] != dim for r in runs):
        raise ValueError(f"a {kind} map is fitted in {n_crit} critical coordinate(s) (and "
                         "the same slow ones in every run)")
    if not all(np.all(np.isfinite(r)) for r in runs):
        raise ValueError("the section points to fit are not all finite")
    x = np.concatenate([r[:-1] for r in runs])
    y = np.concatenate([r[1:] for r in runs])
    exps, masks = _monomials(dim, n_crit)
    known = np.full((dim, dim), np.nan) if linear is None else np.asarray(linear, float)
    if known.shape != (dim, dim):
        raise ValueError(f"the known linear part must be ({dim}, {dim}), got {known.shape}")
    fixed_rows = np.all(np.isfinite(known), axis=1)
    lin = np.array([sum(e) == 1 for e in exps])
    free = np.array([not (centred and sum(e) == 0) for e in exps])

    def fitted(k: int) -> np.ndarray:
        """The monomials fitted in equation ``k``."""
        keep = (masks if masks.ndim == 1 else masks[:, 0 if k < n_crit else 1]) & free
        return keep & ~lin if fixed_rows[k] else keep

    unknowns = max(int(fitted(k).sum()) for k in range(dim))
    if x.shape[0] < 2 * unknowns:
        raise ValueError(f"{x.shape[0]} steps are too few to fit {unknowns} monomials")
    # fit in O(1) coordinates: the critical ones by one scale (their ellipse keeps its
    # shape), each slow one by its own
    sc = np.max(np.abs(x), axis=0)
    sc[:n_crit] = np.max(sc[:n_crit])
    sc[sc == 0] = 1.0
    xs, ys = x / sc, y / sc
    design = _design(xs, exps)
    g = np.zeros((len(exps), dim))
    for k in range(dim):
        target = ys[:, k]
        if fixed_rows[k]:  # in the scaled coordinates: row k of D^-1 L D
            row = known[k] * sc / sc[k]
            lin_idx = np.flatnonzero(lin)
            for i in lin_idx:
                g[i, k] = row[exps[i].index(1)]
            target = target - design[:, lin_idx] @ g[lin_idx, k]
        keep = fitted(k)
        g[keep, k] = np.linalg.lstsq(design[:, keep], target, rcond=None)[0]
    # one-step residual of the critical coordinates (the slow ones are small and carry
    # the projection's share of the faster modes)
    step = (y - x)[:, :n_crit] / sc[:n_crit]
    miss = (design @ g - ys)[:, :n_crit]
    residual = float(np.sqrt(np.mean(miss**2)) / max(np.sqrt(np.mean(step**2)), 1e-300))
    u0 = np.zeros(dim)  # the fixed point (the coordinates are centred near it)
    for _ in range(50):
        f = _derivative(g, exps, u0, (0,) * dim) - u0
        jac = _tensor(g, exps, u0, 1) - np.eye(dim)
        du = np.linalg.solve(jac, -f)
        u0 = u0 + du
        if np.linalg.norm(du) < 1e-14:
            break
    # derivatives in the original coordinates: F(x) = D G(D^-1 x)
    inv = 1.0 / sc
    a = np.einsum("k,ki,i->ki", sc, _tensor(g, exps, u0, 1), inv)
    b = np.einsum("k,kij,i,j->kij", sc, _tensor(g, exps, u0, 2), inv, inv)
    c = np.einsum("k,kijl,i,j,l->kijl", sc, _tensor(g, exps, u0, 3), inv, inv, inv)
    x0 = u0 * sc
    eye = np.eye(dim)

    def bil(u, v):
        return np.einsum("kij,i,j->k", b, u, v)

    mus, vecs = np.linalg.eig(a)
    # the critical eigenvector: the one lying most in the critical coordinates
    along = np.linalg.norm(vecs[:n_crit], axis=0) / np.linalg.norm(vecs, axis=0)
    if kind == "flip":
        real = np.abs(mus.imag) <= 1e-9 * np.abs(mus)
        i = int(np.argmax(np.where(real, along, -1.0)))
        mu = complex(mus[i].real)
        q = vecs[:, i].real.astype(complex)
        q = q / (np.sign(q[0].real or 1.0) * np.linalg.norm(q[:n_crit]))
        lmu, lvecs = np.linalg.eig(a.T)
        pv = lvecs[:, int(np.argmin(np.abs(lmu - mu)))].real.astype(complex)
        pv = pv / np.vdot(pv, q).real
        g2 = 0.5 * np.vdot(pv, bil(q, q))
        w = np.linalg.solve(eye - a, bil(q, q) - 2.0 * g2 * q)
        g3 = np.vdot(pv, np.einsum("kijl,i,j,l->k", c, q, q, q) + 3.0 * bil(q, w)) / 6.0
        coefficient = -float((g2**2 + g3).real)
    else:
        i = int(np.argmax(np.where(mus.imag > 1e-12 * np.abs(mus), along, -1.0)))
        mu = complex(mus[i])
        if abs(mu.imag) < 1e-12:
            raise ValueError(f"the fitted map's multipliers {mus} are real: not a "
                             "Neimark-Sacker point")
        q = vecs[:, i]
        q = q / (2.0 * np.linalg.norm(np.stack([q.real, -q.imag], 1)[:n_crit], 2))
        lmu, lvecs = np.linalg.eig(a.T)
        pv = lvecs[:, int(np.argmin(np.abs(lmu - mu.conjugate())))].astype(complex)
        pv = pv / np.conj(np.vdot(pv, q))  # <p, q> = conj(p) . q = 1
        e = mu / abs(mu)
        h11 = np.linalg.solve(eye - a, bil(q, q.conj()))
        h20 = np.linalg.solve(e**2 * eye - a, bil(q, q))
        inner = (np.einsum("kijl,i,j,l->k", c, q, q, q.conj()) + 2 * bil(q, h11)
                 + bil(q.conj(), h20))
        c1 = 0.5 / e * np.vdot(pv, inner)
        coefficient = float(c1.real)
    grow = abs(mu) - 1.0
    radius = float(np.sqrt(grow / -coefficient)) if coefficient < 0 and grow > 0 else np.inf
    others = np.delete(mus, [i] if kind == "flip" else
                       [i, int(np.argmin(np.abs(mus - mu.conjugate())))])
    return SectionMapFit(kind=kind, fixed=x0, multiplier=mu, coefficient=coefficient,
                         radius=radius, residual=residual, points=int(x.shape[0]),
                         q=q, p=pv, slow_multipliers=others)


_fit = fit_section_map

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
    max_reach: float = 5.0,
    linear: np.ndarray | None = None,
    centred: bool = False,
    rechecks: int = 1,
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
       normal form puts it).  A check that misses with a negative coefficient is
       repeated from the radius of the fit to all runs so far (at most ``rechecks``
       times: a prediction from the transient alone can be 20-30 % off where it
       stayed near the circle); then undetermined.

    A predicted radius beyond ``max_reach`` times the largest amplitude fitted is an
    extrapolation of the cubic map: undetermined, no check run.
    A fit whose rms one-step residual exceeds ``max_residual`` of the rms step (the
    motion went far from the orbit, where a cubic map does not describe it: typically
    a subcritical jump) is undetermined: the caller follows the motion instead.

    Args:
        trajectory: the system's section map in centre-manifold coordinates (critical,
            then slow ones, as :func:`fit_section_map` takes them).
        z_star: (d,) the orbit's section state; kick: (d,) the initial offset.
        kind: ``'neimark-sacker'`` or ``'flip'``.
        linear, centred: a known linear part and fixed point of the map in those
            coordinates (:func:`fit_section_map`).
    """

    def fit_section_map(runs, kind):
        return _fit(runs, kind, linear, centred)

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
    reach = float(np.max(fit.amplitude(coords)))
    if predicted > max_reach * reach:
        return TransientCriticality(
            "undetermined", fit, (coords,), predicted, np.nan, revolutions,
            f"predicted radius {predicted:.4g} beyond {max_reach:g} x the largest amplitude "
            f"fitted ({reach:.4g}): the cubic map is extrapolated")
    runs: tuple[np.ndarray, ...] = (coords,)
    final, radius, checks = fit, predicted, 0
    for _ in range(1 + rechecks):
        checks += 1
        # a check run started at the radius of the latest fit (the kick rescaled)
        scale = radius / float(fit.amplitude(coords[:1])[0])
        check, _ = trajectory(np.asarray(z_star) + scale * kick, n_check)
        revolutions += n_check
        runs = (*runs, check)
        try:
            final = fit_section_map(list(runs), kind)
        except ValueError as err:
            return TransientCriticality("undetermined", fit, runs, predicted, np.nan,
                                        revolutions,
                                        f"the check run does not fit with the transient: {err}")
        settled = float(np.median(final.amplitude(check[-n_keep:])))
        ok = (final.coefficient < 0 and final.residual <= max_residual
              and abs(settled / final.radius - 1.0) <= check_tol)
        if ok or not (final.coefficient < 0 and final.residual <= max_residual
                      and np.isfinite(final.radius)):
            break
        radius = final.radius
    note = "" if ok else (
        f"check run settled at {settled:.4g}, predicted {final.radius:.4g} (coefficient "
        f"{final.coefficient:.4g}, residual {final.residual:.3g}): outside {check_tol:.0%}"
        + (f" after {checks} check runs" if checks > 1 else ""))
    return TransientCriticality("supercritical" if ok else "undetermined", final, runs,
                                predicted, settled, revolutions, note)
