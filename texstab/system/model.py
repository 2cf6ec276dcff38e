"""The coupled rotor-bearing system: rotor matrices, film forces and excitation.

Equation of motion (DESIGN §3, paper eq. 8 and 11)::

    M x'' + (Kb + C_ext + Omega G) x' + (K + Omega Kc) x
        = f_gravity + f_unbalance(t) + P^T F_film(P x, P x')

where ``P`` selects the bearing DOFs ``(u_x, u_y, s_x, s_y)`` of each bearing
node.  This module only assembles; :mod:`texstab.system.operating_point` and
:mod:`texstab.system.equilibrium` solve.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from texstab.config import Config, ConfigError
from texstab.film.bearing import FilmBearing
from texstab.hbm.reduction import craig_bampton
from texstab.hbm.system import Excitation, LinearSystem
from texstab.rotor.assembly import RotorModel
from texstab.rotor.forcing import unbalance_force
from texstab.system.build import film_bearing, rotor_model
from texstab.system.forces import BearingForces
from texstab.system.jfo import MemoryBearingForces

#: Cavitation models each kind of dynamic computation implements.
CAVITATION_SUPPORT: dict[str, tuple[str, ...]] = {
    "harmonic balance": ("reynolds", "jfo"),  # solve, Floquet, continuation, studies
    "time integration": ("reynolds", "jfo"),  # simulate
    "linearised equilibrium": ("reynolds",),  # modes --support film, whirl onset
}


def check_cavitation(cfg: Config, computation: str) -> None:
    """Refuse a configuration whose bearings need a film model ``computation`` lacks.

    The mass-conserving (JFO) film is implemented for steady films
    (:func:`texstab.film.solve_jfo`), for periodic orbits (harmonic balance and
    Floquet) and in time integration (:mod:`texstab.system.jfo`); the
    linearisation of the static equilibrium has the Reynolds (Swift-Stieber) film
    only.  Running
    them with ``cavitation: jfo`` would answer with another model than the one asked
    for, so it is an error.

    Raises:
        ConfigError: naming ``bearings[i].cavitation`` of the first such bearing.
    """
    models = CAVITATION_SUPPORT[computation]
    for i, b in enumerate(cfg.bearings):
        if b.cavitation not in models:
            raise ConfigError(
                f"bearings[{i}].cavitation",
                f"bearing {b.name!r} asks for cavitation model {b.cavitation!r}, which "
                f"texstab's {computation} does not implement (it has "
                + ", ".join(models)
                + "): set `cavitation: reynolds` for this computation",
            )


@dataclass(frozen=True, eq=False)
class RotorBearingSystem:
    """A configured rotor on its film bearings.

    Attributes:
        config: the validated configuration.
        rotor: assembled rotor (N DOFs).
        films: one film model per bearing, in configuration order.
        bearing_nodes: rotor node of each bearing centre.
        nl_dofs: (4 nb,) rotor DOFs of the bearings, ``(ux, uy, sx, sy)`` per bearing.
    """

    config: Config
    rotor: RotorModel
    films: tuple[FilmBearing, ...]
    bearing_nodes: tuple[int, ...]
    nl_dofs: np.ndarray
    _floquet_models: dict = field(default_factory=dict, init=False, repr=False)
    _linear: dict = field(default_factory=dict, init=False, repr=False)

    @classmethod
    def from_config(cls, cfg: Config) -> RotorBearingSystem:
        """The coupled system of ``cfg`` (each computation checks the cavitation models
        it implements, :func:`check_cavitation`)."""
        if not cfg.bearings:
            raise ConfigError(
                "bearings", "the rotor-bearing system needs a bearing: none is configured"
            )
        rotor = rotor_model(cfg)
        nodes = tuple(rotor.node_at(b.position) for b in cfg.bearings)
        nl = np.array([4 * n + k for n in nodes for k in range(4)], dtype=int)
        films = tuple(film_bearing(cfg, i) for i in range(len(cfg.bearings)))
        return cls(config=cfg, rotor=rotor, films=films, bearing_nodes=nodes, nl_dofs=nl)

    @property
    def bearing_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.config.bearings)

    def linear(self, speed: float) -> LinearSystem:
        """Rotor matrices at shaft speed ``speed`` (rad/s), built once per speed and kept
        (read-only; a threshold search asks for them at every point)."""
        key = float(speed)
        if key not in self._linear:
            if len(self._linear) > 16:
                self._linear.clear()
            self._linear[key] = LinearSystem(
                M=self.rotor.M, C=self.rotor.damping(speed), K=self.rotor.stiffness(speed)
            )
        return self._linear[key]

    def floquet_model(self, speed: float, modes: int | None) -> tuple[LinearSystem, np.ndarray]:
        """The Floquet model at ``speed`` (rad/s) and where the bearing DOFs sit in it:
        the full linear system (``modes`` None) or its Craig-Bampton reduction with
        ``modes`` fixed-interface modes, built once per speed and kept (a threshold
        search or a branch asks for it at every point)."""
        key = (float(speed), modes)
        if key not in self._floquet_models:
            if len(self._floquet_models) > 16:
                self._floquet_models.clear()
            linear = self.linear(speed)
            if modes is None:
                model = (linear, self.nl_dofs)
            else:
                n_interior = self.rotor.n_dof - self.nl_dofs.size
                cb = craig_bampton(linear, self.nl_dofs, min(modes, n_interior))
                model = (cb.system, np.arange(self.nl_dofs.size))
            self._floquet_models[key] = model
        return self._floquet_models[key]

    @property
    def cavitation(self) -> tuple[str, ...]:
        """Cavitation model of each bearing."""
        return tuple(b.cavitation for b in self.config.bearings)

    def forces(self, speed: float) -> BearingForces | MemoryBearingForces:
        """A fresh film-force object (own warm-start cache) at ``speed`` (rad/s).

        Memoryless (:class:`BearingForces`) when every bearing has Reynolds
        cavitation; a force with memory (:class:`MemoryBearingForces`, periodic
        films) as soon as one is mass-conserving.
        """
        if all(c == "reynolds" for c in self.cavitation):
            return BearingForces(self.films, speed, self.bearing_names)
        return MemoryBearingForces(self.films, speed, self.bearing_names, self.cavitation)

    def unbalance_harmonics(
        self, speed: float, unbalance: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Cosine and sine parts (N,) of the total unbalance force at ``speed``.

        ``unbalance`` (kg m), when given, replaces the magnitude of the first
        configured unbalance (the study and command parameter); others stay.
        """
        n = self.rotor.n_dof
        c = np.zeros(n)
        s = np.zeros(n)
        items = list(self.config.unbalance)
        if unbalance is not None:
            if not items:
                raise ValueError(
                    "no unbalance is configured: add an `unbalance` entry to set "
                    "its position and phase"
                )
            if not (np.isfinite(unbalance) and unbalance >= 0):
                raise ValueError(f"unbalance must be a non-negative number, got {unbalance!r}")
            items[0] = type(items[0])(
                position=items[0].position, magnitude=float(unbalance), phase=items[0].phase
            )
        for u in items:
            cu, su = unbalance_force(self.rotor, u.position, u.magnitude, u.phase, speed)
            c += cu
            s += su
        return c, s

    def excitation(
        self, speed: float, unbalance: float | None = None, subharmonic: int = 1
    ) -> Excitation:
        """Gravity (harmonic 0) and unbalance on harmonic ``subharmonic`` of w."""
        c, s = self.unbalance_harmonics(speed, unbalance)
        static = (
            self.rotor.gravity_load * (self.config.gravity / self.rotor.gravity)
            if self.rotor.gravity
            else np.zeros(self.rotor.n_dof)
        )
        return Excitation.from_components(
            self.rotor.n_dof, static=static, cos={subharmonic: c}, sin={subharmonic: s}
        )

    def static_excitation(self) -> Excitation:
        """Gravity only (harmonic 0)."""
        static = (
            self.rotor.gravity_load * (self.config.gravity / self.rotor.gravity)
            if self.rotor.gravity
            else np.zeros(self.rotor.n_dof)
        )
        return Excitation.from_components(self.rotor.n_dof, static=static)
