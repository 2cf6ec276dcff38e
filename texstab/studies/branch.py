"""Continuation studies: the synchronous orbit followed in speed, unbalance or texture amplitude.

For each texture of the study, the branch starts from the harmonic-balance
solution at ``start`` and is continued by pseudo-arclength
(:func:`texstab.hbm.continuation.continue_branch`) to ``stop``, with Floquet
multipliers at every point (Craig-Bampton model, as for single points) and
every change of stability located and classified (paper Fig. 4).  ``dR/dp``
comes from central differences of the residual in the parameter (exact
derivatives are used for the harmonics).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from texstab.config import Config
from texstab.hbm.branch_switch import PeriodDoubling, period_doubled_branch
from texstab.hbm.continuation import (
    BifurcationPoint,
    Branch,
    continue_branch,
    hbm_parameter_evaluator,
)
from texstab.hbm.solver import build_problem
from texstab.store import PointRecord, point_key
from texstab.studies.dispatch import Task
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import floquet_system, orbit_floquet, solve_operating_point


@dataclasses.dataclass(frozen=True)
class BranchJob:
    """Continue ``config``'s orbit in ``parameter`` from ``start`` to ``stop``."""

    config: Config
    parameter: str
    start: float
    stop: float
    step: float
    max_step: float
    max_points: int
    speed: float
    unbalance: float | None
    period_doubling: bool = True


def _with_amplitude(cfg: Config, amplitude: float) -> Config:
    bearings = tuple(
        dataclasses.replace(b, texture=dataclasses.replace(b.texture, amplitude=amplitude))
        for b in cfg.bearings
    )
    return dataclasses.replace(cfg, bearings=bearings)


class _OrbitModel:
    """Residual and Floquet stability of the orbit at base frequency Omega / subharmonic."""

    def __init__(self, job: BranchJob) -> None:
        self.job = job
        self.base = RotorBearingSystem.from_config(job.config)
        self.forces = self.base.forces(job.speed)
        self.systems: dict[float, RotorBearingSystem] = {}

    def state(self, p: float) -> tuple[RotorBearingSystem, float, float | None]:
        job = self.job
        if job.parameter == "speed":
            return self.base, p, job.unbalance
        if job.parameter == "unbalance":
            return self.base, job.speed, p
        if p not in self.systems:
            if len(self.systems) > 8:
                self.systems.clear()
            self.systems[p] = RotorBearingSystem.from_config(_with_amplitude(job.config, p))
        return self.systems[p], job.speed, job.unbalance

    def _forces(self, system: RotorBearingSystem, speed: float):
        f = self.forces if system is self.base else system.forces(speed)
        f.speed = speed
        return f

    def evaluate(self, subharmonic: int = 1):
        settings = self.job.config.solver
        nh, nt = subharmonic * settings.harmonics, subharmonic * settings.samples

        def problem_at(p: float):
            system, speed, unbalance = self.state(p)
            return build_problem(
                system.linear(speed),
                system.excitation(speed, unbalance, subharmonic),
                self._forces(system, speed),
                speed / subharmonic,
                nh,
                nt,
                nl_dofs=system.nl_dofs,
            )

        return hbm_parameter_evaluator(problem_at)

    def stability(self, subharmonic: int = 1):
        settings = self.job.config.solver
        nh = subharmonic * settings.harmonics
        n_floquet = subharmonic * (settings.floquet_samples or settings.samples)

        def stability(x: np.ndarray, p: float):
            system, speed, _ = self.state(p)
            model, dofs = floquet_system(system, system.linear(speed), settings.floquet_modes)
            res = orbit_floquet(
                model,
                self._forces(system, speed),
                dofs,
                x.reshape(2 * nh + 1, -1),
                speed / subharmonic,
                n_floquet,
                settings.stability_tolerance,
            )
            return res.multipliers, res.spectral_radius, res.stable, res.bifurcation

        return stability

    def options(self) -> dict:
        """Step, bounds and tolerance of the continuation (scaled by the parameter range)."""
        job = self.job
        p_scale = abs(job.stop - job.start)
        return dict(
            ds=job.step / p_scale,
            ds_max=job.max_step / p_scale,
            ds_min=1e-6,
            p_min=min(job.start, job.stop),
            p_max=max(job.start, job.stop),
            max_points=job.max_points,
            p_scale=p_scale,
            tol=1e-9,
        )


