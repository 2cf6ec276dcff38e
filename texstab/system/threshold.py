"""The minimum unbalance for a stable orbit at one speed (the paper's Fig. 5 search).

:func:`threshold_search` runs the generic search :func:`texstab.hbm.threshold.find_threshold`
on the rotor-bearing system: each trial unbalance is an operating point
(:func:`~texstab.system.operating_point.solve_operating_point`: harmonic balance and
Floquet multipliers), warm-started from the nearest stable orbit already found (a
poor warm start is retried from the centred journals). Unstable below the threshold,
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
    # mass-conserving films start each point from the last one's periodic films
    shared = system.forces(job.speed) if "jfo" in system.cavitation else None

    def evaluate(u: float, warm: Any) -> Outcome:
        op = solve_operating_point(system, job.speed, u, initial=warm, forces=shared)
        if not op.success and warm is not None:  # a poor warm start: retry from the centre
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
