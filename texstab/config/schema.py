"""The typed configuration: frozen dataclasses, one per YAML section.

Each field carries its YAML key, its dimension (values with units are written
``"10 um"`` in YAML and stored in SI), its default, its limits and a short
description, in the field metadata (:func:`spec`), read by
:mod:`texstab.config.build` and by the generator of ``docs/configuration.md``.
The defaults are the dataclass defaults, so ``SolverConfig(harmonics=7)`` is a
complete object, and every object is validated when it is constructed, with
the same messages as the YAML path (naming the key).  Numerics receive these
objects, never raw dicts.

From Python, dimensional values are SI numbers (``clearance=10e-6``) or strings
with a unit as in YAML (``clearance="10 um"``).  Every class has
:meth:`Section.replace` for typed variation of any nested parameter, e.g.
``cfg.replace("bearings[0].clearance", 12e-6)``; ``dataclasses.replace``
re-validates too.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import types
import typing
import unicodedata
from collections.abc import Callable, Mapping
from dataclasses import MISSING, dataclass, field
from typing import Any

from .limits import MAGNITUDES, MAX_ELEMENTS, MAX_FILM_CELLS, MAX_NAME_LENGTH
from .source import ConfigError
from .units import DIMENSIONS, SI_UNITS, UnitError, parse_quantity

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


def name_check(x: str) -> str | None:
    """A name shown in outputs and used in result files: printable, no path separator."""
    if any(unicodedata.category(c).startswith("C") for c in x):
        return "a name must not contain control characters (such as NUL or newline)"
    if "/" in x or "\\" in x:
        return "a name must not contain a path separator (/ or \\)"
    if x in (".", "..") or ".." in x:
        return "a name must not contain '..'"
    if len(x) > MAX_NAME_LENGTH:
        return f"a name must not be longer than {MAX_NAME_LENGTH} characters"
    return None


#: What :func:`name_check` allows, for the docs.
NAME_LIMITS = f"printable; no `/`, `\\` or `..`; at most {MAX_NAME_LENGTH} characters"


def spec(
    dimension: str | None = None,
    *,
    default: Any = MISSING,
    check: Check | None = None,
    doc: str = "",
    choices: tuple[str, ...] | None = None,
    unit: str | None = None,
    bounds: tuple[float, float] | None = None,
    limits: str = "",
) -> Any:
    """A dataclass field with its configuration metadata.

    ``dimension`` names an entry of :data:`texstab.config.units.DIMENSIONS`;
    ``default`` is given as it would be written in YAML (``"0 mm"``, ``5``,
    ``None``, ``[]``) so that the docs show it that way, or as an instance for
    a nested section; the dataclass default is its typed (SI) value.
    ``bounds`` is the (smallest, largest) magnitude of a non-zero value in SI
    (0: no lower limit); it defaults to the dimension's entry of
    :data:`texstab.config.limits.MAGNITUDES`.  ``limits`` describes, for the
    docs, a limit that ``check`` enforces and ``bounds`` cannot express.
    """
    if bounds is None and dimension is not None:
        bounds = MAGNITUDES[dimension]
    meta = {
        "dimension": dimension,
        "check": check,
        "doc": doc,
        "choices": choices,
        "yaml_default": default,
        "unit": unit,
        "bounds": bounds,
        "limits": limits,
    }
    if default is MISSING:
        return field(metadata=meta)
    if dimension is not None and isinstance(default, str):
        value = parse_quantity(default, dimension)
    elif isinstance(default, list):
        value = tuple(default)
    else:
        value = default
    return field(default=value, metadata=meta)


def field_problem(meta: Mapping[str, Any], value: Any) -> str | None:
    """What is wrong with a typed field value (its check, then its limits), or None."""
    check = meta.get("check")
    if check is not None:
        problem = check(value)
        if problem:
            return problem
    bounds = meta.get("bounds")
    if bounds is not None and isinstance(value, int | float) and value != 0:
        lo, hi = bounds
        unit = SI_UNITS.get(meta.get("dimension") or "", "")
        unit = f" {unit}" if unit else ""
        if abs(value) > hi:
            limit = f"{hi:g}" if isinstance(hi, float) else f"{hi:,}"
            return f"exceeds the limit {limit}{unit} of this key (limits: docs/configuration.md)"
        if abs(value) < lo:
            return (
                f"is below the smallest magnitude {lo:g}{unit} of this key "
                "(limits: docs/configuration.md)"
            )
    return None


def describe(raw: Any) -> str:
    """A value as an error message names it: 'nothing', 'a list', "str 'x'"."""
    if raw is None:
        return "nothing"
    if isinstance(raw, dict):
        return "a mapping"
    if isinstance(raw, list):
        return "a list"
    return f"{type(raw).__name__} {raw!r}"


def _optional_inner(tp: Any) -> Any:
    return next(a for a in typing.get_args(tp) if a is not type(None))


def shown(raw: Any) -> str:
    """A raw value as an error message shows it: as written, or quoted if unprintable."""
    text = str(raw)
    return text if text.isprintable() else repr(raw)


def _show(value: Any, dimension: str | None) -> str:
    if dimension is not None and isinstance(value, float):
        return f"{value:g} {SI_UNITS[dimension]}"
    return f"{value:g}" if isinstance(value, float) else str(value)


def coerce(tp: Any, value: Any, path: str, meta: Mapping[str, Any]) -> Any:
    """A Python value checked and converted to the annotated type (SI for dimensions).

    Dimensional values are numbers in SI or strings with a unit (``"10 um"``);
    lists become tuples.  Raises :class:`ConfigError` naming ``path``.
    """
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        return coerce(_optional_inner(tp), value, path, meta)
    dimension = meta.get("dimension")
    if dimension is not None:
        if isinstance(value, str):
            try:
                out: Any = parse_quantity(value, dimension)
            except UnitError as exc:
                raise ConfigError(path, str(exc)) from None
        elif isinstance(value, numbers.Real) and not isinstance(value, bool):
            out = float(value)
        else:
            name = dimension.replace("_", " ")
            raise ConfigError(
                path,
                f"expected a {name} (a number in {SI_UNITS[dimension]}, or a string with a "
                f"unit such as '1 {DIMENSIONS[dimension][1]}'), got {describe(value)}",
            )
        if not math.isfinite(out):
            raise ConfigError(path, "must be a finite number")
    elif origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(path, f"expected a list, got {describe(value)}")
        item_type = typing.get_args(tp)[0]
        return tuple(coerce(item_type, v, f"{path}[{i}]", {}) for i, v in enumerate(value))
    elif origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(path, f"expected a mapping of names, got {describe(value)}")
        item_type = typing.get_args(tp)[1]
        if item_type is Any:
            return dict(value)
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ConfigError(path, f"keys must be strings, got {k!r}")
            out[k] = coerce(item_type, v, f"{path}.{k}" if path else k, {})
        return out
    elif dataclasses.is_dataclass(tp):
        if not isinstance(value, tp):
            raise ConfigError(path, f"expected a {tp.__name__}, got {describe(value)}")
        return value
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ConfigError(path, f"expected a number, got {describe(value)}")
        out = float(value)
        if not math.isfinite(out):
            raise ConfigError(path, "must be a finite number")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ConfigError(path, f"expected an integer, got {describe(value)}")
        out = int(value)
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(path, f"expected a string, got {describe(value)}")
        out = value
        choices = meta.get("choices")
        if choices and out not in choices:
            raise ConfigError(path, f"{out!r} is not one of {', '.join(choices)}")
    elif tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, f"expected true or false, got {describe(value)}")
        out = value
    elif tp is Any:
        return value
    else:  # pragma: no cover - a schema error, not a user error
        raise TypeError(f"unsupported schema type {tp!r} at {path}")
    problem = field_problem(meta, out)
    if problem:
        given = shown(value) if isinstance(value, str) else _show(out, dimension)
        raise ConfigError(path, f"{problem}, got {given}")
    return out


@functools.cache
def typed_fields(cls: type) -> tuple[tuple[dataclasses.Field, Any], ...]:
    """(field, resolved type hint) of a configuration dataclass, in order."""
    hints = typing.get_type_hints(cls)
    return tuple((f, hints[f.name]) for f in dataclasses.fields(cls))


class Section:
    """Base of the configuration dataclasses: checked on construction, varied by path.

    Construction checks and converts every field (:func:`coerce`), then the
    checks involving several fields (:meth:`_check`); errors are
    :class:`ConfigError` naming the key, as from YAML.
    """

    def __post_init__(self) -> None:
        for f, tp in typed_fields(type(self)):
            value = getattr(self, f.name)
            new = coerce(tp, value, f.name, f.metadata)
            if new is not value:
                object.__setattr__(self, f.name, new)
        self._check()

    def _check(self) -> None:
        """Checks that involve several fields (none by default)."""

    def replace(self, changes: str | Mapping[str, Any] | None = None, value: Any = MISSING,
                /, **fields: Any) -> typing.Self:
        """A validated copy with some parameters changed, at any depth.

        ``cfg.replace(speed=3000.0)`` (fields of this object, like
        :func:`dataclasses.replace`), ``cfg.replace("bearings[0].clearance", 12e-6)``
        (one path, as in ``--set``; ``[*]`` means every item of a list), or
        ``cfg.replace({"bearings[*].clearance": "12 um", "solver.harmonics": 7})``.
        Values are typed: SI numbers or strings with a unit, configuration objects
        for sections.  The result is validated like a new object.
        """
        from .variation import replace_paths

        if isinstance(changes, str):
            if value is MISSING:
                raise TypeError("replace(path, value): the value is missing")
            changes = {changes: value}
        elif value is not MISSING:
            raise TypeError("replace(path, value) takes a path string first")
        return replace_paths(self, {**(changes or {}), **fields})


@dataclass(frozen=True, kw_only=True)
class MaterialConfig(Section):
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
class ShaftSectionConfig(Section):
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
        bounds=(0, MAX_ELEMENTS),
        doc="minimum number of elements in this section (alternative to element_length)",
    )


@dataclass(frozen=True, kw_only=True)
class ShaftConfig(Section):
    """The shaft: sections from the coupling end (axial position 0) onwards."""

    sections: tuple[ShaftSectionConfig, ...] = spec(doc="list of sections, in axial order")
    max_element_length: float = spec(
        "length", default="5 mm", check=positive, doc="default maximum element length"
    )


@dataclass(frozen=True, kw_only=True)
class DiskConfig(Section):
    """A rigid disk: either its geometry and material, or its mass and inertias."""

    name: str = spec(
        default="",
        check=name_check,
        limits=NAME_LIMITS,
        doc="label used in outputs (default disk-1, disk-2, ...)",
    )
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
class CouplingConfig(Section):
    """A coupling or spring to ground, isotropic in x and y."""

    name: str = spec(
        default="", check=name_check, limits=NAME_LIMITS, doc="label (default coupling-1, ...)"
    )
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
#: Texture keys that belong to some kinds only.
TEXTURE_KEY_KINDS: dict[str, tuple[str, ...]] = {
    "dimple_radius": ("dimples",),
    "groove_width": ("grooves",),
    "groove_direction": ("grooves",),
    "cell_resolution": CELL_TEXTURES,
    "axial_periods": ("dimples", "sinusoid_2d"),
}
TEXTURE_MODELS = ("homogenized", "deterministic")
#: Texture keys of the deterministic model only.
DETERMINISTIC_KEYS = ("periods", "axial_periods", "cells_per_period")
#: Texture kinds varying along the axis only (their periods count along the axis).
AXIAL_TEXTURES = ("longitudinal", "sinusoid_longitudinal")
#: Default and smallest number of grid cells per period of a deterministic texture
#: (the values of texstab.film.deterministic, which config does not import).
CELLS_PER_PERIOD = 8
MIN_CELLS_PER_PERIOD = 4
SQUARE_CELL_TOLERANCE = 0.02


def open_interval(lo: float, hi: float) -> Check:
    def check(x: float) -> str | None:
        return None if lo < x < hi else f"must lie strictly between {lo:g} and {hi:g}"

    return check


@dataclass(frozen=True, kw_only=True)
class TextureConfig(Section):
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
        bounds=(0, 1024),
        doc="cell-problem textures only: finite volumes per side of the unit cell; none: 64",
    )
    model: str = spec(
        default="homogenized",
        choices=TEXTURE_MODELS,
        doc="homogenized (flow factors: infinitely many periods) or deterministic (the "
        "texture drawn on the film grid with a stated number of periods, to check "
        "homogenization)",
    )
    periods: int | None = spec(
        default=None,
        check=at_least(1),
        bounds=(0, 4096),
        doc="deterministic only (required): texture periods around the circumference, or "
        "along the axis for the longitudinal kinds (longitudinal, sinusoid_longitudinal, "
        "grooves with groove_direction longitudinal)",
    )
    axial_periods: int | None = spec(
        default=None,
        check=at_least(1),
        bounds=(0, 4096),
        doc="deterministic dimples and sinusoid_2d only (required): periods along the axis; "
        "the cell 2 pi R/periods x L/axial_periods must be square within 2 %",
    )
    cells_per_period: int | None = spec(
        default=None,
        check=at_least(MIN_CELLS_PER_PERIOD),
        bounds=(0, 1024),
        doc="deterministic only: film cells per texture period along each direction the "
        f"texture varies in; that grid count is periods x cells_per_period (mesh.n_theta or "
        f"mesh.n_zeta is not used there); none: {CELLS_PER_PERIOD}",
    )

    def _check(self) -> None:
        if self.kind == "smooth" and self.amplitude != 0:
            raise ConfigError("amplitude", "a smooth bearing has no texture amplitude")
        for key, kinds in TEXTURE_KEY_KINDS.items():
            if getattr(self, key) is not None and self.kind not in kinds:
                raise ConfigError(
                    key,
                    f"{key} applies only to texture kind {', '.join(kinds)}; "
                    f"this texture is {self.kind!r}",
                )
        if self.model == "homogenized":
            for key in DETERMINISTIC_KEYS:
                if getattr(self, key) is not None:
                    raise ConfigError(key, f"{key} applies only to model: deterministic")
            return
        if self.kind == "smooth":
            raise ConfigError("model", "a smooth bearing has no texture to resolve")
        if self.cell_resolution is not None:
            raise ConfigError(
                "cell_resolution",
                "cell_resolution applies only to model: homogenized (a deterministic texture "
                "is drawn on the film grid: cells_per_period)",
            )
        if self.periods is None:
            raise ConfigError("periods", "a deterministic texture needs its number of periods")
        if self.kind in ("dimples", "sinusoid_2d") and self.axial_periods is None:
            raise ConfigError(
                "axial_periods", f"a deterministic {self.kind} texture needs its axial periods"
            )

    @property
    def axial(self) -> bool:
        """The texture varies along the axis only (its ``periods`` count along the axis)."""
        return self.kind in AXIAL_TEXTURES or (
            self.kind == "grooves" and self.groove_direction == "longitudinal"
        )

    def grid_cells(self, n_theta: int, n_zeta: int) -> tuple[int, int]:
        """Film grid ``(n_theta, n_zeta)`` of a bearing with this texture and the configured
        mesh: a deterministic texture sets the count along each direction it varies in to
        ``periods x cells_per_period``."""
        if self.model == "homogenized" or self.periods is None:
            return n_theta, n_zeta
        c = CELLS_PER_PERIOD if self.cells_per_period is None else self.cells_per_period
        if self.axial:
            return n_theta, self.periods * c
        if self.axial_periods is not None:
            return self.periods * c, self.axial_periods * c
        return self.periods * c, n_zeta

    @property
    def label(self) -> str:
        """How study points name this texture: ``smooth``, ``<kind> <amplitude>``, or
        ``<kind> <amplitude> deterministic <periods>[x<axial_periods>]``."""
        if self.kind == "smooth":
            return "smooth"
        if self.model == "homogenized":
            return f"{self.kind} {self.amplitude:g}"
        k = f"{self.periods}" + ("" if self.axial_periods is None else f"x{self.axial_periods}")
        c = "" if self.cells_per_period is None else f" c{self.cells_per_period}"
        return f"{self.kind} {self.amplitude:g} deterministic {k}{c}"


@dataclass(frozen=True, kw_only=True)
class FilmMeshConfig(Section):
    """The film grid of one bearing."""

    n_theta: int = spec(
        default=48, check=at_least(8), bounds=(0, 4096), doc="cells around the circumference"
    )
    n_zeta: int = spec(
        default=24,
        check=at_least(2),
        bounds=(0, 4096),
        doc="cells along the bearing length (default 24: the thresholds of the paper's Fig. 5 "
        "and 6 within 0.3 % of their mesh limit, docs/reproduction.md#default-mesh)",
    )

    def _check(self) -> None:
        if self.n_theta * self.n_zeta > MAX_FILM_CELLS:
            raise ConfigError(
                "n_zeta",
                f"{self.n_theta} x {self.n_zeta} = {self.n_theta * self.n_zeta} film cells "
                f"exceed the limit of {MAX_FILM_CELLS} per bearing",
            )


@dataclass(frozen=True, kw_only=True)
class BearingConfig(Section):
    """A plain or textured hydrodynamic journal bearing (the journal is the shaft)."""

    name: str = spec(
        default="", check=name_check, limits=NAME_LIMITS, doc="label (default A, B, C, ...)"
    )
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
    texture: TextureConfig = spec(default=TextureConfig(), doc="surface texture")
    mesh: FilmMeshConfig = spec(default=FilmMeshConfig(), doc="film grid")
    cavitation: str = spec(
        default="reynolds",
        choices=("reynolds", "jfo"),
        doc=(
            "cavitation model: reynolds (Swift-Stieber LCP) or jfo (mass-conserving: "
            "bearing, solve, simulate and studies; modes --support film refuses it)"
        ),
    )

    def _check(self) -> None:
        n_theta, n_zeta = self.grid
        if n_theta * n_zeta > MAX_FILM_CELLS:
            raise ConfigError(
                "texture.periods",
                f"the deterministic texture needs a {n_theta} x {n_zeta} film grid: "
                f"{n_theta * n_zeta} cells exceed the limit of {MAX_FILM_CELLS} per bearing",
            )

    @property
    def grid(self) -> tuple[int, int]:
        """Film grid ``(n_theta, n_zeta)``: the mesh, or what a deterministic texture sets
        (:meth:`TextureConfig.grid_cells`)."""
        return self.texture.grid_cells(self.mesh.n_theta, self.mesh.n_zeta)


@dataclass(frozen=True, kw_only=True)
class UnbalanceConfig(Section):
    """A mass unbalance m*e at a position, rotating with the shaft."""

    position: float = spec("length", check=nonnegative, doc="axial position")
    magnitude: float = spec("unbalance", check=nonnegative, doc="unbalance m e")
    phase: float = spec("angle", default="0 deg", doc="angular position at t = 0, from x towards y")


@dataclass(frozen=True, kw_only=True)
class SolverConfig(Section):
    """Numerical settings of the harmonic balance and stability solvers."""

    harmonics: int = spec(
        default=5, check=at_least(1), bounds=(0, 200), doc="number of harmonics Nh"
    )
    samples: int = spec(
        default=32,
        check=at_least(4),
        bounds=(0, 8192),
        doc="AFT time samples per period Nt (>= 2 Nh + 1)",
    )
    tolerance: float = spec(
        default=1e-8,
        check=positive,
        bounds=(1e-15, 0.1),
        doc="Newton tolerance on the relative residual",
    )
    max_iterations: int = spec(
        default=40, check=at_least(1), bounds=(0, 10_000), doc="Newton iteration limit"
    )
    floquet_modes: int | None = spec(
        default=16,
        check=at_least(0),
        bounds=(0, 10_000),
        doc="fixed-interface modes of the Craig-Bampton model used for Floquet multipliers "
        "(none: the full model)",
    )
    floquet_samples: int | None = spec(
        default=None,
        check=at_least(4),
        bounds=(0, 8192),
        doc="matrix exponentials per period for the monodromy (default: `samples`)",
    )
    stability_tolerance: float = spec(
        default=1e-6,
        check=positive,
        bounds=(1e-15, 0.1),
        doc="an orbit is unstable when max |multiplier| > 1 + this",
    )

    def _check(self) -> None:
        if self.samples < 2 * self.harmonics + 1:
            raise ConfigError(
                "samples",
                f"need at least 2 Nh + 1 = {2 * self.harmonics + 1} samples to avoid aliasing",
            )


@dataclass(frozen=True, kw_only=True)
class Config(Section):
    """A complete texstab configuration: rotor, bearings, operating point, solver, study.

    The physical description (materials to unbalance, gravity, speed) is
    validated as a whole on construction (layout, names; default names are
    filled in); ``solver`` and ``study`` are separate objects, each valid on
    its own (a grid study's paths are checked against this configuration).
    """

    name: str = spec(
        default="",
        check=name_check,
        limits=NAME_LIMITS,
        doc="name of this configuration, shown in outputs and naming its results file",
    )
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
    solver: SolverConfig = spec(default=SolverConfig(), doc="solver settings")
    study: StudyConfig | None = spec(
        default=None, doc="parametric study definition (see the study section)"
    )

    def _check(self) -> None:
        from .validate import validate_config

        for key, value in validate_config(self).items():
            object.__setattr__(self, key, value)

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