def continue_orbit(job: BranchJob) -> Branch:
    """The continued branch (harmonics of the bearing DOFs, condensed layout)."""
    model = _OrbitModel(job)
    system0, speed0, unbalance0 = model.state(job.start)
    first = solve_operating_point(system0, speed0, unbalance0, job.config.solver, stability=False)
    if not first.ok:
        raise RuntimeError(f"no orbit at the start of the branch: {first.failure}")
    x0 = first.harmonics[:, system0.nl_dofs].ravel()
    return continue_branch(
        model.evaluate(),
        x0,
        job.start,
        stability=model.stability(),
        direction=1.0 if job.stop > job.start else -1.0,
        **model.options(),
    )


def period_doublings(
    job: BranchJob, primary: Branch, flips: list[BifurcationPoint] | None = None
) -> list[PeriodDoubling]:
    """The period-doubled branch (base Omega/2) born at each located flip of ``primary``
    (or at ``flips``).

    Each is continued within the study's parameter range and point budget, with
    its own Floquet multipliers and bifurcations; its direction and stability give
    the flip's criticality (:mod:`texstab.hbm.branch_switch`).
    """
    model = _OrbitModel(job)
    out = []
    for flip in primary.bifurcations if flips is None else flips:
        if flip.kind != "flip":
            continue
        out.append(
            period_doubled_branch(
                primary,
                flip,
                model.evaluate(2),
                job.config.solver.harmonics,
                stability=model.stability(2),
                **model.options(),
            )
        )
    return out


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


def _orbit(harmonics: np.ndarray, clear: np.ndarray, samples: int = 128) -> np.ndarray:
    """Vibration about the mean, max over ``samples`` phases of ``|u - u0|`` per bearing, / C.

    ``harmonics`` (m, 2Nh+1, 4 nb) on the bearing DOFs; returns (m, nb).
    """
    nh = (harmonics.shape[1] - 1) // 2
    phases = np.linspace(0, 2 * np.pi, samples + 1)[:-1]
    k = np.arange(1, nh + 1)
    cos, sin = np.cos(np.outer(phases, k)), np.sin(np.outer(phases, k))
    orbit = np.zeros((harmonics.shape[0], clear.size))
    for b in range(clear.size):
        pair = slice(4 * b, 4 * b + 2)
        u = np.einsum("tk,mka->mta", cos, harmonics[:, 1::2, pair]) + np.einsum(
            "tk,mka->mta", sin, harmonics[:, 2::2, pair]
        )
        orbit[:, b] = np.hypot(u[..., 0], u[..., 1]).max(axis=1) / clear[b]
    return orbit


def _doubling_data(j: int, pd: PeriodDoubling, nh: int, clear: np.ndarray):
    """Arrays, strings and scalars of the ``j``-th period-doubled branch."""
    d = pd.branch
    harm = d.X.reshape(d.n_points, 2 * (2 * nh) + 1, -1)
    orbit = _orbit(harm, clear, 256)  # the same sampling in time: twice the period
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
        pre + "reason": d.reason,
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
    orbit = _orbit(harm, clear)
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
        "reason": branch.reason,
        "bifurcation_kinds": ",".join(b.kind for b in bif),
        "fold_parameters": ",".join(repr(f.p) for f in branch.folds),
    }
    scalars = {
        "n_points": float(branch.n_points),
        "n_evaluations": float(branch.n_evaluations),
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
        reason="" if branch.success else f"branch ended early: {branch.reason}",
        scalars=scalars,
        strings=strings,
        arrays=arrays,
    )
