"""Progress display of a study: points done, failed and remaining, ETA, a status text.

On a terminal a rich progress bar is drawn; when output goes to a file or a
pipe (``console.is_terminal`` false, e.g. a batch job log) one plain line is
printed per finished point; ``quiet=True`` prints nothing. Use it as the
``on_record`` callback of :func:`~texstab.studies.dispatch.run_study_points`::

    with StudyProgress(len(tasks), already_done=len(store)) as progress:
        run_study_points(store, tasks, compute, on_record=progress.update)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeRemainingColumn,
)

from texstab.store.records import PointRecord


def eta_seconds(elapsed_s: float, computed: int, remaining: int) -> float | None:
    """Estimated time left [s] at the mean rate so far; ``None`` before any point is computed."""
    if remaining <= 0:
        return 0.0
    if computed <= 0 or elapsed_s <= 0.0:
        return None
    return elapsed_s / computed * remaining


def format_duration(seconds: float | None) -> str:
    """``H:MM:SS`` text of a duration; ``"?"`` when unknown."""
    if seconds is None or not math.isfinite(seconds):
        return "?"
    whole = round(seconds)
    return f"{whole // 3600}:{whole % 3600 // 60:02d}:{whole % 60:02d}"


class StudyProgress:
    """Progress of a study of ``total`` points, ``already_done`` of them stored before.

    Parameters
    ----------
    total
        Number of points of the whole study.
    already_done
        Points already stored (resume); they count as done, not in the ETA.
    description
        Label of the bar / prefix of the plain lines.
    console
        Rich console to print to (default: a new one on stdout).
    quiet
        Print nothing.
    status
        Optional ``status(record) -> text | None``, called on every record;
        a text replaces the status shown (e.g. ``"best threshold 0.31 g mm"``).
    """

    def __init__(
        self,
        total: int,
        *,
        already_done: int = 0,
        description: str = "points",
        console: Console | None = None,
        quiet: bool = False,
        status: Callable[[PointRecord], str | None] | None = None,
    ) -> None:
        if total < 0 or not 0 <= already_done <= total:
            raise ValueError(f"need 0 <= already_done ({already_done}) <= total ({total})")
        self.total = total
        self.done = already_done
        self.failed = 0
        self.computed = 0
        self.status_text = ""
        self._description = description
        self._console = console if console is not None else Console()
        self._quiet = quiet
        self._status = status
        self._start = time.perf_counter()
        self._progress: Progress | None = None
        self._task_id: int | None = None

    @property
    def remaining(self) -> int:
        """Points not yet finished."""
        return self.total - self.done

    @property
    def interactive(self) -> bool:
        """True when a live progress bar is drawn (a terminal and not quiet)."""
        return not self._quiet and self._console.is_terminal

    def __enter__(self) -> StudyProgress:
        self._start = time.perf_counter()
        if self.interactive:
            self._progress = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("failed {task.fields[failed]}"),
                TextColumn("remaining {task.fields[remaining]}"),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                TextColumn("{task.fields[status]}"),
                console=self._console,
            )
            self._progress.start()
            self._task_id = self._progress.add_task(
                self._description,
                total=self.total,
                completed=self.done,
                failed=self.failed,
                remaining=self.remaining,
                status=self.status_text,
            )
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
        if not self._quiet:
            state = "interrupted: " if exc_type is not None else ""
            self._print(
                f"{self._description}: {state}{self.done}/{self.total} done, "
                f"{self.failed} failed, {self.computed} computed in "
                f"{format_duration(time.perf_counter() - self._start)}"
            )

    def _print(self, line: str) -> None:
        self._console.print(line, markup=False, highlight=False, soft_wrap=True)

    def note(self, line: str) -> None:
        """Print one line (above the bar on a terminal); nothing when quiet."""
        if not self._quiet:
            self._print(line)

    def set_status(self, text: str) -> None:
        """Replace the status text shown next to the counts."""
        self.status_text = text
        self._refresh()

    def _refresh(self) -> None:
        if self._progress is not None and self._task_id is not None:
            self._progress.update(
                self._task_id,
                completed=self.done,
                failed=self.failed,
                remaining=self.remaining,
                status=self.status_text,
            )

    def eta(self) -> float | None:
        """Estimated seconds left, from this session's mean time per point."""
        return eta_seconds(time.perf_counter() - self._start, self.computed, self.remaining)

    def update(self, record: PointRecord) -> None:
        """Count one finished point (ok or failed) and show it."""
        self.done += 1
        self.computed += 1
        self.failed += not record.ok
        if self._status is not None:
            text = self._status(record)
            if text is not None:
                self.status_text = text
        if self._quiet:
            return
        if self._progress is not None:
            self._refresh()
            return
        width = len(str(self.total))
        line = (
            f"[{self.done:>{width}}/{self.total}] {record.status:<6} {record.key} "
            f"({record.wall_s:.2f} s) failed {self.failed}, remaining {self.remaining}, "
            f"ETA {format_duration(self.eta())}"
        )
        if not record.ok:
            line += f" | reason: {record.reason}"
        if self.status_text:
            line += f" | {self.status_text}"
        self._print(line)
