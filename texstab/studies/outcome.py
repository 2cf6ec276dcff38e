"""What a study produced, as plain data: its counts, its failures, its curves, its points.

Read from the study's HDF5 file after :func:`~texstab.studies.runner.run_study`
(or at any time), for the summary line of ``texstab sweep`` and its ``--json``
document.  Nothing here computes: the numbers are the stored ones.
"""

from __future__ import annotations

import collections
import math
import os
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from texstab.store import ResultStore
from texstab.store.records import StudyResult


@dataclass(frozen=True)
class StudyOutcome:
    """Counts, failures, study-level results and the summary row of every stored point.

    Attributes:
        path: the results file.
        kind: study kind (``grid``, ``bisect-unbalance``, ...).
        finished: time the study was marked finished, ``""`` if it was not.
        n_ok, n_failed: stored points by status.
        failures: ``(key, reason)`` of every failed point, by index.
        results: the study-level results (threshold curves, continuation branches).
        points: one plain dict per stored point, by index: ``key``, ``index``,
            ``status``, ``reason``, ``wall_s`` (s), ``params``, ``scalars`` and
            ``strings`` (a quantity the point lacks is absent, never NaN).
    """

    path: str
    kind: str
    finished: str
    n_ok: int
    n_failed: int
    failures: tuple[tuple[str, str], ...]
    results: tuple[StudyResult, ...]
    points: tuple[dict[str, Any], ...]

    @property
    def n_points(self) -> int:
        return self.n_ok + self.n_failed

    @property
    def all_failed(self) -> bool:
        """Points were stored and none of them succeeded."""
        return self.n_points > 0 and self.n_ok == 0

    def failure_reasons(self) -> list[tuple[str, int]]:
        """Failure reasons grouped, with their number of points, most frequent first.

        Reasons that differ only in their numbers (``h0_min = -123.5`` and ``-161.1``)
        are one group, represented by its first reason.
        """
        groups: dict[str, list[str]] = collections.defaultdict(list)
        for _, reason in self.failures:
            groups[_NUMBER.sub("#", reason)].append(reason)
        ranked = sorted(groups.values(), key=len, reverse=True)
        return [(reasons[0], len(reasons)) for reasons in ranked]


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _cell(value: Any) -> Any:
    """A summary-table cell as a plain Python value; None where the point lacks it."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8")
    return None if value == "" else value


def _points(summary: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    n = len(summary["key"])
    rows: list[dict[str, Any]] = []
    for i in range(n):
        row: dict[str, Any] = {
            "key": str(summary["key"][i]),
            "index": int(summary["index"][i]),
            "status": str(summary["status"][i]),
            "reason": str(summary["reason"][i]),
            "wall_s": float(summary["wall_s"][i]),
            "params": {},
            "scalars": {},
            "strings": {},
        }
        for path, column in summary.items():
            group, _, name = path.partition("/")
            if name and group in ("params", "scalars", "strings"):
                value = _cell(column[i])
                if value is not None:
                    row[group][name] = value
        rows.append(row)
    return rows


def study_outcome(path: str | os.PathLike[str]) -> StudyOutcome:
    """Read the outcome of the study stored at ``path``.

    Raises :class:`~texstab.store.StoreError` for a missing, foreign or damaged file.
    """
    with ResultStore.open_read(path, verify=False) as store:
        points = _points(store.summary())
        results = tuple(store.result(name) for name in store.result_names())
        kind, finished = store.kind, store.finished
    failures = tuple((p["key"], p["reason"]) for p in points if p["status"] != "ok")
    return StudyOutcome(
        path=str(path),
        kind=kind,
        finished=finished,
        n_ok=len(points) - len(failures),
        n_failed=len(failures),
        failures=failures,
        results=results,
        points=tuple(points),
    )
