"""Dispatcher throughput: many 10 ms tasks on 2 and 8 local loky workers, written to a store.

Usage: ``python benchmarks/store/bench_dispatch.py [--tasks-per-worker 500] [--workers 2 8]``

Each task sleeps 10 ms (it stands for a point whose work does not compete
with the main process for the CPU: on this 2-core machine 8 CPU-bound
workers would measure the cores, not the dispatcher) and returns a small
record; every record is written durably (fsync) to a real result store by
the main process, as a study does. Worker utilisation = the sum of the
tasks' own wall times / (workers x the run's wall time); target >= 90 %
(the main process — dispatching, receiving, writing — is not the bottleneck).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from texstab.store import PointRecord, ResultStore
from texstab.studies.dispatch import Task, run_study_points

TASK_S = 0.010


def sleep_task(task: Task) -> PointRecord:
    """10 ms of 'work' and a small record (a few scalars and an array)."""
    time.sleep(TASK_S)
    return PointRecord(
        key=task.key,
        index=task.index,
        params=dict(task.params),
        scalars={"value": float(task.index)},
        arrays={"x": np.arange(8.0)},
    )


def measure(workers: int, n: int, directory: Path) -> tuple[float, float, float]:
    """(utilisation, tasks per second, run wall time [s]) of ``n`` tasks on ``workers``."""
    tasks = [Task.from_params(i, {"i": i}) for i in range(n)]
    path = directory / f"dispatch-{workers}.h5"
    with ResultStore.create(
        path, kind="grid", study_text="x: 1\n", fingerprint="f", settings={}
    ) as store:
        # warm the pool up (worker start-up is not dispatch throughput)
        run_study_points(store, tasks[: 2 * workers], sleep_task, workers=workers)
        start = time.perf_counter()
        stats = run_study_points(store, tasks, sleep_task, workers=workers)
        wall = time.perf_counter() - start
    busy = sum(r.wall_s for r in ResultStore.open_read(path, verify=False).records()
               if r.index >= 2 * workers)
    assert stats.computed == n - 2 * workers
    return busy / (workers * wall), stats.computed / wall, wall


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks-per-worker", type=int, default=500)
    parser.add_argument("--workers", type=int, nargs="+", default=[2, 8])
    args = parser.parse_args(argv)
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        for workers in args.workers:
            n = args.tasks_per_worker * workers
            use, rate, wall = measure(workers, n, Path(tmp))
            print(f"{workers} workers, {n} tasks of {TASK_S * 1e3:.0f} ms: utilisation "
                  f"{100 * use:.1f} % (target >= 90 %), {rate:.0f} tasks/s, {wall:.1f} s")
            ok &= use >= 0.9
    print("targets met" if ok else "TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
