"""A short description of a study file, for ``texstab info``."""

from __future__ import annotations

import os
from dataclasses import dataclass

from .hdf5 import ResultStore


@dataclass(frozen=True)
class StoreDescription:
    """What a study file holds.

    ``finished`` is ``""`` for a study that has not completed (interrupted or
    still running); ``columns`` are the summary-table column paths (see
    :meth:`ResultStore.summary`); ``size_bytes`` is the file size.
    """

    path: str
    kind: str
    texstab_version: str
    format_version: int
    created: str
    updated: str
    finished: str
    fingerprint: str
    n_points: int
    n_ok: int
    n_failed: int
    results: tuple[str, ...]
    columns: tuple[str, ...]
    size_bytes: int

    def lines(self) -> list[str]:
        """Human-readable ``label: value`` lines."""
        state = f"finished {self.finished}" if self.finished else "not finished"
        return [
            f"file: {self.path} ({self.size_bytes / 1e6:.2f} MB, layout v{self.format_version})",
            f"study: {self.kind}, texstab {self.texstab_version}",
            f"created {self.created}, last written {self.updated}, {state}",
            f"fingerprint: {self.fingerprint}",
            f"points: {self.n_points} ({self.n_ok} ok, {self.n_failed} failed)",
            f"results: {', '.join(self.results) or '-'}",
            f"columns: {', '.join(self.columns)}",
        ]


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
        fingerprint=store.fingerprint,
        n_points=len(store),
        n_ok=store.n_ok,
        n_failed=store.n_failed,
        results=tuple(store.result_names()),
        columns=tuple(store.column_names()),
        size_bytes=os.path.getsize(store.path),
    )
