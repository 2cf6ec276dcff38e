"""The synchronous unbalance response at one (speed, unbalance) and its stability.

Harmonic balance on the bearing DOFs (exact condensation of the rotor), then
Floquet multipliers by the exponentials method on a Craig-Bampton model of the
rotor (bearing DOFs + ``floquet_modes`` fixed-interface modes; ``None`` = full
model).  Everything a study stores about a point is in :class:`OperatingPoint`;
a failure (film contact, no convergence) is a result with ``failure`` set,
never an exception.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from texstab.config import SolverConfig
from texstab.hbm.floquet import FloquetResult, floquet_hbm
from texstab.hbm.fourier import sample_phases, synthesis_matrix
from texstab.hbm.memory import floquet_memory
from texstab.hbm.nonlinear import ForceEvaluationError
from texstab.hbm.reduction import craig_bampton
from texstab.hbm.solver import HBMResult, solve_hbm
from texstab.hbm.system import LinearSystem
from texstab.system.model import RotorBearingSystem

if TYPE_CHECKING:
    from texstab.system.forces import BearingForces
    from texstab.system.jfo import MemoryBearingForces

#: Time samples per period used to measure orbit amplitudes from the harmonics.
AMPLITUDE_SAMPLES = 256


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A periodic response and its stability (SI units).

    Attributes:
        speed: shaft speed Omega (rad/s).
        unbalance: magnitude of the first unbalance (kg m).
        subharmonic: 1 for the synchronous orbit (w = Omega), 2 for period doubled.
        converged: Newton converged.
        failure: '' on success, else why the point failed (never silently dropped).
        harmonics: (2Nh+1, N) harmonics of all rotor DOFs (m, rad), layout [X0, Xc1, Xs1, ...].
        multipliers: (2n,) Floquet multipliers, decreasing modulus (empty if failed).
        spectral_radius: max |multiplier| (NaN never: 0.0 with ``stable=None`` if failed).
        stable: orbit stability, None when not computed.
        critical_type: 'fold', 'flip', 'neimark-sacker', or None when stable/failed.
        amplitudes: named orbit measures, see :func:`orbit_amplitudes`.
        iterations: Newton iterations; residual_norms: their history.
        n_film_solves: film LCP solves spent (HBM + Floquet).
        wall_s: wall time (s).
    """

    speed: float
    unbalance: float | None
    subharmonic: int
    converged: bool
    failure: str
    harmonics: np.ndarray
    multipliers: np.ndarray
    spectral_radius: float
    stable: bool | None
    critical_type: str | None
    amplitudes: dict[str, float] = field(default_factory=dict)
    iterations: int = 0
    residual_norms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    n_film_solves: int = 0
    wall_s: float = 0.0
    message: str = ""

    @property
    def ok(self) -> bool:
        return not self.failure


def orbit_amplitudes(
    system: RotorBearingSystem, harmonics: np.ndarray, w: float
) -> dict[str, float]:
    """Orbit measures from the harmonics, sampled at 256 points over the period.

    Per bearing ``b``: ``ecc_max_b`` = max |u(t)|/C (journal eccentricity ratio),
    ``orbit_b`` = max |u(t) - mean u|/C (vibration about the mean position),
    ``p2p_x_b``, ``p2p_y_b`` peak-to-peak displacement (m), ``h_min_b`` minimum
    plain film over the period and the bearing length (units of C, edges
    included through the slope).  Per disk ``d``: ``disk_orbit_d`` = max radial
    vibration about the mean (m).  ``h_min`` = min over the bearings;
    ``orbit_max`` = the largest ``orbit_b``: the vibration amplitude of the
    studies (paper Figs. 5-6).
    """
    nh = (harmonics.shape[0] - 1) // 2
    e = synthesis_matrix(nh, sample_phases(AMPLITUDE_SAMPLES))
    x = e @ harmonics  # (Nt, N)
    out: dict[str, float] = {}
    rotor = system.rotor
    h_all = []
    for b, node, film in zip(
        system.config.bearings, system.bearing_nodes, system.films, strict=True
    ):
        ux, uy = x[:, 4 * node], x[:, 4 * node + 1]
        sx, sy = x[:, 4 * node + 2], x[:, 4 * node + 3]
        c = film.clearance
        r = np.hypot(ux, uy)
        out[f"ecc_max_{b.name}"] = float(r.max() / c)
        out[f"orbit_{b.name}"] = float(np.hypot(ux - ux.mean(), uy - uy.mean()).max() / c)
        out[f"p2p_x_{b.name}"] = float(ux.max() - ux.min())
        out[f"p2p_y_{b.name}"] = float(uy.max() - uy.min())
        edges = [
            np.hypot(ux + z * film.length * sx, uy + z * film.length * sy) for z in (-0.5, 0.5)
        ]
        h = 1.0 - max(float(np.max(edge)) for edge in edges) / c
        out[f"h_min_{b.name}"] = h
        h_all.append(h)
    for d in system.config.disks:
        node = rotor.node_at(d.position)
        ux, uy = x[:, 4 * node], x[:, 4 * node + 1]
        out[f"disk_orbit_{d.name}"] = float(np.hypot(ux - ux.mean(), uy - uy.mean()).max())
    out["h_min"] = float(min(h_all))
    out["orbit_max"] = max(out[f"orbit_{b.name}"] for b in system.config.bearings)
    return out


