"""Durable files: fsync, atomic replacement, append-and-sync, the single-writer lock.

The result store builds its crash safety from these few POSIX operations (see
``docs/results-format.md``, "Durability design"):

* :func:`replace_atomically` — a finished temporary file is ``fsync``-ed,
  renamed over its target (``rename(2)`` is atomic) and the directory is
  ``fsync``-ed, so the target is the old or the new complete file at every
  instant, and the new one survives a power cut once the call returns;
* :class:`AppendFile` — appends bytes and ``fdatasync``-s them before
  returning, so what was appended survives; a write cut short leaves at most a
  torn tail, which readers detect by the frame checksums of the journal;
* :func:`temporary_path` / :func:`stale_copies` — where a new version is built, and
  the leftovers of a writer killed while building one (removed on the next open);
* :class:`WriterLock` — an advisory ``flock`` on a sibling lock file, taken
  once per study file (symbolic links resolved first), so two processes never
  write the same study.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

try:  # POSIX advisory locks; elsewhere the single-writer rule is not enforced
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


class LockedError(Exception):
    """Another process holds the writer lock."""


def real_path(path: str | os.PathLike[str]) -> Path:
    """``path`` with symbolic links resolved: a study is written where its link points.

    Writing through a symbolic link would otherwise replace the link by a
    regular file (the rename replaces the name, not its target) and leave the
    target stale; and two names of one file would get two locks.
    """
    return Path(os.path.realpath(os.fspath(path)))


def fsync_path(path: Path, *, directory: bool = False) -> None:
    """``fsync`` a file, or a directory (so that renames and new names in it are durable)."""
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


def temporary_path(path: Path) -> Path:
    """The temporary sibling a writer builds a new version of ``path`` in (hidden, per process)."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def stale_copies(path: Path) -> list[Path]:
    """Temporary copies (and version-1 replaced versions) of ``path`` left by a killed writer."""
    out = []
    for p in path.parent.glob(f".{path.name}.*"):
        rest = p.name[len(path.name) + 2 :]
        kind, _, tail = rest.partition("-")
        if kind in ("tmp", "old") and tail.replace("-", "").isdigit():
            out.append(p)
    return out


def replace_atomically(tmp: Path, target: Path, *, fsync: bool) -> None:
    """Make the finished file ``tmp`` the new ``target``, atomically and (with ``fsync``) durably.

    On error ``tmp`` is removed and ``target`` is unchanged.
    """
    try:
        if fsync:
            fsync_path(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if fsync:
        fsync_path(target.parent, directory=True)


class AppendFile:
    """A file that only grows; :meth:`append` returns once the bytes are on disk.

    The file is created exclusively (an existing file is an error: each
    journal segment is written by one writer once) and its directory entry is
    made durable on creation.
    """

    def __init__(self, path: Path, *, fsync: bool) -> None:
        self.path = path
        self._fsync = fsync
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o644)
        self.size = 0
        if fsync:
            fsync_path(path.parent, directory=True)

    def append(self, data: bytes) -> int:
        """Append ``data``; return the offset it starts at. Durable when this returns."""
        offset = self.size
        view = memoryview(data)
        try:
            while view:
                written = os.write(self._fd, view)
                view = view[written:]
            if self._fsync:
                os.fdatasync(self._fd)
        except BaseException:
            # A failed append (disk full) must not leave a partial frame that later ones
            # would follow: cut the file back to its last complete frame.
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, offset)
            raise
        self.size = offset + len(data)
        return offset

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self._fd)
            self._fd = -1


class WriterLock:
    """The advisory lock that makes one process the only writer of a study file.

    Held on ``.<name>.lock`` next to the (symlink-resolved) study file from
    :meth:`acquire` to :meth:`release` or the death of the process; the empty
    lock file may stay behind.
    """

    def __init__(self, path: Path) -> None:
        self.path = path.with_name(f".{path.name}.lock")
        self._fd: int | None = None

    def acquire(self) -> WriterLock:
        """Take the lock; :class:`LockedError` if another process has it."""
        if fcntl is None:  # pragma: no cover
            return self
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise LockedError(self.path.name) from None
        self._fd = fd
        return self

    def held_elsewhere(self) -> bool:
        """True when some process holds the lock (a study is writing this file)."""
        if fcntl is None or not self.path.exists():  # pragma: no cover - no locks
            return False
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return True
        finally:
            os.close(fd)  # also drops the probe's shared lock
        return False

    def release(self) -> None:
        """Drop the lock (idempotent)."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None
