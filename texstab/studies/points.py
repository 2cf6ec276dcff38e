"""What one study task computes, as a picklable function of its :class:`Task`.

Each task carries a validated :class:`~texstab.config.Config` (the study's
variant: texture, grid values) and its parameters in ``payload``; the function
builds the rotor-bearing system in the worker, solves, and returns a
:class:`~texstab.store.PointRecord` with everything the store keeps.  Failures
are records with a reason, never exceptions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from texstab.config import Config
from texstab.hbm.threshold import Outcome, ThresholdResult, find_threshold
from texstab.store import PointRecord
from texstab.studies.dispatch import Task
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import OperatingPoint, solve_operating_point

#: Default first bracket of a threshold search (kg m): 0.1 to 2 g mm.
DEFAULT_BRACKET = (1.0e-7, 2.0e-6)


def point_arrays(op: OperatingPoint, prefix: str = "") -> dict[str, np.ndarray]:
    """Arrays of an operating point for the store (harmonics of all DOFs, multipliers)."""
    out = {f"{prefix}residual_norms": np.asarray(op.residual_norms, dtype=float)}
    if op.harmonics.size:
        out[f"{prefix}harmonics"] = np.asarray(op.harmonics, dtype=float)
    if op.multipliers.size:
        out[f"{prefix}multipliers"] = np.asarray(op.multipliers, dtype=complex)
    return out


def point_scalars(op: OperatingPoint, prefix: str = "") -> dict[str, float]:
    """Scalars of an operating point: amplitudes, spectral radius, cost (no NaN)."""
    out = {f"{prefix}{k}": float(v) for k, v in op.amplitudes.items()}
    out[f"{prefix}iterations"] = float(op.iterations)
    out[f"{prefix}n_film_solves"] = float(op.n_film_solves)
    if op.ok and op.stable is not None:
        out[f"{prefix}spectral_radius"] = float(op.spectral_radius)
    return out


def point_strings(op: OperatingPoint, prefix: str = "") -> dict[str, str]:
    return {
        f"{prefix}stable": {True: "stable", False: "unstable", None: "unknown"}[op.stable],
        f"{prefix}critical_type": op.critical_type or "",
    }


@dataclass(frozen=True)
class OperatingPointJob:
    """Solve one operating point of ``config`` (its speed and first unbalance)."""

    config: Config
    speed: float
    unbalance: float | None


def operating_point_record(task: Task) -> PointRecord:
    job: OperatingPointJob = task.payload
    system = RotorBearingSystem.from_config(job.config)
    op = solve_operating_point(system, job.speed, job.unbalance)
    scalars = point_scalars(op) | {"speed_rad_s": job.speed}
    if job.unbalance is not None:
        scalars["unbalance_kg_m"] = job.unbalance
    if not op.ok:
        return PointRecord(
            key=task.key,
            index=task.index,
            params=dict(task.params),
            status="failed",
            reason=op.failure,
            scalars=scalars,
            arrays=point_arrays(op),
            wall_s=op.wall_s,
        )
    return PointRecord(
        key=task.key,
        index=task.index,
        params=dict(task.params),
        scalars=scalars,
        strings=point_strings(op),
        arrays=point_arrays(op),
        wall_s=op.wall_s,
    )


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
    """Run the search; also return every operating point evaluated (by unbalance)."""
    system = RotorBearingSystem.from_config(job.config)
    solved: dict[float, OperatingPoint] = {}
    # mass-conserving films start each point from the last one's periodic films
    shared = system.forces(job.speed) if "jfo" in system.cavitation else None

    def evaluate(u: float, warm: Any) -> Outcome:
        op = solve_operating_point(system, job.speed, u, initial=warm, forces=shared)
        if not op.ok and warm is not None:  # a poor warm start: retry from the centred journal
            op = solve_operating_point(system, job.speed, u)
        solved[u] = op
        if not op.ok:
            return Outcome(spectral_radius=None, ok=False, reason=op.failure)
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


def threshold_record(task: Task) -> PointRecord:
    job: ThresholdJob = task.payload
    result, solved = threshold_search(job)
    u = np.array([e.u for e in result.evaluations])
    rho = np.array(
        [e.spectral_radius if e.spectral_radius is not None else -1.0 for e in result.evaluations]
    )
    arrays = {
        "evaluated_unbalance": u,
        "evaluated_spectral_radius": rho,
        "evaluated_ok": np.array([e.ok for e in result.evaluations]),
    }
    scalars = {"speed_rad_s": job.speed, "n_solves": float(result.n_evaluations)}
    strings = {
        "search_status": result.status,
        "method": job.method,
        "non_monotone": "yes" if result.non_monotone else "no",
    }
    params = dict(task.params)
    if not result.converged or result.threshold is None:
        return PointRecord(
            key=task.key,
            index=task.index,
            params=params,
            status="failed",
            reason=f"no threshold: {result.status}: {result.reason}",
            scalars=scalars,
            strings=strings,
            arrays=arrays,
        )
    lo, hi = result.bracket
    boundary, below = solved[hi], solved[lo]
    scalars |= {"threshold_kg_m": hi, "lower_bound_kg_m": lo}
    scalars |= point_scalars(boundary, "boundary_")
    if below.ok and below.stable is False:
        scalars["below_spectral_radius"] = float(below.spectral_radius)
    strings["bifurcation"] = below.critical_type or ""
    arrays |= point_arrays(boundary, "boundary_")
    if below.multipliers.size:
        arrays["below_multipliers"] = np.asarray(below.multipliers, dtype=complex)
    return PointRecord(
        key=task.key,
        index=task.index,
        params=params,
        scalars=scalars,
        strings=strings,
        arrays=arrays,
    )
