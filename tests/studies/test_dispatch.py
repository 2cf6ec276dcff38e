"""Task dispatch: serial, loky and Dask runs give the same stored records; failures are results.

Also the progress display (texstab.studies.progress) in its three modes.
"""

from __future__ import annotations

import dataclasses
import io
import sys
import time

import cloudpickle
import numpy as np
import pytest
from rich.console import Console

from texstab.store import PointRecord, ResultStore, StoreError, fingerprint
from texstab.studies.dispatch import (
    RunStats,
    Task,
    execute_task,
    failure_reason,
    run_chains,
    run_study_points,
    run_tasks,
)
from texstab.studies.progress import StudyProgress, eta_seconds, format_duration

# Workers (loky, dask) must unpickle this module's task functions even where it is not
# importable: ship them by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

STUDY = "study:\n  kind: sweep\n"


def sweep(points: int) -> list[Task]:
    """Tasks of a small sweep in two parameters."""
    return [
        Task.from_params(
            i, {"speed": 2000.0 + 100.0 * (i // 3), "mode": "abc"[i % 3]}, payload={"seed": 17 * i}
        )
        for i in range(points)
    ]


def compute(task: Task) -> PointRecord:
    """Deterministic point: sleeps a variable few ms so that completion order varies."""
    time.sleep(0.001 * ((task.index * 7) % 5))
    if task.index % 5 == 3:
        raise np.linalg.LinAlgError(f"singular Jacobian at speed {task.params['speed']!r}")
    rng = np.random.default_rng(task.payload["seed"])
    harmonics = rng.standard_normal((6, 9)) + 1j * rng.standard_normal((6, 9))
    multipliers = np.linalg.eigvals(rng.standard_normal((8, 8)))
    return PointRecord(
        key=task.key,
        index=task.index,
        params=dict(task.params),
        scalars={
            "amplitude": float(np.abs(harmonics).sum()),
            "spectral_radius": float(np.abs(multipliers).max()),
        },
        strings={"verdict": "stable" if np.abs(multipliers).max() < 3 else "unstable"},
        arrays={"harmonics": harmonics, "multipliers": multipliers},
    )


def not_a_record(task: Task) -> object:
    return {"key": task.key}


def wrong_key(task: Task) -> PointRecord:
    return PointRecord(key="somebody-else", index=task.index, params={})


def new_store(path) -> ResultStore:
    return ResultStore.create(
        path,
        kind="sweep",
        study_text=STUDY,
        fingerprint=fingerprint(STUDY),
        settings={},
        fsync=False,
    )


def stored(path) -> tuple[list[str], dict[str, object]]:
    """Digests of the records without timings, and the summary table without wall_s."""
    store = ResultStore.open_read(path)
    table = store.summary()
    table.pop("wall_s")
    return (
        [r.digest(timing=False) for r in store.records()],
        {k: v.tolist() if v.dtype == object else v.tobytes() for k, v in table.items()},
    )


def run_into(path, backend: str, **kwargs) -> tuple[RunStats, list[PointRecord]]:
    reported: list[PointRecord] = []
    with new_store(path) as store:
        stats = run_study_points(
            store, sweep(18), compute, backend=backend, on_record=reported.append, **kwargs
        )
        store.mark_finished()
    return stats, reported


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory) -> tuple[list[str], dict[str, object]]:
    """The reference: the sweep computed in this process, in task order."""
    path = tmp_path_factory.mktemp("serial") / "serial.h5"
    stats, order = run_into(path, "serial")
    assert [r.index for r in order] == list(range(18))
    assert (stats.computed, stats.ok, stats.failed, stats.skipped) == (18, 15, 3, 0)
    return stored(path)


@pytest.mark.parametrize("backend", ["loky", "dask"])
def test_parallel_backends_store_the_serial_records_bitwise(tmp_path, serial_run, backend):
    if backend == "dask":
        pytest.importorskip("distributed")
    stats, order = run_into(tmp_path / f"{backend}.h5", backend, workers=2)
    assert (stats.computed, stats.ok, stats.failed, stats.skipped) == (18, 15, 3, 0)
    assert sorted(r.index for r in order) == list(range(18))
    assert stored(tmp_path / f"{backend}.h5") == serial_run  # digests and summary table
    records = ResultStore.open_read(tmp_path / f"{backend}.h5").records()
    assert records[3].reason == "LinAlgError: singular Jacobian at speed 2100.0"
    assert records[0].arrays["multipliers"].dtype == np.complex128


def test_dask_with_a_running_scheduler(tmp_path):
    distributed = pytest.importorskip("distributed")
    LocalCluster = distributed.LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        reported: list[PointRecord] = []
        stats = run_tasks(
            sweep(5),
            compute,
            backend="dask",
            scheduler=cluster.scheduler_address,
            on_record=reported.append,
        )
    assert stats.computed == 5
    assert sorted(r.digest(timing=False) for r in reported) == sorted(
        execute_task(compute, t).digest(timing=False) for t in sweep(5)
    )


@pytest.mark.parametrize("backend", ["serial", "loky"])
def test_a_failing_task_is_recorded_with_its_reason(tmp_path, backend):
    with new_store(tmp_path / "s.h5") as store:
        stats = run_study_points(store, sweep(4), compute, backend=backend)
    assert (stats.ok, stats.failed) == (3, 1)
    failed = ResultStore.open_read(tmp_path / "s.h5").record(sweep(4)[3].key)
    assert failed.status == "failed" and failed.params == sweep(4)[3].params
    assert failed.reason == "LinAlgError: singular Jacobian at speed 2100.0"
    assert failed.scalars == {} and failed.arrays == {} and failed.wall_s >= 0.0


def test_bad_return_values_become_failed_records():
    task = sweep(1)[0]
    assert "returned dict, not a PointRecord" in execute_task(not_a_record, task).reason
    assert "record of key 'somebody-else'" in execute_task(wrong_key, task).reason


def test_wall_time_is_measured_by_the_dispatcher():
    record = execute_task(compute, sweep(3)[2])
    assert 0.0 < record.wall_s < 1.0


def test_failure_reason_text():
    assert failure_reason(ValueError("bad  ")) == "ValueError: bad"
    assert failure_reason(RuntimeError()) == "RuntimeError"


def test_resume_skips_finished_points(tmp_path):
    calls: list[int] = []

    def counted(task: Task) -> PointRecord:
        calls.append(task.index)
        return compute(task)

    path = tmp_path / "s.h5"
    with new_store(path) as store:
        run_study_points(store, sweep(10)[:4], counted, backend="serial")
    with ResultStore.open_resume(path, fingerprint(STUDY), fsync=False) as store:
        stats = run_study_points(store, sweep(10), counted, backend="serial")
    assert calls == list(range(4)) + list(range(4, 10))
    assert (stats.computed, stats.skipped) == (6, 4)
    reference = tmp_path / "ref.h5"
    with new_store(reference) as store:
        run_study_points(store, sweep(10), compute, backend="serial")
    assert stored(path) == stored(reference)


def test_retry_failed_recomputes_only_the_failed_points(tmp_path):
    calls: list[int] = []

    def flaky(task: Task) -> PointRecord:  # index 1 fails the first time only
        calls.append(task.index)
        if task.index == 1 and calls.count(1) == 1:
            raise MemoryError("out of memory")
        return compute(task)

    path = tmp_path / "s.h5"
    with new_store(path) as store:
        run_study_points(store, sweep(6), flaky, backend="serial")
        assert store.failed_keys() == {sweep(6)[1].key, sweep(6)[3].key}
        assert store.record(sweep(6)[1].key).reason == "MemoryError: out of memory"
        again = run_study_points(store, sweep(6), flaky, backend="serial", retry_failed=True)
    assert calls == [0, 1, 2, 3, 4, 5, 1, 3]
    assert (again.computed, again.ok, again.failed, again.skipped) == (2, 1, 1, 4)
    reference = tmp_path / "ref.h5"
    with new_store(reference) as store:
        run_study_points(store, sweep(6), compute, backend="serial")
    assert stored(path)[0] == stored(reference)[0]


def test_keyboard_interrupt_in_a_task_stops_and_keeps_written_points(tmp_path):
    def interrupted(task: Task) -> PointRecord:
        if task.index == 5:
            raise KeyboardInterrupt
        return compute(task)

    path = tmp_path / "s.h5"
    with new_store(path) as store, pytest.raises(KeyboardInterrupt):
        run_study_points(store, sweep(10), interrupted, backend="serial")
    assert sorted(r.index for r in ResultStore.open_read(path).records()) == [0, 1, 2, 3, 4]


def test_keyboard_interrupt_in_the_main_process_stops_loky_workers(tmp_path):
    seen: list[PointRecord] = []

    def ctrl_c_after_three(record: PointRecord) -> None:
        seen.append(record)
        if len(seen) == 3:
            raise KeyboardInterrupt

    path = tmp_path / "s.h5"
    start = time.perf_counter()
    with new_store(path) as store, pytest.raises(KeyboardInterrupt):
        run_study_points(
            store, sweep(200), compute, backend="loky", workers=2, on_record=ctrl_c_after_three
        )
    assert time.perf_counter() - start < 20.0  # did not run the 200 points to the end
    stored = {r.key for r in ResultStore.open_read(path).records()}
    # every record handed on is stored; records that finished in the same batch as the
    # interrupted one are stored too (one flush per batch, before on_record sees it)
    assert {r.key for r in seen} <= stored
    assert len(stored) < 200


def test_an_error_of_the_writer_propagates(tmp_path):
    path = tmp_path / "s.h5"
    with new_store(path) as store:
        store.write(execute_task(compute, sweep(1)[0]))
        tasks = [Task(key=sweep(1)[0].key + "-other", index=0, params={"speed": 1.0})]
        with pytest.raises(StoreError, match="index 0, already used"):
            run_study_points(store, tasks, compute, backend="serial")


@pytest.mark.parametrize(
    ("tasks", "kwargs", "match"),
    [
        (sweep(2) + sweep(1), {}, "duplicate task key"),
        ([Task("a", 0, {}), Task("b", 0, {})], {}, "duplicate task index"),
        (sweep(1), {"backend": "mpi"}, "unknown backend"),
        (sweep(1), {"workers": 0}, "workers"),
        (sweep(1), {"backend": "loky", "scheduler": "tcp://x:1"}, "scheduler"),
    ],
)
def test_invalid_runs_are_refused(tasks, kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_tasks(tasks, compute, on_record=lambda r: None, **kwargs)


def test_invalid_tasks_are_refused():
    with pytest.raises(ValueError, match="index"):
        Task("a", -1, {})
    with pytest.raises(ValueError, match="booleans"):
        Task("a", 0, {"flag": True})


def test_no_tasks_starts_nothing():
    stats = run_tasks([], compute, backend="dask", on_record=lambda r: None)
    assert stats.computed == 0


# ---------------------------------------------------------------- progress display
def records_of(n: int) -> list[PointRecord]:
    return [execute_task(compute, task) for task in sweep(n)]


def test_plain_progress_prints_one_line_per_point():
    out = io.StringIO()
    console = Console(file=out, force_terminal=False, width=60)
    with StudyProgress(
        6,
        already_done=2,
        console=console,
        status=lambda r: f"best {r.index / 10:.2f}" if r.ok else None,
    ) as p:
        for record in records_of(4):
            p.update(record)
    lines = out.getvalue().splitlines()
    assert len(lines) == 5
    assert lines[0].startswith("[3/6] ok     mode=a|speed=2000.0 (")  # long lines not wrapped
    assert "failed 0, remaining 3, ETA" in lines[0] and lines[0].endswith("| best 0.00")
    assert lines[3].startswith("[6/6] failed") and "reason: LinAlgError" in lines[3]
    assert lines[3].endswith("| best 0.20")  # a failed point keeps the last status text
    assert lines[4].startswith("points: 6/6 done, 1 failed, 4 computed in 0:00:")
    assert (p.done, p.failed, p.remaining) == (6, 1, 0)


def test_quiet_progress_prints_nothing():
    out = io.StringIO()
    with StudyProgress(3, console=Console(file=out), quiet=True) as p:
        for record in records_of(3):
            p.update(record)
    assert out.getvalue() == "" and p.done == 3


def test_terminal_progress_draws_a_bar():
    out = io.StringIO()
    console = Console(file=out, force_terminal=True, width=140)
    with StudyProgress(4, console=console, description="sweep") as p:
        assert p.interactive
        for record in records_of(4):
            p.update(record)
        p.set_status("best threshold 0.31 g mm")
    text = out.getvalue()
    assert "4/4" in text and "failed 1" in text and "best threshold 0.31 g mm" in text


def test_eta_and_durations():
    assert eta_seconds(10.0, 5, 20) == pytest.approx(40.0)
    assert eta_seconds(0.0, 0, 5) is None and eta_seconds(3.0, 2, 0) == 0.0
    assert format_duration(3723.4) == "1:02:03" and format_duration(None) == "?"
    with pytest.raises(ValueError):
        StudyProgress(3, already_done=4)


# ---------------------------------------------------------------- dying workers
def dies_at_two(task: Task) -> PointRecord:
    """Kills its worker process for index 2 (as a segfault or the OOM killer would)."""
    time.sleep(0.02)
    if task.index == 2:
        import os

        os._exit(3)
    return compute(task)


def test_a_dying_loky_worker_fails_only_its_point(tmp_path):
    with new_store(tmp_path / "s.h5") as store:
        stats = run_study_points(store, sweep(5), dies_at_two, backend="loky", workers=2)
    records = ResultStore.open_read(tmp_path / "s.h5").records()
    assert [r.index for r in records] == list(range(5))
    assert [r.index for r in records if not r.ok] == [2, 3]  # 3 fails in compute itself
    assert records[2].reason.startswith("worker process died (3 attempts): TerminatedWorkerError")
    assert (stats.ok, stats.failed) == (3, 2)
    assert stats.retried >= 1
    expected = [execute_task(compute, t) for t in sweep(5)]
    for i in (0, 1, 3, 4):
        assert records[i].digest(timing=False) == expected[i].digest(timing=False)


@pytest.mark.slow
def test_a_dying_dask_worker_fails_only_its_point():
    pytest.importorskip("distributed")
    reported: list[PointRecord] = []
    run_tasks(sweep(4), dies_at_two, backend="dask", workers=2, on_record=reported.append)
    failed = [r for r in reported if not r.ok]
    assert sorted(r.index for r in failed) == [2, 3]
    assert next(r for r in failed if r.index == 2).reason.startswith("worker error: KilledWorker")


def dies_once(task: Task) -> PointRecord:
    """Kills its worker the first time it runs index 2 (a marker file remembers)."""
    import os
    from pathlib import Path

    marker = Path(task.payload["marker"])
    time.sleep(0.02)
    if task.index == 2 and not marker.exists():
        marker.write_text("died")
        os._exit(9)
    return compute(dataclasses.replace(task, payload={"seed": 17 * task.index}))


def test_a_worker_killed_mid_chain_is_retried_and_the_chains_finish(tmp_path):
    """Review item 1: one dead loky worker used to fail every queued threshold search."""
    marker = tmp_path / "marker"
    tasks = [
        Task.from_params(i, {"speed": 2000.0 + 100.0 * i}, payload={"marker": str(marker)})
        for i in range(8)
    ]
    chains = [lambda k, c=c: tasks[2 * k + c] for c in range(2)]  # two chains of four steps
    reported: list[PointRecord] = []
    stats = run_chains(
        chains, [4, 4], dies_once, workers=2, backend="loky", on_record=reported.append
    )
    assert marker.exists()  # the worker did die
    assert sorted(r.index for r in reported) == list(range(8))
    assert [r.index for r in reported if not r.ok] == [3]  # compute's own failure only
    assert stats.retried >= 1 and (stats.ok, stats.failed) == (7, 1)
    for chain in (0, 1):  # each chain still ran in order
        order = [r.index for r in reported if r.index % 2 == chain]
        assert order == sorted(order)


def test_joblib_parallel_works_after_a_loky_study():
    """A study's loky pool is joblib's reusable executor: ``joblib.Parallel(backend="loky")``
    in the same process afterwards (a notebook) works.  On loky's own reusable pool it
    failed with ``'_ReusablePoolExecutor' object has no attribute '_temp_folder_manager'``."""
    from joblib import Parallel, delayed

    records: list[PointRecord] = []
    run_tasks(sweep(4), compute, workers=2, backend="loky", on_record=records.append)
    assert len(records) == 4
    assert Parallel(n_jobs=2, backend="loky")(delayed(abs)(-i) for i in range(3)) == [0, 1, 2]
