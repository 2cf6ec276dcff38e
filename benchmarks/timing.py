"""Small timing helpers shared by the benchmark scripts (medians over repeats)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any


def median_time(func: Callable[[], Any], repeats: int = 5, warmup: int = 1) -> tuple[float, Any]:
    """Median wall time (s) of ``func()`` over ``repeats`` runs after ``warmup`` runs."""
    out = None
    for _ in range(warmup):
        out = func()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out
