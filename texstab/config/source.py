"""Reading YAML text into plain data, remembering the line of every value.

Only this module (with :mod:`texstab.config.build`) touches YAML.  The result
is a plain tree of dicts, lists and scalars plus a map from YAML path
(``bearings[1].clearance``) to line number, so that every later validation
error can say where the offending value is.  ``--set PATH=VALUE`` overrides
are applied to the same tree, and their values are read as YAML scalars, so a
value given on the command line is validated exactly like one in the file.
"""

from __future__ import annotations

import codecs
import difflib
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .limits import MAX_YAML_BYTES, MAX_YAML_DEPTH, MAX_YAML_NODES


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
        #: True once the error carries its place in a source (line, or ``--set``).
        self.located = line is not None or bool(origin)


def suggest(word: str, candidates: typing.Iterable[str]) -> str:
    """A ``" (did you mean 'x'?)"`` hint, or an empty string."""
    match = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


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
        err = ConfigError(path, message, self.line(path), self.origin)
        err.located = True
        return err


def _parent(path: str) -> str:
    if path.endswith("]") and "[" in path:
        return path[: path.rindex("[")]
    return path.rpartition(".")[0]


def join(path: str, key: str | int) -> str:
    """Child path: ``join('bearings', 1) == 'bearings[1]'``, ``join('a', 'b') == 'a.b'``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


class _LimitedLoader(yaml.SafeLoader):
    """A SafeLoader that refuses nesting deeper than :data:`~texstab.config.limits.MAX_YAML_DEPTH`
    while composing (before Python's recursion limit is reached)."""

    def __init__(self, text: str):
        super().__init__(text)
        self.depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        self.depth += 1
        try:
            if self.depth > MAX_YAML_DEPTH:
                mark = self.peek_event().start_mark
                raise _TooLarge(f"nested deeper than {MAX_YAML_DEPTH} levels", mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


class _TooLarge(Exception):
    def __init__(self, message: str, line: int | None):
        super().__init__(message)
        self.message = message
        self.line = line


def _check_text(text: str, origin: str) -> None:
    if len(text) > MAX_YAML_BYTES:
        raise ConfigError(
            "", f"the text is {len(text)} characters long, beyond the limit of {MAX_YAML_BYTES}",
            None, origin,
        )
    nul = text.find("\0")
    if nul >= 0:
        raise ConfigError(
            "", f"binary data, not YAML text (a NUL character at offset {nul})", None, origin
        )


def read_yaml(text: str, origin: str = "") -> Source:
    """Parse YAML text into a :class:`Source`; syntax errors become ConfigError with a line.

    Texts beyond the size limits of :mod:`texstab.config.limits` (characters,
    nesting depth, nodes with aliases expanded) are refused while reading.
    """
    lines: dict[str, int] = {}
    data = _load(text, origin, lines)
    return Source(data={} if data is None else data, lines=lines, origin=origin, text=text)


def _load(text: str, origin: str, lines: dict[str, int]) -> Any:
    """Plain data of YAML text within the limits; fills ``lines`` (path -> line)."""
    _check_text(text, origin)
    loader = _LimitedLoader(text)
    try:
        node = loader.get_single_node()
        return _Converter(loader, lines, origin).convert(node, "", 0)
    except _TooLarge as exc:
        raise ConfigError("", f"too large: {exc.message}", exc.line, origin) from None
    except yaml.YAMLError as exc:
        problem = _yaml_problem(exc)
        raise ConfigError("", f"not valid YAML: {problem}", _yaml_line(exc), origin) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise ConfigError("", f"cannot read a value: {exc}", None, origin) from None
    finally:
        loader.dispose()


def _yaml_problem(exc: yaml.YAMLError) -> str:
    problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or str(exc)
    return " ".join(str(problem).split())


def _yaml_line(exc: yaml.YAMLError) -> int | None:
    mark = getattr(exc, "problem_mark", None)
    return mark.line + 1 if mark is not None else None


class _Converter:
    """YAML nodes to plain data, counting every node visited (aliases expanded)."""

    def __init__(self, loader: yaml.SafeLoader, lines: dict[str, int], origin: str):
        self.loader = loader
        self.lines = lines
        self.origin = origin
        self.count = 0

    def convert(self, node: yaml.Node | None, path: str, depth: int) -> Any:
        if node is None:
            return None
        self.count += 1
        if self.count > MAX_YAML_NODES:
            raise _TooLarge(
                f"more than {MAX_YAML_NODES} YAML nodes (aliases expanded)",
                node.start_mark.line + 1,
            )
        if depth > MAX_YAML_DEPTH:  # a recursive alias: &a [*a]
            raise _TooLarge(
                f"nested deeper than {MAX_YAML_DEPTH} levels (aliases expanded)",
                node.start_mark.line + 1,
            )
        self.lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                key = self.loader.construct_object(key_node)
                if not isinstance(key, str):
                    raise ConfigError(
                        path,
                        f"keys must be strings, got {key!r}",
                        key_node.start_mark.line + 1,
                        self.origin,
                    )
                child = join(path, key)
                if key in out:
                    raise ConfigError(
                        child, "duplicate key", key_node.start_mark.line + 1, self.origin
                    )
                out[key] = self.convert(value_node, child, depth + 1)
                self.lines[child] = key_node.start_mark.line + 1
            return out
        if isinstance(node, yaml.SequenceNode):
            return [
                self.convert(item, join(path, i), depth + 1) for i, item in enumerate(node.value)
            ]
        return self.loader.construct_object(node)


def read_value(text: str, path: str) -> Any:
    """A ``--set`` value read as YAML (scalar or flow value), within the same limits."""
    if not text.strip():
        return None
    try:
        return _load(text, "from --set", {})
    except ConfigError as err:
        message = f"cannot read value {text!r}: {err.message}"
        raise ConfigError(path, message, None, "from --set") from None


def read_file(path: str | Path) -> Source:
    """Read a YAML file (UTF-8 text); a missing, binary or non-UTF-8 file is a ConfigError."""
    p = Path(path)
    origin = str(p)
    try:
        size = p.stat().st_size
        if size > MAX_YAML_BYTES:
            raise ConfigError(
                "", f"the file is {size} bytes, beyond the limit of {MAX_YAML_BYTES}", None, origin
            )
        data = p.read_bytes()
    except OSError as exc:
        message = f"cannot read configuration file: {exc.strerror}"
        raise ConfigError("", message, None, origin) from None
    return read_yaml(decode(data, origin), origin=origin)


def decode(data: bytes, origin: str) -> str:
    """UTF-8 text of a configuration file (a UTF-8 byte-order mark is allowed)."""
    for bom, name in ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
                      (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16")):
        if data.startswith(bom):
            raise ConfigError("", f"the file is {name} text: save it as UTF-8", None, origin)
    nul = data.find(b"\0")
    if nul >= 0:
        raise ConfigError(
            "", f"binary data, not YAML text (a NUL byte at offset {nul})", None, origin
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            "",
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}): "
            "save the file as UTF-8",
            None,
            origin,
        ) from None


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
    value = read_value(value_text, path_text)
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
