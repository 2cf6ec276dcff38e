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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class LcpResult:
    """Outcome of an LCP solve.

    Attributes
    ----------
    p, w:
        Solution and complementary slack, arrays of the problem's shape.
    active:
        Boolean array, true where the node is pressurised (``w = 0`` imposed).
    iterations:
        Number of linear solves performed.
    converged:
        Whether complementarity holds to the tolerance.
    message:
        Human-readable status.
    state:
        Opaque data returned by the last restricted solve (e.g. its factorisation).
    """

    p: NDArray[np.float64]
    w: NDArray[np.float64]
    active: NDArray[np.bool_]
    iterations: int
    converged: bool
    message: str
    state: Any = None


def active_set_lcp(
    solve_active: Callable[[NDArray[np.bool_]], tuple[NDArray[np.float64], Any]],
    slack: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    scale: NDArray[np.float64],
    active0: NDArray[np.bool_],
    max_iter: int = 50,
    tol: float = 1e-10,
) -> LcpResult:
    """Primal-dual active set solution of the LCP.

    Parameters
    ----------
    solve_active:
        ``solve_active(A) -> (p, state)`` returns ``p`` with ``p = 0`` off ``A`` and
        ``(H p - f)_A = 0``.
    slack:
        ``slack(p) -> H p - f``.
    scale:
        Positive array (the diagonal of ``H``) used to compare ``p`` and ``w``.
    active0:
        Initial guess of the pressurised set (warm start).
    max_iter:
        Maximum number of linear solves.
    tol:
        Relative tolerance on the complementarity violation, in units of ``max(p)``.
    """
    active = np.array(active0, dtype=bool, copy=True)
    scale_p = 0.0
    p = w = np.zeros(active.shape)
    state = None
    for it in range(1, max_iter + 1):
        p, state = solve_active(active)
        w = slack(p)
        wd = w / scale
        scale_p = max(float(np.max(p, initial=0.0)), np.finfo(float).tiny)
        thr = tol * scale_p
        leave = active & (p < -thr)
        join = ~active & (wd < -thr)
        if not (leave.any() or join.any()):
            p = np.where(active, np.maximum(p, 0.0), 0.0)
            return LcpResult(p, w, active, it, True, f"converged in {it} solve(s)", state)
        active = (active & ~leave) | join
    viol = max(float(np.max(-p, initial=0.0)), float(np.max(np.where(active, 0.0, -wd))))
    return LcpResult(
        p,
        w,
        active,
        max_iter,
        False,
        f"active-set LCP not converged after {max_iter} solves "
        f"(complementarity violation {viol:.3g} relative to max p {scale_p:.3g})",
        state,
    )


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
