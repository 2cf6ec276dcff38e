"""The typed configuration: frozen dataclasses, one per YAML section.

Each field carries its YAML key, its dimension (values with units are written
``"10 um"`` and stored in SI), its default and a short description, in the
field metadata read by :mod:`texstab.config.build` and by the generator of
``docs/configuration.md``.  Numerics receive these objects, never raw dicts.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field
from typing import Any

Check = Callable[[Any], str | None]


def positive(x: float) -> str | None:
    return None if x > 0 else "must be positive"


def nonnegative(x: float) -> str | None:
    return None if x >= 0 else "must not be negative"


def at_least(n: int) -> Check:
    def check(x: int) -> str | None:
        return None if x >= n else f"must be at least {n}"

    return check


def poisson(x: float) -> str | None:
    return None if 0.0 <= x < 0.5 else "a Poisson ratio must lie in [0, 0.5)"


def below_one(x: float) -> str | None:
    if not 0.0 <= x:
        return "must not be negative"
    if x >= 1.0:
        return (
            "texture amplitude hr/C must be below 1: a texture as deep as the clearance "
            "touches the journal even when it is centred"
        )
    return None


def finite(x: float) -> str | None:
    return None if math.isfinite(x) else "must be a finite number"


def spec(
    dimension: str | None = None,
    *,
    default: Any = MISSING,
    check: Check | None = None,
    doc: str = "",
    choices: tuple[str, ...] | None = None,
    unit: str | None = None,
) -> Any:
    """A dataclass field with its configuration metadata.

    ``dimension`` names an entry of :data:`texstab.config.units.DIMENSIONS`;
    ``default`` is given as it would be written in YAML (``"0 mm"``) so that
    the docs show it that way; it is parsed like a user value.
    """
    meta = {
        "dimension": dimension,
        "check": check,
        "doc": doc,
        "choices": choices,
        "yaml_default": default,
        "unit": unit,
    }
    if default is MISSING:
        return field(metadata=meta)
    return field(default=None, metadata=meta)


@dataclass(frozen=True, kw_only=True)
class MaterialConfig:
    """An isotropic elastic material with viscous internal damping."""

    youngs_modulus: float = spec("modulus", check=positive, doc="Young's modulus E")
    poisson_ratio: float = spec(
        None, check=poisson, doc="Poisson ratio nu (shear modulus E/(2(1+nu)))"
    )
    density: float = spec("density", check=positive, doc="mass density")
    internal_damping: float = spec(
        "time",
        default="0 s",
        check=nonnegative,
        doc="viscous internal damping eta in sigma = E (eps + eta deps/dt); Kb = eta K",
    )


@dataclass(frozen=True, kw_only=True)
class ShaftSectionConfig:
    """A cylindrical (possibly hollow) piece of shaft; sections are laid end to end from 0."""

    length: float = spec("length", check=positive, doc="axial length of the section")
    outer_radius: float = spec("length", check=positive, doc="outer radius")
    inner_radius: float = spec("length", default="0 mm", check=nonnegative, doc="bore radius")
    material: str = spec(doc="name of an entry of `materials`")
    element_length: float | None = spec(
        "length",
        default=None,
        check=positive,
        doc="maximum finite-element length in this section (default: shaft.max_element_length)",
    )
    elements: int | None = spec(
        default=None,
        check=at_least(1),
        doc="minimum number of elements in this section (alternative to element_length)",
    )


@dataclass(frozen=True, kw_only=True)
class ShaftConfig:
    """The shaft: sections from the coupling end (axial position 0) onwards."""

    sections: tuple[ShaftSectionConfig, ...] = spec(doc="list of sections, in axial order")
    max_element_length: float = spec(
        "length", default="5 mm", check=positive, doc="default maximum element length"
    )


@dataclass(frozen=True, kw_only=True)
class DiskConfig:
    """A rigid disk: either its geometry and material, or its mass and inertias."""

    name: str = spec(default="", doc="label used in outputs (default disk-1, disk-2, ...)")
    position: float = spec("length", check=nonnegative, doc="axial position of the disk centre")
    material: str | None = spec(default=None, doc="material name (geometric disk)")
    outer_radius: float | None = spec(
        "length", default=None, check=positive, doc="outer radius (geometric disk)"
    )
    inner_radius: float | None = spec(
        "length",
        default=None,
        check=nonnegative,
        doc="bore radius (geometric disk; default: the shaft radius, i.e. bored to the shaft)",
    )
    length: float | None = spec(
        "length", default=None, check=positive, doc="axial length (geometric disk)"
    )
    mass: float | None = spec("mass", default=None, check=positive, doc="mass (lumped disk)")
    diametral_inertia: float | None = spec(
        "inertia",
        default=None,
        check=nonnegative,
        doc="diametral moment of inertia about the centre (lumped disk)",
    )
    polar_inertia: float | None = spec(
        "inertia", default=None, check=nonnegative, doc="polar moment of inertia (lumped disk)"
    )


@dataclass(frozen=True, kw_only=True)
class CouplingConfig:
    """A coupling or spring to ground, isotropic in x and y."""

    name: str = spec(default="", doc="label (default coupling-1, ...)")
    position: float = spec("length", check=nonnegative, doc="axial position")
    radial_stiffness: float = spec("stiffness", check=nonnegative, doc="translational stiffness")
    angular_stiffness: float = spec(
        "angular_stiffness",
        default="0 N*m/rad",
        check=nonnegative,
        doc="bending (slope) stiffness; the paper's 0.014 N m/deg is read as N m per degree",
    )
    radial_damping: float = spec(
        "damping", default="0 N*s/m", check=nonnegative, doc="translational damping"
    )
    angular_damping: float = spec(
        "angular_damping", default="0 N*m*s/rad", check=nonnegative, doc="bending (slope) damping"
    )


#: Textures with closed-form flow factors (paper Table 1).
CLOSED_FORM_TEXTURES = ("smooth", "transverse", "longitudinal")
#: Textures whose flow factors come from the homogenization cell problems, tabulated
#: over the film and cached on disk (names of ``texstab.film.cell.REGISTRY``).
CELL_TEXTURES = (
    "dimples",
    "grooves",
    "sinusoid_2d",
    "sinusoid_transverse",
    "sinusoid_longitudinal",
)
TEXTURE_KINDS = CLOSED_FORM_TEXTURES + CELL_TEXTURES
GROOVE_DIRECTIONS = ("transverse", "longitudinal")


def open_interval(lo: float, hi: float) -> Check:
    def check(x: float) -> str | None:
        return None if lo < x < hi else f"must lie strictly between {lo:g} and {hi:g}"

    return check


@dataclass(frozen=True, kw_only=True)
class TextureConfig:
    """A periodic texture of the bearing surface (homogenized)."""

    kind: str = spec(
        default="smooth",
        choices=TEXTURE_KINDS,
        doc="smooth; transverse (sinusoid along theta) or longitudinal (sinusoid along z), "
        "closed forms; dimples, grooves, sinusoid_2d, sinusoid_transverse, "
        "sinusoid_longitudinal: numerical cell problems, tabulated and cached on disk",
    )
    amplitude: float = spec(
        default=0.0,
        check=below_one,
        doc="texture amplitude hr/C (fraction of the clearance): the sinusoid amplitude, or "
        "the depth of the dimples or grooves",
    )
    dimple_radius: float | None = spec(
        default=None,
        check=open_interval(0.0, 0.5),
        doc="dimples only: radius of the circular dimple as a fraction of the (square) "
        "texture cell, in (0, 0.5); none: 0.3",
    )
    groove_width: float | None = spec(
        default=None,
        check=open_interval(0.0, 1.0),
        doc="grooves only: groove width as a fraction of the texture period, in (0, 1); none: 0.5",
    )
    groove_direction: str | None = spec(
        default=None,
        choices=GROOVE_DIRECTIONS,
        doc="grooves only: transverse (grooves parallel to the axis, the gap varies along "
        "theta) or longitudinal (grooves along the sliding direction, the gap varies along z); "
        "none: transverse",
    )
    cell_resolution: int | None = spec(
        default=None,
        check=at_least(8),
        doc="cell-problem textures only: finite volumes per side of the unit cell; none: 64",
    )


@dataclass(frozen=True, kw_only=True)
class FilmMeshConfig:
    """The film grid of one bearing."""

    n_theta: int = spec(default=48, check=at_least(8), doc="cells around the circumference")
    n_zeta: int = spec(default=12, check=at_least(2), doc="cells along the bearing length")


@dataclass(frozen=True, kw_only=True)
class BearingConfig:
    """A plain or textured hydrodynamic journal bearing (the journal is the shaft)."""

    name: str = spec(default="", doc="label (default A, B, C, ...)")
    position: float = spec("length", check=nonnegative, doc="axial position of the bearing centre")
    length: float = spec("length", check=positive, doc="bearing length L")
    clearance: float = spec("length", check=positive, doc="radial clearance C")
    viscosity: float = spec(
        "viscosity", check=positive, doc="dynamic viscosity mu of the lubricant"
    )
    ambient_pressure: float = spec(
        "pressure", default="0 bar", doc="pressure at the bearing edges (gauge)"
    )
    cavitation_pressure: float = spec(
        "pressure", default="-1 bar", doc="cavitation pressure (gauge); must be below ambient"
    )
    texture: TextureConfig = spec(default={}, doc="surface texture")
    mesh: FilmMeshConfig = spec(default={}, doc="film grid")
    cavitation: str = spec(
        default="reynolds",
        choices=("reynolds", "jfo"),
        doc=(
            "cavitation model: reynolds (Swift-Stieber LCP) or jfo (mass-conserving: "
            "bearing, solve, simulate and studies; modes --support film refuses it)"
        ),
    )


@dataclass(frozen=True, kw_only=True)
class UnbalanceConfig:
    """A mass unbalance m*e at a position, rotating with the shaft."""

    position: float = spec("length", check=nonnegative, doc="axial position")
    magnitude: float = spec("unbalance", check=nonnegative, doc="unbalance m e")
    phase: float = spec("angle", default="0 deg", doc="angular position at t = 0, from x towards y")


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """Numerical settings of the harmonic balance and stability solvers."""

    harmonics: int = spec(default=5, check=at_least(1), doc="number of harmonics Nh")
    samples: int = spec(
        default=32, check=at_least(4), doc="AFT time samples per period Nt (>= 2 Nh + 1)"
    )
    tolerance: float = spec(
        default=1e-8, check=positive, doc="Newton tolerance on the relative residual"
    )
    max_iterations: int = spec(default=40, check=at_least(1), doc="Newton iteration limit")
    floquet_modes: int | None = spec(
        default=16,
        check=at_least(0),
        doc="fixed-interface modes of the Craig-Bampton model used for Floquet multipliers "
        "(none: the full model)",
    )
    floquet_samples: int | None = spec(
        default=None,
        check=at_least(4),
        doc="matrix exponentials per period for the monodromy (default: `samples`)",
    )
    stability_tolerance: float = spec(
        default=1e-6, check=positive, doc="an orbit is unstable when max |multiplier| > 1 + this"
    )


@dataclass(frozen=True, kw_only=True)
class Config:
    """A complete texstab configuration: rotor, bearings, operating point, solver."""

    name: str = spec(default="", doc="name of this configuration, shown in outputs")
    materials: dict[str, MaterialConfig] = spec(doc="named materials")
    shaft: ShaftConfig = spec(doc="the shaft")
    disks: tuple[DiskConfig, ...] = spec(default=[], doc="rigid disks")
    couplings: tuple[CouplingConfig, ...] = spec(default=[], doc="couplings and springs to ground")
    bearings: tuple[BearingConfig, ...] = spec(default=[], doc="hydrodynamic journal bearings")
    unbalance: tuple[UnbalanceConfig, ...] = spec(default=[], doc="mass unbalances")
    gravity: float = spec(
        "acceleration",
        default="9.81 m/s^2",
        check=nonnegative,
        doc="gravitational acceleration, acting along -y",
    )
    speed: float | None = spec(
        "angular_speed",
        default=None,
        check=positive,
        doc="shaft speed Omega (commands may override it)",
    )
    solver: SolverConfig = spec(default={}, doc="solver settings")
    study: StudyConfig | None = spec(
        default=None, doc="parametric study definition (see the study section)"
    )

    @property
    def shaft_length(self) -> float:
        """Total shaft length (m)."""
        return sum(s.length for s in self.shaft.sections)

    def shaft_radius_at(self, position: float) -> float:
        """Outer shaft radius (m) at an axial position; at a section joint, the larger one."""
        z = 0.0
        radius = 0.0
        for s in self.shaft.sections:
            if z - 1e-12 <= position <= z + s.length + 1e-12:
                radius = max(radius, s.outer_radius)
            z += s.length
        return radius


from .study import StudyConfig  # noqa: E402  (study.py builds on the classes above)
