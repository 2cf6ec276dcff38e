"""Running the independent points of a study in parallel.

A study is a list of :class:`Task` objects and one function turning a task
into a :class:`~texstab.store.records.PointRecord`. :func:`run_tasks`
executes them serially, in joblib/loky worker processes or on a Dask
distributed cluster, and hands every finished record to a callback *in the
main process*, as soon as it is available; the main process is thus the only
one that writes results. :func:`run_study_points` adds the result store:
points already stored are skipped (resume) and each new record is written,
durably, before the next one is reported.

Results never depend on the backend: a task is computed by the same function
from the same pickled inputs wherever it runs, and records are sorted by
their index when read back.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from texstab.process import prepare_worker_process
from texstab.store.hdf5 import ResultStore
from texstab.store.records import ParamValue, PointRecord, canonical_param, point_key

Backend = Literal["serial", "loky", "dask"]
BACKENDS: tuple[str, ...] = ("serial", "loky", "dask")

#: Idle seconds after which a loky worker exits. Short, so that workers orphaned by a
#: killed main process (SIGKILL, OOM killer) go away soon; restarting them costs < 1 s.
LOKY_IDLE_WORKER_TIMEOUT_S = 15


@dataclass(frozen=True)
class Task:
    """One independent point of a study.

    ``key`` and ``index`` become the record's key and index (unique within the
    study); ``params`` are the point's parameters, copied into a failed
    record; ``payload`` is anything picklable the task function needs (a
    configuration, a warm start, ...).
    """

    key: str
    index: int
    params: Mapping[str, ParamValue]
    payload: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not self.key:
            raise ValueError(f"task key must be a non-empty string, got {self.key!r}")
        if isinstance(self.index, bool) or not isinstance(self.index, int) or self.index < 0:
            raise ValueError(f"task {self.key!r}: index must be an int >= 0, got {self.index!r}")
        object.__setattr__(
            self, "params", {name: canonical_param(name, v) for name, v in self.params.items()}
        )

    @classmethod
    def from_params(cls, index: int, params: Mapping[str, ParamValue], payload: Any = None) -> Task:
        """A task whose key is :func:`~texstab.store.records.point_key` of ``params``."""
        return cls(key=point_key(params), index=index, params=params, payload=payload)


@dataclass(frozen=True)
class RunStats:
    """Counts of a run: points ``computed`` (= ``ok + failed``), ``skipped`` and wall time [s]."""

    computed: int
    ok: int
    failed: int
    skipped: int
    wall_s: float


def failure_reason(exc: BaseException) -> str:
    """Text of an exception as stored in a failed record: ``"TypeName: message"``."""
    message = str(exc).strip()
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__


def execute_task(function: Callable[[Task], PointRecord], task: Task) -> PointRecord:
    """Run ``function(task)`` and return its record, or a failed record if it raised.

    Runs in the worker. The record's ``wall_s`` is set to the measured wall
    time of the call. A function returning something other than a record of
    this task's key and index gives a failed record saying so.
    """
    prepare_worker_process()  # a worker process applies texstab's process settings once
    start = time.perf_counter()
    try:
        record = function(task)
    except Exception as exc:  # a failing point is a result, never a crash of the study
        return PointRecord.failed(
            task.key, task.index, task.params, failure_reason(exc), time.perf_counter() - start
        )
    wall = time.perf_counter() - start
    if not isinstance(record, PointRecord):
        reason = f"task function returned {type(record).__name__}, not a PointRecord"
    elif (record.key, record.index) != (task.key, task.index):
        reason = (
            f"task function returned the record of key {record.key!r} index "
            f"{record.index} for task key {task.key!r} index {task.index}"
        )
    else:
        return dataclasses.replace(record, wall_s=wall)
    return PointRecord.failed(task.key, task.index, task.params, reason, wall)


def _check_tasks(tasks: Sequence[Task]) -> None:
    keys: set[str] = set()
    indices: set[int] = set()
    for task in tasks:
        if not isinstance(task, Task):
            raise TypeError(f"expected Task objects, got {type(task).__name__}")
        if task.key in keys:
            raise ValueError(f"duplicate task key {task.key!r}")
        if task.index in indices:
            raise ValueError(f"duplicate task index {task.index} (key {task.key!r})")
        keys.add(task.key)
        indices.add(task.index)


def _serial(
    tasks: Sequence[Task], function: Callable[[Task], PointRecord]
) -> Iterable[PointRecord]:
    for task in tasks:
        yield execute_task(function, task)


def _loky_round(
    tasks: Sequence[Task], function: Callable[[Task], PointRecord], workers: int
) -> Iterator[PointRecord]:
    from joblib import Parallel, delayed

    parallel = Parallel(
        n_jobs=workers,
        backend="loky",
        return_as="generator_unordered",
        batch_size=1,
        idle_worker_timeout=LOKY_IDLE_WORKER_TIMEOUT_S,
    )
    outputs = parallel(delayed(execute_task)(function, task) for task in tasks)
    try:
        yield from outputs
    finally:
        outputs.close()  # stops the workers when the caller stops early (error, Ctrl-C)


def _loky(
    tasks: Sequence[Task], function: Callable[[Task], PointRecord], workers: int
) -> Iterator[PointRecord]:
    """Run on loky workers, surviving workers that die (segfault, OOM kill, ``os._exit``).

    A dead worker breaks the whole pool, without saying which task killed it.
    The unreported tasks are then run again; after a round that reported
    nothing, they are run one at a time until the culprit is found and
    recorded as failed, and parallel rounds resume. Every round makes
    progress, so this ends.
    """
    from joblib.externals.loky.process_executor import BrokenProcessPool

    remaining = {task.key: task for task in tasks}
    isolate = False
    while remaining:
        batch = [next(iter(remaining.values()))] if isolate else list(remaining.values())
        reported = 0
        outputs = _loky_round(batch, function, workers)
        try:
            for record in outputs:
                del remaining[record.key]
                reported += 1
                yield record
        except BrokenProcessPool as exc:
            if len(batch) == 1:
                task = batch[0]
                del remaining[task.key]
                isolate = False
                yield PointRecord.failed(
                    task.key, task.index, task.params, f"worker process died: {failure_reason(exc)}"
                )
            elif reported == 0:
                isolate = True
        finally:
            outputs.close()


def local_cluster(workers: int) -> Any:
    """A Dask ``LocalCluster`` on loopback: ``workers`` processes of one thread, no dashboard."""
    import logging

    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )


def _dask(
    tasks: Sequence[Task],
    function: Callable[[Task], PointRecord],
    workers: int,
    scheduler: str | None,
) -> Iterable[PointRecord]:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # an optional dependency
        raise ImportError(
            "backend 'dask' needs dask.distributed: pip install 'texstab[dask]'"
        ) from exc

    cluster = local_cluster(workers) if scheduler is None else None
    client = Client(cluster if cluster is not None else scheduler)
    futures: dict[Any, Task] = {}
    try:
        futures = {client.submit(execute_task, function, task, pure=False): task for task in tasks}
        for future in as_completed(futures):
            task = futures.pop(future)
            try:
                record = future.result()
            except Exception as exc:  # the worker died or the task could not be run
                record = PointRecord.failed(
                    task.key, task.index, task.params, f"worker error: {failure_reason(exc)}"
                )
            future.release()
            yield record
    finally:
        if futures:
            client.cancel(list(futures))
        client.close()
        if cluster is not None:
            cluster.close()


def run_tasks(
    tasks: Sequence[Task],
    function: Callable[[Task], PointRecord],
    *,
    workers: int = 2,
    backend: Backend = "loky",
    scheduler: str | None = None,
    on_record: Callable[[PointRecord], None],
) -> RunStats:
    """Execute independent ``tasks`` and report each record in the main process.

    Parameters
    ----------
    tasks
        Points to compute; keys and indices must be unique.
    function
        ``function(task) -> PointRecord``, picklable (a module-level function)
        for the ``loky`` and ``dask`` backends. An exception it raises gives a
        failed record whose reason is the exception text.
    workers
        Worker processes for ``loky`` and for a local Dask cluster. (With
        ``loky`` and one worker, joblib runs the tasks in this process.)
    backend
        ``"serial"`` (plain loop in this process), ``"loky"`` (joblib
        processes) or ``"dask"`` (``dask.distributed``).
    scheduler
        Address of a running Dask scheduler (backend ``"dask"`` only);
        ``None`` starts a local cluster of ``workers`` processes for the run.
    on_record
        Called in the main process with every record as it finishes, in
        completion order (which depends on the backend; the records do not).

    Returns the run's counts. A worker process that dies (segfault, killed
    for memory) gives a failed record ``"worker process died: ..."`` for the
    task it was running (``"worker error: ..."`` with Dask, after Dask's own
    retries) and the run goes on. If ``on_record`` raises, or on
    ``KeyboardInterrupt``, the workers are stopped and the exception
    propagates; records already reported stay reported.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an int >= 1, got {workers!r}")
    if scheduler is not None and backend != "dask":
        raise ValueError("a scheduler address is only meaningful with backend='dask'")
    _check_tasks(tasks)
    start = time.perf_counter()
    ok = failed = 0
    if tasks:
        if backend == "serial":
            records = _serial(tasks, function)
        elif backend == "loky":
            records = _loky(tasks, function, workers)
        else:
            records = _dask(tasks, function, workers, scheduler)
        try:
            for record in records:
                on_record(record)
                ok += record.ok
                failed += not record.ok
        finally:
            close = getattr(records, "close", None)
            if close is not None:
                close()
    return RunStats(
        computed=ok + failed, ok=ok, failed=failed, skipped=0, wall_s=time.perf_counter() - start
    )


