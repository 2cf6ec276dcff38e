"""Checks of a whole configuration: layout, names, sizes, and the study against the rotor.

:func:`validate_config` runs when a :class:`~texstab.config.schema.Config` is
constructed (from YAML or from Python).  Errors are
:class:`~texstab.config.source.ConfigError` naming the key path; the YAML
builder adds the line.  Checks of one section alone live with the section
(``_check`` methods of :mod:`texstab.config.schema` and
:mod:`texstab.config.study`).
"""

from __future__ import annotations

import contextvars
import copy
import dataclasses
import math
from typing import TYPE_CHECKING, Any

from .limits import MAX_ELEMENTS
from .schema import SQUARE_CELL_TOLERANCE, name_check, shown
from .source import ConfigError, Source, apply_override, join, suggest

if TYPE_CHECKING:
    from .schema import Config

_EPS = 1e-12

#: The YAML source a configuration is being built from (set by
#: :func:`texstab.config.build.build_config`): grid values are then checked as
#: ``--set`` overrides of that source, as the study will apply them.
BUILDING_FROM: contextvars.ContextVar[Source | None] = contextvars.ContextVar(
    "texstab_config_source", default=None
)


def validate_config(cfg: Config) -> dict[str, Any]:
    """Check a configuration as a whole; returns the fields to complete (default names).

    Raises :class:`ConfigError` naming the offending key.
    """
    for name in cfg.materials:
        problem = name_check(name)
        if problem:
            raise ConfigError(join("materials", name), f"{problem}, got {shown(name)}")
    total = cfg.shaft_length
    if not cfg.shaft.sections:
        raise ConfigError("shaft.sections", "the shaft needs at least one section")
    for i, s in enumerate(cfg.shaft.sections):
        p = join("shaft.sections", i)
        if s.material not in cfg.materials:
            raise ConfigError(
                join(p, "material"),
                f"unknown material {s.material!r}"
                f"{suggest(s.material, cfg.materials)}; defined: "
                f"{', '.join(cfg.materials) or 'none'}",
            )
        if s.inner_radius >= s.outer_radius:
            raise ConfigError(
                join(p, "inner_radius"), "the bore must be smaller than the outer radius"
            )
        if s.element_length is not None and s.elements is not None:
            raise ConfigError(join(p, "elements"), "give element_length or elements, not both")
    if total > 100.0:
        raise ConfigError(
            "shaft.sections", f"the shaft is {total:g} m long, beyond the limit of 100 m"
        )

    def inside(path: str, z: float, what: str) -> None:
        if z > total + _EPS:
            raise ConfigError(
                path, f"{what} at {z * 1e3:g} mm lies beyond the shaft end ({total * 1e3:g} mm)"
            )

    disks = []
    spans: list[tuple[float, float, str]] = []
    for i, d in enumerate(cfg.disks):
        p = join("disks", i)
        inside(join(p, "position"), d.position, "the disk centre")
        geometric = [d.material, d.outer_radius, d.length]
        lumped = [d.mass, d.diametral_inertia, d.polar_inertia]
        if any(v is not None for v in geometric) and any(v is not None for v in lumped):
            raise ConfigError(
                p,
                "give either material/outer_radius/length (geometric disk) "
                "or mass/diametral_inertia/polar_inertia (lumped disk), not both",
            )
        if all(v is None for v in geometric + lumped):
            raise ConfigError(
                p,
                "a disk needs either material, outer_radius and length, "
                "or mass, diametral_inertia and polar_inertia",
            )
        if any(v is not None for v in geometric):
            for key, v in zip(("material", "outer_radius", "length"), geometric, strict=True):
                if v is None:
                    raise ConfigError(
                        join(p, key), f"missing required key {key!r} of a geometric disk"
                    )
            if d.material not in cfg.materials:
                raise ConfigError(
                    join(p, "material"),
                    f"unknown material {d.material!r}{suggest(d.material, cfg.materials)}",
                )
            bore = d.inner_radius if d.inner_radius is not None else cfg.shaft_radius_at(d.position)
            if bore >= d.outer_radius:
                raise ConfigError(
                    join(p, "outer_radius"),
                    f"the disk must be larger than its bore ({bore * 1e3:g} mm)",
                )
            half = d.length / 2
            if d.position - half < -_EPS or d.position + half > total + _EPS:
                raise ConfigError(join(p, "position"), "the disk sticks out beyond the shaft end")
            d = dataclasses.replace(d, inner_radius=bore)
            spans.append((d.position - half, d.position + half, p))
        else:
            for key, v in zip(("mass", "diametral_inertia", "polar_inertia"), lumped, strict=True):
                if v is None:
                    raise ConfigError(
                        join(p, key), f"missing required key {key!r} of a lumped disk"
                    )
            if d.inner_radius is not None:
                raise ConfigError(
                    join(p, "inner_radius"), "inner_radius belongs to a geometric disk"
                )
        disks.append(d if d.name else dataclasses.replace(d, name=f"disk-{i + 1}"))

    bearings = []
    for i, b in enumerate(cfg.bearings):
        p = join("bearings", i)
        half = b.length / 2
        if b.position - half < -_EPS or b.position + half > total + _EPS:
            raise ConfigError(
                join(p, "position"),
                f"the bearing ({(b.position - half) * 1e3:g} to "
                f"{(b.position + half) * 1e3:g} mm) lies outside the shaft "
                f"(0 to {total * 1e3:g} mm)",
            )
        if b.ambient_pressure <= b.cavitation_pressure:
            raise ConfigError(
                join(p, "cavitation_pressure"),
                "the cavitation pressure must be below the ambient pressure",
            )
        for lo, hi, other in spans:
            if b.position - half < hi - _EPS and b.position + half > lo + _EPS:
                raise ConfigError(join(p, "position"), f"the bearing overlaps {other} on the shaft")
        spans.append((b.position - half, b.position + half, p))
        check_square_cell(b.texture, cfg.shaft_radius_at(b.position), b.length, join(p, "texture"))
        bearings.append(b if b.name else dataclasses.replace(b, name=chr(ord("A") + i)))
    for i, c in enumerate(cfg.couplings):
        inside(join(join("couplings", i), "position"), c.position, "the coupling")
    for i, u in enumerate(cfg.unbalance):
        inside(join(join("unbalance", i), "position"), u.position, "the unbalance")
    for section, items in (("disks", disks), ("bearings", bearings)):
        names = [x.name for x in items]
        for i, n in enumerate(names):
            if names.index(n) != i:
                raise ConfigError(join(join(section, i), "name"), f"duplicate name {n!r}")
    check_element_count(cfg)
    couplings = tuple(
        c if c.name else dataclasses.replace(c, name=f"coupling-{i + 1}")
        for i, c in enumerate(cfg.couplings)
    )
    done = {"disks": tuple(disks), "bearings": tuple(bearings), "couplings": couplings}
    if cfg.study is not None:
        check_study_against(cfg, cfg.study)
    return {k: v for k, v in done.items() if v != getattr(cfg, k)}


