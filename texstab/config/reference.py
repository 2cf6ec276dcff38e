"""The key reference of ``docs/configuration.md``, generated from the schema itself.

``python -m texstab.config.reference`` prints it; a test checks that the
document contains exactly this text, so the reference cannot go stale.
"""

from __future__ import annotations

import dataclasses
import types
import typing

from .limits import MAGNITUDES, SIZES
from .schema import Config
from .units import DIMENSIONS, SI_UNITS

BEGIN = "<!-- BEGIN GENERATED KEY REFERENCE (python -m texstab.config.reference) -->"
END = "<!-- END GENERATED KEY REFERENCE -->"


def _inner(tp: typing.Any) -> typing.Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return _inner(next(a for a in typing.get_args(tp) if a is not type(None)))
    if origin is tuple:
        return _inner(typing.get_args(tp)[0])
    if origin is dict:
        return _inner(typing.get_args(tp)[1])
    return tp


def _kind(tp: typing.Any, meta: typing.Mapping[str, typing.Any]) -> str:
    dim = meta.get("dimension")
    if dim:
        return f"{dim.replace('_', ' ')} (e.g. `1 {DIMENSIONS[dim][1]}`)"
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        tp = next(a for a in typing.get_args(tp) if a is not type(None))
        origin = typing.get_origin(tp)
    if meta.get("choices"):
        return "one of " + ", ".join(f"`{c}`" for c in meta["choices"])
    if origin is tuple:
        return f"list of `{_inner(tp).__name__}`"
    if origin is dict:
        inner = _inner(tp)
        return "mapping" if inner is typing.Any else f"mapping name -> `{inner.__name__}`"
    if dataclasses.is_dataclass(tp):
        return f"`{tp.__name__}`"
    if tp is typing.Any:
        return "value (unit as the parameter's)"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}[tp]


def _default(meta: typing.Mapping[str, typing.Any]) -> str:
    d = meta.get("yaml_default", dataclasses.MISSING)
    if d is dataclasses.MISSING:
        return "**required**"
    if d is None:
        return "none"
    if dataclasses.is_dataclass(d):
        return "defaults"
    if isinstance(d, list | tuple) and not d:
        return "empty"
    return f"`{d}`" if d != "" else "automatic"


def _limits(meta: typing.Mapping[str, typing.Any]) -> str:
    bounds = meta.get("bounds")
    if bounds is None:
        return meta.get("limits", "")
    lo, hi = bounds
    dim = meta.get("dimension")
    unit = f" {SI_UNITS[dim]}" if dim else ""
    if dim is None and not lo:
        return f"<= {hi:g}" if isinstance(hi, float) else f"<= {hi:,}"
    return f"{lo:g} to {hi:g}{unit}" if lo else f"<= {hi:g}{unit}"


def limits_reference() -> list[str]:
    """Markdown tables of the size limits and of the magnitude range of each dimension."""
    out = ["### Limits", "", "| size | limit | what is counted |", "|---|---|---|"]
    out += [f"| {name} | {value:,} | {what} |" for name, value, what in SIZES]
    out += [
        "",
        "Magnitude of a non-zero value, per dimension (a key may narrow it: see its "
        "`limits` column above):",
        "",
        "| dimension | smallest | largest |",
        "|---|---|---|",
    ]
    for dim, (lo, hi) in MAGNITUDES.items():
        out.append(
            f"| {dim.replace('_', ' ')} | {f'{lo:g} {SI_UNITS[dim]}' if lo else 'none'} "
            f"| {hi:g} {SI_UNITS[dim]} |"
        )
    return [*out, ""]


def markdown_reference() -> str:
    """Markdown tables of every key of every section, with kind/unit and default."""
    out = [BEGIN, ""]
    seen: set[type] = set()
    queue: list[tuple[str, type]] = [("top level", Config)]
    while queue:
        title, cls = queue.pop(0)
        if cls in seen:
            continue
        seen.add(cls)
        doc = (cls.__doc__ or "").strip().splitlines()[0]
        out += [
            f"### `{cls.__name__}` ({title})",
            "",
            doc,
            "",
            "| key | kind / unit | default | limits | meaning |",
            "|---|---|---|---|---|",
        ]
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            meta = f.metadata
            out.append(
                f"| `{f.name}` | {_kind(hints[f.name], meta)} | {_default(meta)} "
                f"| {_limits(meta)} | {meta.get('doc', '')} |"
            )
            inner = _inner(hints[f.name])
            if dataclasses.is_dataclass(inner):
                queue.append(
                    (f"`{f.name}`" if title == "top level" else f"{title} -> `{f.name}`", inner)
                )
        out.append("")
    out += limits_reference()
    out.append(END)
    return "\n".join(out)


if __name__ == "__main__":
    print(markdown_reference())
