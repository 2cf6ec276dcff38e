"""Typed variation of a configuration: a validated copy with parameters changed by path.

Paths are written as in error messages and ``--set`` (``bearings[0].clearance``,
``solver.harmonics``, ``materials.steel.density``); ``[*]`` stands for every
item of a list (``bearings[*].texture``).  Unlike ``--set``, values are Python
values: SI numbers or strings with a unit for dimensional keys, configuration
objects for sections.  Each changed object is rebuilt with
:func:`dataclasses.replace`, so it is validated as on construction, and an
error names the full path.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from typing import Any, TypeVar

from .source import ConfigError, join, suggest

T = TypeVar("T")

_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(-?\d+|\*)\]")


def parse_path(path: str) -> list[str | int]:
    """``'bearings[0].clearance'`` -> ``['bearings', 0, 'clearance']`` (``[*]`` -> ``'*'``)."""
    steps: list[str | int] = []
    pos = 0
    while pos < len(path):
        if path[pos] == "." and steps:
            pos += 1
        m = _STEP.match(path, pos)
        if m is None:
            raise ConfigError(path, "malformed path (expected e.g. bearings[0].clearance)")
        if m.group(1) is not None:
            steps.append(m.group(1))
        else:
            steps.append("[*]" if m.group(2) == "*" else int(m.group(2)))
        pos = m.end()
    if not steps:
        raise ConfigError(path, "empty path")
    return steps


def replace_paths(obj: T, changes: Mapping[str, Any]) -> T:
    """``obj`` with each ``path: value`` of ``changes`` applied in order, validated."""
    for path, value in changes.items():
        obj = _replace(obj, parse_path(path), value, "")
    return obj


def _replace(obj: Any, steps: list[str | int], value: Any, prefix: str) -> Any:
    if not steps:
        return value
    step, rest = steps[0], steps[1:]
    if isinstance(obj, tuple):
        if step == "[*]":
            return tuple(_replace(x, rest, value, join(prefix, i)) for i, x in enumerate(obj))
        if not isinstance(step, int):
            raise ConfigError(join(prefix, step), f"{prefix} is a list: give an index, e.g. [0]")
        if not -len(obj) <= step < len(obj):
            raise ConfigError(join(prefix, step), f"no such item ({prefix} has {len(obj)})")
        items = list(obj)
        items[step] = _replace(obj[step], rest, value, join(prefix, step))
        return tuple(items)
    if isinstance(obj, dict):
        if not isinstance(step, str) or step == "[*]":
            raise ConfigError(join(prefix, step), f"{prefix} is a mapping of names")
        out = dict(obj)
        if rest and step not in obj:
            raise ConfigError(
                join(prefix, step), f"no entry {step!r}{suggest(step, obj)} in {prefix}"
            )
        out[step] = _replace(obj.get(step), rest, value, join(prefix, step))
        return out
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        names = [f.name for f in dataclasses.fields(obj)]
        if not isinstance(step, str) or step not in names:
            raise ConfigError(
                join(prefix, step),
                f"unknown key {step!r}{suggest(str(step), names)}; allowed here: "
                f"{', '.join(names)}",
            )
        new = _replace(getattr(obj, step), rest, value, join(prefix, step))
        try:
            return dataclasses.replace(obj, **{step: new})
        except ConfigError as err:
            raise ConfigError(_within(prefix, err.path), err.message) from None
    where = prefix or "the top level"
    raise ConfigError(join(prefix, step), f"{where} is a value, it has no {step!r}")


def _within(prefix: str, path: str) -> str:
    """The path ``path`` of an object found at ``prefix``."""
    if not path or not prefix:
        return path or prefix
    return prefix + path if path.startswith("[") else f"{prefix}.{path}"
