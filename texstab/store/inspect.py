"""A short description of a study file, for ``texstab info`` (text or JSON)."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any

from .hdf5 import ResultStore


@dataclass(frozen=True)
class StoreDescription:
    """What a study file holds.

    ``finished`` is ``""`` for a study that has not completed (interrupted or
    still running); ``running`` is true while a process holds the writer lock;
    ``pending`` counts the points still in the journal, not yet merged into
    the HDF5 file (included in ``n_points``); ``columns`` are the
    summary-table column paths (see :meth:`ResultStore.summary`);
    ``size_bytes`` is the HDF5 file's size.
    """

    path: str
    kind: str
    texstab_version: str
    format_version: int
    created: str
    updated: str
    finished: str
    running: bool
    fingerprint: str
    n_points: int
    n_ok: int
    n_failed: int
    pending: int
    results: tuple[str, ...]
    columns: tuple[str, ...]
    size_bytes: int

    @property
    def state(self) -> str:
        """``finished <time>``, ``running`` or ``interrupted`` (and the pending journal)."""
        if self.finished:
            return f"finished {self.finished}"
        state = "running (a process is writing it)" if self.running else "interrupted"
        if self.pending:
            state += (
                f"; {self.pending} points in the journal, not yet merged into the HDF5 file "
                + ("(merged as the study goes)" if self.running else "(--resume merges them)")
            )
        return state

    def rows(self) -> list[tuple[str, str]]:
        """``(label, value)`` pairs, as ``texstab info`` shows them."""
        return [
            (
                "file",
                f"{self.path} ({self.size_bytes / 1e6:.2f} MB, layout v{self.format_version})",
            ),
            ("study", f"{self.kind}, texstab {self.texstab_version}"),
            ("created", self.created),
            ("last written", self.updated),
            ("state", self.state),
            ("fingerprint", self.fingerprint),
            ("points", f"{self.n_points} ({self.n_ok} ok, {self.n_failed} failed)"),
            ("results", ", ".join(self.results) or "-"),
            ("columns", ", ".join(self.columns)),
        ]

    def lines(self) -> list[str]:
        """Human-readable ``label: value`` lines."""
        return [f"{label}: {value}" for label, value in self.rows()]

    def as_dict(self) -> dict[str, Any]:
        """Plain data for JSON (tuples as lists)."""
        out = dataclasses.asdict(self)
        out["state"] = self.state
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


def describe(path: str | os.PathLike[str], *, verify: bool = True) -> StoreDescription:
    """Describe the study file at ``path``.

    Raises :class:`~texstab.store.hdf5.StoreError` for a missing, foreign or
    damaged file (``verify=False`` skips the per-point digest check, faster
    for large files).
    """
    store = ResultStore.open_read(path, verify=verify)
    return StoreDescription(
        path=str(store.path),
        kind=store.kind,
        texstab_version=store.texstab_version,
        format_version=store.format_version,
        created=store.created,
        updated=store.updated,
        finished=store.finished,
        running=store.writer_running(),
        fingerprint=store.fingerprint,
        n_points=len(store),
        n_ok=store.n_ok,
        n_failed=store.n_failed,
        pending=store.n_pending,
        results=tuple(store.result_names()),
        columns=tuple(store.column_names()),
        size_bytes=os.path.getsize(store.path),
    )
