"""Smallest parameter value for which a solution is stable (bracketing + refinement).

Generic: the caller supplies ``evaluate(u, warm_payload) -> Outcome(spectral_radius,
ok, payload, reason)`` (e.g. harmonic balance + Floquet at an unbalance ``u``) and the
search assumes the paper's dichotomy, unstable below the threshold and stable above.
A point is stable when ``ok`` and ``spectral_radius <= 1 + stability_tol``; the
refinement function is ``g(u) = spectral_radius(u) - 1 - stability_tol`` (``> 0``
unstable, ``<= 0`` stable).

1. **Bracketing.** From a guess ``u0`` (or the ends of a ``bracket``), expand
   geometrically: upwards ``u <- u * factor`` while every successful point is
   unstable, downwards ``u <- u / factor`` while the lowest successful point is
   stable, clamped to ``[u_min, u_max]``; the last of the ``max_expansions`` steps
   evaluates the limit itself (``u_min``, or ``u_max`` if finite). If the limit is
   reached or the expansions are exhausted, the result says
   ``status='all unstable'`` / ``'all stable'`` (no threshold in range), or
   ``'failed'`` when the points above the unstable ones all failed — never an
   exception. A failed point during the expansion is recorded and skipped.
2. **Refinement** of the lowest bracket ``(lo, hi)``: adjacent successful points,
   ``lo`` unstable and ``hi`` stable, lowest in ``u`` among all evaluated points, to
   ``hi - lo <= rtol |hi| + atol``:

   * ``method='bisection'`` (the paper's dichotomy): midpoint;
   * ``method='illinois'``: regula falsi on ``g`` with the Illinois modification
     (the value kept at an end twice in a row is halved), safeguarded: bisection
     after a failed point or when three steps did not halve the bracket. Since
     ``g(lo) > 0 >= g(hi)`` the secant point stays in the bracket (up to round-off);
     it is kept ``tol/2`` inside so that the bracket closes from both sides.
     Superlinear (order ~1.44) for smooth ``g``.

   A failed point inside the bracket tells nothing: the next trial is the midpoint
   of the largest gap between the bracket ends and the failed points; after
   ``max_failures`` consecutive failures the search stops (``status='failed'``) with
   the bracket it has.
3. **Warm start.** Each evaluation receives the payload of the nearest (in ``u``)
   stable evaluation, else of the nearest successful one, else the caller's
   ``warm_payload`` (e.g. from the neighbouring speed).
4. **Non-monotone stability.** A stable point below an unstable one among the
   evaluated points sets ``non_monotone`` and lists the offending adjacent pairs
   ``(u_stable, u_unstable)``; the search still refines the lowest
   unstable-to-stable bracket it has evidence for.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from texstab._exports import deprecated_attributes
from texstab.hbm.nonlinear import ForceEvaluationError

#: Exceptions of ``evaluate`` recorded as failed points (instead of propagating).
EVALUATION_ERRORS: tuple[type[Exception], ...] = (ForceEvaluationError, np.linalg.LinAlgError)

METHODS = ("bisection", "illinois")


@dataclass(frozen=True, eq=False)
class Outcome:
    """What ``evaluate(u, warm_payload)`` returns.

    Attributes
    ----------
    spectral_radius : float or None
        Largest Floquet multiplier modulus (``None`` when ``ok`` is False).
    ok : bool
        The point was computed (solution converged, stability known).
    payload : Any
        Warm-start data for neighbouring evaluations and anything to keep
        (harmonics, amplitude, ...).
    reason : str
        Why the point failed (when ``ok`` is False).
    """

    spectral_radius: float | None
    ok: bool
    payload: Any = None
    reason: str = ""


@deprecated_attributes
@dataclass(frozen=True)
class Evaluation:
    """One evaluated point, in evaluation order (``ok``/``reason``: deprecated aliases).

    Attributes
    ----------
    u : float
        Parameter value.
    spectral_radius : float or None
        ``None`` for a failed point.
    success : bool
        The point was computed.
    stable : bool or None
        ``spectral_radius <= 1 + stability_tol`` (``None`` for a failed point).
    message : str
        Failure reason (empty on success).
    """

    u: float
    spectral_radius: float | None
    success: bool
    stable: bool | None
    message: str


@deprecated_attributes
@dataclass(frozen=True, eq=False)
class ThresholdResult:
    """Outcome of :func:`find_threshold` (scipy-style: check ``success``, read ``message``).

    Field names follow the result vocabulary of ``docs/results.md``; the old names
    ``converged``, ``reason`` and ``n_evaluations`` are deprecated read-only aliases.

    Attributes
    ----------
    threshold : float or None
        Smallest stable ``u`` found: the upper end of the final bracket (``None`` when
        no bracket was found).
    bracket : tuple (lo, hi) or None
        Final bracket, ``lo`` unstable, ``hi`` stable.
    success : bool
        ``hi - lo <= rtol |hi| + atol`` (``status == 'converged'``).
    status : str
        ``'converged'``, ``'all stable'``, ``'all unstable'`` (no threshold in range),
        ``'max evaluations'`` or ``'failed'`` (consecutive failed points in the bracket).
    method : str
        ``'bisection'`` or ``'illinois'``.
    nfev : int
        Calls of ``evaluate``.
    evaluations : tuple of Evaluation
        All points in evaluation order.
    payload : Any
        Payload of the boundary stable point ``hi`` (``None`` without bracket).
    message : str
        Human-readable account of the outcome.
    non_monotone : bool
        A stable point lies below an unstable one among the evaluated points.
    non_monotone_values : tuple of (u_stable, u_unstable)
        Offending adjacent pairs (sorted in ``u``, failed points ignored).
    wall_s : float
        Wall time of the search [s].
    """

    threshold: float | None
    bracket: tuple[float, float] | None
    success: bool
    status: str
    method: str
    nfev: int
    evaluations: tuple[Evaluation, ...]
    payload: Any
    message: str
    non_monotone: bool
    non_monotone_values: tuple[tuple[float, float], ...]
    wall_s: float


class _Search:
    """Evaluation records, warm starts and bracket queries (internal)."""

    def __init__(
        self,
        evaluate: Callable[[float, Any], Outcome],
        warm_payload: Any,
        stability_tol: float,
        errors: tuple[type[Exception], ...],
    ) -> None:
        self.evaluate = evaluate
        self.warm_payload = warm_payload
        self.stability_tol = stability_tol
        self.errors = errors
        self.records: list[Evaluation] = []
        self.payloads: list[Any] = []

    def warm(self, u: float) -> Any:
        for want_stable in (True, False):
            cand = [
                i
                for i, r in enumerate(self.records)
                if r.success and (r.stable or not want_stable)
            ]
            if cand:
                return self.payloads[min(cand, key=lambda i: abs(self.records[i].u - u))]
        return self.warm_payload

    def run(self, u: float) -> Evaluation:
        try:
            out = self.evaluate(u, self.warm(u))
        except self.errors as err:
            out = Outcome(None, False, None, f"{type(err).__name__}: {err}")
        rho = out.spectral_radius
        if out.ok and (rho is None or not math.isfinite(float(rho))):
            out = Outcome(None, False, out.payload, f"non-finite spectral radius {rho}")
        if out.ok:
            rho = float(rho)
            rec = Evaluation(u, rho, True, rho <= 1.0 + self.stability_tol, "")
        else:
            rec = Evaluation(u, None, False, None, out.reason or "evaluation failed")
        self.records.append(rec)
        self.payloads.append(out.payload)
        return rec

    def g(self, rec: Evaluation) -> float:
        return rec.spectral_radius - 1.0 - self.stability_tol  # type: ignore[operator]

    def sorted_ok(self) -> list[int]:
        idx = [i for i, r in enumerate(self.records) if r.success]
        return sorted(idx, key=lambda i: self.records[i].u)

    def lowest_bracket(self) -> tuple[int, int] | None:
        """Indices of the lowest adjacent (unstable, stable) pair of successful points."""
        idx = self.sorted_ok()
        for a, b in itertools.pairwise(idx):
            if not self.records[a].stable and self.records[b].stable:
                return a, b
        return None

    def inversions(self) -> tuple[tuple[float, float], ...]:
        idx = self.sorted_ok()
        recs = self.records
        return tuple(
            (recs[a].u, recs[b].u)
            for a, b in itertools.pairwise(idx)
            if recs[a].stable and not recs[b].stable and recs[a].u < recs[b].u
        )


@dataclass(frozen=True)
class ThresholdOptions:
    """Settings of :func:`find_threshold` (validated on construction).

    Attributes
    ----------
    method : {'illinois', 'bisection'}
        Refinement: safeguarded Illinois regula falsi on ``rho - 1`` or dichotomy.
    rtol, atol : float
        Stop when ``hi - lo <= rtol |hi| + atol`` [units of u].
    factor : float
        Geometric expansion factor (> 1).
    u_min, u_max : float
        Search limits (``0 <= u_min < u_max``).
    max_expansions : int
        Expansion steps before reporting no threshold in range; the last one
        evaluates the limit itself (``u_min``, or a finite ``u_max``).
    max_evaluations : int
        Total budget of calls of ``evaluate``.
    max_failures : int
        Consecutive failed points tolerated inside the bracket.
    stability_tol : float
        Stable if ``spectral_radius <= 1 + stability_tol``.
    errors : tuple of exception types
        Exceptions of ``evaluate`` recorded as failed points.
    """

    method: str = "illinois"
    rtol: float = 1e-4
    atol: float = 0.0
    factor: float = 2.0
    u_min: float = 0.0
    u_max: float = math.inf
    max_expansions: int = 12
    max_evaluations: int = 100
    max_failures: int = 3
    stability_tol: float = 1e-6
    errors: tuple[type[Exception], ...] = EVALUATION_ERRORS

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if not self.factor > 1.0:
            raise ValueError("factor must be > 1")
        if not (0.0 <= self.u_min < self.u_max):
            raise ValueError("need 0 <= u_min < u_max")
        if not (self.rtol >= 0 and self.atol >= 0 and self.rtol + self.atol > 0):
            raise ValueError("need rtol, atol >= 0, not both zero")


_OPTION_NAMES = frozenset(f.name for f in dataclasses.fields(ThresholdOptions))


def _starts(u0: float | None, bracket: tuple[float, float] | None, opts: ThresholdOptions):
    """The first points to evaluate: both ends of ``bracket``, or ``u0``."""
    if bracket is not None:
        starts = [float(bracket[0]), float(bracket[1])]
        if not starts[0] < starts[1]:
            raise ValueError(f"bracket must satisfy lo < hi, got {bracket}")
    elif u0 is not None:
        starts = [float(u0)]
    else:
        raise ValueError("give u0 or bracket")
    if any(not (opts.u_min <= s <= opts.u_max) for s in starts):
        raise ValueError(
            f"start {starts} outside [u_min, u_max] = [{opts.u_min}, {opts.u_max}]"
        )
    return starts


@dataclass(frozen=True)
class _End:
    """How a phase of the search ended: ``status`` and ``message``, the bracket indices."""

    status: str
    pair: tuple[int, int] | None
    message: str


def _bracketing(search: _Search, opts: ThresholdOptions) -> tuple[int, int] | _End:
    """Phase 1: expand geometrically until the evaluated points bracket the threshold.

    Returns the indices ``(lo, hi)`` of the lowest (unstable, stable) pair, or how the
    search ended without one."""
    u_min, u_max, factor = opts.u_min, opts.u_max, opts.factor
    max_expansions = opts.max_expansions
    expansions = 0
    while (pair := search.lowest_bracket()) is None:
        if len(search.records) >= opts.max_evaluations:
            return _End("max evaluations", None, "evaluation budget spent while bracketing")
        idx = search.sorted_ok()
        recs = search.records
        if idx and recs[idx[0]].stable:
            lowest = recs[idx[0]].u
            if lowest <= u_min:
                return _End("all stable", None, f"stable down to u_min={u_min:.6g}")
            base = min(r.u for r in recs if not r.success or r.u <= lowest)
            if base <= u_min:
                return _End("all stable", None, f"stable down to u={lowest:.6g}, failed below it")
            trial = u_min if expansions == max_expansions - 1 else max(base / factor, u_min)
            direction = "down"
        else:
            top_rec = max(recs, key=lambda r: r.u)
            ok_recs = [r for r in recs if r.success]
            top_ok = max(ok_recs, key=lambda r: r.u) if ok_recs else None
            ceiling = min(
                (r.u for r in recs if not r.success and (top_ok is None or r.u > top_ok.u)),
                default=None,
            )
            if ceiling is not None and top_ok is not None:
                # points fail above the highest unstable one (e.g. the orbit touches the
                # bearing): look for the stable band below the failures, not beyond them
                if ceiling - top_ok.u <= opts.rtol * ceiling + opts.atol:
                    return _End(
                        "failed",
                        None,
                        f"no stable point below u={ceiling:.6g}, "
                        f"where the evaluations fail: unstable up to {top_ok.u:.6g}",
                    )
                search.run(
                    math.sqrt(top_ok.u * ceiling) if top_ok.u > 0 else 0.5 * (top_ok.u + ceiling)
                )
                expansions += 1
                if expansions > max_expansions + 60:
                    return _End("failed", None, "no bracket below the failing points")
                continue
            if top_rec.u >= u_max:
                if not top_rec.success:
                    return _End(
                        "failed", None, f"no stable point: evaluations failed up to u={u_max:.6g}"
                    )
                return _End("all unstable", None, f"unstable up to u_max={u_max:.6g}")
            if top_rec.u <= 0.0:
                raise ValueError("expansion upwards needs a positive start")
            last = expansions == max_expansions - 1 and math.isfinite(u_max)
            trial = u_max if last else min(top_rec.u * factor, u_max)
            direction = "up"
        if expansions >= max_expansions:
            status = "all stable" if direction == "down" else "all unstable"
            failed_top = direction == "up" and not max(recs, key=lambda r: r.u).success
            status = "failed" if failed_top else status
            why = f"no bracket after {max_expansions} expansions"
            failures = [r for r in recs if not r.success]
            if failures:
                last = failures[-1]
                share = "every" if len(failures) == len(recs) else f"{len(failures)} of the"
                why += (
                    f"; {share} {len(recs)} evaluations failed, the last at "
                    f"u={last.u:.6g}: {last.message}"
                )
            return _End(status, None, why)
        search.run(trial)
        expansions += 1
    return pair


def _refinement(search: _Search, pair: tuple[int, int], opts: ThresholdOptions) -> _End:
    """Phase 2: narrow the bracket ``pair`` (indices of lo unstable, hi stable) to tolerance."""
    method = opts.method
    lo_i, hi_i = pair
    recs = search.records
    f_lo, f_hi = search.g(recs[lo_i]), search.g(recs[hi_i])
    side = 0
    widths = [recs[hi_i].u - recs[lo_i].u]
    bisect_next = method == "bisection"
    failed: list[float] = []
    n_fail = 0
    while True:
        lo, hi = recs[lo_i].u, recs[hi_i].u
        tol_u = opts.rtol * abs(hi) + opts.atol
        if hi - lo <= tol_u:
            why = f"threshold in [{lo:.10g}, {hi:.10g}] ({method})"
            return _End("converged", (lo_i, hi_i), why)
        if len(recs) >= opts.max_evaluations:
            return _End(
                "max evaluations",
                (lo_i, hi_i),
                f"budget of {opts.max_evaluations} evaluations spent",
            )
        trial = _trial(lo, hi, f_lo, f_hi, tol_u, failed, bisect_next)
        rec = search.run(trial)
        if not rec.success:
            failed.append(trial)
            n_fail += 1
            if n_fail >= opts.max_failures:
                return _End(
                    "failed",
                    (lo_i, hi_i),
                    f"{n_fail} consecutive failed points in the bracket, last at "
                    f"u={trial:.10g}: {rec.message}",
                )
            continue
        n_fail = 0
        new = len(recs) - 1
        g_new = search.g(rec)
        if rec.stable:
            hi_i, f_hi = new, g_new
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo_i, f_lo = new, g_new
            if side == -1:
                f_hi *= 0.5
            side = -1
        widths.append(recs[hi_i].u - recs[lo_i].u)
        if method == "illinois":
            bisect_next = len(widths) >= 4 and widths[-1] > 0.5 * widths[-4]


def _trial(
    lo: float,
    hi: float,
    f_lo: float,
    f_hi: float,
    tol_u: float,
    failed: list[float],
    bisect: bool,
) -> float:
    """The next point in ``(lo, hi)``: the midpoint of the largest gap between the ends and
    the failed points inside, the midpoint when ``bisect``, else the (Illinois) secant point."""
    inside = sorted(f for f in failed if lo < f < hi)
    if inside or bisect:
        knots = [lo, *inside, hi]
        gaps = np.diff(knots)
        k = int(np.argmax(gaps))
        return 0.5 * (knots[k] + knots[k + 1])
    # f_lo > 0 >= f_hi: the secant point lies in [lo, hi] up to round-off; keep
    # it tol/2 inside (a root hit exactly at hi is then closed from below)
    trial = hi - f_hi * (hi - lo) / (f_hi - f_lo)
    if not math.isfinite(trial):
        trial = 0.5 * (lo + hi)
    half = 0.5 * tol_u
    return min(max(trial, lo + half), hi - half)


def find_threshold(
    evaluate: Callable[[float, Any], Outcome],
    u0: float | None = None,
    *,
    bracket: tuple[float, float] | None = None,
    warm_payload: Any = None,
    options: ThresholdOptions | None = None,
    **settings: Any,
) -> ThresholdResult:
    """Smallest ``u`` with a stable solution, assuming unstable below and stable above.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(u, warm_payload) -> Outcome``; exceptions in ``options.errors`` are
        recorded as failed points.
    u0 : float, optional
        Initial guess (``> 0`` when an expansion is needed); give ``u0`` or ``bracket``.
    bracket : (float, float), optional
        Initial interval ``lo < hi`` (e.g. the threshold at the neighbouring speed
        widened); both ends are evaluated, then expanded if they do not bracket.
    warm_payload : Any
        Passed to the first evaluation (and whenever no successful point exists yet).
    options : ThresholdOptions, optional
        Method, tolerances, limits and budgets (default ``ThresholdOptions()``).
    **settings
        Any field of :class:`ThresholdOptions` (``method='bisection'``, ``rtol=1e-3``,
        ...), replacing the one of ``options``.

    Returns
    -------
    ThresholdResult
        Never raises for unstable/stable/failed points; invalid arguments raise
        ``ValueError`` (an unknown setting ``TypeError``).
    """
    unknown = sorted(set(settings) - _OPTION_NAMES)
    if unknown:
        raise TypeError(f"unknown threshold option(s) {unknown}; see ThresholdOptions")
    opts = options if options is not None else ThresholdOptions()
    opts = dataclasses.replace(opts, **settings) if settings else opts
    started = time.perf_counter()
    starts = _starts(u0, bracket, opts)
    search = _Search(evaluate, warm_payload, opts.stability_tol, opts.errors)
    for s in starts:
        search.run(s)
    end = _bracketing(search, opts)
    if not isinstance(end, _End):
        end = _refinement(search, end, opts)
    return _result(search, end, opts.method, started)


def _result(search: _Search, end: _End, method: str, started: float) -> ThresholdResult:
    inv = search.inversions()
    recs = search.records
    pair = end.pair
    br = None if pair is None else (recs[pair[0]].u, recs[pair[1]].u)
    message = end.message
    if inv:
        message += f"; non-monotone stability: stable below unstable at {list(inv)}"
    return ThresholdResult(
        threshold=None if br is None else br[1],
        bracket=br,
        success=end.status == "converged",
        status=end.status,
        method=method,
        nfev=len(recs),
        evaluations=tuple(recs),
        payload=None if pair is None else search.payloads[pair[1]],
        message=message,
        non_monotone=bool(inv),
        non_monotone_values=inv,
        wall_s=time.perf_counter() - started,
    )
