"""Criticality of every located stability boundary of a stored study (post-processing).

``texstab criticality RESULTS.h5`` reads a ``bisect-unbalance``, ``texture-sweep`` or
``continuation`` store, makes one task per located flip or Neimark-Sacker boundary,
runs them in parallel (:func:`~texstab.studies.dispatch.run_tasks`) and writes each
verdict with its evidence into the same store as the study result
``criticality <point key>`` (``|bifurcation=<j>`` appended for the ``j``-th
bifurcation of a continuation branch), durably as it finishes; a rerun skips the
boundaries already stored (resume).  The keys are listed in docs/results-format.md.

* **Flip** of a threshold search: a short continuation in the unbalance across the
  boundary (``p* -+ 2 delta``), branch switching at its flip and the direction and
  stability of the period-doubled branch
  (:func:`texstab.studies.branch.period_doublings`).  A flip of a continuation branch
  already carries this evidence in its record (``doubled_<j>_criticality``) and is
  copied.
* **Neimark-Sacker**: time integration on the unstable side, judged from Poincare
  sections (:func:`texstab.system.criticality.rotor_ns_criticality`).
* Where a boundary is **subcritical**, the hysteresis width: from the distant motion
  reached at ``delta``, the parameter is stepped back into the stable side (each step
  restarting from the previous end state) until the motion collapses onto the orbit.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from texstab.config import Config, loads_config
from texstab.store import PointRecord, ResultStore, StudyResult, point_key
from texstab.studies.dispatch import Task, run_tasks
from texstab.system.criticality import (
    IntegrationSettings,
    RotorCriticality,
    RotorSection,
    critical_kind,
    offset_for_growth,
    refine_offset,
    rotor_ns_criticality,
)
from texstab.system.model import RotorBearingSystem

#: Prefix of the study results written by this study.
RESULT_PREFIX = "criticality "
KINDS = ("bisect-unbalance", "texture-sweep", "continuation")
BOUNDARY_KINDS = ("flip", "neimark-sacker")
#: Points of the period-doubled branch followed from a threshold's flip: enough to see
#: it leave the branch point (its direction and stability are the verdict).
DOUBLED_POINTS = 5


@dataclass(frozen=True)
class BoundaryJob:
    """One located boundary to classify (SI units).

    ``parameter`` is ``'unbalance'`` or ``'speed'``; the other is fixed at ``speed`` /
    ``unbalance``; ``(p_stable, rho_stable)`` and ``(p_unstable, rho_unstable)`` bracket
    the boundary with their spectral radii; ``warm`` are bearing-DOF harmonics near it.
    ``copied``: evidence already stored by the study (continuation flips), no work.
    """

    config: Config
    kind: str
    parameter: str
    speed: float
    unbalance: float | None
    p_stable: float
    rho_stable: float
    p_unstable: float
    rho_unstable: float
    warm: np.ndarray | None
    settings: IntegrationSettings
    hysteresis: bool = True
    copied: tuple[tuple[str, str], ...] = ()
    multipliers_stable: np.ndarray | None = None
    multipliers_unstable: np.ndarray | None = None


def result_name(key: str) -> str:
    return RESULT_PREFIX + key


def stored_verdicts(store: ResultStore) -> dict[str, StudyResult]:
    """The criticality results of ``store`` by boundary key."""
    return {
        name[len(RESULT_PREFIX) :]: store.result(name)
        for name in store.result_names()
        if name.startswith(RESULT_PREFIX)
    }


def _variants(cfg: Config) -> dict[str, Config]:
    from texstab.studies.runner import texture_variants, with_texture

    study = cfg.study
    assert study is not None
    if study.kind == "texture-sweep":
        kinds = study.textures or (cfg.bearings[0].texture,)
        return {k.kind: with_texture(cfg, k) for k in kinds}
    return dict(texture_variants(cfg))


def _threshold_config(cfg: Config, vcfg: Config, params: dict) -> tuple[Config, float]:
    from texstab.config import TextureConfig
    from texstab.studies.runner import with_texture

    study = cfg.study
    assert study is not None
    if study.kind == "bisect-unbalance":
        return vcfg, float(params["speed"])
    hr = float(params["hr"])
    texture = dataclasses.replace(vcfg.bearings[0].texture, amplitude=hr)
    if hr == 0.0:
        texture = TextureConfig(kind="smooth", amplitude=0.0)
    return with_texture(vcfg, texture), float(study.speed)


def boundary_tasks(
    store: ResultStore, settings: IntegrationSettings, hysteresis: bool = True
) -> list[Task]:
    """One task per located flip / Neimark-Sacker boundary of the stored study."""
    if store.kind not in KINDS:
        raise ValueError(
            f"criticality needs a {', '.join(KINDS)} study; {store.path.name} is a "
            f"{store.kind} study"
        )
    cfg = loads_config(store.study_text)
    variants = _variants(cfg)
    tasks: list[Task] = []
    for r in store.records(verify=False):
        if not r.ok:
            continue
        label = str(r.params.get("texture"))
        vcfg = variants[label]
        if store.kind == "continuation":
            tasks += _branch_tasks(cfg, dataclasses.replace(vcfg, study=None), r, settings,
                                   hysteresis, len(tasks))
            continue
        kind = r.strings.get("bifurcation", "")
        if kind not in BOUNDARY_KINDS or "below_spectral_radius" not in r.scalars:
            continue
        pcfg, speed = _threshold_config(cfg, vcfg, dict(r.params))
        system_dofs = RotorBearingSystem.from_config(dataclasses.replace(pcfg, study=None)).nl_dofs
        job = BoundaryJob(
            config=dataclasses.replace(pcfg, study=None),
            kind=kind,
            parameter="unbalance",
            speed=speed,
            unbalance=None,
            p_stable=r.scalars["threshold_kg_m"],
            rho_stable=r.scalars["boundary_spectral_radius"],
            p_unstable=r.scalars["lower_bound_kg_m"],
            rho_unstable=r.scalars["below_spectral_radius"],
            warm=np.asarray(r.arrays["boundary_harmonics"])[:, system_dofs],
            settings=settings,
            hysteresis=hysteresis,
            multipliers_stable=r.arrays.get("boundary_multipliers"),
            multipliers_unstable=r.arrays.get("below_multipliers"),
        )
        tasks.append(Task(key=r.key, index=len(tasks), params=dict(r.params), payload=job))
    return tasks


def _branch_tasks(
    cfg: Config, vcfg: Config, r: PointRecord, settings: IntegrationSettings,
    hysteresis: bool, start: int,
) -> list[Task]:
    """The flips and Neimark-Sacker points of one stored continuation branch."""
    study = cfg.study
    assert study is not None
    parameter = r.strings.get("parameter", "")
    kinds = [k for k in r.strings.get("bifurcation_kinds", "").split(",") if k]
    bif_p = np.asarray(r.arrays.get("bifurcation_parameter", []), dtype=float)
    p = np.asarray(r.arrays["parameter"], dtype=float)
    rho = np.asarray(r.arrays.get("spectral_radius", np.zeros(p.size)), dtype=float)
    harm = np.asarray(r.arrays["harmonics"])
    speed = study.speed if study.speed is not None else cfg.speed
    crit = r.strings.get("flip_criticality", "").split(",")
    out = []
    n_flip = 0
    for j, (pb, kind) in enumerate(zip(bif_p, kinds, strict=True)):
        if kind not in BOUNDARY_KINDS:
            continue
        copied: tuple[tuple[str, str], ...] = ()
        if kind == "flip":
            pre = f"doubled_{n_flip}_"
            verdict = crit[n_flip] if n_flip < len(crit) else ""
            copied = (("criticality", verdict or "not stored"),
                      ("note", "" if verdict else "the branch record has no flip criticality "
                       "(a store written before branch switching): run the study again"),
                      ("method", "period-doubled branch (continuation record)"),
                      ("evidence", pre + "*"))
            n_flip += 1
        # the branch points around the located point
        i = int(np.clip(np.searchsorted(np.sort(p), pb), 1, p.size - 1))
        order = np.argsort(p)
        a, b = order[i - 1], order[i]
        stable_first = rho[a] <= rho[b]
        ps, pu = (p[a], p[b]) if stable_first else (p[b], p[a])
        rs, ru = (rho[a], rho[b]) if stable_first else (rho[b], rho[a])
        params = {"texture": r.params["texture"], "bifurcation": j}
        job = BoundaryJob(
            config=vcfg,
            kind=kind,
            parameter=parameter,
            speed=float(pb if parameter == "speed" else speed or 0.0),
            unbalance=study.unbalance,
            p_stable=float(ps),
            rho_stable=float(rs),
            p_unstable=float(pu),
            rho_unstable=float(ru),
            warm=harm[a].reshape(-1, 4 * len(vcfg.bearings)),
            settings=settings,
            hysteresis=hysteresis,
            copied=copied,
        )
        out.append(Task(key=point_key(params), index=start + len(out), params=params,
                        payload=job))
    return out


class _UnbalanceOrbit:
    """Residual and Floquet stability of the orbit in the unbalance (kg m) at base
    frequency Omega / subharmonic."""

    def __init__(self, config: Config, speed: float) -> None:
        self.system = RotorBearingSystem.from_config(config)
        self.speed = speed
        self.forces = self.system.forces(speed)
        self.settings = config.solver

    def evaluate(self, subharmonic: int = 1):
        """``evaluate(X, u)`` (:func:`~texstab.system.continuation.unbalance_evaluator`)."""
        from texstab.system.continuation import unbalance_evaluator

        return unbalance_evaluator(
            self.system, self.forces, self.speed, self.settings, subharmonic
        )

    def stability(self, subharmonic: int = 1):
        from texstab.system.operating_point import orbit_stability

        s = self.settings
        nh = subharmonic * s.harmonics

        def stability(x: np.ndarray, p: float):
            res = orbit_stability(self.system, self.speed, x.reshape(2 * nh + 1, -1), s,
                                  subharmonic=subharmonic, forces=self.forces)
            return res.multipliers, res.spectral_radius, res.stable, res.bifurcation

        return stability


@dataclass(frozen=True, eq=False)
class _Bracket:
    """The two orbits of a threshold search's final bracket, as the primary branch of
    :func:`~texstab.hbm.branch_switch.period_doubled_branch` sees it (its sides)."""

    p: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray


def _flip_evidence(job: BoundaryJob, p_star: float, side: float, delta: float):
    """Branch switching at the flip bracketed by the threshold search.

    The flip orbit is the harmonic balance at ``p*`` (the bracket's linear estimate of
    the boundary); the period-doubled branch is switched to there and followed for
    :data:`DOUBLED_POINTS` points within ``p* -+ 2 delta``; its direction against the
    bracket's unstable side and its stability are the verdict.
    """
    from texstab.hbm.branch_switch import period_doubled_branch
    from texstab.hbm.continuation import BifurcationPoint
    from texstab.system.operating_point import solve_operating_point

    model = _UnbalanceOrbit(job.config, job.speed)
    op = solve_operating_point(model.system, job.speed, p_star, initial=job.warm,
                               stability=False)
    if not op.success:
        raise RuntimeError(f"no orbit at the flip {p_star:.6g} kg m: {op.message}")
    mus = np.array([job.multipliers_unstable, job.multipliers_stable])
    order = np.argsort([job.p_unstable, job.p_stable])
    bracket = _Bracket(p=np.array([job.p_unstable, job.p_stable])[order], multipliers=mus[order],
                       stable=np.array([False, True])[order])
    width = abs(job.p_stable - job.p_unstable)
    flip = BifurcationPoint(
        kind="flip", detected_by="stability", p=p_star,
        X=op.harmonics[:, model.system.nl_dofs].ravel(), arclength=0.0,
        multipliers=np.asarray(job.multipliers_unstable), spectral_radius=job.rho_unstable,
        index=0, located=True, arclength_tolerance=0.0, tolerance=0.5 * width,
    )
    lo, hi = p_star - 2.0 * delta, p_star + 2.0 * delta
    return period_doubled_branch(
        bracket, flip, model.evaluate(2), job.config.solver.harmonics,  # type: ignore[arg-type]
        stability=model.stability(2), p_tol=0.1 * width, ds=0.1, ds_max=0.25, ds_min=1e-6,
        p_min=lo, p_max=hi, p_scale=hi - lo, tol=1e-9, max_points=DOUBLED_POINTS,
    )


def _period2_amplitude(harmonics: np.ndarray, clearances: np.ndarray) -> np.ndarray:
    """Amplitude of the odd (period-2) part of doubled-branch harmonics, per point / C.

    ``harmonics`` (m, (4Nh+1) 4 nb) at base Omega/2; returns (m,), the largest over the
    bearings of ``sqrt(sum_odd (c^2 + s^2))`` of the journal displacements.
    """
    m = harmonics.shape[0]
    h = harmonics.reshape(m, -1, 4 * clearances.size)
    nh = (h.shape[1] - 1) // 2
    odd = [row for k in range(1, nh + 1, 2) for row in (2 * k - 1, 2 * k)]
    amp = np.zeros((m, clearances.size))
    for b, c in enumerate(clearances):
        amp[:, b] = np.sqrt(np.sum(h[:, odd, 4 * b : 4 * b + 2] ** 2, axis=(1, 2))) / c
    return amp.max(axis=1)


def boundary_record(task: Task) -> PointRecord:
    """Classify one boundary (runs in a worker); the evidence as record content."""
    job: BoundaryJob = task.payload
    t0 = time.perf_counter()
    strings = {"kind": job.kind, "parameter": job.parameter}
    if job.copied:  # a continuation flip: its doubled branch was followed by the study
        strings |= dict(job.copied)
        if strings.get("criticality") not in ("undetermined", "subcritical"):
            return PointRecord(key=task.key, index=task.index, params=dict(task.params),
                               strings=strings, scalars={}, wall_s=time.perf_counter() - t0)
        # the branch did not decide (or says subcritical: the hysteresis): time integration
        strings["branch_criticality"] = strings["criticality"]
    if min(job.rho_stable, job.rho_unstable) > 1.0 + job.config.solver.stability_tolerance:
        strings |= {"criticality": "not a loss of stability",
                    "note": "the orbit is unstable on both sides (a further multiplier leaves "
                    f"an already unstable orbit: spectral radii {job.rho_stable:.6g}, "
                    f"{job.rho_unstable:.6g})"}
        return PointRecord(key=task.key, index=task.index, params=dict(task.params),
                           strings=strings, scalars={"speed_rad_s": job.speed})
    p_star, side, delta = offset_for_growth(
        job.p_stable, job.rho_stable, job.p_unstable, job.rho_unstable, job.settings.growth
    )
    system = RotorBearingSystem.from_config(job.config)
    section = RotorSection(system, job.parameter, job.speed, job.unbalance,
                           job.settings.steps_per_revolution, job.warm,
                           newton_tol=job.settings.newton_tol)
    bracket_delta = delta
    delta = refine_offset(lambda p: section.orbit(p).spectral_radius, p_star, side, delta,
                          job.settings.growth,
                          same_kind=lambda p: critical_kind(section.orbit(p).multipliers)
                          == job.kind)
    scalars = {"boundary": p_star, "unstable_side": side, "delta": delta,
               "delta_bracket": bracket_delta, "speed_rad_s": job.speed}
    scalars |= {f"setting_{k}": float(v) for k, v in dataclasses.asdict(job.settings).items()}
    arrays: dict[str, np.ndarray] = {}
    branch_verdict = ""
    if job.kind == "flip" and job.settings.fit:
        # the normal form of a transient first (cheap); the period-doubled branch and the
        # settled runs only where it does not confirm a supercritical flip
        rc = rotor_ns_criticality(section, p_star, side, delta, job.settings,
                                  kind="flip", settle=False)
        if rc.criticality == "supercritical":
            return _with_integration(task, job, strings, scalars, arrays, rc, "")
        strings["fit_before_branch"] = rc.note
    if job.copied:
        branch_verdict = strings["branch_criticality"]
    elif job.kind == "flip":
        try:
            pd = _flip_evidence(job, p_star, side, delta)
        except (RuntimeError, ValueError) as err:
            branch_verdict, strings["doubled_reason"] = "undetermined", str(err)
        else:
            branch_verdict = pd.criticality
            d = pd.branch
            clear = np.array([f.clearance for f in system.films])
            strings |= {"doubled_reason": d.reason,
                        "doubled_stable_at_departure": str(pd.doubled_stable)}
            scalars |= {"flip_parameter": pd.flip.p, "doubled_direction": pd.direction,
                        "flip_unstable_side": pd.unstable_side,
                        "singular_ratio": pd.singular_ratio}
            arrays |= {"doubled_parameter": d.p,
                       "doubled_period2_amplitude": _period2_amplitude(d.X, clear)}
            if d.stable is not None:
                arrays["doubled_stable"] = np.asarray(d.stable, dtype=bool)
                arrays["doubled_spectral_radius"] = np.asarray(d.spectral_radius, dtype=float)
        strings |= {"branch_criticality": branch_verdict, "criticality": branch_verdict,
                    "method": "period-doubled branch"}
        if branch_verdict == "supercritical":
            return PointRecord(key=task.key, index=task.index, params=dict(task.params),
                               strings=strings, scalars=scalars, arrays=arrays)
    # Neimark-Sacker; a flip whose doubled branch is subcritical (its hysteresis) or did
    # not decide (the film is only piecewise smooth at the threshold: the branch can
    # stall at its branch point): time integration, both verdicts kept
    settings = job.settings
    if job.kind == "flip":  # its transient was fitted above
        settings = dataclasses.replace(settings, fit=False)
    rc = rotor_ns_criticality(section, p_star, side, delta, settings,
                              hysteresis=job.hysteresis, kind=job.kind)
    return _with_integration(task, job, strings, scalars, arrays, rc, branch_verdict)


def _with_integration(task: Task, job: BoundaryJob, strings: dict, scalars: dict,
                      arrays: dict, rc: RotorCriticality, branch_verdict: str) -> PointRecord:
    """The record of a boundary decided (or not) by time integration."""
    pre = "" if job.kind == "neimark-sacker" else "integration_"
    strings |= _integration_strings(rc, pre)
    if job.kind == "neimark-sacker" or branch_verdict in ("undetermined", ""):
        strings["criticality"] = rc.criticality
        strings["method"] = f"time integration, Poincare sections: {rc.method}" + (
            " (period-doubled branch undetermined)" if branch_verdict else "")
    scalars |= _integration_scalars(rc, pre)
    arrays |= {f"{pre}section_{i + 1}": s for i, s in enumerate(rc.sections)}
    return PointRecord(key=task.key, index=task.index, params=dict(task.params),
                       strings=strings, scalars=scalars, arrays=arrays)


def _integration_strings(rc: RotorCriticality, pre: str) -> dict[str, str]:
    out = {pre + "criticality": rc.criticality, pre + "note": rc.note,
           pre + "integration_method": rc.method}
    if rc.fit is not None:
        out[pre + "fit_criticality"] = rc.fit.criticality
        out[pre + "fit_note"] = rc.fit.note
    if rc.result is not None and rc.result.hysteresis is not None:
        out[pre + "hysteresis_bounded"] = str(rc.result.hysteresis_bounded)
    return out


def _integration_scalars(rc: RotorCriticality, pre: str) -> dict[str, float]:
    out = {f"{pre}modulus_{i + 1}": float(m) for i, m in enumerate(rc.moduli)}
    out[pre + "revolutions"] = float(rc.revolutions)
    if rc.fit is not None:
        f = rc.fit.fit
        out |= {pre + "fit_coefficient": f.coefficient,
                pre + "fit_multiplier_modulus": abs(f.multiplier),
                pre + "fit_multiplier_angle_deg": float(np.degrees(np.angle(f.multiplier))),
                pre + "fit_residual": f.residual,
                pre + "fit_slow_coordinates": float(f.slow_multipliers.size),
                pre + "fit_revolutions": float(rc.fit.revolutions)}
        if np.isfinite(rc.fit.predicted):
            out[pre + "fit_radius_predicted"] = rc.fit.predicted
        if np.isfinite(f.radius):
            out[pre + "fit_radius"] = f.radius
        if np.isfinite(rc.fit.settled):
            out[pre + "fit_radius_settled"] = rc.fit.settled
    if rc.result is not None:
        res = rc.result
        out |= {pre + "parameter_1": float(res.parameters[0]),
                pre + "parameter_2": float(res.parameters[1]),
                pre + "distance_1": float(res.distances[0]),
                pre + "distance_2": float(res.distances[1])}
        if np.isfinite(res.ratio):
            out[pre + "ratio"] = float(res.ratio)
        if res.hysteresis is not None:
            out[pre + "hysteresis"] = float(res.hysteresis)
    return out


def _as_result(record: PointRecord) -> StudyResult:
    strings = dict(record.strings)
    strings["status"] = record.status
    strings["reason"] = record.reason
    if not record.ok:
        strings.setdefault("criticality", "failed")
    scalars = dict(record.scalars) | {"wall_s": float(record.wall_s)}
    return StudyResult(name=result_name(record.key), arrays=dict(record.arrays),
                       scalars=scalars, strings=strings)


def run_criticality(
    path: str | Path,
    *,
    workers: int = 2,
    backend: str = "loky",
    settings: IntegrationSettings | None = None,
    hysteresis: bool = True,
    on_result: Callable[[StudyResult], None] | None = None,
    retry_failed: bool = False,
) -> dict[str, StudyResult]:
    """Classify every located boundary of the study in ``path`` not yet classified.

    A boundary stored as failed is a result, skipped unless ``retry_failed``.
    Returns all the criticality results of the store (earlier ones included).
    """
    settings = settings or IntegrationSettings()
    with ResultStore.open_read(path, verify=False) as probe:
        fingerprint = probe.fingerprint
    with ResultStore.open_resume(path, fingerprint) as store:
        done = {k for k, r in stored_verdicts(store).items()
                if not (retry_failed and r.strings.get("status") == "failed")}
        todo = [t for t in boundary_tasks(store, settings, hysteresis) if t.key not in done]

        def write(record: PointRecord) -> None:
            result = _as_result(record)
            store.write_result(result.name, arrays=result.arrays, scalars=result.scalars,
                               strings=result.strings)
            if on_result is not None:
                on_result(result)

        if todo:
            run_tasks(todo, boundary_record, workers=workers, backend=backend,  # type: ignore[arg-type]
                      on_record=write)
        return stored_verdicts(store)
