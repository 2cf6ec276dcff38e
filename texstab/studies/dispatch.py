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
import os
import time
from collections import deque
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
    """Counts of a run: points ``computed`` (= ``ok + failed``), ``skipped``, wall time [s],
    and ``retried``: tasks run again because their worker process died."""

    computed: int
    ok: int
    failed: int
    skipped: int
    wall_s: float
    retried: int = 0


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


#: Times a task may be running when its worker process dies before it is recorded as failed.
MAX_ATTEMPTS = 3
#: Independent tasks are sent to a worker in chunks of about this many seconds of work
#: (measured as the run goes), so that cheap tasks do not make the main process the
#: bottleneck; a chunk never holds more than ``MAX_CHUNK`` tasks.
CHUNK_TARGET_S = 0.05
MAX_CHUNK = 64


def execute_chunk(function: Callable[[Task], PointRecord], tasks: list[Task]) -> list[PointRecord]:
    """:func:`execute_task` on each task of ``tasks`` (one round trip to a worker)."""
    return [execute_task(function, task) for task in tasks]


Follow = Callable[[Task, PointRecord], "Task | None"]


class _Queue:
    """Ready tasks, the tasks they unlock, and the bookkeeping of dead workers.

    ``follow(task, record)`` returns the task that becomes ready once ``record``
    (of ``task``) has been reported, or ``None``. Tasks that were running when a
    worker died are *suspects*: they are run again one at a time, so that the one
    that kills its worker is found; it is recorded as failed after
    :data:`MAX_ATTEMPTS` deaths, the others are simply computed again.
    """

    def __init__(self, ready: Iterable[Task], follow: Follow | None, workers: int) -> None:
        self.ready = deque(ready)
        self.follow = follow
        self.workers = workers
        self.suspects: deque[Task] = deque()
        self.attempts: dict[str, int] = {}
        self.retried: set[str] = set()
        self.wall = [0.0, 0]  # total task seconds, tasks

    def chunk(self) -> list[Task]:
        """The next tasks to send to one worker."""
        if self.suspects:
            return [self.suspects.popleft()]
        size = 1
        if self.follow is None and self.wall[1]:
            mean = self.wall[0] / self.wall[1]
            size = int(CHUNK_TARGET_S / max(mean, 1e-6))
            size = max(1, min(size, MAX_CHUNK, len(self.ready) // (2 * self.workers) or 1))
        return [self.ready.popleft() for _ in range(min(size, len(self.ready)))]

    def done(self, task: Task, record: PointRecord) -> None:
        self.wall[0] += record.wall_s
        self.wall[1] += 1
        if self.follow is not None:
            nxt = self.follow(task, record)
            if nxt is not None:  # depth first: a chain goes on before the next one starts
                self.ready.appendleft(nxt)

    def died(self, tasks: list[Task], alone: bool, exc: BaseException) -> list[PointRecord]:
        """Tasks whose worker died: retried, or failed records for those out of attempts."""
        failed = []
        if not alone:
            self.suspects.extend(tasks)
            self.retried.update(t.key for t in tasks)
            return failed
        (task,) = tasks
        self.attempts[task.key] = self.attempts.get(task.key, 0) + 1
        if self.attempts[task.key] >= MAX_ATTEMPTS:
            reason = (
                f"worker process died ({self.attempts[task.key]} attempts): {failure_reason(exc)}"
            )
            failed.append(PointRecord.failed(task.key, task.index, task.params, reason))
        else:
            self.suspects.appendleft(task)
            self.retried.add(task.key)
        return failed


Batches = Iterator[list[tuple[Task, PointRecord]]]


def _serial(queue: _Queue, function: Callable[[Task], PointRecord]) -> Batches:
    while queue.ready:
        task = queue.ready.popleft()
        yield [(task, execute_task(function, task))]


def _loky(queue: _Queue, function: Callable[[Task], PointRecord], workers: int) -> Batches:
    """Run on loky worker processes, surviving workers that die (segfault, OOM kill).

    At most two chunks per worker are in flight, so that results stream back and a
    stop (error, Ctrl-C) abandons little. A dead worker breaks the whole pool
    without saying which task killed it: every task in flight becomes a suspect
    (see :class:`_Queue`); the pool is restarted and the run goes on.
    """
    from concurrent.futures import FIRST_COMPLETED, wait

    from joblib.executor import get_memmapping_executor
    from joblib.externals.loky.process_executor import BrokenProcessPool

    def executor() -> Any:
        # joblib's reusable executor, not loky's own: both are the one process-wide
        # pool, and joblib.Parallel(backend="loky") in the same process (a user's
        # notebook, the tests) fails on a plain loky pool left behind by a study
        return get_memmapping_executor(workers, timeout=LOKY_IDLE_WORKER_TIMEOUT_S)

    pool = executor()
    inflight: dict[Any, tuple[list[Task], bool]] = {}
    try:
        while queue.ready or queue.suspects or inflight:
            while (queue.ready or queue.suspects) and len(inflight) < 2 * workers:
                if queue.suspects and inflight:
                    break  # a suspect runs alone
                alone = bool(queue.suspects)
                tasks = queue.chunk()
                inflight[pool.submit(execute_chunk, function, tasks)] = (tasks, alone)
                if alone:
                    break
            finished, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
            broken = False
            batch: list[tuple[Task, PointRecord]] = []
            for future in finished:
                tasks, alone = inflight.pop(future)
                try:
                    records = future.result()
                except BrokenProcessPool as exc:  # includes TerminatedWorkerError
                    broken = True
                    given_up = queue.died(tasks, alone, exc)
                    batch.extend(zip(tasks, given_up, strict=True) if given_up else ())
                    continue
                batch.extend(zip(tasks, records, strict=True))
            if batch:
                yield batch
            if broken:
                for future, (tasks, _alone) in list(inflight.items()):
                    # the other futures of a broken pool fail too: they are suspects as well
                    inflight.pop(future)
                    queue.died(tasks, False, RuntimeError("pool broken"))
                pool = executor()
    except BaseException:
        for future in inflight:
            future.cancel()
        pool.shutdown(wait=False, kill_workers=True)
        raise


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
    queue: _Queue,
    function: Callable[[Task], PointRecord],
    workers: int,
    scheduler: str | None,
) -> Batches:
    """Run on a Dask cluster (a local one unless ``scheduler`` is given).

    Dask itself resubmits the task of a worker that died, and marks it
    ``KilledWorker`` after its ``allowed-failures``; that gives a failed record.
    """
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # an optional dependency
        raise ImportError(
            "backend 'dask' needs dask.distributed: pip install 'texstab[dask]'"
        ) from exc

    cluster = local_cluster(workers) if scheduler is None else None
    client = Client(cluster if cluster is not None else scheduler)
    meta: dict[Any, list[Task]] = {}
    pending = as_completed()

    def submit() -> None:
        while queue.ready and len(meta) < max(4 * workers, 64):
            tasks = queue.chunk()
            future = client.submit(execute_chunk, function, tasks, pure=False)
            meta[future] = tasks
            pending.add(future)

    try:
        submit()
        for futures in pending.batches():
            batch: list[tuple[Task, PointRecord]] = []
            for future in futures:
                tasks = meta.pop(future)
                try:
                    records = future.result()
                except Exception as exc:  # the worker died (KilledWorker), or cannot run it
                    records = [
                        PointRecord.failed(
                            t.key, t.index, t.params, f"worker error: {failure_reason(exc)}"
                        )
                        for t in tasks
                    ]
                future.release()
                batch.extend(zip(tasks, records, strict=True))
            yield batch
            submit()
    finally:
        if meta:
            client.cancel(list(meta))
        client.close()
        if cluster is not None:
            cluster.close()


def _run(
    queue: _Queue,
    function: Callable[[Task], PointRecord],
    *,
    workers: int,
    backend: str,
    scheduler: str | None,
    on_record: Callable[[PointRecord], None],
    on_batch: Callable[[list[PointRecord]], None] | None = None,
) -> RunStats:
    """Drive ``queue`` on ``backend``, reporting every record; the common core of the runs.

    Records arrive in batches (those finished together); ``on_batch`` (e.g. one durable
    store write for the batch) sees each batch before ``on_record`` sees its records, and
    only then are the tasks they unlock queued.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    check_workers(workers)
    if scheduler is not None and backend != "dask":
        raise ValueError("a scheduler address is only meaningful with backend='dask'")
    start = time.perf_counter()
    ok = failed = 0
    if queue.ready:
        if backend == "serial":
            batches = _serial(queue, function)
        elif backend == "loky":
            batches = _loky(queue, function, workers)
        else:
            batches = _dask(queue, function, workers, scheduler)
        try:
            for batch in batches:
                if on_batch is not None:
                    on_batch([record for _, record in batch])
                for task, record in batch:
                    on_record(record)
                    ok += record.ok
                    failed += not record.ok
                    queue.done(task, record)
        finally:
            batches.close()
    return RunStats(
        computed=ok + failed,
        ok=ok,
        failed=failed,
        skipped=0,
        wall_s=time.perf_counter() - start,
        retried=len(queue.retried),
    )


#: Largest ``workers`` accepted, as a multiple of the machine's cores.
MAX_WORKERS_PER_CORE = 4


def max_workers() -> int:
    """The most local worker processes a run may start: 4 per core (at least 8)."""
    return max(8, MAX_WORKERS_PER_CORE * (os.cpu_count() or 1))


def check_workers(workers: object) -> int:
    """``workers`` if it is an int in ``1..max_workers()``, else ``ValueError`` naming it."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an int >= 1, got {workers!r}")
    if workers > max_workers():
        raise ValueError(
            f"workers = {workers} is more than {max_workers()} ({MAX_WORKERS_PER_CORE} per core "
            f"of this machine's {os.cpu_count()}); use a Dask cluster (--scheduler) for more"
        )
    return workers