def element_count_bound(cfg: Config) -> int:
    """An upper bound on the number of shaft finite elements the mesh will have.

    Each section is split into ``ceil(length / element length)`` elements (or
    ``elements``); every station (bearing, disk, coupling, unbalance) inside a
    section can add at most one more.
    """
    count = sum(
        max(1, math.ceil(s.length / _element_length(cfg, i) * (1.0 - 1e-12)))
        for i, s in enumerate(cfg.shaft.sections)
    )
    stations = len(cfg.bearings) + len(cfg.disks) + len(cfg.couplings) + len(cfg.unbalance)
    return count + stations


def check_element_count(cfg: Config) -> None:
    """Refuse a shaft mesh beyond :data:`~texstab.config.limits.MAX_ELEMENTS`, before meshing."""
    n = element_count_bound(cfg)
    if n <= MAX_ELEMENTS:
        return
    sections = cfg.shaft.sections
    if len(sections) >= MAX_ELEMENTS:
        key = "shaft.sections"
    else:
        i = max(range(len(sections)), key=lambda k: sections[k].length / _element_length(cfg, k))
        given = [k for k in ("elements", "element_length") if getattr(sections[i], k) is not None]
        key = join(join("shaft.sections", i), given[0]) if given else "shaft.max_element_length"
    raise ConfigError(
        key,
        f"the shaft mesh would have up to {n} elements ({len(sections)} sections), "
        f"beyond the limit of {MAX_ELEMENTS}: use fewer sections or longer elements",
    )


