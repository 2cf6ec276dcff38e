"""Linear complementarity solvers for the Reynolds (Swift-Stieber) cavitation condition.

Problem: find ``p`` with ``w = H p - f``, ``p >= 0``, ``w >= 0``, ``p . w = 0``.

* :func:`active_set_lcp` — primal-dual active set method (equivalently semismooth Newton
  on ``min(p, w / d) = 0`` with the Jacobi scaling ``d = diag(H)``). Each iteration is one
  linear solve restricted to the current pressurised set; for an M-matrix ``H`` it
  terminates in finitely many steps, and from a nearby warm start usually in one or two.
  The operator is only accessed through callbacks, so the banded storage is kept.
* :func:`psor_lcp` — projected successive over-relaxation on a dense matrix; slow, simple,
  used only as an independent reference in the tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class LcpResult(NamedTuple):
    """Outcome of ``S`` LCP solves, arrays with a leading sample axis.

    Attributes
    ----------
    p, w:
        Solutions (``p >= 0``) and complementary slacks ``w = H p - f``, shape (S, n).
    active:
        Boolean (S, n), true where the node is pressurised (``w = 0`` imposed).
    iterations:
        Linear solves per sample, (S,).
    converged:
        Whether complementarity holds to the tolerance, (S,).
    violation:
        Complementarity violation relative to ``max p`` of each sample, (S,) (0 where
        converged).
    """

    p: NDArray[np.float64]
    w: NDArray[np.float64]
    active: NDArray[np.bool_]
    iterations: NDArray[np.intp]
    converged: NDArray[np.bool_]
    violation: NDArray[np.float64]


def active_set_lcp(
    solve_active: Callable[[NDArray[np.intp], NDArray[np.bool_]], NDArray[np.float64]],
    slack: Callable[[NDArray[np.intp], NDArray[np.float64]], NDArray[np.float64]],
    scale: NDArray[np.float64],
    active0: NDArray[np.bool_],
    max_iter: int = 50,
    tol: float = 1e-10,
) -> LcpResult:
    """Primal-dual active set solution of ``S`` independent LCPs in lock step.

    All samples iterate together from their own starting sets; a sample whose set did
    not change leaves the iteration.

    Parameters
    ----------
    solve_active:
        ``solve_active(rows, A) -> p``: for the samples ``rows`` (k,) and their sets
        ``A`` (k, n), ``p`` (k, n) with ``p = 0`` off ``A`` and ``(H p - f)_A = 0``.
    slack:
        ``slack(rows, p) -> H p - f`` (k, n) for the samples ``rows``.
    scale:
        Positive (S, n) (the diagonal of ``H``) used to compare ``p`` and ``w``.
    active0:
        Initial guesses of the pressurised sets (S, n) (warm start).
    max_iter:
        Maximum number of linear solves per sample.
    tol:
        Relative tolerance on the complementarity violation, in units of ``max(p)``.
    """
    if max_iter < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")
    active = np.array(active0, dtype=bool, copy=True)
    s = active.shape[0]
    iterations = np.zeros(s, dtype=np.intp)
    converged = np.zeros(s, dtype=bool)
    violation = np.zeros(s)
    todo = np.arange(s)
    p = w = np.empty((0, 0))  # the first iteration covers every sample and sets them
    for it in range(max_iter):
        full = todo.size == s
        at = active if full else active[todo]
        pt = solve_active(todo, at)
        wt = slack(todo, pt)
        if it == 0:
            p, w = pt, wt
        else:
            p[todo] = pt
            w[todo] = wt
        if full:
            iterations += 1
        else:
            iterations[todo] += 1
        # complementarity violations: p < 0 on the pressurised set, w / d < 0 off it
        st = np.where(at, pt, wt / (scale if full else scale[todo]))
        thr = pt.max(axis=1)
        np.maximum(thr, _TINY, out=thr)
        thr *= -tol
        bad = st < thr[:, None]
        changed = bad.any(axis=1)
        if not changed.any():
            converged[todo] = True
            todo = todo[:0]
            break
        violation[todo] = np.where(changed, st.min(axis=1) / thr, 0.0) * tol
        active[todo] = at ^ bad  # a violated node switches sides
        converged[todo[~changed]] = True
        todo = todo[changed]
    violation[converged] = 0.0
    np.maximum(p, 0.0, out=p)
    p *= active
    return LcpResult(p, w, active, iterations, converged, violation)


_TINY = np.finfo(float).tiny


def psor_lcp(
    h: NDArray[np.float64],
    f: NDArray[np.float64],
    omega: float = 1.5,
    tol: float = 1e-13,
    max_iter: int = 200_000,
) -> NDArray[np.float64]:
    """Reference projected SOR for a dense SPD matrix ``h`` (n, n) and ``f`` (n,).

    Returns ``p`` (n,); raises ``RuntimeError`` if the sweep change does not fall below
    ``tol * max(|p|)`` in ``max_iter`` sweeps.
    """
    h = np.asarray(h, dtype=float)
    f = np.asarray(f, dtype=float)
    n = f.size
    p = np.zeros(n)
    d = np.diag(h).copy()
    for _ in range(max_iter):
        change = 0.0
        for i in range(n):
            r = f[i] - h[i] @ p
            new = max(0.0, p[i] + omega * r / d[i])
            change = max(change, abs(new - p[i]))
            p[i] = new
        if change <= tol * max(float(np.max(np.abs(p))), 1e-300):
            return p
    raise RuntimeError("PSOR did not converge")
