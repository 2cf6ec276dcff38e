"""The study result file: one HDF5 file per study, written crash-safely.

Durability design (details in ``docs/results-format.md``): HDF5 itself is not
crash-safe — a process killed while the library flushes metadata can leave
the whole file unreadable. The store therefore never modifies the study file
in place. Every change (a point, a study result, the finish mark) is made on
a copy: the file is copied to a hidden sibling ``.<name>.tmp-<pid>``, the
change is written there with h5py, the copy is closed and ``fsync``-ed, and
``os.replace`` swaps it over the original (then the directory is
``fsync``-ed). At any instant the study file is either the old or the new
complete version, and a point reported by :meth:`ResultStore.write` is on
disk. (The replaced version is kept under a second name,
``.<name>.old-<pid>-<n>``, and deleted by a background thread, so that the
writer does not wait for the file system to free it.) Only one process writes
(an advisory ``flock`` on ``.<name>.lock``).

Damage that does happen (a truncated copy, a disk error, a file edited by
hand) is detected when the file is opened: HDF5 structure errors, a missing
or foreign format attribute, a summary table inconsistent with the point
groups and, with ``verify=True`` (the default), a per-point SHA-256 digest
of the stored content.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import os
import re
import shutil
import weakref
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from texstab import __version__

from .records import (
    PointRecord,
    StudyResult,
    check_name,
    read_record,
    read_result_group,
    write_record,
    write_result_group,
)

try:  # POSIX advisory locks; elsewhere the single-writer rule is not enforced
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

#: Value of the root ``format`` attribute of every texstab result file.
FORMAT = "texstab-results"
#: Layout version written by this code; files with a higher one are refused.
FORMAT_VERSION = 1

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


def _fsync_path(path: Path, *, directory: bool = False) -> None:
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0)
    try:
        fd = os.open(path, flags)
    except OSError:  # pragma: no cover - directories cannot be opened on some systems
        if directory:
            return
        raise
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _tmp_prefix(path: Path) -> str:
    return f".{path.name}.tmp-"


def _old_prefix(path: Path) -> str:
    return f".{path.name}.old-"


def _helper_files(path: Path) -> list[Path]:
    """Temporary copies and replaced versions of ``path`` left by a writer."""
    pattern = re.compile(
        rf"{re.escape(_tmp_prefix(path))}\d+|{re.escape(_old_prefix(path))}\d+-\d+"
    )
    return [p for p in path.parent.glob(f".{path.name}.*") if pattern.fullmatch(p.name)]


def _lock_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.lock")


def _acquire_lock(path: Path) -> int | None:
    """Take the writer lock of ``path`` (a sibling lock file); refuse if another process has it."""
    if fcntl is None:  # pragma: no cover
        return None
    fd = os.open(_lock_path(path), os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise StoreError(
            f"{path}: the study file is being written by another process (lock "
            f"{_lock_path(path).name} is held); wait for it or stop it first"
        ) from None
    return fd


def _release_lock(fd: int | None) -> None:
    if fd is not None:
        with contextlib.suppress(OSError):
            os.close(fd)  # closing the descriptor drops the flock


def _release(fd: int | None, discarder: ThreadPoolExecutor | None) -> None:
    """Finish deleting replaced versions, then drop the writer lock."""
    if discarder is not None:
        discarder.shutdown(wait=True)
    _release_lock(fd)


def _discard(old: Path) -> None:
    with contextlib.suppress(OSError):
        old.unlink()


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


def _is_text(ds: h5py.Dataset) -> bool:
    return h5py.check_string_dtype(ds.dtype) is not None


def _read_column(ds: h5py.Dataset) -> np.ndarray:
    if _is_text(ds):
        return ds.asstr()[()].astype(object) if ds.shape[0] else np.empty(0, dtype=object)
    return ds[()]


def _write_row(f: h5py.File, record: PointRecord, row: int | None = None) -> None:
    """Write ``record`` as a row of the summary table, adding new columns as needed.

    ``row=None`` appends a row; otherwise row ``row`` is overwritten.
    """
    columns = _columns(f)
    rows = columns["key"].shape[0]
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
    for path, value in values.items():
        text = isinstance(value, str)
        if path in columns:
            if _is_text(columns[path]) != text:
                kind = "text" if _is_text(columns[path]) else "numbers"
                raise StoreError(
                    f"point {record.key!r}: {path} is {value!r} but earlier points have "
                    f"{kind} in that column; a quantity must keep one type across a study"
                )
        else:
            dtype = _STR if text else np.float64
            columns[path] = _empty_column(f, f"summary/{path}", dtype, rows, "" if text else np.nan)
    if row is None:
        row = rows
        for ds in columns.values():
            ds.resize((rows + 1,))
    for path, ds in columns.items():
        if path in values:
            ds[row] = values[path]
        else:
            ds[row] = "" if _is_text(ds) else np.nan


@dataclass(frozen=True)
class _Entry:
    index: int
    status: str


class ResultStore:
    """The HDF5 result file of one study.

    Obtain one with :meth:`create` (new study), :meth:`open_resume`
    (continue an interrupted study) or :meth:`open_read` (read only). The
    object does not keep the HDF5 file open: each read opens it, each write
    goes through an atomic file replacement (see the module docstring), so a
    writable store can be read at any time by other processes. Writable stores
    hold the study's writer lock until :meth:`close` (also a context manager).
    """

    def __init__(
        self,
        path: Path,
        attrs: Mapping[str, Any],
        entries: dict[str, _Entry],
        *,
        writable: bool,
        lock: int | None,
        fsync: bool,
    ) -> None:
        self._path = path
        self._attrs = dict(attrs)
        self._entries = entries
        self._indices = {e.index for e in entries.values()}
        self._writable = writable
        self._fsync = fsync
        self._lock = lock
        # Replaced versions are deleted in the background: freeing a file of some MB
        # takes the file system several ms, which the writer need not wait for.
        self._discarder = (
            ThreadPoolExecutor(max_workers=1, thread_name_prefix="texstab-store")
            if writable
            else None
        )
        self._versions = itertools.count()
        self._finalizer = weakref.finalize(self, _release, lock, self._discarder)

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
    ) -> ResultStore:
        """Create the result file of a new study and return it open for writing.

        ``kind`` names the study type (``"continuation"``, ``"threshold"``,
        ...), ``study_text`` is the full YAML text of the study,
        ``fingerprint`` identifies the configuration (see :func:`fingerprint`)
        and ``settings`` are the solver settings (stored as JSON). An existing
        file is refused unless ``overwrite=True``. ``fsync=False`` skips the
        ``fsync`` calls: still safe against the process being killed, not
        against a power cut or kernel crash.
        """
        path = Path(path)
        if not isinstance(kind, str) or not kind:
            raise ValueError("the study kind must be a non-empty string")
        if not isinstance(fingerprint, str) or not fingerprint:
            raise ValueError("the fingerprint must be a non-empty string")
        text_settings = settings_json(settings)
        if not path.parent.is_dir():
            raise StoreError(f"{path}: directory {path.parent} does not exist")
        lock = _acquire_lock(path)
        try:
            if path.exists() and not overwrite:
                raise StoreError(
                    f"{path}: a study file already exists; resume it (--resume) or "
                    "replace it explicitly (overwrite)"
                )
            cls._remove_stale_copies(path)
            tmp = path.with_name(f"{_tmp_prefix(path)}{os.getpid()}")
            now = _now()
            attrs = {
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
            }
            try:
                with h5py.File(tmp, "w", libver=_LIBVER) as f:
                    for name, value in attrs.items():
                        f.attrs[name] = value
                    f.create_group("points")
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
                if fsync:
                    _fsync_path(tmp)
                os.replace(tmp, path)
            except BaseException:
                tmp.unlink(missing_ok=True)
                raise
            if fsync:
                _fsync_path(path.parent, directory=True)
        except BaseException:
            _release_lock(lock)
            raise
        return cls(path, attrs, {}, writable=True, lock=lock, fsync=fsync)

    @classmethod
    def open_resume(
        cls,
        path: str | os.PathLike[str],
        fingerprint: str,
        *,
        verify: bool = True,
        fsync: bool = True,
    ) -> ResultStore:
        """Open an existing study file to continue writing it.

        Refused (:class:`StoreError`) when the file does not exist, is damaged
        or not a texstab result file, or was made from another configuration
        (its ``fingerprint`` attribute differs). Left-over temporary copies of
        an interrupted write are removed.
        """
        path = Path(path)
        if not path.exists():
            raise StoreError(f"{path}: no study file to resume; start the study without --resume")
        lock = _acquire_lock(path)
        try:
            cls._remove_stale_copies(path)
            attrs, entries = _load(path, verify=verify)
            if attrs["fingerprint"] != fingerprint:
                raise StoreError(
                    f"{path}: the file was written for another configuration (fingerprint "
                    f"{attrs['fingerprint'][:12]}..., this study has {fingerprint[:12]}...); "
                    "refusing to mix results — use another output file or overwrite it"
                )
        except BaseException:
            _release_lock(lock)
            raise
        return cls(path, attrs, entries, writable=True, lock=lock, fsync=fsync)

    @classmethod
    def open_read(cls, path: str | os.PathLike[str], *, verify: bool = True) -> ResultStore:
        """Open a study file read-only; a damaged or foreign file raises :class:`StoreError`.

        ``verify=False`` skips reading every point to check its digest (the
        structure and the summary table are still checked).
        """
        path = Path(path)
        if not path.exists():
            raise StoreError(f"{path}: no such study file")
        attrs, entries = _load(path, verify=verify)
        return cls(path, attrs, entries, writable=False, lock=None, fsync=False)

    @staticmethod
    def _remove_stale_copies(path: Path) -> None:
        """Delete copies and old versions left by a killed writer (the caller holds the lock)."""
        for stale in _helper_files(path):
            stale.unlink(missing_ok=True)

    def close(self) -> None:
        """Finish pending deletions and release the writer lock; the store becomes read-only.

        Idempotent; also done when the store is garbage-collected.
        """
        self._writable = False
        self._finalizer()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------- attributes
    @property
    def path(self) -> Path:
        """Location of the study file."""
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
        """Time of the last write, ISO 8601 UTC."""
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

    def __len__(self) -> int:
        return len(self._entries)

    def finished_keys(self) -> frozenset[str]:
        """Keys of all stored points, ok and failed (a recorded failure is a result)."""
        return frozenset(self._entries)

    def failed_keys(self) -> frozenset[str]:
        """Keys of the stored points whose status is ``"failed"``."""
        return frozenset(k for k, e in self._entries.items() if e.status == "failed")

    # ----------------------------------------------------------------- writing
    def _update(self, edit: Callable[[h5py.File], None]) -> str:
        """Apply ``edit`` to a copy of the file and atomically replace the file by it."""
        if not self._writable:
            raise StoreError(f"{self._path}: the store is open read-only")
        path = self._path
        tmp = path.with_name(f"{_tmp_prefix(path)}{os.getpid()}")
        old: Path | None = path.with_name(
            f"{_old_prefix(path)}{os.getpid()}-{next(self._versions)}"
        )
        now = _now()
        try:
            shutil.copyfile(path, tmp)
            with h5py.File(tmp, "r+", libver=_LIBVER) as f:
                edit(f)
                f.attrs["updated"] = now
            if self._fsync:
                _fsync_path(tmp)
            try:  # a second link keeps the replaced version's blocks from being freed now
                os.link(path, old)
            except OSError:  # no hard links on this file system: replace directly
                old = None
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            if old is not None:
                old.unlink(missing_ok=True)
            raise
        if self._fsync:
            _fsync_path(path.parent, directory=True)
        if old is not None and self._discarder is not None:
            self._discarder.submit(_discard, old)
        self._attrs["updated"] = now
        return now

    def write(self, record: PointRecord, *, replace_failed: bool = False) -> None:
        """Store one point durably: when this returns, the point is in the file on disk.

        Refuses a key or an index already stored — except, with
        ``replace_failed=True``, a point stored as failed, which is replaced
        (same key and index; its summary row is rewritten in place) — and a
        summary column whose type (number/text) differs from earlier points.
        On any error the file is unchanged.
        """
        if not isinstance(record, PointRecord):
            raise TypeError(f"expected a PointRecord, got {type(record).__name__}")
        stored = self._entries.get(record.key)
        if stored is not None:
            if not replace_failed or stored.status != "failed":
                raise StoreError(f"{self._path}: point {record.key!r} is already stored")
            if stored.index != record.index:
                raise StoreError(
                    f"{self._path}: point {record.key!r} is stored with index {stored.index}, "
                    f"not {record.index}"
                )
        elif record.index in self._indices:
            raise StoreError(
                f"{self._path}: point {record.key!r} has index {record.index}, already used"
            )
        name = f"{record.index:06d}"

        def edit(f: h5py.File) -> None:
            points = f["points"]
            row = None
            if stored is not None:
                del points[name]
                keys = f["summary/key"].asstr()[()]
                row = int(np.flatnonzero(keys == record.key)[0])
            write_record(points.create_group(name), record)
            _write_row(f, record, row)

        self._update(edit)
        self._entries[record.key] = _Entry(record.index, record.status)
        self._indices.add(record.index)

    def write_result(
        self,
        name: str,
        *,
        arrays: Mapping[str, Any] | None = None,
        scalars: Mapping[str, float] | None = None,
        strings: Mapping[str, str] | None = None,
    ) -> StudyResult:
        """Store (or replace) the study-level result ``name`` durably; return it as stored."""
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

        self._update(edit)
        return result

    def mark_finished(self) -> None:
        """Record the finish time and sort the summary table by index (durably)."""

        def edit(f: h5py.File) -> None:
            columns = _columns(f)
            order = np.argsort(columns["index"][()], kind="stable")
            if np.any(order != np.arange(order.size)):
                for ds in columns.values():
                    data = _read_column(ds)
                    ds[:] = data[order]
            f.attrs["finished"] = now

        now = _now()
        self._update(edit)
        self._attrs["finished"] = now

    # ----------------------------------------------------------------- reading
    @contextlib.contextmanager
    def _file(self) -> Iterator[h5py.File]:
        try:
            f = h5py.File(self._path, "r")
        except OSError as exc:
            raise StoreError(f"{self._path}: cannot be read as HDF5 ({exc})") from exc
        with f:
            yield f

    def records(self, *, verify: bool = True) -> list[PointRecord]:
        """All stored points, sorted by index (digests checked with ``verify``)."""
        with self._file() as f:
            try:
                out = [read_record(g, verify=verify) for g in f["points"].values()]
            except (KeyError, ValueError, OSError) as exc:
                raise StoreError(f"{self._path}: damaged point data ({exc})") from exc
        return sorted(out, key=lambda r: r.index)

    def record(self, key: str, *, verify: bool = True) -> PointRecord:
        """The stored point ``key`` (``KeyError`` if absent)."""
        entry = self._entries[key]
        with self._file() as f:
            try:
                return read_record(f["points"][f"{entry.index:06d}"], verify=verify)
            except (KeyError, ValueError, OSError) as exc:
                raise StoreError(f"{self._path}: damaged point data ({exc})") from exc

    def summary(self) -> dict[str, np.ndarray]:
        """The summary table as columns sorted by index.

        Keys are the column paths below ``/summary``: ``key``, ``index``,
        ``status``, ``reason``, ``wall_s``, then ``params/<name>``,
        ``scalars/<name>`` and ``strings/<name>``. Text columns are object
        arrays of ``str``; a quantity a point lacks is NaN (numbers) or ``""``.
        """
        with self._file() as f:
            data = {path: _read_column(ds) for path, ds in _columns(f).items()}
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
        with self._file() as f:
            return list(_columns(f))


def _load(path: Path, *, verify: bool) -> tuple[dict[str, Any], dict[str, _Entry]]:
    """Read and check a study file's attributes and point index; raise :class:`StoreError`."""

    def damaged(why: str) -> StoreError:
        return StoreError(
            f"{path}: the study file is damaged ({why}); it was not modified — "
            "move it away and rerun the study, or restore a copy"
        )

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
            missing = [name for name in _ROOT_ATTRS if name not in f.attrs]
            if missing:
                raise damaged(f"missing root attributes {missing}")
            attrs = {name: _text(f.attrs[name]) for name in _ROOT_ATTRS}
            attrs["format_version"] = version
            json.loads(attrs["settings"])

            columns = {path_: _read_column(ds) for path_, ds in _columns(f).items()}
            lengths = {len(c) for c in columns.values()}
            if len(lengths) > 1:
                raise damaged(f"summary columns of different lengths {sorted(lengths)}")
            groups = f["points"]
            entries: dict[str, _Entry] = {}
            for name, group in groups.items():
                if verify:
                    record = read_record(group, verify=True)
                    key, index, status = record.key, record.index, record.status
                else:
                    key = _text(group.attrs["key"])
                    index = int(group.attrs["index"])
                    status = _text(group.attrs["status"])
                if name != f"{index:06d}" or key in entries:
                    raise damaged(f"point group {name!r} does not match its index or key")
                entries[key] = _Entry(index, status)
            table = {
                k: (int(i), s)
                for k, i, s in zip(columns["key"], columns["index"], columns["status"], strict=True)
            }
            if len(table) != len(columns["key"]) or table != {
                k: (e.index, e.status) for k, e in entries.items()
            }:
                raise damaged("the summary table does not match the stored points")
            if verify:
                for name, group in f["results"].items():
                    read_result_group(group, name, verify=True)
    except StoreError:
        raise
    except Exception as exc:  # any failure to read a stored object means damage
        raise damaged(f"{type(exc).__name__}: {exc}") from exc
    return attrs, entries