def floquet_system(
    system: RotorBearingSystem, linear: LinearSystem, modes: int | None
) -> tuple[LinearSystem, np.ndarray]:
    """The model used for Floquet multipliers and where the bearing DOFs sit in it."""
    if modes is None:
        return linear, system.nl_dofs
    n_interior = system.rotor.n_dof - system.nl_dofs.size
    cb = craig_bampton(linear, system.nl_dofs, min(modes, n_interior))
    return cb.system, np.arange(system.nl_dofs.size)


#: Multipliers computed for an orbit on films with memory (JFO): ``None`` forms the
#: hybrid monodromy on the ruptured support and gives all of them (a few hundred at
#: 48 x 12); an integer ``k`` would give only the ``k`` dominant ones by Arnoldi on the
#: matrix-free map (enough for the verdict, the rest being the film's own, ~0).
MEMORY_MULTIPLIERS: int | None = None


def orbit_floquet(
    model: LinearSystem,
    forces: object,
    dofs: np.ndarray,
    harmonics_nl: np.ndarray,
    w: float,
    n_samples: int,
    tol: float,
) -> FloquetResult:
    """Floquet multipliers of an orbit on the films ``forces``, with or without memory.

    Memoryless films (Reynolds): the exponential midpoint product
    (:func:`texstab.hbm.floquet.floquet_hbm`).  Films with memory (JFO): the hybrid
    monodromy of rotor and film states (:func:`texstab.hbm.memory.floquet_memory`),
    the periodic film re-solved at ``n_samples`` steps per period; the ``2 N``
    dominant multipliers are kept (``N`` the DOFs of ``model``), as many as without
    memory.
    """
    if hasattr(forces, "evaluate_periodic"):
        fl = floquet_memory(
            model, forces, dofs, harmonics_nl, w, n_samples, count=MEMORY_MULTIPLIERS, tol=tol
        )
        # as many multipliers as the rotor model has states: the dominant ones (the film's
        # own are ~0.01 and their number follows the ruptured area, which changes along a
        # branch; continuation tracks a set of constant size)
        return dataclasses.replace(fl, multipliers=fl.multipliers[: 2 * model.n_dofs])
    return floquet_hbm(model, forces, dofs, harmonics_nl, w, n_samples, tol=tol)


