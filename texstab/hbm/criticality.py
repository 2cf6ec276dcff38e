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
