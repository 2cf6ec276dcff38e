"""Continuation studies: the tasks and the stored record of a branch per texture.

For each texture of the study, the orbit is continued in speed, unbalance or
texture amplitude by :func:`texstab.system.continuation.continue_orbit` (the
rotor-level continuation, a library function; re-exported here with
``BranchJob`` and ``period_doublings``) and stored with its located
bifurcations and, at each flip, the period-doubled branch (paper Fig. 4).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from texstab.config import Config
from texstab.hbm.branch_switch import PeriodDoubling
from texstab.store import PointRecord, point_key
from texstab.studies.dispatch import Task
from texstab.system.continuation import (
    BranchJob,
    _OrbitModel,
    continue_orbit,
    orbit_radii,
    period_doublings,
)
from texstab.system.model import RotorBearingSystem

#: The former private name (kept importable for code written against it).
_orbit = orbit_radii

#: Re-exported: the rotor-level continuation lives in :mod:`texstab.system.continuation`.
__all__ = [
    "BranchJob",
    "_OrbitModel",
    "_orbit",
    "branch_record",
    "branch_tasks",
    "continue_orbit",
    "orbit_radii",
    "period_doublings",
]


def branch_tasks(cfg: Config) -> list[Task]:
    from texstab.studies.runner import texture_variants

    study = cfg.study
    assert study is not None and study.parameter is not None
    span = abs(study.stop - study.start)
    speed = study.speed if study.speed is not None else cfg.speed
    if study.parameter != "speed" and speed is None:
        raise ValueError("a continuation in unbalance or texture amplitude needs a speed")
    tasks = []
    for index, (label, vcfg) in enumerate(texture_variants(cfg)):
        job = BranchJob(
            config=dataclasses.replace(vcfg, study=None),
            parameter=study.parameter,
            start=study.start,
            stop=study.stop,
            step=study.step or span / 50,
            max_step=study.max_step or span / 10,
            max_points=study.max_points,
            speed=float(speed if speed is not None else study.start),
            unbalance=study.unbalance,
            period_doubling=study.period_doubling,
        )
        params = {"texture": label}
        tasks.append(Task(key=point_key(params), index=index, params=params, payload=job))
    return tasks


def _doubling_data(j: int, pd: PeriodDoubling, nh: int, clear: np.ndarray):
    """Arrays, strings and scalars of the ``j``-th period-doubled branch."""
    d = pd.branch
    harm = d.X.reshape(d.n_points, 2 * (2 * nh) + 1, -1)
    orbit = orbit_radii(harm, clear, 256)  # the same sampling in time: twice the period
    pre = f"doubled_{j}_"
    arrays = {
        pre + "parameter": d.p,
        pre + "harmonics": d.X,
        pre + "orbit": orbit,
        pre + "orbit_max": orbit.max(axis=1),
        pre + "bifurcation_parameter": np.array([b.p for b in d.bifurcations], dtype=float),
    }
    if d.stable is not None:
        arrays |= {
            pre + "stable": np.asarray(d.stable, dtype=bool),
            pre + "spectral_radius": np.asarray(d.spectral_radius, dtype=float),
        }
    strings = {
        pre + "reason": d.message,
        pre + "bifurcation_kinds": ",".join(b.kind for b in d.bifurcations),
        pre + "criticality": pd.criticality,
    }
    scalars = {
        pre + "flip_parameter": pd.flip.p,
        pre + "direction": pd.direction,
        pre + "unstable_side": pd.unstable_side,
        pre + "singular_ratio": pd.singular_ratio,
    }
    if pd.doubled_stable is not None:
        strings[pre + "stable_at_departure"] = str(pd.doubled_stable)
    if pd.primary_stable_side is not None:
        strings[pre + "primary_stable_side"] = str(pd.primary_stable_side)
    return arrays, strings, scalars


def branch_record(task: Task) -> PointRecord:
    """The primary branch and, at each flip, the period-doubled branch and the criticality.

    Doubled branch ``j`` (in flip order): arrays ``doubled_{j}_parameter``,
    ``_harmonics`` (base Omega/2, 2 Nh harmonics), ``_orbit``, ``_orbit_max``,
    ``_stable``, ``_spectral_radius``, ``_bifurcation_parameter``; strings
    ``_criticality`` (supercritical / subcritical / undetermined), ``_reason``,
    ``_bifurcation_kinds``, ``_stable_at_departure``, ``_primary_stable_side``
    (False: the flip happens on an already unstable orbit); scalars ``_flip_parameter``,
    ``_direction`` and ``_unstable_side`` (sides of the flip in the parameter),
    ``_singular_ratio``. ``flip_criticality`` lists the criticalities; a doubled
    branch that could not be started is listed there as ``failed: <reason>``.
    """
    job: BranchJob = task.payload
    branch = continue_orbit(job)
    system = RotorBearingSystem.from_config(job.config)
    nh = job.config.solver.harmonics
    harm = branch.X.reshape(branch.n_points, 2 * nh + 1, -1)
    clear = np.array([f.clearance for f in system.films])
    orbit = orbit_radii(harm, clear)
    arrays = {
        "parameter": branch.p,
        "harmonics": branch.X,
        "arclength": branch.arclength,
        "dp_ds": branch.dp_ds,
        "orbit": orbit,
        "orbit_max": orbit.max(axis=1),
    }
    if branch.stable is not None:
        arrays |= {
            "stable": np.asarray(branch.stable, dtype=bool),
            "spectral_radius": np.asarray(branch.spectral_radius, dtype=float),
            "multipliers": np.asarray(branch.multipliers, dtype=complex),
        }
    bif = branch.bifurcations
    arrays["bifurcation_parameter"] = np.array([b.p for b in bif], dtype=float)
    if bif:
        arrays["bifurcation_multipliers"] = np.array([b.multipliers for b in bif], dtype=complex)
    strings = {
        "parameter": job.parameter,
        "reason": branch.message,  # the stored keys keep their names
        "bifurcation_kinds": ",".join(b.kind for b in bif),
        "fold_parameters": ",".join(repr(f.p) for f in branch.folds),
    }
    scalars = {
        "n_points": float(branch.n_points),
        "n_evaluations": float(branch.nfev),
        "speed_rad_s": job.speed,
    }
    if job.period_doubling and any(b.kind == "flip" for b in bif):
        kinds = []
        for j, flip in enumerate(b for b in bif if b.kind == "flip"):
            try:
                pd = period_doublings(job, branch, [flip])[0]
            except ValueError as err:
                kinds.append(f"failed: {err}")
                continue
            a, st, sc = _doubling_data(j, pd, nh, clear)
            arrays |= a
            strings |= st
            scalars |= sc
            kinds.append(pd.criticality)
        strings["flip_criticality"] = ",".join(kinds)
        scalars["n_doubled"] = float(len(kinds))
    status = "ok" if branch.success else "failed"
    return PointRecord(
        key=task.key,
        index=task.index,
        params=dict(task.params),
        status=status,
        reason="" if branch.success else f"branch ended early: {branch.message}",
        scalars=scalars,
        strings=strings,
        arrays=arrays,
    )
