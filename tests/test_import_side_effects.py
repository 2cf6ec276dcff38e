"""Importing texstab changes nothing in the process; the settings are applied on request.

``texstab.process.configure_process`` is what the ``texstab`` command and study workers
call; a library user calls it explicitly (docs/api.md).
"""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
import textwrap

import pytest

from texstab import process

# Run in a fresh interpreter with a fake ``mallopt``: ctypes.CDLL(None) is replaced before
# texstab is imported, so every heap setting texstab would make is recorded.
_PROBE = textwrap.dedent(
    """
    import ctypes, json, os, sys
    calls = []
    class FakeLibc:
        def mallopt(self, param, value):
            calls.append([param, value])
            return 1
    real_cdll = ctypes.CDLL
    # the process's own C library (CDLL(None)) is faked; real libraries (llvmlite's,
    # loaded by numba) load as usual
    ctypes.CDLL = lambda name, *a, **k: FakeLibc() if name is None else real_cdll(name, *a, **k)
    before = dict(os.environ)
    import texstab
    {body}
    after = dict(os.environ)
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    print(json.dumps({{"mallopt": calls, "environ": changed,
                       "modules": sorted(m for m in sys.modules if m.split(".")[0] in
                                         ("numpy", "scipy", "matplotlib", "h5py", "yaml"))}}))
    """
)

_CLEAN_ENV = {
    k: v
    for k, v in os.environ.items()
    if k not in (*process.BLAS_THREAD_VARIABLES, *process.HEAP_VARIABLES, "MPLBACKEND")
}


def _probe(body: str = "") -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE.format(body=body)],
        env=_CLEAN_ENV,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.splitlines()[-1])


def test_import_texstab_changes_neither_environment_nor_allocator() -> None:
    seen = _probe()
    assert seen == {"mallopt": [], "environ": [], "modules": []}  # and imports no numpy


def test_public_names_and_sub_packages_import_without_side_effects() -> None:
    body = "[getattr(texstab, n) for n in texstab.__all__]; import texstab.cli.common"
    seen = _probe(body)
    assert seen["mallopt"] == [] and seen["environ"] == []


@pytest.mark.skipif(sys.platform != "linux", reason="glibc only")
def test_configure_process_sets_threads_and_heap_in_a_fresh_process() -> None:
    seen = _probe("texstab.configure_process()")
    assert seen["mallopt"] == [[-3, 64 << 20], [-1, 256 << 20]]  # M_MMAP_, M_TRIM_THRESHOLD
    assert seen["environ"] == sorted(process.BLAS_THREAD_VARIABLES)


@pytest.mark.skipif(sys.platform != "linux", reason="glibc only")
def test_the_command_configures_its_process() -> None:
    seen = _probe("import texstab.cli.main")
    assert seen["mallopt"] == [[-3, 64 << 20], [-1, 256 << 20]]
    assert seen["environ"] == sorted((*process.BLAS_THREAD_VARIABLES, "MPLBACKEND"))


class _FakeLibc:
    def __init__(self) -> None:
        self.calls: list[tuple[int, int]] = []

    def mallopt(self, param: int, value: int) -> int:
        self.calls.append((param, value))
        return 1


@pytest.mark.skipif(sys.platform != "linux", reason="glibc only")
def test_heap_thresholds_are_raised_unless_the_user_set_them(monkeypatch) -> None:
    fake = _FakeLibc()
    monkeypatch.setattr(ctypes, "CDLL", lambda name: fake)
    for var in process.HEAP_VARIABLES:
        monkeypatch.delenv(var, raising=False)
    assert process.keep_freed_memory()
    assert fake.calls == [(-3, 64 << 20), (-1, 256 << 20)]

    fake.calls.clear()
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "131072")
    assert not process.keep_freed_memory()
    assert fake.calls == []  # the user's glibc setting wins


def test_heap_setting_is_a_no_op_without_mallopt(monkeypatch) -> None:
    def missing(name):
        raise OSError("no libc")

    monkeypatch.setattr(ctypes, "CDLL", missing)
    for var in process.HEAP_VARIABLES:
        monkeypatch.delenv(var, raising=False)
    assert not process.keep_freed_memory()  # no error


def test_thread_variables_set_by_the_user_are_kept(monkeypatch) -> None:
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    for var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.delenv(var, raising=False)
    assert process.single_threaded_blas() == ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
    assert os.environ["OMP_NUM_THREADS"] == "3"
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"


def test_worker_settings_apply_in_child_processes_only(monkeypatch) -> None:
    fake = _FakeLibc()
    monkeypatch.setattr(ctypes, "CDLL", lambda name: fake)
    monkeypatch.setattr(process, "_worker_configured", False)
    for var in process.HEAP_VARIABLES:
        monkeypatch.delenv(var, raising=False)
    process.prepare_worker_process()  # this is the main process: untouched
    assert fake.calls == []


def _worker_probe() -> bool:
    """In a loky worker: whether the dispatcher's hook has applied the settings."""
    from texstab.store import PointRecord
    from texstab.studies.dispatch import Task, execute_task

    execute_task(lambda t: PointRecord(key=t.key, index=t.index, params={}), Task("k", 0, {}))
    return process._worker_configured


def test_study_workers_configure_themselves() -> None:
    from joblib import Parallel, delayed

    assert Parallel(n_jobs=2, backend="loky")([delayed(_worker_probe)()]) == [True]