def pending_tasks(
    store: ResultStore, tasks: Sequence[Task], *, retry_failed: bool = False
) -> list[Task]:
    """The tasks whose key is not yet stored in ``store`` (or stored as failed, if retried)."""
    done = store.finished_keys()
    if retry_failed:
        done = done - store.failed_keys()
    return [task for task in tasks if task.key not in done]


def run_study_points(
    store: ResultStore,
    tasks: Sequence[Task],
    function: Callable[[Task], PointRecord],
    *,
    workers: int = 2,
    backend: Backend = "loky",
    scheduler: str | None = None,
    on_record: Callable[[PointRecord], None] | None = None,
    retry_failed: bool = False,
) -> RunStats:
    """Compute the tasks not yet in ``store`` and write each record as it finishes.

    Tasks whose key is already stored (a resumed study) are skipped and
    counted in ``RunStats.skipped``; with ``retry_failed=True`` the points
    stored as failed are computed again and their records replaced (for
    failures that may not recur: a worker killed for memory, a time limit).
    Each record is written durably by :meth:`ResultStore.write` before
    ``on_record`` (e.g. a progress display) sees it and before the next
    record is handled. The store is not marked
    finished: call :meth:`ResultStore.mark_finished` once the study's own
    results are written. Other arguments as in :func:`run_tasks`.
    """
    _check_tasks(tasks)
    todo = pending_tasks(store, tasks, retry_failed=retry_failed)

    def write(record: PointRecord) -> None:
        store.write(record, replace_failed=retry_failed)
        if on_record is not None:
            on_record(record)

    stats = run_tasks(
        todo, function, workers=workers, backend=backend, scheduler=scheduler, on_record=write
    )
    return dataclasses.replace(stats, skipped=len(tasks) - len(todo))


