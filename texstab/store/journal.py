"""The write-ahead journal of a study file: finished points, durable before they are merged.

Each finished point is appended to a journal *segment*, the sibling file
``.<name>.journal-<seq>``, as one self-checking frame, and ``fdatasync``-ed:
a constant cost per point, whatever the size of the study. Segments are
merged into the HDF5 file in batches (:mod:`texstab.store.hdf5`); the HDF5
file records the highest segment number it holds (``journal_merged``), so a
segment is either merged (and deleted) or pending, never both.

Frame layout (little-endian)::

    magic  b"TXJ1"          4 bytes
    header length           uint32
    payload length          uint64
    SHA-256 of header+payload   32 bytes
    header                  UTF-8 JSON: key, index, status, reason, wall_s, params,
                            scalars, strings, arrays (name, dtype, shape, nbytes),
                            digest (the record's own), replace (bool)
    payload                 the arrays' bytes, C order, little-endian, one after another

Floats are written as ``float.hex`` text, so records come back bit for bit.
A frame cut short by a crash (the tail of the last segment) is ignored: it
was never reported. A bad frame followed by good ones is damage.
"""

from __future__ import annotations

import hashlib
import json
import re
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from .records import PointRecord

MAGIC = b"TXJ1"
_HEAD = struct.Struct("<4sIQ32s")


class JournalDamage(ValueError):
    """A journal segment whose content is damaged (not just cut short at its end)."""


def segment_path(path: Path, seq: int) -> Path:
    """The journal segment ``seq`` of the study file ``path``."""
    return path.with_name(f".{path.name}.journal-{seq:06d}")


def segments(path: Path) -> list[tuple[int, Path]]:
    """The journal segments of ``path`` that exist, as ``(seq, path)`` sorted by ``seq``."""
    pattern = re.compile(rf"\.{re.escape(path.name)}\.journal-(\d{{6,}})")
    found = []
    for candidate in path.parent.glob(f".{path.name}.journal-*"):
        match = pattern.fullmatch(candidate.name)
        if match:
            found.append((int(match.group(1)), candidate))
    return sorted(found)


def header(record: PointRecord) -> dict:
    """The JSON-able description of ``record`` (everything but the array bytes).

    ``arrays`` lists ``[name, dtype, shape, nbytes]``; the HDF5 file stores the same
    header with each array's element offset in its flat dataset instead of ``nbytes``.
    Floats are ``float.hex`` text, so the record comes back bit for bit.
    """
    return {
        "key": record.key,
        "index": record.index,
        "status": record.status,
        "reason": record.reason,
        "wall_s": record.wall_s.hex(),
        "params": [
            [name, type(value).__name__, value.hex() if isinstance(value, float) else str(value)]
            for name, value in record.params.items()
        ],
        "scalars": [[name, value.hex()] for name, value in record.scalars.items()],
        "strings": [[name, text] for name, text in record.strings.items()],
        "arrays": [
            [name, array.dtype.newbyteorder("<").str, list(array.shape), array.nbytes]
            for name, array in record.arrays.items()
        ],
        "digest": record.digest(),
    }


def dumps(h: dict) -> str:
    """Compact JSON text of a header."""
    return json.dumps(h, separators=(",", ":"), ensure_ascii=False)


def encode(record: PointRecord, *, replace: bool = False, h: dict | None = None) -> bytes:
    """The journal frame of ``record`` (``replace``: it replaces a stored failed point);
    ``h`` is its :func:`header` if already made."""
    h = dict(header(record) if h is None else h)
    h["replace"] = bool(replace)
    payload = [
        np.ascontiguousarray(array.astype(array.dtype.newbyteorder("<"), copy=False)).tobytes()
        for array in record.arrays.values()
    ]
    head = dumps(h).encode("utf-8")
    body = b"".join(payload)
    check = hashlib.sha256(head + body).digest()
    return _HEAD.pack(MAGIC, len(head), len(body), check) + head + body


_PARAM_TYPES = {"float": float.fromhex, "int": int, "str": str}


def from_header(h: dict, arrays: dict[str, np.ndarray], *, verify: bool = True) -> PointRecord:
    """The record described by header ``h`` with its ``arrays``; its digest checked."""
    record = PointRecord(
        key=h["key"],
        index=h["index"],
        params={name: _PARAM_TYPES[kind](text) for name, kind, text in h["params"]},
        status=h["status"],
        reason=h["reason"],
        scalars={name: float.fromhex(text) for name, text in h["scalars"]},
        strings=dict(h["strings"]),
        arrays=arrays,
        wall_s=float.fromhex(h["wall_s"]),
    )
    if verify and record.digest() != h["digest"]:
        raise JournalDamage(f"point {record.key!r}: stored data does not match its digest")
    return record


