"""The minimum unbalance for a stable orbit at one speed (the paper's Fig. 5 search).

:func:`threshold_search` runs the generic search :func:`texstab.hbm.threshold.find_threshold`
on the rotor-bearing system: each trial unbalance is an operating point
(:func:`~texstab.system.operating_point.solve_operating_point`: harmonic balance and
Floquet multipliers), warm-started from the orbit interpolated linearly in the
unbalance between the two nearest points already solved (:func:`predicted_orbit`), else
(fewer than two, or Newton failed from it) from the nearest stable orbit; a poor warm
start is retried from the centred journals. Unstable below the threshold,
stable above it (the paper's dichotomy); the result says where, how it ended and
every point evaluated.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from texstab.config import Config
from texstab.hbm.threshold import Outcome, ThresholdResult, find_threshold
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import OperatingPoint, solve_operating_point


@dataclass(frozen=True)
class ThresholdJob:
    """Minimum unbalance for a stable orbit of ``config`` at ``speed``.

    ``bracket`` (kg m) starts the search (expanded if needed); ``warm`` are the
    bearing-DOF harmonics of a neighbouring boundary orbit to start Newton from.
    """

    config: Config
    speed: float
    bracket: tuple[float, float]
    tolerance: float
    method: str
    warm: np.ndarray | None = None


def threshold_search(job: ThresholdJob) -> tuple[ThresholdResult, dict[float, OperatingPoint]]:
    """Run the search; also return every operating point evaluated (by unbalance).

    ``job.method`` is ``'illinois'`` (regula falsi on ``rho - 1``) or ``'dichotomy'``
    (bisection); ``job.tolerance`` the relative width of the final bracket. The
    :class:`~texstab.hbm.threshold.ThresholdResult` has ``success``, ``status``,
    ``message``, ``threshold`` (kg m), ``bracket`` and every evaluation; the dict maps
    each unbalance tried (kg m) to its :class:`OperatingPoint`.
    """
    system = RotorBearingSystem.from_config(job.config)
    solved: dict[float, OperatingPoint] = {}
    # one film-force object for every point: its films start each point from the last
    # one's active sets (mass-conserving films: from its periodic films)
    shared = system.forces(job.speed)

    def evaluate(u: float, warm: Any) -> Outcome:
        op = None
        for start in (predicted_orbit(solved, u, system.nl_dofs), warm):
            if start is not None:
                op = solve_operating_point(system, job.speed, u, initial=start, forces=shared)
                if op.success:
                    break
        if op is None:  # nothing solved yet to start from
            op = solve_operating_point(system, job.speed, u, forces=shared)
        elif not op.success:  # poor warm starts: retry from the centre
            op = solve_operating_point(system, job.speed, u)
        solved[u] = op
        if not op.success:
            return Outcome(spectral_radius=None, ok=False, reason=op.message)
        return Outcome(
            spectral_radius=op.spectral_radius, ok=True, payload=op.harmonics[:, system.nl_dofs]
        )

    method = {"dichotomy": "bisection", "illinois": "illinois"}[job.method]
    result = find_threshold(
        evaluate,
        bracket=job.bracket,
        warm_payload=job.warm,
        method=method,
        rtol=job.tolerance,
        stability_tol=job.config.solver.stability_tolerance,
    )
    return result, solved


def predicted_orbit(
    solved: dict[float, OperatingPoint], u: float, nl_dofs: np.ndarray
) -> np.ndarray | None:
    """Bearing-DOF harmonics (2Nh+1, 4 nb) at unbalance ``u`` interpolated (or
    extrapolated) linearly in the unbalance from the two converged points of ``solved``
    nearest to it (error second order in their distances, where a copy of the nearest is
    first order); ``None`` when fewer than two have converged."""
    ok = sorted((v for v in solved if solved[v].success), key=lambda v: abs(v - u))
    if len(ok) < 2:
        return None
    a, b = ok[0], ok[1]
    xa = solved[a].harmonics[:, nl_dofs]
    xb = solved[b].harmonics[:, nl_dofs]
    return xa + (u - a) / (b - a) * (xb - xa)
