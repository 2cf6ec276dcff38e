"""What one study task computes, as a picklable function of its :class:`Task`.

Each task carries a validated :class:`~texstab.config.Config` (the study's
variant: texture, grid values) and its parameters in ``payload``; the function
builds the rotor-bearing system in the worker, solves, and returns a
:class:`~texstab.store.PointRecord` with everything the store keeps.  Failures
are records with a reason, never exceptions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from texstab.config import Config
from texstab.store import PointRecord
from texstab.studies.dispatch import Task
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import OperatingPoint, solve_operating_point
from texstab.system.threshold import ThresholdJob, threshold_search

#: Re-exported: the rotor-level search lives in :mod:`texstab.system.threshold`.
__all__ = [
    "DEFAULT_BRACKET",
    "OperatingPointJob",
    "ThresholdJob",
    "operating_point_record",
    "point_arrays",
    "point_scalars",
    "point_strings",
    "threshold_record",
    "threshold_search",
]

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
    flat = op.amplitudes.flat() if op.amplitudes is not None else {}
    out = {f"{prefix}{k}": float(v) for k, v in flat.items()}
    out[f"{prefix}iterations"] = float(op.nit)  # the stored key keeps its name
    out[f"{prefix}n_film_solves"] = float(op.n_film_solves)
    if op.success and op.stable is not None:
        out[f"{prefix}spectral_radius"] = float(op.spectral_radius)
    return out


def point_strings(op: OperatingPoint, prefix: str = "") -> dict[str, str]:
    return {
        f"{prefix}stable": {True: "stable", False: "unstable", None: "unknown"}[op.stable],
        f"{prefix}critical_type": op.bifurcation or "",  # the stored key keeps its name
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
    if not op.success:
        return PointRecord(
            key=task.key,
            index=task.index,
            params=dict(task.params),
            status="failed",
            reason=op.message,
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
        "evaluated_ok": np.array([e.success for e in result.evaluations]),
    }
    scalars = {"speed_rad_s": job.speed, "n_solves": float(result.nfev)}
    strings = {
        "search_status": result.status,
        "method": job.method,
        "non_monotone": "yes" if result.non_monotone else "no",
    }
    params = dict(task.params)
    if not result.success or result.threshold is None:
        return PointRecord(
            key=task.key,
            index=task.index,
            params=params,
            status="failed",
            reason=f"no threshold: {result.status}: {result.message}",
            scalars=scalars,
            strings=strings,
            arrays=arrays,
        )
    lo, hi = result.bracket
    boundary, below = solved[hi], solved[lo]
    scalars |= {"threshold_kg_m": hi, "lower_bound_kg_m": lo}
    scalars |= point_scalars(boundary, "boundary_")
    if below.success and below.stable is False:
        scalars["below_spectral_radius"] = float(below.spectral_radius)
    strings["bifurcation"] = below.bifurcation or ""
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