def decode(head: bytes, body: bytes) -> tuple[PointRecord, bool]:
    """The record (and its ``replace`` flag) of a frame whose checksum was verified."""
    h = json.loads(head.decode("utf-8"))
    arrays = {}
    offset = 0
    for name, dtype, shape, nbytes in h["arrays"]:
        chunk = body[offset : offset + nbytes]
        arrays[name] = np.frombuffer(chunk, dtype=np.dtype(dtype)).reshape(shape)
        offset += nbytes
    return from_header(h, arrays), bool(h["replace"])


@dataclass(frozen=True)
class Frame:
    """Where one point sits in a journal segment, and what the index needs of it."""

    seq: int
    offset: int
    key: str
    index: int
    status: str
    replace: bool
    columns: tuple[tuple[str, str], ...] = ()


def columns_of(h: dict) -> tuple[tuple[str, str], ...]:
    """What a header's point puts where: ``(path, kind)`` for its summary columns
    (kind ``"text"`` or ``"number"``) and its arrays (``arrays/<name>``, kind its dtype)."""
    out = [
        (f"params/{name}", "text" if kind == "str" else "number") for name, kind, _ in h["params"]
    ]
    out += [(f"scalars/{name}", "number") for name, _ in h["scalars"]]
    out += [(f"strings/{name}", "text") for name, _ in h["strings"]]
    out += [(f"arrays/{name}", dtype) for name, dtype, _, _ in h["arrays"]]
    return tuple(out)


def _frames(path: Path, seq: int) -> Iterator[tuple[Frame, bytes, bytes]]:
    """The complete frames of a segment, read one at a time (memory: one frame)."""
    name = path.name
    with path.open("rb") as f:
        offset = 0
        while True:
            fixed = f.read(_HEAD.size)
            if len(fixed) < _HEAD.size:  # the end, or a header cut short by a crash
                return
            magic, n_head, n_body, check = _HEAD.unpack(fixed)
            if magic != MAGIC:
                _zeros_to_the_end(f, fixed, offset, name)
                return
            rest = f.read(n_head + n_body)
            if len(rest) < n_head + n_body:  # cut short by a crash: never reported
                return
            if hashlib.sha256(rest).digest() != check:
                if not f.read(1):  # the last frame, partly written
                    return
                raise JournalDamage(f"{name}: frame at byte {offset} does not match its checksum")
            head, body = rest[:n_head], rest[n_head:]
            h = json.loads(head.decode("utf-8"))
            yield (
                Frame(seq, offset, h["key"], int(h["index"]), h["status"], bool(h["replace"]),
                      columns_of(h)),
                head,
                body,
            )
            offset += _HEAD.size + n_head + n_body


def _zeros_to_the_end(f: BinaryIO, first: bytes, offset: int, name: str) -> None:
    """A tail of zeros is a crash's leftover (ignored); anything else is damage."""
    chunk = first
    while chunk:
        if any(chunk):
            raise JournalDamage(f"{name}: unreadable data at byte {offset}")
        chunk = f.read(1 << 20)


def scan(path: Path, seq: int) -> list[Frame]:
    """The complete frames of segment ``path`` (checksums verified, torn tail ignored)."""
    return [frame for frame, _, _ in _frames(path, seq)]


def read_segment(path: Path, seq: int) -> Iterator[tuple[Frame, PointRecord, bool]]:
    """Every complete frame of a segment with its decoded record and ``replace`` flag."""
    for frame, head, body in _frames(path, seq):
        record, replace = decode(head, body)
        yield frame, record, replace


def read_frame(path: Path, offset: int) -> PointRecord:
    """The record of the frame at ``offset`` of segment ``path`` (checksum verified)."""
    with path.open("rb") as f:
        f.seek(offset)
        fixed = f.read(_HEAD.size)
        magic, n_head, n_body, check = _HEAD.unpack(fixed)
        rest = f.read(n_head + n_body)
    if magic != MAGIC or len(rest) != n_head + n_body or hashlib.sha256(rest).digest() != check:
        raise JournalDamage(f"{path.name}: frame at byte {offset} is damaged")
    return decode(rest[:n_head], rest[n_head:])[0]
