"""Motion-map studies: the settled motion from time integration over a (speed, unbalance) grid.

One task per (texture, speed, unbalance) (keys ``speed=...|texture=...|unbalance=...``),
all independent, run in parallel into the study's store and resumable like a grid
(:mod:`texstab.studies.runner`).  Each point integrates the rotor from its
harmonic-balance orbit plus a small offset for ``revolutions`` revolutions and
classifies the last ``keep`` (:func:`texstab.system.settled.settled_motion`).
Stored per point: strings ``motion`` (``periodic``, ``period-<k>``,
``quasi-periodic``, ``unclassified``, ``contact``), ``start``, ``contact``
(``yes``/``no``), ``failure``; scalars ``speed_rad_s``, ``unbalance_kg_m``,
``period``, ``ecc_max``, ``h_min``, ``orbit_max``, ``whirl_ratio``,
``section_size``, ``revolutions``; array ``section`` (keep + 1, 2 nb): the journal
Poincare points / C.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from texstab.config import Config
from texstab.store import PointRecord, point_key
from texstab.studies.dispatch import Task
from texstab.system.model import RotorBearingSystem
from texstab.system.settled import settled_motion


@dataclass(frozen=True)
class MotionJob:
    """Integrate ``config`` at ``speed`` (rad/s) and ``unbalance`` (kg m)."""

    config: Config
    speed: float
    unbalance: float
    revolutions: int
    keep: int
    steps_per_revolution: int
    perturbation: float


def motion_tasks(cfg: Config) -> list[Task]:
    """One task per texture, speed and unbalance of the study."""
    from texstab.studies.runner import texture_variants

    study = cfg.study
    assert study is not None and study.speeds is not None and study.unbalances is not None
    speeds = np.linspace(study.speeds.start, study.speeds.stop, study.speeds.count)
    unbalances = np.linspace(study.unbalances.start, study.unbalances.stop,
                             study.unbalances.count)
    tasks = []
    for label, vcfg in texture_variants(cfg):
        for speed in speeds:
            for u in unbalances:
                params = {"texture": label, "speed": float(speed), "unbalance": float(u)}
                job = MotionJob(
                    config=dataclasses.replace(vcfg, study=None),
                    speed=float(speed),
                    unbalance=float(u),
                    revolutions=study.revolutions,
                    keep=study.keep,
                    steps_per_revolution=study.steps_per_revolution,
                    perturbation=study.perturbation,
                )
                tasks.append(Task(key=point_key(params), index=len(tasks), params=params,
                                  payload=job))
    return tasks


def motion_record(task: Task) -> PointRecord:
    """Integrate one point (runs in a worker)."""
    job: MotionJob = task.payload
    system = RotorBearingSystem.from_config(job.config)
    m = settled_motion(
        system,
        job.speed,
        job.unbalance,
        revolutions=job.revolutions,
        keep=job.keep,
        steps_per_revolution=job.steps_per_revolution,
        perturbation=job.perturbation,
    )
    scalars = {
        "speed_rad_s": job.speed,
        "unbalance_kg_m": job.unbalance,
        "period": float(m.period),
        "ecc_max": m.ecc_max,
        "h_min": m.h_min,
        "orbit_max": m.orbit_max,
        "whirl_ratio": m.whirl_ratio,
        "revolutions": float(m.revolutions),
    }
    if m.verdict is not None:
        scalars["section_size"] = m.verdict.size
    strings = {
        "motion": m.kind,
        "start": m.start,
        "contact": "yes" if m.kind == "contact" else "no",
        "failure": m.failure,
    }
    return PointRecord(
        key=task.key,
        index=task.index,
        params=dict(task.params),
        scalars=scalars,
        strings=strings,
        arrays={"section": m.section},
        wall_s=m.wall_s,
    )
