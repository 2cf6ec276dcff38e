"""The study result file: one HDF5 file per study, written crash-safely at a constant cost.

Durability design (details in ``docs/results-format.md``): HDF5 itself is not
crash-safe — a process killed while the library flushes metadata can leave
the whole file unreadable — so the study file is never modified in place.

* A finished point is appended to the study's write-ahead journal
  (:mod:`texstab.store.journal`: one checksummed frame, ``fdatasync``-ed) and
  only then reported. This costs the same at the first point and the 50 000th.
* The journal is merged into the HDF5 file in batches whose size grows with
  the file (when the journal holds as many points as the file, and at least
  ``merge_min``), in a background thread: the file is copied, the batch added
  to the copy, and the copy atomically renamed over the file
  (:func:`texstab.store.atomic.replace_atomically`); then the merged journal
  segments are deleted. Copying costs O(file) per merge but the batches grow
  as fast as the file, so the cost per point stays constant.
* Study results, the finish mark and :meth:`ResultStore.close` merge
  everything, so a finished (or cleanly interrupted) study is one
  self-contained HDF5 file.

At every instant the HDF5 file is a complete version, and every reported
point is either in it or in the journal; texstab's readers combine both
(plain h5py sees the last merged version; ``texstab info`` says how many
points are pending). Only one process writes (:class:`~texstab.store.atomic.WriterLock`).

Damage (a truncated copy, a disk error, an edited file) is detected when the
file is opened: HDF5 structure errors, a foreign format, the ``file_digest``
over the root attributes and the whole summary table, the journal's frame
checksums and, with ``verify=True``, every point's own SHA-256 digest.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import threading
import time
import weakref
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from texstab import __version__

from . import journal
from .atomic import (
    AppendFile,
    LockedError,
    WriterLock,
    fsync_path,
    real_path,
    replace_atomically,
    stale_copies,
    temporary_path,
)
from .records import (
    PointRecord,
    StudyResult,
    check_name,
    read_record,
    read_result_group,
    write_result_group,
)

#: Value of the root ``format`` attribute of every texstab result file.
FORMAT = "texstab-results"
#: Layout version written by this code; files with a higher one are refused.
#: Version 2 added the journal and the ``file_digest``; version 1 files are read as before.
FORMAT_VERSION = 2
#: Points the journal collects before the first merge into the HDF5 file.
MERGE_MIN = 256

_ROOT_ATTRS = (
    "format",
    "format_version",
    "kind",
    "texstab_version",
    "created",
    "finished",
    "updated",
    "fingerprint",
    "settings",
    "study_text",
)
_V2_ATTRS = ("journal_merged", "file_digest")
_FIXED_COLUMNS = ("key", "index", "status", "reason", "wall_s")
_COLUMN_GROUPS = ("params", "scalars", "strings")
_CHUNK_ROWS = 256
_STR = h5py.string_dtype("utf-8")
_LIBVER = ("v110", "latest")  # compact groups: smaller files, readable by HDF5 >= 1.10


class StoreError(Exception):
    """A result file that cannot be used as asked; the message names the file and why."""


def settings_json(settings: Mapping[str, Any]) -> str:
    """Canonical JSON text of solver settings (sorted keys; numpy scalars/arrays as lists)."""

    def default(value: Any) -> Any:
        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, set | frozenset):
            return sorted(value)
        raise TypeError(f"setting of type {type(value).__name__} is not JSON serialisable")

    return json.dumps(dict(settings), sort_keys=True, separators=(",", ":"), default=default)


def fingerprint(study_text: str, settings: Mapping[str, Any] | None = None) -> str:
    """SHA-256 (hex) identifying a study configuration.

    Hashes the canonical study/configuration text (line endings normalised to
    ``\\n``) and, when given, the canonical JSON of the solver settings, so a
    change of either makes :meth:`ResultStore.open_resume` refuse the file.
    """
    h = hashlib.sha256()
    h.update(b"texstab-fingerprint-v1\0")
    h.update(study_text.replace("\r\n", "\n").replace("\r", "\n").encode("utf-8"))
    h.update(b"\0")
    if settings is not None:
        h.update(settings_json(settings).encode("utf-8"))
    return h.hexdigest()


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _empty_column(f: h5py.File, path: str, dtype: Any, rows: int, fill: Any) -> h5py.Dataset:
    ds = f.create_dataset(path, shape=(rows,), maxshape=(None,), dtype=dtype, chunks=(_CHUNK_ROWS,))
    if rows:
        ds[:] = np.full(rows, fill, dtype=object if dtype is _STR else dtype)
    return ds


def _columns(f: h5py.File) -> dict[str, h5py.Dataset]:
    """All summary columns by path relative to ``/summary`` (fixed ones first)."""
    summary = f["summary"]
    out = {name: summary[name] for name in _FIXED_COLUMNS}
    for group in _COLUMN_GROUPS:
        for name, ds in summary[group].items():
            out[f"{group}/{name}"] = ds
    return out


def _is_text(ds: h5py.Dataset | np.ndarray) -> bool:
    if isinstance(ds, np.ndarray):
        return ds.dtype == object
    return h5py.check_string_dtype(ds.dtype) is not None


def _read_column(ds: h5py.Dataset) -> np.ndarray:
    if _is_text(ds):
        return ds.asstr()[()].astype(object) if ds.shape[0] else np.empty(0, dtype=object)
    return ds[()]


def _row(record: PointRecord) -> dict[str, Any]:
    """The summary-table row of ``record``: column path -> value."""
    values: dict[str, Any] = {
        "key": record.key,
        "index": record.index,
        "status": record.status,
        "reason": record.reason,
        "wall_s": record.wall_s,
    }
    for name, value in record.params.items():
        values[f"params/{name}"] = value
    for name, number in record.scalars.items():
        values[f"scalars/{name}"] = number
    for name, text in record.strings.items():
        values[f"strings/{name}"] = text
    return values


def _check_type(path: str, text_column: bool, value: Any, key: str) -> None:
    if text_column != isinstance(value, str):
        kind = "text" if text_column else "numbers"
        raise StoreError(
            f"point {key!r}: {path} is {value!r} but earlier points have "
            f"{kind} in that column; a quantity must keep one type across a study"
        )


def _check_kind(path: str, known: str, kind: str, key: str) -> None:
    """A column keeps text or numbers, an array keeps its dtype, across a study."""
    if known != kind:
        raise StoreError(
            f"point {key!r}: {path} is {kind} but earlier points have {known} there; a "
            "quantity must keep one type across a study"
        )


def _write_rows(
    f: h5py.File, new: list[dict[str, Any]], changed: dict[int, dict[str, Any]]
) -> None:
    """Append the rows ``new`` and overwrite the rows ``changed`` (by row number), in one go."""
    columns = _columns(f)
    rows = columns["key"].shape[0]
    for values in [*new, *changed.values()]:
        for path, value in values.items():
            if path in columns:
                _check_type(path, _is_text(columns[path]), value, values["key"])
            else:
                text = isinstance(value, str)
                dtype = _STR if text else np.float64
                columns[path] = _empty_column(
                    f, f"summary/{path}", dtype, rows, "" if text else np.nan
                )
    for path, ds in columns.items():
        fill = "" if _is_text(ds) else np.nan
        if new:
            data = [values.get(path, fill) for values in new]
            ds.resize((rows + len(new),))
            ds[rows:] = np.array(data, dtype=object if fill == "" else ds.dtype)
        for row, values in changed.items():
            ds[row] = values.get(path, fill)


#: Rows of a column hashed at a time (the file digest never holds a whole column).
_DIGEST_ROWS = 4096


def _rows(column: h5py.Dataset | np.ndarray, start: int, stop: int) -> np.ndarray:
    if isinstance(column, h5py.Dataset) and _is_text(column):
        return column.asstr()[start:stop]
    return column[start:stop]


def _file_digest(
    attrs: Mapping[str, Any], columns: Mapping[str, h5py.Dataset | np.ndarray]
) -> str:
    """SHA-256 over the root attributes (except the digest itself) and every column given
    (datasets are read a slice at a time: bounded memory whatever the study size)."""
    h = hashlib.sha256()

    def put(data: bytes) -> None:
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)

    put(b"texstab-file-v2")
    for name in sorted(attrs):
        if name != "file_digest":
            put(name.encode())
            put(str(attrs[name]).encode("utf-8"))
    for path in sorted(columns):
        column = columns[path]
        text = _is_text(column)
        little = None if text else np.dtype(column.dtype).newbyteorder("<")
        put(path.encode())
        put(b"text" if little is None else little.str.encode())
        rows = column.shape[0]
        h.update(rows.to_bytes(8, "little"))
        for start in range(0, rows, _DIGEST_ROWS):
            part = _rows(column, start, start + _DIGEST_ROWS)
            if little is None:
                for item in part:
                    put(str(item).encode("utf-8"))
            else:
                h.update(np.ascontiguousarray(part.astype(little)).tobytes())
    return h.hexdigest()


def _point_layout(f: h5py.File) -> None:
    """The (empty) point storage of layout v2: one header per row, flat array datasets."""
    points = f.create_group("points")
    _empty_column(f, "points/header", _STR, 0, None)
    points.create_group("arrays")


def _digested_columns(f: h5py.File) -> dict[str, h5py.Dataset]:
    """What the file digest covers besides the root attributes: the summary table and,
    in layout v2, the point headers (which hold each point's own digest)."""
    columns = dict(_columns(f))
    if "header" in f["points"]:
        columns["points/header"] = f["points/header"]
    return columns


def _is_v2(f: h5py.File) -> bool:
    return isinstance(f["points"].get("header"), h5py.Dataset)


def _v2_record(f: h5py.File, text: str, verify: bool, cache: dict | None = None) -> PointRecord:
    """The record of one v2 header, its arrays sliced from the flat datasets."""
    h = json.loads(text)
    arrays = {}
    for name, dtype, shape, start in h["arrays"]:
        size = int(np.prod(shape, dtype=np.int64))
        if cache is not None:
            flat = cache.setdefault(name, f["points/arrays"][name][()])[start : start + size]
        else:
            flat = f["points/arrays"][name][start : start + size]
        arrays[name] = np.asarray(flat, dtype=np.dtype(dtype)).reshape(shape)
    try:
        return journal.from_header(h, arrays, verify=verify)
    except journal.JournalDamage as exc:
        raise ValueError(str(exc)) from None


def _root_attrs(f: h5py.File) -> dict[str, Any]:
    names = _ROOT_ATTRS + (_V2_ATTRS if int(f.attrs["format_version"]) >= 2 else ())
    attrs: dict[str, Any] = {name: _text(f.attrs[name]) for name in names}
    attrs["format_version"] = int(f.attrs["format_version"])
    if "journal_merged" in attrs:
        attrs["journal_merged"] = int(attrs["journal_merged"])
    return attrs


def _seal(f: h5py.File, attrs: dict[str, Any]) -> None:
    """Write the root attributes, the layout version and the file digest (the last step)."""
    attrs["format_version"] = FORMAT_VERSION
    for name, value in attrs.items():
        if name != "file_digest":
            f.attrs[name] = value
    attrs["file_digest"] = _file_digest(attrs, _digested_columns(f))
    f.attrs["file_digest"] = attrs["file_digest"]


@dataclass(frozen=True)
class _Entry:
    index: int
    status: str


@dataclass
class _Loaded:
    """What opening a file finds: attributes, every point's index entry, pending journal."""

    attrs: dict[str, Any]
    entries: dict[str, _Entry]
    pending: dict[str, journal.Frame]
    pending_segments: list[tuple[int, Path]]
    stale_segments: list[tuple[int, Path]]
    n_merged: int
    types: dict[str, str]


class ResultStore:
    """The HDF5 result file of one study, with its write-ahead journal.

    Obtain one with :meth:`create` (new study), :meth:`open_resume`
    (continue an interrupted study) or :meth:`open_read` (read only). The
    object does not keep the HDF5 file open: each read opens it, points are
    journaled and merged in batches (see the module docstring), so a
    writable store can be read at any time by other processes. Writable stores
    hold the study's writer lock until :meth:`close` (also a context manager),
    which merges the journal.
    """

    def __init__(
        self,
        path: Path,
        loaded: _Loaded,
        *,
        lock: WriterLock | None,
        fsync: bool,
        merge_min: int = MERGE_MIN,
    ) -> None:
        self._path = path
        self._attrs = loaded.attrs
        self._entries = loaded.entries
        self._indices = {e.index for e in loaded.entries.values()}
        self._pending = loaded.pending
        self._segments = list(loaded.pending_segments)  # unmerged, in order
        self._n_merged = loaded.n_merged
        self._writable = lock is not None
        self._fsync = fsync
        self._lock = lock
        self._merge_min = max(1, int(merge_min))
        self._state = threading.Lock()  # the journal index and the file swap
        self._merging = threading.Lock()  # one merge at a time
        self._segment: AppendFile | None = None
        self._next_seq = 1 + max(
            [loaded.attrs.get("journal_merged", 0)]
            + [seq for seq, _ in loaded.pending_segments + loaded.stale_segments]
        )
        self._types = dict(loaded.types)  # column or array -> "text", "number" or dtype
        #: Merges into the HDF5 file done by this store, and their total wall time [s].
        self.merges = 0
        self.merge_s = 0.0
        self._merger = ThreadPoolExecutor(1, "texstab-merge") if self._writable else None
        self._merge_future: Future[None] | None = None
        self._segment_box: list[AppendFile | None] = [None]  # for the finalizer
        self._finalizer = weakref.finalize(self, _release, lock, self._merger, self._segment_box)

    # ----------------------------------------------------------------- opening
    @classmethod
    def create(
        cls,
        path: str | os.PathLike[str],
        *,
        kind: str,
        study_text: str,
        fingerprint: str,
        settings: Mapping[str, Any],
        overwrite: bool = False,
        fsync: bool = True,
        merge_min: int = MERGE_MIN,
    ) -> ResultStore:
        """Create the result file of a new study and return it open for writing.

        ``kind`` names the study type (``"continuation"``, ``"threshold"``,
        ...), ``study_text`` is the full YAML text of the study,
        ``fingerprint`` identifies the configuration (see :func:`fingerprint`)
        and ``settings`` are the solver settings (stored as JSON). An existing
        file is refused unless ``overwrite=True``. ``fsync=False`` skips the
        ``fsync`` calls: still safe against the process being killed, not
        against a power cut or kernel crash. ``merge_min`` is the number of
        journaled points before the first merge into the HDF5 file.
        """
        path = real_path(path)
        if not isinstance(kind, str) or not kind:
            raise ValueError("the study kind must be a non-empty string")
        if not isinstance(fingerprint, str) or not fingerprint:
            raise ValueError("the fingerprint must be a non-empty string")
        text_settings = settings_json(settings)
        if not path.parent.is_dir():
            raise StoreError(f"{path}: directory {path.parent} does not exist")
        lock = _lock(path)
        try:
            if path.exists() and not overwrite:
                raise StoreError(
                    f"{path}: a study file already exists; resume it (--resume) or "
                    "replace it explicitly (overwrite)"
                )
            for stale in stale_copies(path):
                stale.unlink(missing_ok=True)
            now = _now()
            attrs: dict[str, Any] = {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "kind": kind,
                "texstab_version": __version__,
                "created": now,
                "finished": "",
                "updated": now,
                "fingerprint": fingerprint,
                "settings": text_settings,
                "study_text": study_text,
                "journal_merged": 0,
            }
            tmp = temporary_path(path)
            try:
                with h5py.File(tmp, "w", libver=_LIBVER) as f:
                    _point_layout(f)
                    f.create_group("results")
                    summary = f.create_group("summary")
                    for group in _COLUMN_GROUPS:
                        summary.create_group(group)
                    for name, dtype in (
                        ("key", _STR),
                        ("index", np.int64),
                        ("status", _STR),
                        ("reason", _STR),
                        ("wall_s", np.float64),
                    ):
                        _empty_column(f, f"summary/{name}", dtype, 0, None)
                    _seal(f, attrs)
            except BaseException:
                tmp.unlink(missing_ok=True)
                raise
            # An old journal of a replaced file must not leak into the new study.
            for _, segment in journal.segments(path):
                segment.unlink(missing_ok=True)
            replace_atomically(tmp, path, fsync=fsync)
        except OSError as exc:
            lock.release()
            raise StoreError(
                f"{path}: cannot create the study file ({exc.strerror or exc})"
            ) from exc
        except BaseException:
            lock.release()
            raise
        loaded = _Loaded(attrs, {}, {}, [], [], 0, {})
        return cls(path, loaded, lock=lock, fsync=fsync, merge_min=merge_min)

    @classmethod
    def open_resume(
        cls,
        path: str | os.PathLike[str],
        fingerprint: str,
        *,
        verify: bool = False,
        fsync: bool = True,
        merge_min: int = MERGE_MIN,
    ) -> ResultStore:
        """Open an existing study file to continue writing it.

        Refused (:class:`StoreError`) when the file does not exist, is damaged
        or not a texstab result file, or was made from another configuration
        (its ``fingerprint`` attribute differs). The root attributes and the
        summary table are checked against the file digest and the journal
        against its checksums; ``verify=True`` also reads every point to check
        its digest (slow for large files). Left-over temporary copies and
        journal segments already merged are removed; pending journal points
        count as stored and are merged with the next batch.
        """
        path = real_path(path)
        if not path.exists():
            raise StoreError(f"{path}: no study file to resume; start the study without --resume")
        lock = _lock(path)
        try:
            for stale in stale_copies(path):
                stale.unlink(missing_ok=True)
            loaded = _load(path, verify=verify)
            if loaded.attrs["fingerprint"] != fingerprint:
                raise StoreError(
                    f"{path}: the file was written for another configuration (fingerprint "
                    f"{loaded.attrs['fingerprint'][:12]}..., this study has "
                    f"{fingerprint[:12]}...); "
                    "refusing to mix results — use another output file or overwrite it"
                )
            for _, segment in loaded.stale_segments:
                segment.unlink(missing_ok=True)
        except BaseException:
            lock.release()
            raise
        return cls(path, loaded, lock=lock, fsync=fsync, merge_min=merge_min)

    @classmethod
    def open_read(cls, path: str | os.PathLike[str], *, verify: bool = True) -> ResultStore:
        """Open a study file read-only; a damaged or foreign file raises :class:`StoreError`.

        Points still in the journal (a running or killed study) are included.
        ``verify=False`` skips reading every point to check its digest (the
        file digest, the structure and the journal checksums are still checked).
        """
        path = real_path(path)
        if not path.exists():
            raise StoreError(f"{path}: no such study file")
        return cls(path, _load(path, verify=verify), lock=None, fsync=False)

    def close(self) -> None:
        """Merge the journal into the HDF5 file, release the writer lock; become read-only.

        Idempotent; also done (without the merge) when the store is garbage-collected.
        """
        if self._writable:
            try:
                self.merge()
            finally:
                self._writable = False
                self._finalizer()
        else:
            self._finalizer()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------- attributes
    @property
    def path(self) -> Path:
        """Location of the study file (symbolic links resolved)."""
        return self._path

    @property
    def writable(self) -> bool:
        """True for stores from :meth:`create`/:meth:`open_resume` that are not closed."""
        return self._writable

    @property
    def format_version(self) -> int:
        """Layout version of the file (``format_version`` attribute)."""
        return int(self._attrs["format_version"])

    @property
    def kind(self) -> str:
        """Study type given at creation."""
        return self._attrs["kind"]

    @property
    def texstab_version(self) -> str:
        """texstab version that created the file."""
        return self._attrs["texstab_version"]

    @property
    def created(self) -> str:
        """Creation time, ISO 8601 UTC."""
        return self._attrs["created"]

    @property
    def finished(self) -> str:
        """Time of :meth:`mark_finished`, ISO 8601 UTC; ``""`` while unfinished."""
        return self._attrs["finished"]

    @property
    def updated(self) -> str:
        """Time of the last merge into the HDF5 file, ISO 8601 UTC."""
        return self._attrs["updated"]

    @property
    def fingerprint(self) -> str:
        """Configuration fingerprint given at creation."""
        return self._attrs["fingerprint"]

    @property
    def settings(self) -> dict[str, Any]:
        """Solver settings given at creation (parsed back from their JSON text)."""
        return json.loads(self._attrs["settings"])

    @property
    def study_text(self) -> str:
        """Full study (YAML) text given at creation."""
        return self._attrs["study_text"]

    @property
    def n_ok(self) -> int:
        """Number of stored points with status ``"ok"``."""
        return sum(e.status == "ok" for e in self._entries.values())

    @property
    def n_failed(self) -> int:
        """Number of stored points with status ``"failed"``."""
        return sum(e.status == "failed" for e in self._entries.values())

    @property
    def n_pending(self) -> int:
        """Stored points still in the journal, not yet merged into the HDF5 file."""
        return len(self._pending)

    def writer_running(self) -> bool:
        """True when another process holds the writer lock (the study is running)."""
        return not self._writable and WriterLock(self._path).held_elsewhere()

    def __len__(self) -> int:
        return len(self._entries)

    def status(self, key: str) -> str | None:
        """``"ok"`` or ``"failed"`` for a stored point, ``None`` if ``key`` is not stored."""
        entry = self._entries.get(key)
        return None if entry is None else entry.status

    def finished_keys(self) -> frozenset[str]:
        """Keys of all stored points, ok and failed (a recorded failure is a result)."""
        return frozenset(self._entries)

    def failed_keys(self) -> frozenset[str]:
        """Keys of the stored points whose status is ``"failed"``."""
        return frozenset(k for k, e in self._entries.items() if e.status == "failed")

    # ----------------------------------------------------------------- writing
    def _check_writable(self) -> None:
        if not self._writable:
            raise StoreError(f"{self._path}: the store is open read-only")
        future = self._merge_future
        if future is not None and future.done() and future.exception() is not None:
            exc = future.exception()
            self._merge_future = None
            raise StoreError(
                f"{self._path}: merging the journal into the file failed ({exc}); the points "
                "are safe in the journal and --resume merges them"
            ) from exc

    def write(self, record: PointRecord, *, replace_failed: bool = False) -> None:
        """Store one point durably: when this returns, the point is on disk.

        The point goes to the journal (constant cost) and reaches the HDF5
        file with the next merge. Refuses a key or an index already stored —
        except, with ``replace_failed=True``, a point stored as failed, which
        is replaced (same key and index; its summary row is rewritten in
        place) — and a summary column or array whose type (number/text,
        dtype) differs from earlier points. On any error nothing is stored.
        """
        self.write_many([record], replace_failed=replace_failed)

    def write_many(self, records: Sequence[PointRecord], *, replace_failed: bool = False) -> None:
        """Store several points durably with one disk flush (a *group commit*).

        Same rules as :meth:`write`, for every record; all or none is stored.
        """
        self._check_writable()
        frames = []
        entries: dict[str, _Entry] = {}
        types: dict[str, str] = {}
        for record in records:
            if not isinstance(record, PointRecord):
                raise TypeError(f"expected a PointRecord, got {type(record).__name__}")
            stored = self._entries.get(record.key)
            if record.key in entries:
                raise StoreError(f"{self._path}: point {record.key!r} is given twice")
            if stored is not None:
                if not replace_failed or stored.status != "failed":
                    raise StoreError(f"{self._path}: point {record.key!r} is already stored")
                if stored.index != record.index:
                    raise StoreError(
                        f"{self._path}: point {record.key!r} is stored with index "
                        f"{stored.index}, not {record.index}"
                    )
            elif record.index in self._indices or any(
                e.index == record.index for e in entries.values()
            ):
                raise StoreError(
                    f"{self._path}: point {record.key!r} has index {record.index}, already used"
                )
            h = journal.header(record)
            for path, kind in journal.columns_of(h):
                known = self._types.get(path, types.get(path))
                if known is not None:
                    _check_kind(path, known, kind, record.key)
                types.setdefault(path, kind)
            frames.append((record, journal.encode(record, replace=stored is not None, h=h)))
            entries[record.key] = _Entry(record.index, record.status)
        if not frames:
            return
        with self._state:
            if self._segment is None:
                seq = self._next_seq
                self._next_seq += 1
                try:
                    self._segment = AppendFile(
                        journal.segment_path(self._path, seq), fsync=self._fsync
                    )
                except OSError as exc:
                    raise StoreError(
                        f"{self._path}: cannot write the journal ({exc.strerror or exc})"
                    ) from exc
                self._segment_box[0] = self._segment
                self._segments.append((seq, self._segment.path))
            seq = self._segments[-1][0]
            try:
                offset = self._segment.append(b"".join(frame for _, frame in frames))
            except OSError as exc:
                raise StoreError(
                    f"{self._path}: cannot write point {frames[0][0].key!r} to the journal "
                    f"({exc.strerror or exc}); the points written before are safe"
                ) from exc
            for record, frame in frames:
                self._pending[record.key] = journal.Frame(
                    seq, offset, record.key, record.index, record.status, False
                )
                offset += len(frame)
            self._entries.update(entries)
            self._indices.update(e.index for e in entries.values())
            for path, kind in types.items():
                self._types.setdefault(path, kind)
        if len(self._pending) >= max(self._merge_min, self._n_merged) and (
            self._merge_future is None or self._merge_future.done()
        ):
            assert self._merger is not None
            self._merge_future = self._merger.submit(self._merge)

    def wait_merged(self) -> None:
        """Wait for a background merge in progress (errors are raised)."""
        future = self._merge_future
        if future is not None:
            future.result()

    def merge(self, extra: Callable[[h5py.File], None] | None = None) -> None:
        """Merge everything journaled into the HDF5 file now (and apply ``extra`` to it).

        Plain-h5py readers then see every point written so far. Done by
        :meth:`write_result`, :meth:`mark_finished` and :meth:`close`.
        """
        self._check_writable()
        if self._merge_future is not None:
            try:
                self._merge_future.result()
            except Exception:
                pass
            self._merge_future = None
        self._merge(extra)

    def _merge(self, extra: Callable[[h5py.File], None] | None = None) -> None:
        """Copy the file, add the pending journal segments (and ``extra``), swap atomically."""
        with self._merging:
            with self._state:
                if self._segment is not None:
                    self._segment.close()
                    self._segment = None
                    self._segment_box[0] = None
                segments = list(self._segments)
            if not segments and extra is None:
                return
            start = time.perf_counter()
            attrs = dict(self._attrs)
            attrs["journal_merged"] = max(
                [int(attrs.get("journal_merged", 0))] + [seq for seq, _ in segments]
            )
            attrs["updated"] = _now()
            tmp = temporary_path(self._path)
            try:
                shutil.copyfile(self._path, tmp)
                with h5py.File(tmp, "r+", libver=_LIBVER) as f:
                    merged = _merge_segments(f, segments)
                    if extra is not None:
                        extra(f)
                        attrs["finished"] = _text(f.attrs["finished"])
                    _seal(f, attrs)
                if self._fsync:
                    fsync_path(tmp)
            except OSError as exc:
                tmp.unlink(missing_ok=True)
                raise StoreError(
                    f"{self._path}: cannot write the study file ({exc.strerror or exc}); "
                    "it is unchanged and the journal keeps every point"
                ) from exc
            except BaseException:
                tmp.unlink(missing_ok=True)
                raise
            with self._state:
                replace_atomically(tmp, self._path, fsync=self._fsync)
                self._attrs = attrs
                done = {seq for seq, _ in segments}
                for _, segment in segments:
                    segment.unlink(missing_ok=True)
                self._segments = [s for s in self._segments if s[0] not in done]
                self._pending = {k: fr for k, fr in self._pending.items() if fr.seq not in done}
                self._n_merged += merged
            self.merges += 1
            self.merge_s += time.perf_counter() - start

    def write_result(
        self,
        name: str,
        *,
        arrays: Mapping[str, Any] | None = None,
        scalars: Mapping[str, float] | None = None,
        strings: Mapping[str, str] | None = None,
    ) -> StudyResult:
        """Store (or replace) the study-level result ``name`` durably; return it as stored.

        Merges the journal in the same file replacement.
        """
        result = StudyResult(
            name=check_name(name, "result"),
            arrays=dict(arrays or {}),
            scalars=dict(scalars or {}),
            strings=dict(strings or {}),
        )

        def edit(f: h5py.File) -> None:
            results = f["results"]
            if name in results:
                del results[name]
            write_result_group(results.create_group(name), result)

        self.merge(edit)
        return result

    def mark_finished(self) -> None:
        """Merge the journal, record the finish time and sort the summary table by index."""
        now = _now()

        def edit(f: h5py.File) -> None:
            columns = _columns(f)
            columns["points/header"] = f["points/header"]
            order = np.argsort(columns["index"][()], kind="stable")
            if np.any(order != np.arange(order.size)):
                for ds in columns.values():
                    data = _read_column(ds)
                    ds[:] = data[order]
            f.attrs["finished"] = now

        self.merge(edit)

    # ----------------------------------------------------------------- reading
    @contextlib.contextmanager
    def _view(self) -> Iterator[tuple[h5py.File, dict[str, PointRecord]]]:
        """The HDF5 file and the journal points not in it, one consistent version."""
        if self._writable:
            with self._state:
                pending = {
                    key: journal.read_frame(journal.segment_path(self._path, fr.seq), fr.offset)
                    for key, fr in self._pending.items()
                }
                with self._file() as f:
                    yield f, pending
            return
        for _attempt in range(20):
            try:
                found = _journal_records(self._path)
                with self._file() as f:
                    merged = int(f.attrs.get("journal_merged", 0))
                    pending = {}
                    for seq, record in found:
                        if seq > merged:
                            pending[record.key] = record
                    yield f, pending
                    return
            except FileNotFoundError:  # a segment merged while it was read: look again
                continue
        raise StoreError(f"{self._path}: the journal kept changing while it was read")

    @contextlib.contextmanager
    def _file(self) -> Iterator[h5py.File]:
        try:
            f = h5py.File(self._path, "r")
        except OSError as exc:
            raise StoreError(f"{self._path}: cannot be read as HDF5 ({exc})") from exc
        with f:
            yield f

    def records(self, *, verify: bool = True) -> list[PointRecord]:
        """All stored points (journal included) sorted by index; digests checked with ``verify``."""
        try:
            with self._view() as (f, pending):
                if _is_v2(f):
                    cache: dict[str, np.ndarray] = {}
                    stored = [
                        _v2_record(f, text, verify, cache)
                        for text in _read_column(f["points/header"])
                    ]
                else:
                    stored = [read_record(g, verify=verify) for g in f["points"].values()]
        except (KeyError, ValueError, OSError) as exc:
            raise StoreError(f"{self._path}: damaged point data ({exc})") from exc
        out = {r.key: r for r in stored}
        out.update(pending)
        return sorted(out.values(), key=lambda r: r.index)

    def record(self, key: str, *, verify: bool = True) -> PointRecord:
        """The stored point ``key`` (``KeyError`` if absent)."""
        entry = self._entries[key]
        if self._writable:
            with self._state:
                frame = self._pending.get(key)
                if frame is not None:  # one frame, not the whole journal
                    path = journal.segment_path(self._path, frame.seq)
                    try:
                        return journal.read_frame(path, frame.offset)
                    except (journal.JournalDamage, OSError) as exc:
                        raise StoreError(f"{self._path}: damaged journal ({exc})") from exc
        try:
            with self._view() as (f, pending):
                if key in pending:
                    return pending[key]
                if not _is_v2(f):
                    return read_record(f["points"][f"{entry.index:06d}"], verify=verify)
                keys = _read_column(f["summary/key"])
                (row,) = np.flatnonzero(keys == key)
                return _v2_record(f, _text(f["points/header"][row]), verify)
        except (KeyError, ValueError, OSError) as exc:
            raise StoreError(f"{self._path}: damaged point data ({exc})") from exc

    def summary(self) -> dict[str, np.ndarray]:
        """The summary table (journal points included) as columns sorted by index.

        Keys are the column paths below ``/summary``: ``key``, ``index``,
        ``status``, ``reason``, ``wall_s``, then ``params/<name>``,
        ``scalars/<name>`` and ``strings/<name>``. Text columns are object
        arrays of ``str``; a quantity a point lacks is NaN (numbers) or ``""``.
        """
        with self._view() as (f, pending):
            data = {path: _read_column(ds) for path, ds in _columns(f).items()}
        if pending:
            data = _with_rows(data, [_row(r) for r in pending.values()])
        order = np.argsort(data["index"], kind="stable")
        return {path: column[order] for path, column in data.items()}

    def result_names(self) -> list[str]:
        """Names of the stored study-level results, sorted."""
        with self._file() as f:
            return sorted(f["results"])

    def result(self, name: str) -> StudyResult:
        """The study-level result ``name`` (``KeyError`` if absent)."""
        with self._file() as f:
            try:
                return read_result_group(f["results"][name], name)
            except ValueError as exc:
                raise StoreError(f"{self._path}: damaged result {name!r} ({exc})") from exc

    def column_names(self) -> list[str]:
        """Paths of the summary columns (see :meth:`summary`)."""
        return list(self.summary())


def _lock(path: Path) -> WriterLock:
    try:
        return WriterLock(path).acquire()
    except LockedError as exc:
        raise StoreError(
            f"{path}: the study file is being written by another process (lock "
            f"{exc} is held); wait for it or stop it first"
        ) from None
    except OSError as exc:
        raise StoreError(
            f"{path}: cannot take the writer lock in {path.parent} ({exc.strerror or exc})"
        ) from None


def _release(lock: WriterLock | None, merger: ThreadPoolExecutor | None, box: list) -> None:
    """Stop the merge thread, close the journal segment, drop the writer lock."""
    if merger is not None:
        merger.shutdown(wait=True)
    if box and box[0] is not None:
        box[0].close()
    if lock is not None:
        lock.release()


def _with_rows(data: dict[str, np.ndarray], rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """Columns ``data`` with ``rows`` replacing same-key rows or appended (for reading only)."""
    keys = {str(k): i for i, k in enumerate(data["key"])}
    replaced = {keys[row["key"]]: row for row in rows if row["key"] in keys}
    new = [row for row in rows if row["key"] not in keys]
    paths = list(data) + sorted({p for row in rows for p in row} - set(data))
    out = {}
    for path in paths:
        text = path in data and _is_text(data[path])
        if path not in data:
            text = any(isinstance(row.get(path), str) for row in rows)
        fill = "" if text else np.nan
        base = data.get(path)
        if base is None:
            base = np.full(len(data["key"]), fill, dtype=object if text else float)
        column = base.astype(object if text else base.dtype, copy=True)
        for i, row in replaced.items():
            column[i] = row.get(path, fill)
        extra = np.array([row.get(path, fill) for row in new], dtype=object if text else float)
        if extra.size and column.dtype.kind == "i":
            extra = extra.astype(column.dtype)
        out[path] = np.concatenate([column, extra]) if extra.size else column
    return out


#: Points appended to the HDF5 copy at a time during a merge (bounds its memory).
MERGE_CHUNK = 512


def _merge_segments(f: h5py.File, segments: list[tuple[int, Path]]) -> int:
    """Add the points of the journal segments to the open copy ``f``; return how many are new.

    Layout v2: each point's arrays are appended to the flat dataset of their name, its
    header (with the arrays' offsets) to ``points/header``, its row to the summary; a
    point replacing a failed one rewrites that row. Appended :data:`MERGE_CHUNK` points
    at a time, so a merge holds a bounded number of points in memory.
    """
    if not _is_v2(f):
        _upgrade(f)
    points = f["points"]
    flat = points["arrays"]
    headers = points["header"]
    sizes = {name: ds.shape[0] for name, ds in flat.items()}
    rows_of = {str(k): i for i, k in enumerate(_read_column(f["summary/key"]))}
    chunks: dict[str, list[np.ndarray]] = {}
    new: dict[str, tuple[dict[str, Any], str]] = {}
    changed: dict[int, tuple[dict[str, Any], str]] = {}
    added = 0

    def flush() -> None:
        nonlocal added
        for name, parts in chunks.items():
            ds = flat[name]
            start = ds.shape[0]
            data = np.concatenate(parts)
            ds.resize((start + data.size,))
            ds[start:] = data
        chunks.clear()
        _write_rows(f, [row for row, _ in new.values()], {i: r for i, (r, _) in changed.items()})
        rows = headers.shape[0]
        if new:
            headers.resize((rows + len(new),))
            headers[rows:] = np.array([text for _, text in new.values()], dtype=object)
        for i, (_, text) in changed.items():
            headers[i] = text
        for n, key in enumerate(new):
            rows_of[key] = rows + n
        added += len(new)
        new.clear()
        changed.clear()

    for seq, segment in segments:
        for _frame, record, _replace in journal.read_segment(segment, seq):
            h = journal.header(record)
            for entry, array in zip(h["arrays"], record.arrays.values(), strict=True):
                name = entry[0]
                if name not in sizes:
                    flat.create_dataset(
                        name, shape=(0,), maxshape=(None,), dtype=array.dtype,
                        chunks=_array_chunks(array),
                    )
                    sizes[name] = 0
                entry[3] = sizes[name]  # element offset instead of byte count
                sizes[name] += array.size
                chunks.setdefault(name, []).append(array.ravel())
            item = (_row(record), journal.dumps(h))
            if record.key in rows_of:
                changed[rows_of[record.key]] = item
            else:
                new[record.key] = item
            if len(new) + len(changed) >= MERGE_CHUNK:
                flush()
    flush()
    return added


def _array_chunks(array: np.ndarray) -> tuple[int]:
    """Chunk shape of a flat array dataset: one point's array, and at least 8 kB."""
    return (max(array.size, 8192 // array.itemsize, 1),)


def _upgrade(f: h5py.File) -> None:
    """Turn the point groups of a layout-1 file (open ``f``) into the layout-2 storage."""
    old = f["points"]
    records = {r.key: r for r in (read_record(g) for g in old.values())}
    del f["points"]
    _point_layout(f)
    flat = f["points/arrays"]
    headers = []
    for key in _read_column(f["summary/key"]):
        record = records[str(key)]
        h = journal.header(record)
        for entry, array in zip(h["arrays"], record.arrays.values(), strict=True):
            name = entry[0]
            if name not in flat:
                flat.create_dataset(name, shape=(0,), maxshape=(None,), dtype=array.dtype,
                                    chunks=_array_chunks(array))
            ds = flat[name]
            entry[3] = ds.shape[0]
            ds.resize((ds.shape[0] + array.size,))
            ds[entry[3] :] = array.ravel()
        headers.append(journal.dumps(h))
    column = f["points/header"]
    column.resize((len(headers),))
    if headers:
        column[:] = np.array(headers, dtype=object)


def _journal_records(path: Path) -> list[tuple[int, PointRecord]]:
    """Every complete journal point of ``path``, in journal order, with its segment number."""
    out = []
    for seq, segment in journal.segments(path):
        try:
            for _frame, record, _replace in journal.read_segment(segment, seq):
                out.append((seq, record))
        except journal.JournalDamage as exc:
            raise StoreError(f"{path}: the journal is damaged ({exc})") from exc
    return out


def _frames_of(segment: Path, seq: int, *, decode: bool) -> list[journal.Frame]:
    """The complete frames of a segment; with ``decode`` every record's digest is checked too."""
    if decode:
        return [frame for frame, _, _ in journal.read_segment(segment, seq)]
    return journal.scan(segment, seq)


def _load(path: Path, *, verify: bool) -> _Loaded:
    """Read and check a study file, its journal and its point index; raise :class:`StoreError`."""

    def damaged(why: str) -> StoreError:
        return StoreError(
            f"{path}: the study file is damaged ({why}); it was not modified — "
            "move it away and rerun the study, or restore a copy"
        )

    for _attempt in range(20):
        try:
            found = [
                (seq, seg, _frames_of(seg, seq, decode=verify))
                for seq, seg in journal.segments(path)
            ]
            break
        except FileNotFoundError:  # merged and deleted while it was read: look again
            continue
        except journal.JournalDamage as exc:
            raise damaged(f"journal: {exc}") from exc
    else:  # pragma: no cover - a writer merging continuously
        raise StoreError(f"{path}: the journal kept changing while it was read")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise damaged(f"not readable as HDF5: {exc}") from exc
    try:
        with f:
            fmt = _text(f.attrs.get("format", ""))
            if fmt != FORMAT:
                if "format" not in f.attrs and len(f) == 0:
                    raise damaged("no texstab attributes")
                raise StoreError(f"{path}: not a texstab result file (format {fmt!r})")
            version = int(f.attrs["format_version"])
            if version > FORMAT_VERSION:
                raise StoreError(
                    f"{path}: layout version {version} is newer than this texstab "
                    f"({__version__}) reads ({FORMAT_VERSION}); upgrade texstab"
                )
            wanted = _ROOT_ATTRS + (_V2_ATTRS if version >= 2 else ())
            missing = [name for name in wanted if name not in f.attrs]
            if missing:
                raise damaged(f"missing root attributes {missing}")
            attrs = _root_attrs(f)
            digested = _digested_columns(f)
            lengths = {ds.shape[0] for ds in digested.values()}
            if len(lengths) > 1:
                raise damaged(f"summary columns of different lengths {sorted(lengths)}")
            if version >= 2 and _file_digest(attrs, digested) != attrs["file_digest"]:
                raise damaged("the root attributes or summary table do not match the file digest")
            json.loads(attrs["settings"])
            columns = {name: _read_column(digested[name]) for name in ("key", "index", "status")}
            table = {
                str(k): _Entry(int(i), str(s))
                for k, i, s in zip(columns["key"], columns["index"], columns["status"], strict=True)
            }
            if len(table) != len(columns["key"]):
                raise damaged("the summary table has a key twice")
            if _is_v2(f):
                arrays = {f"arrays/{n}": ds.dtype.newbyteorder("<").str
                          for n, ds in f["points/arrays"].items()}
                if verify:
                    cache: dict[str, np.ndarray] = {}
                    for row, text in enumerate(_read_column(digested["points/header"])):
                        record = _v2_record(f, text, True, cache)
                        if columns["key"][row] != record.key:
                            raise damaged("the summary table does not match the stored points")
            else:
                arrays = {}
                columns = {p: _read_column(ds) for p, ds in digested.items()}
                _check_v1_points(f, table, columns, verify, damaged)
            types = {
                p: "text" if _is_text(ds) else "number"
                for p, ds in digested.items()
                if not p.startswith("points/")
            }
            if verify:
                for name, group in f["results"].items():
                    read_result_group(group, name, verify=True)
    except StoreError:
        raise
    except Exception as exc:  # any failure to read a stored object means damage
        raise damaged(f"{type(exc).__name__}: {exc}") from exc
    merged = int(attrs.get("journal_merged", 0))
    types.update(arrays)
    entries = dict(table)
    pending: dict[str, journal.Frame] = {}
    pending_segments, stale_segments = [], []
    for seq, segment, frames in found:
        if seq <= merged:
            stale_segments.append((seq, segment))
            continue
        pending_segments.append((seq, segment))
        for frame in frames:
            pending[frame.key] = frame
            entries[frame.key] = _Entry(frame.index, frame.status)
            for column, text in frame.columns:
                types.setdefault(column, text)
    return _Loaded(attrs, entries, pending, pending_segments, stale_segments, len(table), types)


def _check_v1_points(
    f: h5py.File,
    table: dict[str, _Entry],
    columns: dict[str, np.ndarray],
    verify: bool,
    damaged: Callable[[str], Exception],
) -> None:
    """Layout v1 (one group per point, no file digest): the groups must match the summary
    table, and with ``verify`` the table must equal the one rebuilt from the points."""
    groups = f["points"]
    names = set(groups)
    if names != {f"{e.index:06d}" for e in table.values()}:
        raise damaged("the summary table does not match the stored points")
    rows = []
    for name in sorted(names):
        group = groups[name]
        if verify:
            record = read_record(group, verify=True)
            key, entry = record.key, _Entry(record.index, record.status)
            rows.append(_row(record))
        else:
            key = _text(group.attrs["key"])
            entry = _Entry(int(group.attrs["index"]), _text(group.attrs["status"]))
        if table.get(key) != entry or name != f"{entry.index:06d}":
            raise damaged("the summary table does not match the stored points")
    if rows:
        _check_table(columns, rows, damaged)


def _check_table(
    columns: dict[str, np.ndarray], rows: list[dict[str, Any]], damaged: Callable[[str], Exception]
) -> None:
    """A version-1 file (no file digest): its summary table must equal the one rebuilt from
    the verified points (same columns, same values row by row)."""
    rebuilt = _with_rows({p: c[:0] for p, c in columns.items()}, rows)
    if set(rebuilt) != set(columns):
        raise damaged("the summary columns do not match the stored points")
    order = np.argsort(columns["index"], kind="stable")
    again = np.argsort(rebuilt["index"], kind="stable")
    for path, column in columns.items():
        a, b = column[order], rebuilt[path][again]
        if _is_text(column):
            same = len(a) == len(b) and all(str(x) == str(y) for x, y in zip(a, b, strict=True))
        else:
            same = np.array_equal(np.asarray(a, float), np.asarray(b, float), equal_nan=True)
        if not same:
            raise damaged(f"summary column {path} does not match the stored points")
