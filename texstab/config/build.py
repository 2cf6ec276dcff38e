"""From plain YAML data to the typed, validated :class:`~texstab.config.schema.Config`.

One generic builder walks the dataclass fields of the schema (type hints plus
field metadata), so every key of every section is read, unit-checked and
range-checked the same way, and every error names its YAML path and line.
The dataclasses validate themselves when constructed (their own ``_check``
and :func:`texstab.config.validate.validate_config`); this module adds what
only YAML has: units are required, unknown keys are refused, a key that a
study kind does not use is refused even when it repeats the default.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from .schema import Config, describe, field_problem, shown, typed_fields
from .source import ConfigError, Source, apply_override, join, read_file, read_yaml, suggest
from .study import DIMENSIONAL_PARAMETERS, KIND_KEYS
from .units import UnitError, parse_quantity
from .validate import BUILDING_FROM


def _type_name(tp: Any) -> str:
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(
        tp, str(tp)
    )


def build_dataclass(cls: type, raw: Any, path: str, src: Source) -> Any:
    """Build dataclass ``cls`` from the mapping ``raw`` found at ``path``.

    Keys not given take the dataclass defaults; errors raised by the class's
    own validation are located in ``src`` (line, or ``--set``).
    """
    if not isinstance(raw, dict):
        raise src.error(path, f"expected a mapping of keys, got {describe(raw)}")
    fields = typed_fields(cls)
    names = [f.name for f, _ in fields]
    for key in raw:
        if key not in names:
            raise src.error(
                join(path, key),
                f"unknown key {key!r}{suggest(key, names)}; allowed here: {', '.join(names)}",
            )
    values: dict[str, Any] = {}
    for f, tp in fields:
        child = join(path, f.name)
        if f.name in raw:
            values[f.name] = convert(tp, raw[f.name], child, f.metadata, src)
        elif f.default is dataclasses.MISSING:
            raise src.error(child, f"missing required key {f.name!r}")
    try:
        return cls(**values)
    except ConfigError as err:
        if err.located:
            raise
        raise src.error(join(path, err.path) if err.path else path, err.message) from None


def convert(tp: Any, raw: Any, path: str, meta: typing.Mapping[str, Any], src: Source) -> Any:
    """Convert one raw YAML value to the annotated type, with the field's unit and checks."""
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
            raise src.error(path, f"expected a list, got {describe(raw)}")
        return tuple(convert(item_type, item, join(path, i), {}, src) for i, item in enumerate(raw))
    elif origin is dict:
        _, item_type = typing.get_args(tp)
        if not isinstance(raw, dict):
            raise src.error(path, f"expected a mapping of names, got {describe(raw)}")
        if item_type is Any:
            return dict(raw)
        return {str(k): convert(item_type, v, join(path, str(k)), {}, src) for k, v in raw.items()}
    elif dataclasses.is_dataclass(tp):
        return build_dataclass(tp, raw, path, src)
    elif tp is float:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise src.error(path, f"expected {_type_name(tp)}, got {describe(raw)}")
        value = float(raw)
        if not math.isfinite(value):
            raise src.error(path, "must be a finite number")
    elif tp is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise src.error(path, f"expected {_type_name(tp)}, got {describe(raw)}")
        value = raw
    elif tp is str:
        if not isinstance(raw, str):
            raise src.error(path, f"expected {_type_name(tp)}, got {describe(raw)}")
        value = raw
        choices = meta.get("choices")
        if choices and value not in choices:
            raise src.error(
                path, f"{value!r} is not one of {', '.join(choices)}{suggest(value, choices)}"
            )
    elif tp is Any:
        return raw  # read later with a unit that depends on another key (see StudyConfig)
    elif tp is bool:
        if not isinstance(raw, bool):
            raise src.error(path, f"expected {_type_name(tp)}, got {describe(raw)}")
        value = raw
    else:  # pragma: no cover - a schema error, not a user error
        raise TypeError(f"unsupported schema type {tp!r} at {path}")
    problem = field_problem(meta, value)
    if problem:
        raise src.error(path, f"{problem}, got {shown(raw if isinstance(raw, str) else value)}")
    return value


# --------------------------------------------------------------------------- YAML-only checks


def check_yaml_only(src: Source) -> None:
    """What only the YAML text shows: textures without a kind, study keys given in vain,
    continuation values without their unit."""
    data = src.data if isinstance(src.data, dict) else {}
    bearings = data.get("bearings")
    for i, b in enumerate(bearings if isinstance(bearings, list) else []):
        texture = b.get("texture") if isinstance(b, dict) else None
        if isinstance(texture, dict) and texture and "kind" not in texture:
            raise src.error(
                join(join(join("bearings", i), "texture"), "kind"),
                "a texture needs its kind (smooth, transverse, longitudinal, dimples, ...)",
            )
    study = data.get("study")
    if not isinstance(study, dict) or not isinstance(study.get("kind"), str):
        return
    if study["kind"] not in KIND_KEYS:
        return
    textures = study.get("textures")
    for i, t in enumerate(textures if isinstance(textures, list) else []):
        if isinstance(t, dict) and "kind" not in t:
            raise src.error(
                join(join("study.textures", i), "kind"),
                "a study texture needs its kind (smooth, transverse, longitudinal, dimples, ...)",
            )
    kind = study["kind"]
    required, optional = KIND_KEYS[kind]
    for key in sorted(set(study) - set(required) - set(optional) - {"kind"}):
        raise src.error(
            join("study", key),
            f"{key!r} is not used by a {kind} study (it uses {', '.join(required + optional)})",
        )
    parameter = study.get("parameter")
    dimension = DIMENSIONAL_PARAMETERS.get(parameter) if isinstance(parameter, str) else None
    if kind == "continuation" and dimension is not None:
        for key in ("start", "stop", "step", "max_step"):
            raw = study.get(key)
            if raw is not None and not isinstance(raw, str):
                try:
                    parse_quantity(raw, dimension)
                except UnitError as exc:
                    raise src.error(join("study", key), str(exc)) from None


def flow_yaml(value: Any) -> str:
    """One-line YAML for a value (as it would be written after ``--set PATH=``)."""
    return (
        yaml.safe_dump(value, default_flow_style=True, width=10**6)
        .strip()
        .removesuffix("...")
        .strip()
    )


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
    check_yaml_only(src)
    token = BUILDING_FROM.set(src)
    try:
        return build_dataclass(Config, src.data, "", src)
    finally:
        BUILDING_FROM.reset(token)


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
