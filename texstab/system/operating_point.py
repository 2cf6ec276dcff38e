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
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from texstab._exports import deprecated_attributes
from texstab.config import SolverConfig
from texstab.hbm.floquet import FloquetResult, floquet_hbm
from texstab.hbm.fourier import sample_phases, synthesis_matrix
from texstab.hbm.memory import floquet_memory
from texstab.hbm.nonlinear import ForceEvaluationError
from texstab.hbm.solver import HBMResult, solve_hbm
from texstab.hbm.system import LinearSystem
from texstab.system.model import RotorBearingSystem

if TYPE_CHECKING:
    from texstab.system.forces import BearingForces
    from texstab.system.jfo import MemoryBearingForces

#: Time samples per period used to measure orbit amplitudes from the harmonics.
AMPLITUDE_SAMPLES = 256


@dataclass(frozen=True)
class BearingAmplitudes:
    """Orbit measures of the journal in one bearing over the period.

    Attributes:
        name: the bearing's name in the configuration.
        max_eccentricity: max |u(t)| / C, the journal eccentricity ratio.
        orbit_radius: max |u(t) - mean u| / C, the vibration about the mean position.
        peak_to_peak_x, peak_to_peak_y: peak-to-peak displacement (m).
        h_min: minimum plain film over the period and the bearing length (units of C,
            the edges included through the journal slope).
    """

    name: str
    max_eccentricity: float
    orbit_radius: float
    peak_to_peak_x: float
    peak_to_peak_y: float
    h_min: float


@dataclass(frozen=True)
class DiskAmplitudes:
    """Orbit of one disk: ``orbit_radius`` = max radial vibration about the mean (m)."""

    name: str
    orbit_radius: float


#: Key prefixes of the flat form (the store's scalar columns) of a bearing's measures.
_FLAT_BEARING_KEYS = (
    ("ecc_max", "max_eccentricity"),
    ("orbit", "orbit_radius"),
    ("p2p_x", "peak_to_peak_x"),
    ("p2p_y", "peak_to_peak_y"),
    ("h_min", "h_min"),
)


@dataclass(frozen=True, eq=False)
class OrbitAmplitudes:
    """Orbit measures of an operating point per bearing and per disk (:func:`orbit_amplitudes`).

    Attributes:
        bearings: one :class:`BearingAmplitudes` per bearing, in configuration order.
        disks: one :class:`DiskAmplitudes` per disk.
        h_min: the smallest ``h_min`` over the bearings (units of C).
        orbit_max: the largest ``orbit_radius`` over the bearings: the vibration
            amplitude of the studies (paper Figs. 5-6).

    ``flat()`` is the form the store keeps (keys ``ecc_max_<bearing>``, ``orbit_<bearing>``,
    ``p2p_x_<bearing>``, ``p2p_y_<bearing>``, ``h_min_<bearing>``, ``disk_orbit_<disk>``,
    ``h_min``, ``orbit_max``). Reading the object as that mapping (``amplitudes["orbit_A"]``,
    ``.get``, ``.items()``) is deprecated (removed in the next release).
    """

    bearings: tuple[BearingAmplitudes, ...]
    disks: tuple[DiskAmplitudes, ...]
    h_min: float
    orbit_max: float

    def bearing(self, name: str) -> BearingAmplitudes:
        """The measures of the bearing called ``name``."""
        for b in self.bearings:
            if b.name == name:
                return b
        raise KeyError(f"no bearing {name!r}: {[b.name for b in self.bearings]}")

    def disk(self, name: str) -> DiskAmplitudes:
        """The orbit of the disk called ``name``."""
        for d in self.disks:
            if d.name == name:
                return d
        raise KeyError(f"no disk {name!r}: {[d.name for d in self.disks]}")

    def flat(self) -> dict[str, float]:
        """The flat ``{key: value}`` form of the store (keys in the class docstring)."""
        out = {
            f"{prefix}_{b.name}": getattr(b, attr)
            for b in self.bearings
            for prefix, attr in _FLAT_BEARING_KEYS
        }
        out |= {f"disk_orbit_{d.name}": d.orbit_radius for d in self.disks}
        out["h_min"] = self.h_min
        out["orbit_max"] = self.orbit_max
        return out

    # deprecated: the flat mapping the amplitudes used to be
    def _mapping(self) -> dict[str, float]:
        warnings.warn(
            "reading OrbitAmplitudes as a mapping is deprecated and removed in the next "
            "release: use .bearing(name).orbit_radius etc., or .flat()",
            DeprecationWarning,
            stacklevel=3,
        )
        return self.flat()

    def __getitem__(self, key: str) -> float:
        return self._mapping()[key]

    def get(self, key: str, default: float | None = None) -> float | None:
        return self._mapping().get(key, default)

    def keys(self):
        return self._mapping().keys()

    def items(self):
        return self._mapping().items()

    def values(self):
        return self._mapping().values()

    def __iter__(self):
        return iter(self._mapping())

    def __len__(self) -> int:
        return len(self._mapping())

    def __contains__(self, key: object) -> bool:
        return key in self._mapping()