def run_tasks(
    tasks: Sequence[Task],
    function: Callable[[Task], PointRecord],
    *,
    workers: int = 2,
    backend: Backend = "loky",
    scheduler: str | None = None,
    on_record: Callable[[PointRecord], None],
    on_batch: Callable[[list[PointRecord]], None] | None = None,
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
    on_batch
        Called first with each batch of records that finished together (for
        one durable store write per batch: a group commit).

    Returns the run's counts. A worker process that dies (segfault, killed
    for memory) gives a failed record ``"worker process died: ..."`` for the
    task it was running (``"worker error: ..."`` with Dask, after Dask's own
    retries) and the run goes on. If ``on_record`` raises, or on
    ``KeyboardInterrupt``, the workers are stopped and the exception
    propagates; records already reported stay reported.
    """
    _check_tasks(tasks)
    return _run(
        _Queue(tasks, None, workers),
        function,
        workers=workers,
        backend=backend,
        scheduler=scheduler,
        on_record=on_record,
        on_batch=on_batch,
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
    Each record is written durably (:meth:`ResultStore.write_many`, one
    flush per batch of records that finished together) before ``on_record``
    (e.g. a progress display) sees it and before the next batch is handled. The store is not marked
    finished: call :meth:`ResultStore.mark_finished` once the study's own
    results are written. Other arguments as in :func:`run_tasks`.
    """
    _check_tasks(tasks)
    todo = pending_tasks(store, tasks, retry_failed=retry_failed)

    def write(records: list[PointRecord]) -> None:
        store.write_many(records, replace_failed=retry_failed)

    stats = run_tasks(
        todo,
        function,
        workers=workers,
        backend=backend,
        scheduler=scheduler,
        on_record=on_record or (lambda record: None),
        on_batch=write,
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
    on_batch: Callable[[list[PointRecord]], None] | None = None,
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
    skipped = 0
    position: dict[str, tuple[int, int]] = {}

    def first(c: int, k: int) -> Task | None:
        nonlocal skipped
        while k < lengths[c]:
            task = chains[c](k)
            if task is None or done(task):
                skipped += task is not None
                k += 1
                continue
            position[task.key] = (c, k)
            return task
        return None

    def follow(task: Task, record: PointRecord) -> Task | None:
        c, k = position.pop(task.key)
        return first(c, k + 1)

    ready = [t for t in (first(c, 0) for c in range(len(chains))) if t is not None]
    stats = _run(
        _Queue(ready, follow, workers),
        function,
        workers=workers,
        backend="serial" if workers <= 1 else backend,
        scheduler=scheduler,
        on_record=on_record,
        on_batch=on_batch,
    )
    return dataclasses.replace(stats, skipped=skipped)
