"""Reading YAML text into plain data, remembering the line of every value.

Only this module (with :mod:`texstab.config.build`) touches YAML.  The result
is a plain tree of dicts, lists and scalars plus a map from YAML path
(``bearings[1].clearance``) to line number, so that every later validation
error can say where the offending value is.  ``--set PATH=VALUE`` overrides
are applied to the same tree, and their values are read as YAML scalars, so a
value given on the command line is validated exactly like one in the file.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """An invalid configuration: names the YAML path and, where known, the line."""

    def __init__(self, path: str, message: str, line: int | None = None, origin: str = ""):
        self.path = path
        self.message = message
        self.line = line
        self.origin = origin
        where = path or "<top level>"
        if line is not None:
            where += f" ({origin + ':' if origin else 'line '}{line})"
        elif origin:
            where += f" ({origin})"
        super().__init__(f"{where}: {message}")


@dataclass
class Source:
    """Plain data read from YAML, with the line of each path and the origin."""

    data: Any
    lines: dict[str, int] = field(default_factory=dict)
    origin: str = ""
    text: str = ""
    overridden: set[str] = field(default_factory=set)

    def line(self, path: str) -> int | None:
        """Line of ``path`` or of its nearest ancestor that has one."""
        while path:
            if path in self.lines:
                return self.lines[path]
            path = _parent(path)
        return None

    def error(self, path: str, message: str) -> ConfigError:
        """A ConfigError at ``path``, located in the file or attributed to ``--set``."""
        probe = path
        while probe:
            if probe in self.overridden:
                return ConfigError(path, message, None, "from --set")
            probe = _parent(probe)
        return ConfigError(path, message, self.line(path), self.origin)


def _parent(path: str) -> str:
    if path.endswith("]") and "[" in path:
        return path[: path.rindex("[")]
    return path.rpartition(".")[0]


def join(path: str, key: str | int) -> str:
    """Child path: ``join('bearings', 1) == 'bearings[1]'``, ``join('a', 'b') == 'a.b'``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def read_yaml(text: str, origin: str = "") -> Source:
    """Parse YAML text into a :class:`Source`; syntax errors become ConfigError with a line."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        lines: dict[str, int] = {}
        data = _convert(loader, node, "", lines, origin)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError("", f"not valid YAML: {problem}", line, origin) from None
    finally:
        loader.dispose()
    return Source(data={} if data is None else data, lines=lines, origin=origin, text=text)


def _convert(
    loader: yaml.SafeLoader, node: yaml.Node | None, path: str, lines: dict[str, int], origin: str
) -> Any:
    if node is None:
        return None
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node)
            if not isinstance(key, str):
                raise ConfigError(
                    path, f"keys must be strings, got {key!r}", key_node.start_mark.line + 1, origin
                )
            child = join(path, key)
            if key in out:
                raise ConfigError(child, "duplicate key", key_node.start_mark.line + 1, origin)
            out[key] = _convert(loader, value_node, child, lines, origin)
            lines[child] = key_node.start_mark.line + 1
        return out
    if isinstance(node, yaml.SequenceNode):
        return [
            _convert(loader, item, join(path, i), lines, origin)
            for i, item in enumerate(node.value)
        ]
    return loader.construct_object(node)


def read_file(path: str | Path) -> Source:
    """Read a YAML file; a missing file is a ConfigError naming it."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            "", f"cannot read configuration file: {exc.strerror}", None, str(p)
        ) from None
    return read_yaml(text, origin=str(p))


_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(-?\d+)\]")


def split_path(path: str) -> list[str | int]:
    """``'bearings[0].clearance'`` -> ``['bearings', 0, 'clearance']``."""
    steps: list[str | int] = []
    pos = 0
    text = path.strip()
    while pos < len(text):
        if text[pos] == "." and steps:
            pos += 1
        m = _STEP.match(text, pos)
        if m is None:
            raise ConfigError(
                path,
                "malformed override path (expected e.g. bearings[0].clearance)",
                None,
                "from --set",
            )
        steps.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if not steps:
        raise ConfigError(path, "empty override path", None, "from --set")
    return steps


def apply_override(source: Source, assignment: str) -> None:
    """Apply one ``PATH=VALUE`` override in place (VALUE is read as a YAML scalar or flow value).

    ``[*]`` in PATH applies the value to every item of that list, e.g.
    ``bearings[*].texture.kind=transverse``.
    """
    if "=" not in assignment:
        raise ConfigError(assignment, "an override must look like PATH=VALUE", None, "from --set")
    path_text, _, value_text = assignment.partition("=")
    if "[*]" in path_text:
        prefix, _, rest = path_text.partition("[*]")
        node: Any = source.data
        for step in split_path(prefix):
            if isinstance(step, int):
                node = (
                    node[step]
                    if isinstance(node, list) and -len(node) <= step < len(node)
                    else None
                )
            else:
                node = node.get(step) if isinstance(node, dict) else None
        if not isinstance(node, list):
            raise ConfigError(prefix, "[*] needs a list here", None, "from --set")
        for i in range(len(node)):
            apply_override(source, f"{prefix}[{i}]{rest}={value_text}")
        return
    steps = split_path(path_text)
    try:
        value = yaml.safe_load(value_text) if value_text.strip() else None
    except yaml.YAMLError:
        raise ConfigError(
            path_text, f"cannot read value {value_text!r}", None, "from --set"
        ) from None
    node = source.data
    path = ""
    for step in steps[:-1]:
        node = _descend(node, step, path)
        path = join(path, step)
    last = steps[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or not -len(node) <= last < len(node):
            raise ConfigError(join(path, last), "no such list item to override", None, "from --set")
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise ConfigError(
                join(path, last), f"{path or 'top level'} is not a mapping", None, "from --set"
            )
        node[last] = value
    target = join(path, last)
    source.overridden.add(target)
    for key in [
        k
        for k in source.lines
        if k == target or k.startswith(target + ".") or k.startswith(target + "[")
    ]:
        del source.lines[key]


def _descend(node: Any, step: str | int, path: str) -> Any:
    if isinstance(step, int):
        if not isinstance(node, list) or not -len(node) <= step < len(node):
            raise ConfigError(join(path, step), "no such list item to override", None, "from --set")
        return node[step]
    if not isinstance(node, dict):
        raise ConfigError(
            join(path, step), f"{path or 'top level'} is not a mapping", None, "from --set"
        )
    if step not in node or node[step] is None:
        node[step] = {}
    return node[step]