@deprecated_attributes
@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A periodic response and its stability (SI units).

    Field names follow the result vocabulary of ``docs/results.md``; the old names
    ``ok``, ``failure``, ``converged``, ``critical_type`` and ``iterations`` are
    deprecated read-only aliases.

    Attributes:
        speed: shaft speed Omega (rad/s).
        unbalance: magnitude of the first unbalance (kg m).
        subharmonic: 1 for the synchronous orbit (w = Omega), 2 for period doubled.
        success: the orbit was found and, if asked, its stability (a failed point is a
            result with ``success=False`` and ``message`` saying why, never an exception).
        status: ``'converged'`` (success), ``'not converged'`` (harmonic balance),
            ``'invalid input'`` (e.g. no unbalance to scale) or ``'stability failed'``
            (the orbit converged, the Floquet analysis failed).
        message: on failure why; on success the harmonic balance's account.
        harmonics: (2Nh+1, N) harmonics of all rotor DOFs (m, rad), layout [X0, Xc1, Xs1, ...].
        multipliers: (2n,) Floquet multipliers, decreasing modulus (empty if failed).
        spectral_radius: max |multiplier| (NaN never: 0.0 with ``stable=None`` if failed).
        stable: orbit stability, None when not computed.
        bifurcation: type of the critical multiplier, 'fold', 'flip', 'neimark-sacker',
            or None when stable/failed.
        amplitudes: orbit measures per bearing and disk (:class:`OrbitAmplitudes`),
            None when the orbit was not found.
        nit: Newton iterations; residual_norms: their history.
        n_film_solves: film LCP solves spent (HBM + Floquet).
        wall_s: wall time (s).
    """

    speed: float
    unbalance: float | None
    subharmonic: int
    success: bool
    status: str
    message: str
    harmonics: np.ndarray
    multipliers: np.ndarray
    spectral_radius: float
    stable: bool | None
    bifurcation: str | None
    amplitudes: OrbitAmplitudes | None = None
    nit: int = 0
    residual_norms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    n_film_solves: int = 0
    wall_s: float = 0.0


def orbit_amplitudes(
    system: RotorBearingSystem, harmonics: np.ndarray, w: float
) -> OrbitAmplitudes:
    """Orbit measures from the harmonics, sampled at 256 points over the period.

    Per bearing: the eccentricity ratio max |u(t)|/C, the vibration about the mean
    position max |u(t) - mean u|/C, the peak-to-peak displacements (m) and the
    minimum plain film over the period and the bearing length (units of C, edges
    included through the slope); per disk the max radial vibration about the mean (m);
    the smallest film and the largest vibration over the bearings. ``w`` is unused
    (the measures are over one period whatever its length).
    """
    nh = (harmonics.shape[0] - 1) // 2
    e = synthesis_matrix(nh, sample_phases(AMPLITUDE_SAMPLES))
    x = e @ harmonics  # (Nt, N)
    rotor = system.rotor
    bearings = []
    for b, node, film in zip(
        system.config.bearings, system.bearing_nodes, system.films, strict=True
    ):
        ux, uy = x[:, 4 * node], x[:, 4 * node + 1]
        sx, sy = x[:, 4 * node + 2], x[:, 4 * node + 3]
        c = film.clearance
        r = np.hypot(ux, uy)
        edges = [
            np.hypot(ux + z * film.length * sx, uy + z * film.length * sy) for z in (-0.5, 0.5)
        ]
        bearings.append(
            BearingAmplitudes(
                name=b.name,
                max_eccentricity=float(r.max() / c),
                orbit_radius=float(np.hypot(ux - ux.mean(), uy - uy.mean()).max() / c),
                peak_to_peak_x=float(ux.max() - ux.min()),
                peak_to_peak_y=float(uy.max() - uy.min()),
                h_min=1.0 - max(float(np.max(edge)) for edge in edges) / c,
            )
        )
    disks = []
    for d in system.config.disks:
        node = rotor.node_at(d.position)
        ux, uy = x[:, 4 * node], x[:, 4 * node + 1]
        disks.append(DiskAmplitudes(d.name, float(np.hypot(ux - ux.mean(), uy - uy.mean()).max())))
    return OrbitAmplitudes(
        bearings=tuple(bearings),
        disks=tuple(disks),
        h_min=float(min(b.h_min for b in bearings)),
        orbit_max=max(b.orbit_radius for b in bearings),
    )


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


def orbit_stability(
    system: RotorBearingSystem,
    speed: float,
    harmonics_nl: np.ndarray,
    settings: SolverConfig,
    *,
    subharmonic: int = 1,
    samples: int | None = None,
    forces: object | None = None,
) -> FloquetResult:
    """Floquet multipliers of the orbit ``harmonics_nl`` (2Nh+1, 4 nb) on the bearing DOFs.

    The model and samples of ``settings`` (``floquet_modes`` Craig-Bampton modes,
    ``stability_tolerance``; ``samples`` exponentials over the base period, default
    ``subharmonic * (floquet_samples or samples)``: the same time step as the
    synchronous orbit), at base frequency ``speed / subharmonic``; ``forces`` (the films
    at ``speed``) are built when not given; the Floquet model is the system's, kept per
    speed (:meth:`RotorBearingSystem.floquet_model`).
    ``wall_s`` is measured. Raises what the Floquet analysis raises
    (``ForceEvaluationError``, ``LinAlgError`` on overflow).
    """
    t0 = time.perf_counter()
    forces = system.forces(speed) if forces is None else forces
    model, dofs = system.floquet_model(speed, settings.floquet_modes)
    if samples is None:
        samples = subharmonic * (settings.floquet_samples or settings.samples)
    fl = orbit_floquet(
        model,
        forces,
        dofs,
        harmonics_nl,
        speed / subharmonic,
        samples,
        settings.stability_tolerance,
    )
    return dataclasses.replace(fl, wall_s=time.perf_counter() - t0)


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
        return _failed(common, "invalid input", str(err), t0)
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
    solved = dict(harmonics=hbm.harmonics, nit=hbm.nit, residual_norms=hbm.residual_norms)
    if not hbm.success:
        why = f"harmonic balance did not converge: {hbm.message}"
        return _failed(common, "not converged", why, t0, forces.n_film_solves - n_solves, **solved)
    amplitudes = orbit_amplitudes(system, hbm.harmonics, w)
    fl: FloquetResult | None = None
    if stability:
        try:
            fl = orbit_stability(
                system,
                speed,
                hbm.harmonics_nl,
                settings,
                subharmonic=subharmonic,
                samples=settings.floquet_samples or settings.samples,
                forces=forces,
            )
        except (ForceEvaluationError, np.linalg.LinAlgError) as err:  # LinAlgError: overflow
            why = f"Floquet analysis failed: {err}"
        else:
            finite = np.all(np.isfinite(fl.multipliers)) and np.isfinite(fl.spectral_radius)
            why = "" if finite else "Floquet analysis gave non-finite multipliers (overflow)"
        if why:
            n_film = forces.n_film_solves - n_solves
            return _failed(common, "stability failed", why, t0, n_film, **solved)
    return OperatingPoint(
        **common,
        **solved,
        success=True,
        status="converged",
        message=hbm.message,
        multipliers=fl.multipliers if fl is not None else np.zeros(0),
        spectral_radius=fl.spectral_radius if fl is not None else 0.0,
        stable=fl.stable if fl is not None else None,
        bifurcation=fl.bifurcation if fl is not None else None,
        amplitudes=amplitudes,
        n_film_solves=forces.n_film_solves - n_solves,
        wall_s=time.perf_counter() - t0,
    )


def _failed(
    common: dict, status: str, reason: str, t0: float, n_film: int = 0, **extra: object
) -> OperatingPoint:
    harmonics = extra.pop("harmonics", np.zeros((0, 0)))
    return OperatingPoint(
        **common,
        success=False,
        status=status,
        message=reason,
        harmonics=np.asarray(harmonics),
        multipliers=np.zeros(0),
        spectral_radius=0.0,
        stable=None,
        bifurcation=None,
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
