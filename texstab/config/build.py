"""From plain YAML data to the typed, validated :class:`~texstab.config.schema.Config`.

One generic builder walks the dataclass fields of the schema (type hints plus
field metadata), so every key of every section is read, unit-checked and
range-checked the same way, and every error names its YAML path.  Checks that
involve several values (a bearing beyond the shaft end, a disk overlapping a
bearing, ...) follow in :func:`validate`.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import types
import typing
from dataclasses import MISSING
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from .schema import CELL_TEXTURES, Config, TextureConfig
from .source import ConfigError, Source, apply_override, join, read_file, read_yaml
from .study import KIND_KEYS, StudyConfig
from .units import UnitError, parse_quantity


def suggest(word: str, candidates: typing.Iterable[str]) -> str:
    """A ``" (did you mean 'x'?)"`` hint, or an empty string."""
    match = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _type_name(tp: Any) -> str:
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(
        tp, str(tp)
    )


def build_dataclass(cls: type, raw: Any, path: str, src: Source) -> Any:
    """Build dataclass ``cls`` from the mapping ``raw`` found at ``path``."""
    if not isinstance(raw, dict):
        raise src.error(path, f"expected a mapping of keys, got {_describe(raw)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in raw:
        if key not in fields:
            raise src.error(
                join(path, key),
                f"unknown key {key!r}{suggest(key, fields)}; allowed here: {', '.join(fields)}",
            )
    values: dict[str, Any] = {}
    for name, f in fields.items():
        child = join(path, name)
        if name in raw:
            value = raw[name]
        else:
            value = f.metadata.get("yaml_default", MISSING)
            if value is MISSING:
                raise src.error(child, f"missing required key {name!r}")
        values[name] = convert(hints[name], value, child, f.metadata, src)
    return cls(**values)


def _describe(raw: Any) -> str:
    if raw is None:
        return "nothing"
    if isinstance(raw, dict):
        return "a mapping"
    if isinstance(raw, list):
        return "a list"
    return f"{type(raw).__name__} {raw!r}"


def convert(tp: Any, raw: Any, path: str, meta: typing.Mapping[str, Any], src: Source) -> Any:
    """Convert one raw value to the annotated type, with the field's unit and checks."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if raw is None:
            return None
        return convert(args[0], raw, path, meta, src)
    dimension = meta.get("dimension")
    if dimension is not None:
        try:
            value: Any = parse_quantity(raw, dimension)
        except UnitError as exc:
            raise src.error(path, str(exc)) from None
    elif origin is tuple:
        (item_type, _) = typing.get_args(tp)
        if not isinstance(raw, list):
            raise src.error(path, f"expected a list, got {_describe(raw)}")
        return tuple(convert(item_type, item, join(path, i), {}, src) for i, item in enumerate(raw))
    elif origin is dict:
        _, item_type = typing.get_args(tp)
        if not isinstance(raw, dict):
            raise src.error(path, f"expected a mapping of names, got {_describe(raw)}")
        if item_type is Any:
            return dict(raw)
        return {str(k): convert(item_type, v, join(path, str(k)), {}, src) for k, v in raw.items()}
    elif dataclasses.is_dataclass(tp):
        return build_dataclass(tp, raw, path, src)
    elif tp is float:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise src.error(path, f"expected {_type_name(tp)}, got {_describe(raw)}")
        value = float(raw)
        if not math.isfinite(value):
            raise src.error(path, "must be a finite number")
    elif tp is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise src.error(path, f"expected {_type_name(tp)}, got {_describe(raw)}")
        value = raw
    elif tp is str:
        if not isinstance(raw, str):
            raise src.error(path, f"expected {_type_name(tp)}, got {_describe(raw)}")
        value = raw
        choices = meta.get("choices")
        if choices and value not in choices:
            raise src.error(
                path, f"{value!r} is not one of {', '.join(choices)}{suggest(value, choices)}"
            )
    elif tp is Any:
        return raw  # read later with a unit that depends on another key (see validate_study)
    elif tp is bool:
        if not isinstance(raw, bool):
            raise src.error(path, f"expected {_type_name(tp)}, got {_describe(raw)}")
        value = raw
    else:  # pragma: no cover - a schema error, not a user error
        raise TypeError(f"unsupported schema type {tp!r} at {path}")
    check = meta.get("check")
    if check is not None:
        problem = check(value)
        if problem:
            shown = raw if isinstance(raw, str) else value
            raise src.error(path, f"{problem}, got {shown}")
    return value


# --------------------------------------------------------------------------- validation

_EPS = 1e-12


