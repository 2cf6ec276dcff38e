"""Hydrodynamic film of a plain or textured journal bearing.

Homogenized Reynolds equation on a periodic finite-volume grid, Reynolds (Swift-Stieber)
cavitation as a linear complementarity problem solved by a primal-dual active set method
on a Cholesky factorisation (banded, or a nested-dissection sparse factor on fine
meshes), generalised forces on the journal (two forces, two
moments) with exact Jacobians, steady bearing characteristics, numerical cell problems
for arbitrary periodic textures (``cell``), the same textures drawn on the grid with a
stated number of periods to check homogenization (``deterministic``), mass-conserving
JFO cavitation, steady
(``jfo``) and transient (``transient``), and the periodic film along a prescribed
journal motion with either model (``periodic``). Bearing characteristics with either
cavitation model, aligned or tilted, at an eccentricity or under a load
(``bearing_characteristics``, ``design_chart``: ``steady``), and the eight coefficients
versus speed (``coefficients_over_speed``: ``coefficients``). A texture's factors from cell
problems, table and closed form side by side: ``FactorSources`` (``factor_check``). The
discrete operator is defined once, in ``reynolds``.

Submodules ``flow_factors`` and ``characteristics`` hold the functions of the same
name (not re-exported here, so that the module names stay importable). This package
imports neither :mod:`texstab.rotor` nor :mod:`texstab.config`.
"""

from texstab.film.bearing import BatchResult, FilmBearing, FilmSolution
from texstab.film.characteristics import BearingCharacteristics, characteristics_at, equilibrium
from texstab.film.coefficients import CoefficientTable, coefficients_over_speed
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.factor_check import FactorComparison, FactorSources
from texstab.film.flow_factors import FlowFactors, Texture
from texstab.film.jfo import JfoSolution, solve_jfo
from texstab.film.mesh import FilmMesh
from texstab.film.periodic import PeriodicFilm, periodic_film
from texstab.film.steady import (
    bearing_characteristics,
    design_chart,
    jfo_jacobian,
    jfo_stiffness,
    load_equilibrium,
    vertical_load_angle,
)
from texstab.film.transient import JfoStep, jfo_step

__all__ = [
    "BatchResult",
    "BearingCharacteristics",
    "CoefficientTable",
    "FactorComparison",
    "FactorSources",
    "FilmBearing",
    "FilmContactError",
    "FilmConvergenceError",
    "FilmMesh",
    "FilmSolution",
    "FlowFactors",
    "JfoSolution",
    "JfoStep",
    "PeriodicFilm",
    "Texture",
    "bearing_characteristics",
    "characteristics_at",
    "coefficients_over_speed",
    "design_chart",
    "equilibrium",
    "jfo_jacobian",
    "jfo_step",
    "jfo_stiffness",
    "load_equilibrium",
    "periodic_film",
    "solve_jfo",
    "vertical_load_angle",
]