def solve_operating_point(
    system: RotorBearingSystem,
    speed: float,
    unbalance: float | None = None,
    solver: SolverConfig | None = None,
    *,
    initial: np.ndarray | None = None,
    subharmonic: int = 1,
    stability: bool = True,
    forces: BearingForces | MemoryBearingForces | None = None,
) -> OperatingPoint:
    """Synchronous (or period-``subharmonic``) unbalance response and its Floquet multipliers.

    Args:
        system: the rotor-bearing system.
        speed: shaft speed (rad/s).
        unbalance: magnitude of the first configured unbalance (kg m); None keeps the
            configured value.
        solver: settings (default: the configuration's).
        initial: (2Nh'+1, N) or (2Nh'+1, 4 nb) harmonics to start from (warm start);
            default: the journals centred, no vibration.
        subharmonic: base frequency w = speed / subharmonic.
        stability: compute the Floquet multipliers.
        forces: the film-force object to use, ``system.forces(speed)`` of an earlier
            call at the same speed (its films warm-start this one's: mass-conserving
            films start from their last periodic state); default a fresh one.
    """
    t0 = time.perf_counter()
    settings = solver if solver is not None else system.config.solver
    w = speed / subharmonic
    linear = system.linear(speed)
    if forces is None:
        forces = system.forces(speed)
    elif forces.speed != speed:
        raise ValueError(f"forces are at {forces.speed} rad/s, the point at {speed} rad/s")
    n_solves = forces.n_film_solves  # of earlier calls
    nh = settings.harmonics
    x0 = initial if initial is not None else np.zeros((2 * nh + 1, system.nl_dofs.size))
    common = dict(speed=float(speed), unbalance=unbalance, subharmonic=subharmonic)
    try:
        excitation = system.excitation(speed, unbalance, subharmonic)
    except ValueError as err:
        return _failed(common, str(err), t0)
    hbm: HBMResult = solve_hbm(
        linear,
        excitation,
        forces,
        w,
        nh,
        settings.samples,
        x0,
        nl_dofs=system.nl_dofs,
        tol=settings.tolerance,
        max_iter=settings.max_iterations,
    )
    base = dict(
        common,
        harmonics=hbm.harmonics,
        iterations=hbm.iterations,
        residual_norms=hbm.residual_norms,
        message=hbm.message,
    )
    if not hbm.converged:
        return _failed(
            common,
            f"harmonic balance did not converge: {hbm.message}",
            t0,
            forces.n_film_solves - n_solves,
            **{k: v for k, v in base.items() if k not in common},
        )
    amplitudes = orbit_amplitudes(system, hbm.harmonics, w)
    if not stability:
        return OperatingPoint(
            **base,
            converged=True,
            failure="",
            multipliers=np.zeros(0),
            spectral_radius=0.0,
            stable=None,
            critical_type=None,
            amplitudes=amplitudes,
            n_film_solves=forces.n_film_solves - n_solves,
            wall_s=time.perf_counter() - t0,
        )
    model, dofs = floquet_system(system, linear, settings.floquet_modes)
    try:
        fl: FloquetResult = orbit_floquet(
            model,
            forces,
            dofs,
            hbm.harmonics_nl,
            w,
            settings.floquet_samples or settings.samples,
            settings.stability_tolerance,
        )
    except (ForceEvaluationError, np.linalg.LinAlgError) as err:  # LinAlgError: overflow
        fl, why = None, f"Floquet analysis failed: {err}"
    else:
        finite = np.all(np.isfinite(fl.multipliers)) and np.isfinite(fl.spectral_radius)
        why = "" if finite else "Floquet analysis gave non-finite multipliers (overflow)"
    if fl is None or why:
        return _failed(
            common,
            why,
            t0,
            forces.n_film_solves - n_solves,
            **{k: v for k, v in base.items() if k not in common},
        )
    return OperatingPoint(
        **base,
        converged=True,
        failure="",
        multipliers=fl.multipliers,
        spectral_radius=fl.spectral_radius,
        stable=fl.stable,
        critical_type=fl.bifurcation,
        amplitudes=amplitudes,
        n_film_solves=forces.n_film_solves - n_solves,
        wall_s=time.perf_counter() - t0,
    )


def _failed(
    common: dict, reason: str, t0: float, n_film: int = 0, **extra: object
) -> OperatingPoint:
    harmonics = extra.pop("harmonics", np.zeros((0, 0)))
    return OperatingPoint(
        **common,
        converged=False,
        failure=reason,
        harmonics=np.asarray(harmonics),
        multipliers=np.zeros(0),
        spectral_radius=0.0,
        stable=None,
        critical_type=None,
        n_film_solves=n_film,
        wall_s=time.perf_counter() - t0,
        **extra,
    )  # type: ignore[arg-type]


def journal_orbits(
    system: RotorBearingSystem, harmonics: np.ndarray, n_samples: int = AMPLITUDE_SAMPLES
) -> dict[str, np.ndarray]:
    """Journal centre orbits ``(u_x, u_y)/C`` (n_samples, 2) per bearing name, over one period."""
    nh = (harmonics.shape[0] - 1) // 2
    x = synthesis_matrix(nh, sample_phases(n_samples)) @ harmonics
    return {
        b.name: x[:, 4 * node : 4 * node + 2] / film.clearance
        for b, node, film in zip(
            system.config.bearings, system.bearing_nodes, system.films, strict=True
        )
    }