def _element_length(cfg: Config, i: int) -> float:
    s = cfg.shaft.sections[i]
    if s.elements is not None:
        return s.length / s.elements
    return s.element_length if s.element_length is not None else cfg.shaft.max_element_length


def check_square_cell(texture: Any, radius: float, length: float, path: str) -> None:
    """A deterministic 2-D texture's cell ``2 pi R/periods x L/axial_periods`` must be
    square within 2 % (the homogenized cell is; texstab.film.deterministic checks the same)."""
    if texture.model != "deterministic" or texture.axial_periods is None:
        return
    aspect = (2 * math.pi * radius / texture.periods) / (length / texture.axial_periods)
    if abs(aspect - 1.0) > SQUARE_CELL_TOLERANCE:
        best = max(1, round(texture.periods * length / (2 * math.pi * radius)))
        raise ConfigError(
            join(path, "axial_periods"),
            f"the {texture.kind} cell is {aspect:.4g} times as long around as along the axis "
            f"(2 pi R = {2e3 * math.pi * radius:.4g} mm, L = {1e3 * length:.4g} mm); the "
            f"homogenized cell is square: use about {best} axial periods",
        )


def check_study_against(cfg: Config, study: Any) -> None:
    """Checks of the study that need the configuration: textures to vary, grid values."""
    for j, t in enumerate(study.textures):
        for b in cfg.bearings:
            check_square_cell(
                t, cfg.shaft_radius_at(b.position), b.length, join("study.textures", j)
            )
    configured = cfg.bearings[0].texture if cfg.bearings else None
    if study.kind == "texture-sweep" and not study.textures and (
        configured is None or configured.kind == "smooth"
    ):
        raise ConfigError(
            "study.textures",
            "a texture-sweep varies the texture amplitude: list the texture kinds "
            "(the configured bearings are smooth)",
        )
    if study.kind == "continuation" and study.parameter == "texture_amplitude":
        kinds = [t.kind for t in study.textures] or [configured.kind if configured else "smooth"]
        if "smooth" in kinds:
            raise ConfigError(
                "study.textures",
                "a continuation in texture_amplitude needs textured bearings: "
                "a smooth bearing has no amplitude to vary",
            )
    if study.kind == "grid":
        check_grid_values(cfg, study)


def check_grid_values(cfg: Config, study: Any) -> None:
    """Every grid value must make a valid configuration, applied as ``--set`` would be."""
    from .build import build_config, flow_yaml
    from .dump import to_plain

    src = BUILDING_FROM.get()
    if src is None:
        src = Source(data=to_plain(dataclasses.replace(cfg, study=None)))
    for path, values in study.parameters.items():
        for value in values:
            probe = copy.deepcopy(src)
            if isinstance(probe.data, dict):
                probe.data.pop("study", None)
            try:
                apply_override(probe, f"{path}={flow_yaml(value)}")
                build_config(probe)
            except ConfigError as err:
                raise ConfigError(
                    join("study.parameters", path), f"value {value!r} is not valid: {err}"
                ) from None
