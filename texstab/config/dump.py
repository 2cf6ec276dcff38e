"""Writing a typed configuration back as YAML (SI units, exact round trip).

Used to store the resolved configuration of a run next to its results, and to
check that what was read is what was meant: ``loads_config(dump_config(c)) == c``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import yaml

from .schema import Config
from .units import SI_UNITS


def to_plain(obj: Any) -> Any:
    """Plain YAML-ready data for a config dataclass (dimensional values as SI strings)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue
            dimension = f.metadata.get("dimension")
            if dimension is not None:
                out[f.name] = f"{value!r} {SI_UNITS[dimension]}"
            else:
                out[f.name] = to_plain(value)
        return out
    if isinstance(obj, tuple | list):
        return [to_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_plain(v) for k, v in obj.items()}
    return obj


def dump_config(cfg: Config) -> str:
    """YAML text of a configuration; reading it back gives an equal :class:`Config`."""
    return yaml.safe_dump(to_plain(cfg), sort_keys=False, allow_unicode=True)
