"""A real Dask cluster: `dask scheduler` and two `dask worker` processes on loopback.

`texstab sweep --backend dask --scheduler ADDRESS` runs a small grid on them; one
worker is killed with SIGKILL mid-study; the study must still finish and store
exactly what a serial run stores (records bitwise, summary table, counts).
Timeouts only turn a hang into a failure; nothing asserts on wall-clock time.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from texstab.config.build import build_config, load_source
from texstab.store import ResultStore
from texstab.studies.runner import run_study

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "studies" / "quick-grid.yaml"
GRID = (
    "study={kind: grid, parameters: {speed: [2400 rad/s, 2500 rad/s, 2600 rad/s, "
    "2700 rad/s, 2800 rad/s, 2900 rad/s], 'unbalance[0].magnitude': [0.5 g*mm, 1 g*mm]}}"
)
TIMEOUT_S = 300  # to fail instead of hanging

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(os.name != "posix", reason="needs SIGKILL"),
]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, what: str, timeout: float = TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.2)


@contextlib.contextmanager
def cluster(log_dir: Path) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A scheduler and two single-threaded workers (no nanny: a kill is final)."""
    address = f"tcp://127.0.0.1:{free_port()}"
    procs: list[subprocess.Popen] = []

    def start(name: str, *args: str) -> subprocess.Popen:
        log = (log_dir / f"{name}.log").open("w")
        proc = subprocess.Popen([sys.executable, "-m", *args], stdout=log, stderr=log,
                                start_new_session=True)
        procs.append(proc)
        return proc

    try:
        start("scheduler", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
              "--port", address.rsplit(":", 1)[1], "--no-dashboard")
        workers = [
            start(f"worker{i}", "distributed.cli.dask_worker", address, "--host", "127.0.0.1",
                  "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{i}")
            for i in range(2)
        ]
        with distributed.Client(address, timeout=TIMEOUT_S) as client:
            client.wait_for_workers(2, timeout=TIMEOUT_S)
        yield address, workers
    finally:
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=60)


def comparable(path: Path) -> tuple:
    store = ResultStore.open_read(path)
    table = store.summary()
    table.pop("wall_s")
    return (
        [r.digest(timing=False) for r in store.records()],
        {k: v.tolist() for k, v in table.items()},
        (len(store), store.n_ok, store.n_failed, store.finished != ""),
    )


def test_study_on_a_real_cluster_survives_a_killed_worker(tmp_path):
    src = load_source(str(STUDY), [GRID])
    serial = run_study(build_config(src), "grid", tmp_path / "serial.h5", backend="serial",
                       quiet=True, src=src)
    output = tmp_path / "cluster.h5"
    with cluster(tmp_path) as (address, workers):
        sweep = subprocess.Popen(
            [sys.executable, "-m", "texstab.cli.main", "sweep", str(STUDY), "--set", GRID,
             "-o", str(output), "--backend", "dask", "--scheduler", address, "--quiet"],
            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        # kill worker 0 once the study is under way (some points stored, more to come)
        wait_for(lambda: (output.exists() and len(ResultStore.open_read(output)) >= 2)
                 or sweep.poll() is not None, "the first points")
        assert sweep.poll() is None, "the study ended before the kill: " + sweep.stderr.read()
        killed_at = len(ResultStore.open_read(output))
        workers[0].send_signal(signal.SIGKILL)
        workers[0].wait(timeout=60)
        _, err = sweep.communicate(timeout=TIMEOUT_S)
    assert sweep.returncode == 0, err
    assert killed_at < 12
    assert comparable(output) == comparable(serial)
    assert ResultStore.open_read(output).n_failed == 0  # the lost task was rescheduled
