"""Rotor-level continuation: the synchronous orbit followed in speed, unbalance or texture.

:func:`continue_orbit` starts from the harmonic-balance solution at ``start``
(:func:`~texstab.system.operating_point.solve_operating_point`) and continues it by
pseudo-arclength (:func:`texstab.hbm.continuation.continue_branch`) to ``stop``, with
Floquet multipliers at every point (:func:`~texstab.system.operating_point.orbit_stability`:
the Craig-Bampton model of single points) and every change of stability located and
classified (paper Fig. 4). ``dR/dp`` comes from central differences of the residual in
the parameter (exact derivatives are used for the harmonics).
:func:`period_doublings` continues the period-doubled branch born at each flip and
gives its criticality (:mod:`texstab.hbm.branch_switch`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from texstab.config import Config, SolverConfig
from texstab.hbm.branch_switch import PeriodDoubling, period_doubled_branch
from texstab.hbm.continuation import (
    BifurcationPoint,
    Branch,
    continue_branch,
    hbm_parameter_evaluator,
)
from texstab.hbm.solver import build_problem
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import orbit_stability, solve_operating_point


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


def unbalance_evaluator(
    system: RotorBearingSystem,
    forces: object,
    speed: float,
    settings: SolverConfig,
    subharmonic: int = 1,
):
    """``evaluate(X, u)`` of the harmonic balance in the unbalance ``u`` (kg m).

    The condensed problem is built once: its excitation is affine in the unbalance
    (built at 0 and at 1e-6 kg m), nothing else depends on it, so ``dR/du`` is exact
    for any difference step and ``u`` may cross zero inside a difference.
    """

    def build(u: float):
        return build_problem(
            system.linear(speed),
            system.excitation(speed, u, subharmonic),
            forces,
            speed / subharmonic,
            subharmonic * settings.harmonics,
            subharmonic * settings.samples,
            nl_dofs=system.nl_dofs,
        )

    base, unit = build(0.0), build(_UNIT_UNBALANCE)
    g0, dg = base.excitation, (unit.excitation - base.excitation) / _UNIT_UNBALANCE
    g0_w = base.excitation_dw
    dg_w = (unit.excitation_dw - base.excitation_dw) / _UNIT_UNBALANCE

    def problem_at(u: float):
        return dataclasses.replace(base, excitation=g0 + u * dg, excitation_dw=g0_w + u * dg_w)

    return hbm_parameter_evaluator(problem_at, fd_floor=1e-3 * _UNIT_UNBALANCE)


#: Unbalance (kg m, 1 g mm) at which the affine excitation's slope is built.
_UNIT_UNBALANCE = 1e-6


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
        if self.job.parameter == "unbalance":
            return unbalance_evaluator(
                self.base, self._forces(self.base, self.job.speed), self.job.speed,
                settings, subharmonic,
            )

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

        def stability(x: np.ndarray, p: float):
            system, speed, _ = self.state(p)
            res = orbit_stability(
                system,
                speed,
                x.reshape(2 * nh + 1, -1),
                settings,
                subharmonic=subharmonic,
                forces=self._forces(system, speed),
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
    """The continued branch (harmonics of the bearing DOFs, condensed layout).

    The :class:`~texstab.hbm.continuation.Branch` has ``success``, ``status``,
    ``message``, the parameter ``p`` and harmonics ``X`` at every point, their
    ``stable``/``spectral_radius``/``multipliers``/``bifurcation``, and the located
    ``bifurcations`` and ``folds``. Raises ``RuntimeError`` when no orbit is found at
    ``job.start``.
    """
    model = _OrbitModel(job)
    system0, speed0, unbalance0 = model.state(job.start)
    first = solve_operating_point(system0, speed0, unbalance0, job.config.solver, stability=False)
    if not first.success:
        raise RuntimeError(f"no orbit at the start of the branch: {first.message}")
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


def orbit_radii(harmonics: np.ndarray, clear: np.ndarray, samples: int = 128) -> np.ndarray:
    """Vibration about the mean along a branch: max over ``samples`` phases of
    ``|u - u0|`` per bearing, / C.

    ``harmonics`` (m, 2Nh+1, 4 nb) on the bearing DOFs, ``clear`` (nb,) the clearances
    (m); returns (m, nb). (An operating point's ``orbit_radius`` samples 256 phases.)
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
