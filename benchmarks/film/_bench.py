"""Timing helpers of the film benchmarks: interleaved repeats, medians, a machine note.

The candidates of one comparison are timed in alternation (A, B, A, B, ...) so that a
change of machine load affects all of them alike; each repeat times ``number`` calls;
ratios are the median of the per-repeat ratios. The clock is the process CPU time
(``time.process_time``) unless asked otherwise: everything timed is single-threaded
(texstab pins BLAS to one thread), and on a shared, overloaded machine the wall clock
mostly measures the scheduler (a 1 ms solve took 1-4 ms of wall time at a load average
of 11 on 2 cores, and 1.0-1.1 ms of CPU time).
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import scipy

from texstab.process import configure_process

configure_process()  # the heap thresholds the command runs with (docs/performance.md)


def interleaved(
    funcs: Mapping[str, Callable[[], Any]],
    number: int,
    repeats: int,
    clock: Callable[[], float] = time.process_time,
) -> dict[str, list[float]]:
    """Per-call times (s) of each function, one entry per repeat."""
    for f in funcs.values():  # warm up
        f()
    times: dict[str, list[float]] = {k: [] for k in funcs}
    for _ in range(repeats):
        for name, f in funcs.items():
            t0 = clock()
            for _ in range(number):
                f()
            times[name].append((clock() - t0) / number)
    return times


def median(values: list[float]) -> float:
    return statistics.median(values)


def ratio(times: Mapping[str, list[float]], num: str, den: str) -> float:
    """Median over repeats of ``num / den``."""
    return statistics.median(a / b for a, b in zip(times[num], times[den], strict=True))


def timing_rows(
    times: Mapping[str, list[float]], base: Callable[[str], str]
) -> list[tuple[str, ...]]:
    """Table rows (name, median us, IQR, ratio to ``base(name)``) of :func:`interleaved`."""
    return [
        (name, f"{median(v) * 1e6:.0f}", spread(v), f"{ratio(times, name, base(name)):.2f}")
        for name, v in times.items()
    ]


def verdict(what: str, value: float, limit: float) -> str:
    """``target <what> <= <limit> x: met|MISSED (<value> x)``."""
    return f"target {what} <= {limit:g} x: {'met' if value <= limit else 'MISSED'} ({value:.2f} x)"


def spread(values: list[float]) -> str:
    """Interquartile range relative to the median, as text."""
    q1, _, q3 = np.percentile(values, [25, 50, 75])
    return f"+-{50 * (q3 - q1) / statistics.median(values):.0f}%"


def machine_note() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if "model name" in line)
    except (OSError, StopIteration):
        pass
    return (
        f"{cpu}, {os.cpu_count()} CPUs, load average {load:.2f}; Python "
        f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}"
    )


def table(rows: list[tuple[str, ...]], header: tuple[str, ...]) -> str:
    """A plain-text table (Markdown pipe syntax, pasteable into docs/performance.md)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
