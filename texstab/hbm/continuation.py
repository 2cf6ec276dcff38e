"""Pseudo-arclength continuation of ``R(X, p) = 0`` with fold and stability-change location.

Problem-agnostic: the caller supplies ``evaluate(X, p) -> (R, dR/dX, dR/dp)`` with
``X`` of shape ``(n,)``, ``R`` ``(n,)``, ``dR/dX`` ``(n, n)``, ``dR/dp`` ``(n,)``, and
optionally ``stability(X, p) -> (multipliers, spectral_radius, stable,
critical_type)``. Adapters build both for a harmonic-balance problem
(:func:`hbm_frequency_evaluator`, :func:`hbm_parameter_evaluator`,
:func:`hbm_floquet_stability`).

Scaling. The continuation works in the scaled unknowns ``u = (X / x_scale, p / p_scale)``
(``n+1``): ``x_scale`` (default the RMS of the initial ``X``) and ``p_scale``
(default ``|p0|``) make both parts dimensionless and of order one, so the
arclength ``ds^2 = |dX / x_scale|^2 + (dp / p_scale)^2`` weighs a relative change
of the solution like a relative change of the parameter. Step sizes
``ds, ds_min, ds_max`` and the location tolerance are in these units.

Step. Predictor ``u_pred = u_i + ds t_i`` along the unit tangent ``t_i`` (the null
vector of the augmented Jacobian ``[R_u]`` of shape ``(n, n+1)``, from the bordered
system ``[[R_u], [t_{i-1}^T]] t = e_{n+1}``, which orients it so that
``t_i . t_{i-1} > 0``; at the first point from the SVD, oriented by ``direction``).
Corrector: Newton on ``R(u) = 0``, ``t_i . (u - u_i) = ds`` (pseudo-arclength
hyperplane), converged when the scaled Newton update is ``<= tol`` in the infinity
norm; a diverging update, ``max_corrector_iterations`` reached, a singular matrix, a
tangent turning by more than ``max_angle`` or an evaluation error rejects the step
(``ds`` halved, down to ``ds_min``). After an accepted step
``ds <- clip(ds * clip(target_iterations / iterations, 0.5, 2), ds_min, ds_max)``
(no growth right after a rejection).

Bounds. A corrected point beyond ``p_min``/``p_max`` is replaced by the point exactly
on the bound (Newton at fixed ``p`` from the chord interpolation), which ends the
branch.

Folds (turning points): sign change of ``dp/ds`` (the ``p`` component of the tangent)
between consecutive points. Stability changes: the number ``k`` of multipliers with
``|mu| > 1 + crossing_tol`` changes (from ``k_a`` to ``k_b``; ``k = 0`` stable), or
else the verdict ``stable`` flips. Both are located on the arc between the two
points, parametrised by ``sigma = t_i . (u - u_i)`` (one corrector solve per trial,
predictor on the chord), by the Illinois variant of regula falsi on ``dp/ds`` resp.
``|mu|_(r) - 1``, the modulus of rank ``r = min(k_a, k_b)`` in decreasing order
(``r = 0``: the spectral radius; ``r > 0``: a further multiplier leaving an already
unstable branch), or pure bisection on the verdict, to ``locate_tol`` in ``sigma``.
When an end has neutral multipliers (``||mu| - 1| <= crossing_tol``, e.g. a
conservative part), whose round-off could take rank ``r``, the root of
``|mu|_(r) - 1 - crossing_tol / 2`` is bisected instead.
The crossing is classified from the multiplier of rank ``r`` on the side with more
multipliers outside at the end of the final bracket: real positive ``'fold'``, real
negative ``'flip'``, complex ``'neimark-sacker'`` (:func:`classify_crossing`). Only
one crossing per interval is located; steps are kept small by ``ds_max``.

Evaluation errors: ``evaluate`` and ``stability`` may raise any exception in
``EVALUATION_ERRORS`` (:class:`~texstab.hbm.nonlinear.ForceEvaluationError`,
``numpy.linalg.LinAlgError`` and its subclass
:class:`~texstab.hbm.condensation.SingularDynamicStiffnessError`) or return
non-finite values: in ``evaluate`` it rejects the step, in ``stability`` it ends
the branch; the reason is kept. Nothing raises on failure; :class:`Branch` says why
it ended.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from texstab._exports import deprecated_attributes
from texstab.hbm.floquet import floquet_hbm
from texstab.hbm.nonlinear import ForceEvaluationError, NonlinearForce
from texstab.hbm.solver import HBMProblem, build_problem, residual
from texstab.hbm.system import Excitation, LinearSystem

#: Exceptions of ``evaluate``/``stability`` turned into a rejected step / branch end.
EVALUATION_ERRORS: tuple[type[Exception], ...] = (ForceEvaluationError, np.linalg.LinAlgError)

#: ``evaluate(X, p) -> (R (n,), dR/dX (n, n), dR/dp (n,))``.
Evaluate = Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: ``stability(X, p) -> (multipliers (k,) complex, spectral_radius, stable, critical_type)``.
StabilityFunction = Callable[[np.ndarray, float], tuple[np.ndarray, float, bool, str | None]]


@dataclass(frozen=True, eq=False)
class BifurcationPoint:
    """A located turning point or stability change.

    Attributes
    ----------
    kind : str
        ``'fold'``, ``'flip'`` or ``'neimark-sacker'``. Turning points (from ``dp/ds``)
        are ``'fold'``; stability changes are classified from the critical multiplier.
    detected_by : str
        ``'turning point'`` (sign change of ``dp/ds``) or ``'stability'``.
    p : float
        Parameter at the located point [units of p].
    X : ndarray, shape (n,)
        Solution there.
    arclength : float
        Scaled arclength from the start of the branch.
    multipliers : ndarray, shape (k,), complex
        Multipliers at the located point (empty without a stability function).
    spectral_radius : float or None
        ``max |multipliers|`` (``None`` without a stability function).
    index : int
        The point lies between branch points ``index`` and ``index + 1``.
    located : bool
        The bracket was reduced to ``locate_tol`` (or the function vanished).
    arclength_tolerance : float
        Width of the final bracket in scaled arclength.
    tolerance : float
        ``max |p_end - p|`` over the two ends of the final bracket [units of p]:
        a bound on the error in ``p`` (for a turning point, much larger than it).
    """

    kind: str
    detected_by: str
    p: float
    X: np.ndarray
    arclength: float
    multipliers: np.ndarray
    spectral_radius: float | None
    index: int
    located: bool
    arclength_tolerance: float
    tolerance: float


@deprecated_attributes
@dataclass(frozen=True, eq=False)
class Branch:
    """A computed solution branch (check ``success``, read ``message``).

    Field names follow the result vocabulary of ``docs/results.md``; the old names
    ``reason``, ``critical_type``, ``n_evaluations`` and ``n_corrector_iterations``
    are deprecated read-only aliases.

    Attributes
    ----------
    X : ndarray, shape (m, n)
        Solutions at the accepted points.
    p : ndarray, shape (m,)
        Parameter values.
    arclength : ndarray, shape (m,)
        Scaled pseudo-arclength from the first point (sum of the accepted steps
        ``t_i . (u_{i+1} - u_i)``, increasing).
    dp_ds : ndarray, shape (m,)
        ``p`` component of the unit tangent in unscaled ``p`` units per unit scaled
        arclength (``p_scale * t_p``); changes sign at folds.
    stable : ndarray of bool, shape (m,), or None
        Verdict of the stability function (``None`` without one).
    spectral_radius : ndarray, shape (m,), or None
    multipliers : ndarray, shape (m, k), complex, or None
    bifurcation : tuple of (str or None), length m, or None
        Type of the critical multiplier at each point (``None`` where stable), as
        ``FloquetResult.bifurcation``.
    bifurcations : tuple of BifurcationPoint
        Located stability changes, in branch order.
    folds : tuple of BifurcationPoint
        Located turning points (``kind='fold'``), in branch order.
    success : bool
        Ended at a parameter bound or after ``max_points`` points.
    status : str
        ``'bound'`` (ended on ``p_min``/``p_max``), ``'max points'`` or ``'failed'``.
    message : str
        Why the branch ended.
    nfev : int
        Calls of ``evaluate``.
    n_stability_evaluations : int
        Calls of ``stability``.
    n_rejected_steps : int
    nit : int
        Newton iterations over all corrector solves (including location).
    x_scale : ndarray, shape (n,)
    p_scale : float
        Scales of the arclength (see module docstring).
    wall_s : float
        Wall time of the continuation [s].
    """

    X: np.ndarray
    p: np.ndarray
    arclength: np.ndarray
    dp_ds: np.ndarray
    stable: np.ndarray | None
    spectral_radius: np.ndarray | None
    multipliers: np.ndarray | None
    bifurcation: tuple[str | None, ...] | None
    bifurcations: tuple[BifurcationPoint, ...]
    folds: tuple[BifurcationPoint, ...]
    success: bool
    status: str
    message: str
    nfev: int
    n_stability_evaluations: int
    n_rejected_steps: int
    nit: int
    x_scale: np.ndarray
    p_scale: float
    wall_s: float

    @property
    def n_points(self) -> int:
        """``m``."""
        return self.p.size


def classify_crossing(multipliers: np.ndarray, imag_tol: float = 1e-6) -> str:
    """Type of a loss of stability from the critical (largest-modulus) multiplier.

    Parameters
    ----------
    multipliers : ndarray, shape (k,), complex
        Multipliers just on the unstable side of the crossing (``k >= 1``).
    imag_tol : float
        The critical multiplier is real if ``|Im mu| <= imag_tol * max(1, |mu|)``.

    Returns
    -------
    str
        ``'fold'`` (real, > 0), ``'flip'`` (real, < 0) or ``'neimark-sacker'`` (complex).
    """
    mu = np.asarray(multipliers, dtype=complex).ravel()
    if mu.size == 0:
        raise ValueError("at least one multiplier is needed")
    crit = mu[np.argmax(np.abs(mu))]
    if abs(crit.imag) <= imag_tol * max(1.0, abs(crit)):
        return "fold" if crit.real > 0 else "flip"
    return "neimark-sacker"


class _EvaluationFailure(Exception):
    """Internal: a point could not be evaluated (reason in ``args[0]``)."""


@dataclass(frozen=True, eq=False)
class _Stab:
    multipliers: np.ndarray
    rho: float
    stable: bool
    critical: str | None


@dataclass(frozen=True, eq=False)
class _Correction:
    ok: bool
    u: np.ndarray
    jac: np.ndarray | None
    iterations: int
    reason: str


class _Model:
    """Scaled residual ``G(u)`` and ``dG/du`` (n, n+1), with counters (internal)."""

    def __init__(
        self,
        evaluate: Evaluate,
        stability: StabilityFunction | None,
        x_scale: np.ndarray,
        p_scale: float,
        errors: tuple[type[Exception], ...],
    ) -> None:
        self.evaluate = evaluate
        self.stability = stability
        self.sx = x_scale
        self.sp = p_scale
        self.errors = errors
        self.n = x_scale.size
        self.n_eval = 0
        self.n_stab = 0
        self.n_iter = 0
        self.n_mult: int | None = None

    def unscale(self, u: np.ndarray) -> tuple[np.ndarray, float]:
        return self.sx * u[: self.n], float(self.sp * u[self.n])

    def __call__(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, p = self.unscale(u)
        self.n_eval += 1
        try:
            r, jx, jp = self.evaluate(x, p)
        except self.errors as err:
            raise _EvaluationFailure(f"evaluation failed at p={p:.10g}: {err}") from err
        n = self.n
        r = np.asarray(r, dtype=float).ravel()
        jx = np.asarray(jx, dtype=float)
        jp = np.asarray(jp, dtype=float).ravel()
        if r.shape != (n,) or jx.shape != (n, n) or jp.shape != (n,):
            raise ValueError(
                f"evaluate returned shapes {r.shape}, {jx.shape}, {jp.shape}; "
                f"expected ({n},), ({n}, {n}), ({n},)"
            )
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(jx)) and np.all(np.isfinite(jp))):
            raise _EvaluationFailure(f"evaluate returned non-finite values at p={p:.10g}")
        jac = np.empty((n, n + 1))
        jac[:, :n] = jx * self.sx[None, :]
        jac[:, n] = jp * self.sp
        return r, jac

    def stab(self, u: np.ndarray) -> _Stab:
        x, p = self.unscale(u)
        self.n_stab += 1
        try:
            mu, rho, stable, crit = self.stability(x, p)  # type: ignore[misc]
        except self.errors as err:
            raise _EvaluationFailure(f"stability failed at p={p:.10g}: {err}") from err
        mu = np.asarray(mu, dtype=complex).ravel()
        rho = float(rho)
        if not (np.all(np.isfinite(mu)) and math.isfinite(rho)):
            raise _EvaluationFailure(f"stability returned non-finite values at p={p:.10g}")
        if self.n_mult is None:
            self.n_mult = mu.size
        elif mu.size != self.n_mult:
            raise ValueError(f"stability returned {mu.size} multipliers, before {self.n_mult}")
        return _Stab(mu, rho, bool(stable), None if crit is None else str(crit))


def _correct(
    model: _Model, u0: np.ndarray, c: np.ndarray, b: float, tol: float, max_iter: int
) -> _Correction:
    """Newton on ``G(u) = 0``, ``c . u = b`` from ``u0``."""
    u = u0.copy()
    previous = math.inf
    for it in range(max_iter):
        try:
            g, jac = model(u)
        except _EvaluationFailure as err:
            return _Correction(False, u, None, it, str(err))
        mat = np.vstack([jac, c[None, :]])
        rhs = -np.append(g, c @ u - b)
        model.n_iter += 1
        try:
            du = np.linalg.solve(mat, rhs)
        except np.linalg.LinAlgError:
            return _Correction(False, u, None, it + 1, "singular augmented Jacobian")
        size = float(np.max(np.abs(du)))
        if not math.isfinite(size):
            return _Correction(False, u, None, it + 1, "non-finite corrector update")
        if it > 0 and size > previous and size > tol:
            return _Correction(False, u, None, it + 1, f"corrector diverging (update {size:.2e})")
        u = u + du
        if size <= tol:
            # Jacobian of the last iterate: differs from the one at u by O(tol).
            return _Correction(True, u, jac, it + 1, "")
        previous = size
    return _Correction(
        False, u, None, max_iter, f"corrector not converged in {max_iter} iterations"
    )


def _tangent(jac: np.ndarray, reference: np.ndarray | None, direction: float = 1.0) -> np.ndarray:
    """Unit null vector of ``jac`` (n, n+1), with ``t . reference > 0`` when given."""
    if reference is not None:
        try:
            t = np.linalg.solve(np.vstack([jac, reference[None, :]]), np.eye(jac.shape[1])[-1])
            if np.all(np.isfinite(t)):
                return t / np.linalg.norm(t)
        except np.linalg.LinAlgError:
            pass
    t = np.linalg.svd(jac)[2][-1]
    sign = np.sign(t @ reference) if reference is not None else np.sign(t[-1] * direction)
    return t * (sign if sign != 0 else 1.0)


@dataclass(frozen=True, eq=False)
class _End:
    u: np.ndarray
    stab: _Stab | None
    f: float


@dataclass(frozen=True, eq=False)
class _Located:
    u: np.ndarray
    sigma: float
    stab: _Stab | None
    located: bool
    width: float
    ends: tuple[_End, _End]


def _locate(
    model: _Model,
    a: _End,
    t_a: np.ndarray,
    b: _End,
    value: Callable[[np.ndarray, _Stab | None], float],
    want_stab: bool,
    tol: float,
    newton_tol: float,
    max_newton: int,
    max_iter: int,
    bisect: bool = False,
) -> _Located:
    """Root of ``value`` on the arc between the ends ``a`` and ``b`` (Illinois, bracketing).

    The arc is parametrised by ``sigma = t_a . (u - u_a)`` in ``[0, sigma_b]``;
    ``value(t, stab)`` (unit tangent and stability at a corrected point) has opposite
    signs ``a.f``, ``b.f`` at the ends. Returns the trial point with the smallest
    ``|value|``; with ``bisect`` (a value that is only a sign, or flat on one side)
    the trials are midpoints and the last one is returned.
    """
    sigma_b = float(t_a @ (b.u - a.u))
    lo, hi = (0.0, a), (sigma_b, b)
    f_lo, f_hi = a.f, b.f
    side = 0
    best: tuple[np.ndarray, float, _Stab | None] | None = None
    best_f = math.inf
    located = False
    for _ in range(max_iter):
        width = hi[0] - lo[0]
        if abs(width) <= tol:
            located = True
            break
        sigma = (lo[0] * f_hi - hi[0] * f_lo) / (f_hi - f_lo) if not bisect else math.nan
        if not (math.isfinite(sigma) and min(lo[0], hi[0]) < sigma < max(lo[0], hi[0])):
            sigma = 0.5 * (lo[0] + hi[0])
        # keep the trial at least tol/2 inside so that the bracket can close to tol
        margin = math.copysign(0.5 * tol, width)
        if abs(sigma - lo[0]) < 0.5 * tol:
            sigma = lo[0] + margin
        elif abs(hi[0] - sigma) < 0.5 * tol:
            sigma = hi[0] - margin
        guess = a.u + (sigma / sigma_b) * (b.u - a.u)
        corr = _correct(model, guess, t_a, float(t_a @ a.u) + sigma, newton_tol, max_newton)
        if not corr.ok:
            break
        try:
            stab = model.stab(corr.u) if want_stab else None
        except _EvaluationFailure:
            break
        f = value(_tangent(corr.jac, t_a), stab)
        if abs(f) < best_f or bisect:
            best, best_f = (corr.u, sigma, stab), abs(f)
        end = _End(corr.u, stab, f)
        if f == 0.0:
            lo = hi = (sigma, end)
            located = True
            break
        if (f > 0) == (f_lo > 0):
            lo, f_lo = (sigma, end), f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = (sigma, end), f
            if side == 1:
                f_lo *= 0.5
            side = 1
    else:
        located = abs(hi[0] - lo[0]) <= tol
    ends = (lo[1], hi[1])
    if best is None:
        frac = a.f / (a.f - b.f)
        u = a.u + frac * (b.u - a.u)
        return _Located(u, frac * sigma_b, None, False, abs(sigma_b), ends)
    u, sigma, stab = best
    return _Located(u, sigma, stab, located, abs(hi[0] - lo[0]), ends)


@dataclass(frozen=True, eq=False)
class ContinuationOptions:
    """Settings of :func:`continue_branch` (validated on construction).

    Attributes
    ----------
    direction : float
        Sign of ``dp/ds`` at the start (``+1``: increasing ``p``).
    ds, ds_min, ds_max : float
        Initial, smallest and largest step in scaled arclength.
    p_min, p_max : float
        Parameter bounds; the branch ends exactly on them.
    max_points : int
        Largest number of points (including the first).
    x_scale : float or ndarray (n,), optional
        Scale of ``X`` [units of X]; default the RMS of ``x0`` (1 if zero).
    p_scale : float, optional
        Scale of ``p``; default ``|p0|`` (1 if zero).
    tol : float
        Corrector convergence on the scaled Newton update (infinity norm).
    max_corrector_iterations, target_iterations : int
        Corrector iteration limit; iterations aimed at by the step adaptation.
    max_angle : float
        Largest angle [rad] between consecutive tangents before a step is rejected.
    locate_tol : float
        Bracket width in scaled arclength at which a fold / stability change is located.
    max_locate_iterations : int
        Trial points per location.
    locate_folds : bool
        Locate turning points (``dp/ds = 0``).
    crossing_tol : float
        A multiplier counts as outside the unit circle if ``|mu| > 1 + crossing_tol``
        (as ``floquet_hbm``'s ``tol``): round-off on a conservative system's unit
        circle does not trigger crossings. The crossing is located at ``|mu| = 1``,
        or at ``1 + crossing_tol / 2`` when an end has neutral multipliers
        (``||mu| - 1| <= crossing_tol``), whose round-off would otherwise confuse
        the location.
    errors : tuple of exception types
        Exceptions of ``evaluate``/``stability`` treated as failed evaluations.
    """

    direction: float = 1.0
    ds: float = 0.05
    ds_min: float = 1e-6
    ds_max: float = 0.1
    p_min: float = -math.inf
    p_max: float = math.inf
    max_points: int = 1000
    x_scale: float | np.ndarray | None = None
    p_scale: float | None = None
    tol: float = 1e-10
    max_corrector_iterations: int = 8
    target_iterations: int = 4
    max_angle: float = 0.5
    locate_tol: float = 1e-8
    max_locate_iterations: int = 40
    locate_folds: bool = True
    crossing_tol: float = 1e-6
    errors: tuple[type[Exception], ...] = EVALUATION_ERRORS

    def __post_init__(self) -> None:
        if not 0 < self.ds_min <= self.ds <= self.ds_max:
            raise ValueError("need 0 < ds_min <= ds <= ds_max")
        if self.direction == 0 or self.max_points < 1:
            raise ValueError("direction must be nonzero and max_points >= 1")
        if self.x_scale is not None:
            sx = np.asarray(self.x_scale, dtype=float)
            if np.any(~np.isfinite(sx)) or np.any(sx <= 0):
                raise ValueError("x_scale must be positive and finite")
        if self.p_scale is not None and not (
            math.isfinite(self.p_scale) and self.p_scale > 0
        ):
            raise ValueError("p_scale must be positive and finite")

    def scales(self, x0: np.ndarray, p0: float) -> tuple[np.ndarray, float]:
        """``(x_scale (n,), p_scale)`` for a branch from ``(x0, p0)`` (defaults filled in)."""
        n = x0.size
        if self.x_scale is None:
            rms = float(np.sqrt(np.mean(x0**2))) if n else 0.0
            sx = np.full(n, rms if rms > 0 else 1.0)
        else:
            sx = np.broadcast_to(np.asarray(self.x_scale, dtype=float), (n,)).copy()
        sp = float(self.p_scale) if self.p_scale is not None else (abs(p0) if p0 != 0 else 1.0)
        return sx, sp


_OPTION_NAMES = frozenset(f.name for f in dataclasses.fields(ContinuationOptions))


def continuation_options(
    options: ContinuationOptions | None = None, **settings: object
) -> ContinuationOptions:
    """``options`` (default :class:`ContinuationOptions()`) with ``settings`` replaced.

    An unknown setting raises ``TypeError`` naming it.
    """
    unknown = sorted(set(settings) - _OPTION_NAMES)
    if unknown:
        raise TypeError(f"unknown continuation option(s) {unknown}; see ContinuationOptions")
    base = options if options is not None else ContinuationOptions()
    return replace(base, **settings) if settings else base


class _Trace:
    """The accepted points of a branch and its located events, turned into a :class:`Branch`."""

    def __init__(self, model: _Model, has_stability: bool) -> None:
        self.model = model
        self.has_stability = has_stability
        self.us: list[np.ndarray] = []
        self.ps: list[float] = []  # exact parameter values (p0 and bounds are kept bit-exact)
        self.ts: list[np.ndarray] = []
        self.ss: list[float] = []
        self.stabs: list[_Stab] = []
        self.bifs: list[BifurcationPoint] = []
        self.folds: list[BifurcationPoint] = []
        self.n_rejected = 0
        self.started = time.perf_counter()

    def append(self, u: np.ndarray, p: float, t: np.ndarray, s: float, stab: _Stab | None) -> None:
        self.us.append(u)
        self.ps.append(p)
        self.ts.append(t)
        self.ss.append(s)
        if stab is not None:
            self.stabs.append(stab)

    def point(self, index: int, kind: str, by: str, loc: _Located) -> BifurcationPoint:
        """The located event ``loc`` between points ``index`` and ``index + 1``."""
        model = self.model
        x, p = model.unscale(loc.u)
        stab = loc.stab
        return BifurcationPoint(
            kind=kind,
            detected_by=by,
            p=p,
            X=x,
            arclength=self.ss[index] + loc.sigma,
            multipliers=stab.multipliers if stab is not None else np.zeros(0, dtype=complex),
            spectral_radius=stab.rho if stab is not None else None,
            index=index,
            located=loc.located,
            arclength_tolerance=loc.width,
            tolerance=max(abs(model.unscale(e.u)[1] - p) for e in loc.ends),
        )

    def branch(self, status: str, message: str) -> Branch:
        """The :class:`Branch`, ended with ``status`` ('failed', 'bound', 'max points')."""
        model = self.model
        n = model.n
        m = len(self.us)
        u_arr = np.array(self.us).reshape(m, n + 1)
        stabs, has_stab = self.stabs, self.has_stability
        return Branch(
            X=u_arr[:, :n] * model.sx[None, :],
            p=np.array(self.ps, dtype=float),
            arclength=np.array(self.ss, dtype=float),
            dp_ds=np.array([t[n] * model.sp for t in self.ts], dtype=float),
            stable=np.array([s.stable for s in stabs], dtype=bool) if has_stab else None,
            spectral_radius=np.array([s.rho for s in stabs], dtype=float) if has_stab else None,
            multipliers=(
                np.array([s.multipliers for s in stabs], dtype=complex).reshape(
                    m, model.n_mult or 0
                )
                if has_stab
                else None
            ),
            bifurcation=tuple(s.critical for s in stabs) if has_stab else None,
            bifurcations=tuple(self.bifs),
            folds=tuple(self.folds),
            success=status != "failed",
            status=status,
            message=message,
            nfev=model.n_eval,
            n_stability_evaluations=model.n_stab,
            n_rejected_steps=self.n_rejected,
            nit=model.n_iter,
            x_scale=model.sx,
            p_scale=model.sp,
            wall_s=time.perf_counter() - self.started,
        )


def _locate_events(
    trace: _Trace,
    opts: ContinuationOptions,
    i: int,
    u_b: np.ndarray,
    t_b: np.ndarray,
    stab_b: _Stab | None,
) -> None:
    """Event location: folds and stability changes between accepted point ``i`` and
    ``(u_b, t_b)``, appended to ``trace``."""
    model = trace.model
    n = model.n
    u_a, t_a = trace.us[i], trace.ts[i]
    stab_a = trace.stabs[i] if trace.stabs else None
    crossing_tol = opts.crossing_tol
    tols = (opts.locate_tol, opts.tol, opts.max_corrector_iterations, opts.max_locate_iterations)
    if opts.locate_folds and t_a[n] * t_b[n] < 0:
        loc = _locate(
            model,
            _End(u_a, stab_a, float(t_a[n])),
            t_a,
            _End(u_b, stab_b, float(t_b[n])),
            lambda t, s: float(t[n]),
            False,
            *tols,
        )
        if model.stability is not None:
            # multipliers at the located turning point only (not at every trial)
            try:
                loc = replace(loc, stab=model.stab(loc.u))
            except _EvaluationFailure:
                pass
        trace.folds.append(trace.point(i, "fold", "turning point", loc))
    if stab_a is None or stab_b is None:
        return
    n_a, n_b = _n_outside(stab_a, crossing_tol), _n_outside(stab_b, crossing_tol)
    if n_a != n_b:
        # the multiplier of modulus rank min(n_a, n_b) crosses the unit circle
        # (rank 0: the spectral radius; rank > 0: on an already unstable branch);
        # root of |mu| - 1; of |mu| - 1 - crossing_tol / 2 when neutral multipliers
        # (||mu| - 1| <= crossing_tol) at an end may take rank r and carry noise
        rank = min(n_a, n_b)
        # (then flat on one side: bisection)
        neutral = any(_has_neutral(s, crossing_tol) for s in (stab_a, stab_b))
        value = _modulus_minus_one(rank, 0.5 * crossing_tol if neutral else 0.0)
    elif stab_a.stable != stab_b.stable:
        rank, value, neutral = 0, _verdict, True
    else:
        return
    end_a = _End(u_a, stab_a, value(t_a, stab_a))
    end_b = _End(u_b, stab_b, value(t_b, stab_b))
    loc = _locate(model, end_a, t_a, end_b, value, True, *tols, bisect=neutral)
    # classify on the side of the final bracket with more multipliers outside
    # (positive value; if the root was hit exactly, the larger value)
    ends = [e for e in loc.ends if e.stab is not None]
    unstable = max(ends, key=lambda e: e.f).stab
    mu = unstable.multipliers
    crit = mu[np.argsort(-np.abs(mu), kind="stable")[rank : rank + 1]] if mu.size else mu
    kind = classify_crossing(crit) if crit.size else unstable.critical or "fold"
    trace.bifs.append(trace.point(i, kind, "stability", loc))


class _StepControl:
    """Step-size control: halve on rejection, adapt to the corrector's iterations."""

    def __init__(self, opts: ContinuationOptions) -> None:
        self.opts = opts
        self.step = opts.ds
        self.grow = True

    def reject(self) -> bool:
        """Halve the step after a rejection; ``False`` when it is already ``ds_min``."""
        if self.step <= self.opts.ds_min:
            return False
        self.step = max(0.5 * self.step, self.opts.ds_min)
        self.grow = False
        return True

    def accept(self, iterations: int) -> None:
        """``ds <- clip(ds * clip(target / iterations, 0.5, 2), ds_min, ds_max)``
        (no growth right after a rejection)."""
        opts = self.opts
        factor = min(max(opts.target_iterations / max(iterations, 1), 0.5), 2.0)
        if not self.grow:
            factor = min(factor, 1.0)
        self.step = min(max(self.step * factor, opts.ds_min), opts.ds_max)
        self.grow = True


def _predict(u: np.ndarray, t: np.ndarray, step: float) -> np.ndarray:
    """Predictor: ``u + step t`` along the unit tangent."""
    return u + step * t


@dataclass(frozen=True, eq=False)
class _Step:
    """One predictor-corrector step: the corrected point and its tangent, or why not."""

    corr: _Correction
    tangent: np.ndarray | None
    reason: str
    bound: float = math.nan
    landed: bool = False
    at_bound: bool = False  # the previous point already lies on the bound: the branch ends


def _advance(
    model: _Model, opts: ContinuationOptions, u_i: np.ndarray, t_i: np.ndarray, step: float
) -> _Step:
    """Predict, correct on the pseudo-arclength hyperplane, check the turn of the tangent,
    and land exactly on a parameter bound when the corrected point passes it."""
    n, sp = model.n, model.sp
    corr = _correct(
        model,
        _predict(u_i, t_i, step),
        t_i,
        float(t_i @ u_i) + step,
        opts.tol,
        opts.max_corrector_iterations,
    )
    if not corr.ok:
        return _Step(corr, None, corr.reason)
    t_new = _tangent(corr.jac, t_i)
    p_new = corr.u[n] * sp
    if t_new @ t_i < math.cos(opts.max_angle) and step > opts.ds_min:
        reason = "tangent turned too fast"
        return _Step(_Correction(False, corr.u, None, corr.iterations, reason), None, reason)
    if not (p_new > opts.p_max or p_new < opts.p_min):
        return _Step(corr, t_new, corr.reason)
    bound = opts.p_max if p_new > opts.p_max else opts.p_min
    lam = (bound / sp - u_i[n]) / (corr.u[n] - u_i[n])
    if lam <= 1e-12:
        return _Step(corr, None, "", bound, at_bound=True)
    guess = u_i + lam * (corr.u - u_i)
    e_p = np.zeros(n + 1)
    e_p[n] = 1.0
    corr = _correct(model, guess, e_p, bound / sp, opts.tol, opts.max_corrector_iterations)
    reason = f"landing on p={bound:.10g} failed: {corr.reason}"
    if not corr.ok:
        return _Step(corr, None, reason, bound)
    return _Step(corr, _tangent(corr.jac, t_i), reason, bound, landed=True)


def continue_branch(
    evaluate: Evaluate,
    x0: np.ndarray,
    p0: float,
    *,
    stability: StabilityFunction | None = None,
    options: ContinuationOptions | None = None,
    start_tangent: np.ndarray | None = None,
    **settings: object,
) -> Branch:
    """Pseudo-arclength continuation of ``R(X, p) = 0`` from ``(x0, p0)``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(X, p) -> (R (n,), dR/dX (n, n), dR/dp (n,))``; may raise one of
        ``options.errors`` (the step is then rejected).
    x0 : ndarray, shape (n,)
        Initial guess at ``p0`` (corrected at fixed ``p0`` first).
    p0 : float
        Initial parameter, within ``[p_min, p_max]``.
    stability : callable, optional
        ``stability(X, p) -> (multipliers (k,), spectral_radius, stable, critical_type)``
        at every accepted point (e.g. :func:`hbm_floquet_stability`).
    options : ContinuationOptions, optional
        Steps, bounds, tolerances (default ``ContinuationOptions()``).
    start_tangent : ndarray, shape (n+1,), optional
        Branch switching: the direction ``(dX, dp)`` [units of X and p] in which the
        branch leaves ``(x0, p0)``, e.g. ``(phi, 0)`` at a branch point where ``phi``
        spans the new null direction (:mod:`texstab.hbm.branch_switch`). ``(x0, p0)``
        must then already be a solution: it is kept as the first point without the
        correction at fixed ``p0`` (the bordered matrix is singular at a branch
        point), and ``direction`` is ignored.
    **settings
        Any field of :class:`ContinuationOptions` (``ds=0.01``, ``p_max=3000.0``, ...),
        replacing the one of ``options``.

    Returns
    -------
    Branch
        Never raises on a failed evaluation or corrector; invalid input raises ``ValueError``
        (an unknown setting ``TypeError``).
    """
    opts = continuation_options(options, **settings)
    x0 = np.asarray(x0, dtype=float).ravel()
    n = x0.size
    if not np.all(np.isfinite(x0)) or not math.isfinite(p0):
        raise ValueError("x0 and p0 must be finite")
    if not opts.p_min <= p0 <= opts.p_max:
        raise ValueError(f"p0={p0} outside [{opts.p_min}, {opts.p_max}]")
    sx, sp = opts.scales(x0, p0)
    model = _Model(evaluate, stability, sx, sp, opts.errors)
    trace = _Trace(model, stability is not None)

    u0 = np.append(x0 / sx, p0 / sp)
    if start_tangent is None:
        # initial correction at fixed p0
        e_p = np.zeros(n + 1)
        e_p[n] = 1.0
        corr = _correct(model, u0, e_p, p0 / sp, opts.tol, max(opts.max_corrector_iterations, 20))
        if not corr.ok:
            return trace.branch("failed", f"initial point not converged: {corr.reason}")
        t = _tangent(corr.jac, None, opts.direction)
    else:
        t = np.asarray(start_tangent, dtype=float).ravel()
        if t.shape != (n + 1,) or not np.all(np.isfinite(t)) or not np.any(t):
            raise ValueError(f"start_tangent must be a nonzero finite vector of size {n + 1}")
        t = np.append(t[:n] / sx, t[n] / sp)
        t /= np.linalg.norm(t)
        corr = _Correction(True, u0, None, 0, "")
    try:
        stab0 = model.stab(corr.u) if stability is not None else None
    except _EvaluationFailure as err:
        return trace.branch("failed", str(err))
    trace.append(corr.u, float(p0), t, 0.0, stab0)

    control = _StepControl(opts)
    while len(trace.us) < opts.max_points:
        u_i, t_i = trace.us[-1], trace.ts[-1]
        step = _advance(model, opts, u_i, t_i, control.step)
        if step.at_bound:
            return trace.branch("bound", f"reached parameter bound p={step.bound:.10g}")
        corr = step.corr
        if not corr.ok:
            trace.n_rejected += 1
            if not control.reject():
                return trace.branch(
                    "failed", f"step size at ds_min={opts.ds_min:.3g}: {step.reason}"
                )
            continue
        try:
            stab_new = model.stab(corr.u) if stability is not None else None
        except _EvaluationFailure as err:
            return trace.branch("failed", str(err))
        _locate_events(trace, opts, len(trace.us) - 1, corr.u, step.tangent, stab_new)
        trace.append(
            corr.u,
            step.bound if step.landed else model.unscale(corr.u)[1],
            step.tangent,
            trace.ss[-1] + float(t_i @ (corr.u - u_i)),
            stab_new,
        )
        if step.landed:
            return trace.branch("bound", f"reached parameter bound p={step.bound:.10g}")
        control.accept(corr.iterations)
    return trace.branch("max points", f"reached max_points={opts.max_points}")


def _n_outside(stab: _Stab, tol: float) -> int:
    """Number of multipliers of modulus > 1 + tol (from ``rho`` without multipliers)."""
    if stab.multipliers.size == 0:
        return int(stab.rho > 1.0 + tol)
    return int(np.count_nonzero(np.abs(stab.multipliers) > 1.0 + tol))


def _has_neutral(stab: _Stab, tol: float) -> bool:
    """Some multiplier lies on the unit circle within ``tol``."""
    return bool(np.any(np.abs(np.abs(stab.multipliers) - 1.0) <= tol))


def _modulus_minus_one(rank: int, offset: float) -> Callable[[np.ndarray, _Stab | None], float]:
    """Location function: (``rank``-th largest modulus) - 1 - offset (rank 0: ``rho``)."""

    def value(t: np.ndarray, stab: _Stab | None) -> float:
        mu = stab.multipliers  # type: ignore[union-attr]
        if mu.size == 0:
            return stab.rho - 1.0 - offset  # type: ignore[union-attr]
        return float(np.sort(np.abs(mu))[::-1][rank]) - 1.0 - offset

    return value


def _verdict(t: np.ndarray, stab: _Stab | None) -> float:
    """Location function when ``rho - 1`` keeps its sign: ``+1`` unstable, ``-1`` stable."""
    return -1.0 if stab.stable else 1.0  # type: ignore[union-attr]


# --------------------------------------------------------------------------------------
# Adapters for harmonic-balance problems


def hbm_frequency_evaluator(
    system: LinearSystem,
    excitation: Excitation,
    nonlinear: NonlinearForce,
    n_harmonics: int,
    n_samples: int,
    *,
    nl_dofs: np.ndarray | None = None,
    condense_linear: bool = True,
    subharmonic: int = 1,
) -> Evaluate:
    """``evaluate(X, w)`` for a continuation in the excitation frequency ``w`` [rad/s].

    The base frequency of the harmonics is ``w / subharmonic`` (``subharmonic = 2``:
    a period-doubled orbit, the excitation then given on harmonic 2). The problem
    (condensation at the base frequency) is rebuilt at each new ``w``; ``dR/dw`` is
    exact (``Residual.d_dw / subharmonic``: matrices and excitation harmonics
    independent of ``w``). ``X`` is the flattened retained harmonics
    ``((2Nh+1) nr,)`` (harmonic-major). Raises ``ForceEvaluationError`` /
    ``SingularDynamicStiffnessError`` as the solver does.
    """
    if subharmonic < 1:
        raise ValueError(f"subharmonic must be >= 1, got {subharmonic}")
    cache: dict[float, HBMProblem] = {}

    def evaluate(x: np.ndarray, p: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = p / subharmonic
        problem = cache.get(w)
        if problem is None:
            problem = build_problem(
                system,
                excitation,
                nonlinear,
                w,
                n_harmonics,
                n_samples,
                nl_dofs=nl_dofs,
                condense_linear=condense_linear,
            )
            cache.clear()
            cache[w] = problem
        res = residual(x, problem)
        if res.d_dw is None:
            raise ValueError(
                "continuation in the base frequency needs dR/dw, which this nonlinear "
                "force (a force with memory) does not provide: continue in a parameter "
                "with hbm_parameter_evaluator (numerical dR/dp) instead"
            )
        return res.value.ravel(), res.jacobian, res.d_dw.ravel() / subharmonic

    return evaluate


def hbm_parameter_evaluator(
    problem_at: Callable[[float], HBMProblem],
    *,
    d_residual_dp: Callable[[np.ndarray, float, HBMProblem], np.ndarray] | None = None,
    fd_step: float = 1e-6,
    fd_floor: float = 1e-6,
) -> Evaluate:
    """``evaluate(X, p)`` for a parameter entering the linear system, excitation or force.

    Parameters
    ----------
    problem_at : callable
        ``problem_at(p) -> HBMProblem`` rebuilds the problem at ``p`` (e.g. matrices,
        unbalance, base frequency and nonlinear force at a speed ``p``).
    d_residual_dp : callable, optional
        Exact ``dR/dp (X, p, problem) -> (2Nh+1, nr)`` when available (e.g. from
        :func:`~texstab.hbm.solver.linear_parameter_derivative` plus ``Residual.d_dw``
        ``dw/dp``).
    fd_step, fd_floor : float
        Otherwise ``dR/dp`` is the central difference
        ``(R(X, p + h) - R(X, p - h)) / (2 h)``, ``h = max(fd_step |p|, fd_floor)``
        (two rebuilds and two residuals; error ``O(h^2)``). Central rather than
        one-sided: the ``O(h^2)`` error keeps the tangent, hence the predictor and
        fold location, accurate to ~1e-10 relative at ``fd_step = 1e-6`` while the
        round-off stays ~1e-10. ``dR/dp`` enters only the tangent and the corrector
        matrix, never the residual, so it does not affect the converged points.
    """

    def evaluate(x: np.ndarray, p: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        problem = problem_at(p)
        res = residual(x, problem)
        if d_residual_dp is not None:
            dp = np.asarray(d_residual_dp(x, p, problem), dtype=float).ravel()
        else:
            h = max(fd_step * abs(p), fd_floor)
            r_plus = residual(x, problem_at(p + h)).value
            r_minus = residual(x, problem_at(p - h)).value
            dp = ((r_plus - r_minus) / (2.0 * h)).ravel()
        return res.value.ravel(), res.jacobian, dp

    return evaluate


def hbm_floquet_stability(
    model_at: Callable[[float], tuple[LinearSystem, NonlinearForce, np.ndarray, float]],
    n_harmonics: int,
    n_samples: int,
    *,
    nl_positions: Sequence[int] | None = None,
    tol: float = 1e-6,
) -> StabilityFunction:
    """``stability(X, p)`` by :func:`~texstab.hbm.floquet.floquet_hbm`.

    Parameters
    ----------
    model_at : callable
        ``model_at(p) -> (system, nonlinear, nl_dofs, w)``: full (or reduced) linear
        system, force, its DOFs and the base frequency at ``p``
        (frequency continuation: ``lambda w: (system, force, nl_dofs, w)``).
    n_harmonics : int
        ``Nh`` of the continued harmonics.
    n_samples : int
        ``Nt`` of the exponentials product (>= 128 for < 1e-4 on the multipliers).
    nl_positions : sequence of int, optional
        Columns of the nonlinear DOFs among the retained ones in ``X``
        (default: all columns, i.e. the condensed layout).
    tol : float
        Stable if ``spectral_radius <= 1 + tol``.
    """

    def stability(x: np.ndarray, p: float) -> tuple[np.ndarray, float, bool, str | None]:
        system, force, nl_dofs, w = model_at(p)
        h = 2 * n_harmonics + 1
        harm = np.asarray(x, dtype=float).reshape(h, -1)
        if nl_positions is not None:
            harm = harm[:, list(nl_positions)]
        res = floquet_hbm(system, force, nl_dofs, harm, w, n_samples, tol=tol)
        return res.multipliers, res.spectral_radius, res.stable, res.bifurcation

    return stability