def run_chains(
    chains: Sequence[Callable[[int], Task | None]],
    lengths: Sequence[int],
    function: Callable[[Task], PointRecord],
    *,
    workers: int = 2,
    backend: Backend = "loky",
    scheduler: str | None = None,
    on_record: Callable[[PointRecord], None],
    done: Callable[[Task], bool] = lambda task: False,
) -> RunStats:
    """Run chains of dependent tasks, the chains in parallel, each chain in order.

    ``chains[c](k)`` builds the k-th task of chain ``c`` (``k < lengths[c]``), after
    ``on_record`` has seen the record of step ``k - 1`` (so a task can be seeded
    by its predecessor's stored result).  As soon as a step finishes, the next
    step of the same chain is submitted: no chain waits for another, so two
    chains keep two workers busy (waves across chains would wait for the slowest
    task of each wave).  ``done(task)`` skips finished steps (resume).  Errors in
    a task become failed records, as in :func:`run_tasks`.
    """
    t0 = time.perf_counter()
    counts = {"computed": 0, "ok": 0, "failed": 0, "skipped": 0}

    def next_task(c: int, k: int) -> tuple[int, Task] | None:
        while k < lengths[c]:
            task = chains[c](k)
            if task is None or done(task):
                counts["skipped"] += task is not None
                k += 1
                continue
            return k, task
        return None

    def report(record: PointRecord) -> None:
        counts["computed"] += 1
        counts["ok" if record.ok else "failed"] += 1
        on_record(record)

    if backend == "serial" or workers <= 1:
        for c in range(len(chains)):
            k = 0
            while (item := next_task(c, k)) is not None:
                k, task = item
                report(execute_task(function, task))
                k += 1
    elif backend == "loky":
        from concurrent.futures import FIRST_COMPLETED, wait

        from joblib.externals.loky import get_reusable_executor

        executor = get_reusable_executor(max_workers=workers)
        pending: dict[Any, tuple[int, int, Task]] = {}

        def submit(c: int, k: int) -> None:
            item = next_task(c, k)
            if item is not None:
                k, task = item
                pending[executor.submit(execute_task, function, task)] = (c, k, task)

        for c in range(len(chains)):
            submit(c, 0)
        while pending:
            finished, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for future in finished:
                c, k, task = pending.pop(future)
                try:
                    record = future.result()
                except Exception as exc:  # a dead worker: this point fails, the study goes on
                    record = PointRecord.failed(
                        task.key, task.index, task.params, f"worker error: {failure_reason(exc)}"
                    )
                    executor = get_reusable_executor(max_workers=workers)
                report(record)
                submit(c, k + 1)
    elif backend == "dask":
        from distributed import Client, as_completed

        cluster = local_cluster(workers) if scheduler is None else None
        client = Client(cluster if cluster is not None else scheduler)
        try:
            meta: dict[Any, tuple[int, int, Task]] = {}
            queue = as_completed()

            def submit_dask(c: int, k: int) -> None:
                item = next_task(c, k)
                if item is not None:
                    k, task = item
                    future = client.submit(execute_task, function, task, pure=False)
                    meta[future] = (c, k, task)
                    queue.add(future)

            for c in range(len(chains)):
                submit_dask(c, 0)
            for future in queue:
                c, k, task = meta.pop(future)
                try:
                    record = future.result()
                except Exception as exc:
                    record = PointRecord.failed(
                        task.key, task.index, task.params, f"worker error: {failure_reason(exc)}"
                    )
                future.release()
                report(record)
                submit_dask(c, k + 1)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        raise ValueError(f"unknown backend {backend!r}")
    return RunStats(wall_s=time.perf_counter() - t0, **counts)