def validate(cfg: Config, src: Source) -> Config:
    """Checks involving several values; returns the config with default names filled in."""
    total = cfg.shaft_length
    if not cfg.shaft.sections:
        raise src.error("shaft.sections", "the shaft needs at least one section")
    for i, s in enumerate(cfg.shaft.sections):
        p = join("shaft.sections", i)
        if s.material not in cfg.materials:
            raise src.error(
                join(p, "material"),
                f"unknown material {s.material!r}"
                f"{suggest(s.material, cfg.materials)}; defined: "
                f"{', '.join(cfg.materials) or 'none'}",
            )
        if s.inner_radius >= s.outer_radius:
            raise src.error(
                join(p, "inner_radius"), "the bore must be smaller than the outer radius"
            )
        if s.element_length is not None and s.elements is not None:
            raise src.error(join(p, "elements"), "give element_length or elements, not both")

    def inside(path: str, z: float, what: str) -> None:
        if z > total + _EPS:
            raise src.error(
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
            raise src.error(
                p,
                "give either material/outer_radius/length (geometric disk) "
                "or mass/diametral_inertia/polar_inertia (lumped disk), not both",
            )
        if all(v is None for v in geometric + lumped):
            raise src.error(
                p,
                "a disk needs either material, outer_radius and length, "
                "or mass, diametral_inertia and polar_inertia",
            )
        if any(v is not None for v in geometric):
            for key, v in zip(("material", "outer_radius", "length"), geometric, strict=True):
                if v is None:
                    raise src.error(
                        join(p, key), f"missing required key {key!r} of a geometric disk"
                    )
            if d.material not in cfg.materials:
                raise src.error(
                    join(p, "material"),
                    f"unknown material {d.material!r}{suggest(d.material, cfg.materials)}",
                )
            bore = d.inner_radius if d.inner_radius is not None else cfg.shaft_radius_at(d.position)
            if bore >= d.outer_radius:
                raise src.error(
                    join(p, "outer_radius"),
                    f"the disk must be larger than its bore ({bore * 1e3:g} mm)",
                )
            half = d.length / 2
            if d.position - half < -_EPS or d.position + half > total + _EPS:
                raise src.error(join(p, "position"), "the disk sticks out beyond the shaft end")
            d = dataclasses.replace(d, inner_radius=bore)
            spans.append((d.position - half, d.position + half, p))
        else:
            for key, v in zip(("mass", "diametral_inertia", "polar_inertia"), lumped, strict=True):
                if v is None:
                    raise src.error(join(p, key), f"missing required key {key!r} of a lumped disk")
            if d.inner_radius is not None:
                raise src.error(join(p, "inner_radius"), "inner_radius belongs to a geometric disk")
        disks.append(dataclasses.replace(d, name=d.name or f"disk-{i + 1}"))

    bearings = []
    for i, b in enumerate(cfg.bearings):
        p = join("bearings", i)
        half = b.length / 2
        if b.position - half < -_EPS or b.position + half > total + _EPS:
            raise src.error(
                join(p, "position"),
                f"the bearing ({(b.position - half) * 1e3:g} to "
                f"{(b.position + half) * 1e3:g} mm) lies outside the shaft "
                f"(0 to {total * 1e3:g} mm)",
            )
        if b.ambient_pressure <= b.cavitation_pressure:
            raise src.error(
                join(p, "cavitation_pressure"),
                "the cavitation pressure must be below the ambient pressure",
            )
        validate_texture(b.texture, join(p, "texture"), src)
        for lo, hi, other in spans:
            if b.position - half < hi - _EPS and b.position + half > lo + _EPS:
                raise src.error(join(p, "position"), f"the bearing overlaps {other} on the shaft")
        spans.append((b.position - half, b.position + half, p))
        bearings.append(dataclasses.replace(b, name=b.name or chr(ord("A") + i)))
    for i, c in enumerate(cfg.couplings):
        inside(join(join("couplings", i), "position"), c.position, "the coupling")
    for i, u in enumerate(cfg.unbalance):
        inside(join(join("unbalance", i), "position"), u.position, "the unbalance")
    for section, items in (("disks", disks), ("bearings", bearings)):
        names = [x.name for x in items]
        for i, n in enumerate(names):
            if names.index(n) != i:
                raise src.error(join(join(section, i), "name"), f"duplicate name {n!r}")
    if cfg.solver.samples < 2 * cfg.solver.harmonics + 1:
        raise src.error(
            "solver.samples",
            f"need at least 2 Nh + 1 = {2 * cfg.solver.harmonics + 1} samples to avoid aliasing",
        )
    couplings = tuple(
        dataclasses.replace(c, name=c.name or f"coupling-{i + 1}")
        for i, c in enumerate(cfg.couplings)
    )
    study = validate_study(cfg.study, src) if cfg.study is not None else None
    return dataclasses.replace(
        cfg, disks=tuple(disks), bearings=tuple(bearings), couplings=couplings, study=study
    )


def validate_texture(t: TextureConfig, path: str, src: Source) -> None:
    """Texture keys that belong to one kind only, and the smooth bearing's zero amplitude."""
    if t.kind == "smooth" and t.amplitude != 0:
        raise src.error(join(path, "amplitude"), "a smooth bearing has no texture amplitude")
    owners = {"dimple_radius": ("dimples",), "groove_width": ("grooves",)}
    owners["groove_direction"] = ("grooves",)
    owners["cell_resolution"] = CELL_TEXTURES
    for key, kinds in owners.items():
        if getattr(t, key) is not None and t.kind not in kinds:
            raise src.error(
                join(path, key),
                f"{key} applies only to texture kind {', '.join(kinds)}; "
                f"this texture is {t.kind!r}",
            )


def flow_yaml(value: Any) -> str:
    """One-line YAML for a value (as it would be written after ``--set PATH=``)."""
    return (
        yaml.safe_dump(value, default_flow_style=True, width=10**6)
        .strip()
        .removesuffix("...")
        .strip()
    )


def validate_study(study: StudyConfig, src: Source) -> StudyConfig:
    """Per-kind checks of the study section; continuation values get their units here."""
    required, optional = KIND_KEYS[study.kind]
    given = set(src.data.get("study", {}) if isinstance(src.data.get("study"), dict) else {})
    for key in required:
        if getattr(study, key) is None:
            raise src.error(join("study", key), f"a {study.kind} study needs {key!r}")
    for key in sorted(given - set(required) - set(optional) - {"kind"}):
        raise src.error(
            join("study", key),
            f"{key!r} is not used by a {study.kind} study "
            f"(it uses {', '.join(required + optional)})",
        )
    if study.amplitudes is not None:
        for i, a in enumerate(study.amplitudes):
            if not 0.0 <= a < 1.0:
                raise src.error(join("study.amplitudes", i), f"hr/C must be in [0, 1), got {a}")
        if sorted(study.amplitudes) != list(study.amplitudes):
            raise src.error("study.amplitudes", "list the amplitudes in increasing order")
    if study.unbalance_low and study.unbalance_high and study.unbalance_low >= study.unbalance_high:
        raise src.error("study.unbalance_high", "must be above unbalance_low")
    if study.kind == "continuation":
        dimension = {"speed": "angular_speed", "unbalance": "unbalance", "texture_amplitude": None}[
            study.parameter or ""
        ]
        values = {}
        for key in ("start", "stop", "step", "max_step"):
            raw = getattr(study, key)
            if raw is None:
                values[key] = None
                continue
            if dimension is None:
                if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                    raise src.error(
                        join("study", key), "a texture amplitude is a plain number hr/C"
                    )
                values[key] = float(raw)
            else:
                try:
                    values[key] = parse_quantity(raw, dimension)
                except UnitError as exc:
                    raise src.error(join("study", key), str(exc)) from None
        if values["start"] == values["stop"]:
            raise src.error("study.stop", "start and stop must differ")
        for key in ("step", "max_step"):
            if values[key] is not None and not values[key] > 0:
                raise src.error(join("study", key), "must be positive")
        if dimension is None and not all(0 <= values[k] < 1 for k in ("start", "stop")):
            raise src.error("study.stop", "texture amplitudes hr/C must lie in [0, 1)")
        study = dataclasses.replace(study, **values)
    if study.kind == "grid":
        if not study.parameters:
            raise src.error("study.parameters", "a grid needs at least one parameter")
        lengths = set()
        for path, values in study.parameters.items():
            if not isinstance(values, list) or not values:
                raise src.error(join("study.parameters", path), "give a non-empty list of values")
            lengths.add(len(values))
            for value in values:  # every grid value must make a valid configuration
                probe = copy.deepcopy(src)
                probe.data.pop("study", None)
                try:
                    apply_override(probe, f"{path}={flow_yaml(value)}")
                    build_config(probe)
                except ConfigError as err:
                    raise src.error(
                        join("study.parameters", path), f"value {value!r} is not valid: {err}"
                    ) from None
        if study.mode == "zip" and len(lengths) > 1:
            raise src.error("study.parameters", "mode zip needs lists of equal length")
    return study


# --------------------------------------------------------------------------- entry points

REFERENCE_ROTOR = "paper-rotor.yaml"


def reference_rotor_text() -> str:
    """YAML text of the built-in reference rotor (paper Table 2, reconstructed layout)."""
    return resources.files("texstab.config").joinpath(REFERENCE_ROTOR).read_text(encoding="utf-8")


def load_source(path: str | Path | None = None, overrides: typing.Sequence[str] = ()) -> Source:
    """Read a config file (or the built-in reference rotor) and apply ``--set`` overrides."""
    src = (
        read_yaml(reference_rotor_text(), "built-in reference rotor")
        if path is None
        else read_file(path)
    )
    for assignment in overrides:
        apply_override(src, assignment)
    return src


def build_config(src: Source) -> Config:
    """Validate plain data into a :class:`Config` (raises :class:`ConfigError`)."""
    return validate(build_dataclass(Config, src.data, "", src), src)


def load_config(path: str | Path | None = None, overrides: typing.Sequence[str] = ()) -> Config:
    """Load and validate a configuration; ``path=None`` gives the built-in reference rotor."""
    return build_config(load_source(path, overrides))


def loads_config(text: str, overrides: typing.Sequence[str] = ()) -> Config:
    """Load and validate a configuration from YAML text."""
    src = read_yaml(text, "")
    for assignment in overrides:
        apply_override(src, assignment)
    return build_config(src)


__all__ = ["ConfigError", "build_config", "load_config", "load_source", "loads_config"]
