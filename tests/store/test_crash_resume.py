"""A study killed with SIGKILL at random moments and resumed ends exactly like an uninterrupted run.

The study is ``fake_study.py`` (next to this file) run as a subprocess: 40
points that sleep a few ms, produce deterministic arrays, and fail every
ninth time.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from texstab.store import ResultStore

SCRIPT = Path(__file__).with_name("fake_study.py")
POINTS = 40

pytestmark = pytest.mark.skipif(os.name != "posix", reason="needs SIGKILL")


def launch(path: Path, log: Path, *extra: str) -> subprocess.Popen[str]:
    args = [sys.executable, str(SCRIPT), str(path), "--points", str(POINTS), *extra]
    if path.exists():
        args.append("--resume")
    env = {**os.environ, "FAKE_STUDY_LOG": str(log)}
    return subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )


def run_to_end(path: Path, log: Path, *extra: str) -> None:
    proc = launch(path, log, *extra)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert out.splitlines()[-1] == "done"


def computed_by(log: Path, pid: int) -> list[str]:
    if not log.exists():
        return []
    lines = log.read_text(encoding="utf-8").splitlines()
    return [line.split(" ", 1)[1] for line in lines if line.split(" ", 1)[0] == str(pid)]


def stored_keys(path: Path) -> frozenset[str]:
    """Keys in the file; opening also checks the file is intact (digests included)."""
    return ResultStore.open_read(path).finished_keys() if path.exists() else frozenset()


def comparable(path: Path) -> dict[str, object]:
    """Everything in the file that must not depend on interruptions (not the timings)."""
    store = ResultStore.open_read(path)
    table = store.summary()
    table.pop("wall_s")
    with h5py.File(path, "r") as f:  # the table as plain h5py sees it, sorted once finished
        raw = {name: f["summary"][name][()] for name in ("key", "index", "status", "reason")}
    return {
        "digests": [r.digest(timing=False) for r in store.records()],
        "count": (len(store), store.n_ok, store.n_failed),
        "table": {k: v.tolist() for k, v in table.items()},
        "raw": {k: v.tolist() for k, v in raw.items()},
        "results": store.result("curve"),
        "finished": store.finished != "",
        "attrs": (store.kind, store.fingerprint, store.settings, store.study_text),
    }


def assert_same(actual: dict[str, object], expected: dict[str, object]) -> None:
    assert actual["count"] == expected["count"]
    assert actual["digests"] == expected["digests"]
    for name in expected["table"]:
        np.testing.assert_array_equal(actual["table"][name], expected["table"][name], name)
    assert actual["raw"] == expected["raw"]
    assert actual["results"] == expected["results"]
    assert actual["attrs"] == expected["attrs"]
    assert actual["finished"] and expected["finished"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, object]:
    """The same study run without interruption."""
    directory = tmp_path_factory.mktemp("reference")
    run_to_end(directory / "ref.h5", directory / "log", "--no-fsync")
    return comparable(directory / "ref.h5")


def kill_resume_compare(
    tmp_path: Path, reference: dict[str, object], n_kills: int, seed: int
) -> None:
    """Kill the study ``n_kills`` times at random moments, resume it, compare at the end."""
    path, log = tmp_path / "study.h5", tmp_path / "log"
    rng = random.Random(seed)
    kills = partial_kills = attempts = 0
    while kills < n_kills:
        attempts += 1
        assert attempts <= 10 * n_kills, "the study always finished before the kill"
        before = stored_keys(path)
        proc = launch(path, log)
        if not path.exists() and rng.random() < 0.5:
            time.sleep(rng.uniform(0.0, 0.3))  # possibly before or while creating the file
        else:
            assert proc.stdout.readline().strip() == "started"
            time.sleep(rng.uniform(0.0, 0.4))  # somewhere in the point loop
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        if proc.returncode == 0:  # finished before the kill: check it, then start afresh
            assert_same(comparable(path), reference)
            path.unlink()
            continue
        assert proc.returncode == -signal.SIGKILL
        kills += 1
        after = stored_keys(path)  # never damaged by a kill
        assert before <= after
        partial_kills += 0 < len(after) < POINTS
        assert not set(computed_by(log, proc.pid)) & before, "a finished point was recomputed"
    assert partial_kills >= n_kills // 2
    run_to_end(path, log)
    assert_same(comparable(path), reference)
    assert not leftovers(tmp_path)


def test_random_sigkills_then_resume_give_the_uninterrupted_result(tmp_path, reference):
    kill_resume_compare(tmp_path, reference, n_kills=7, seed=4242)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_many_random_sigkills(tmp_path, reference, seed):
    kill_resume_compare(tmp_path, reference, n_kills=40, seed=seed)


def leftovers(directory: Path) -> list[Path]:
    """Temporary copies and journal segments next to the study file."""
    return [p for p in directory.iterdir() if p.name.startswith(".study.h5.") and
            not p.name.endswith(".lock")]


def test_kills_inside_store_updates_then_resume(tmp_path, reference):
    """Killed at each step of a journal append and of a merge, then resumed.

    The first file replacement of a new study creates the file; in resumed runs they are
    merges of the journal (every 8 points at first). (Without fsync, which guards
    against power loss, not a killed process.)
    """
    path, log = tmp_path / "study.h5", tmp_path / "log"
    steps = [("merge:1", 0), ("append:10", 9), ("appended:3", 12), ("torn:2", 13),
             ("merge:1", None), ("merged:1", None)]
    for window, expected in steps:
        before = len(stored_keys(path))
        proc = launch(path, log, "--die-at", window, "--no-fsync")
        proc.communicate(timeout=60)
        assert proc.returncode == -signal.SIGKILL, window
        if expected == 0:
            assert not path.exists()  # killed before the file ever appeared
            continue
        stored = len(stored_keys(path))  # opening checks the file and journal
        if expected is not None:
            assert stored == expected, window
        else:
            assert stored > before, window
        if window.startswith("merged"):  # merged segments not yet deleted: ignored, then removed
            assert any(".journal-" in p.name for p in leftovers(tmp_path))
    run_to_end(path, log, "--no-fsync")
    assert_same(comparable(path), reference)
    assert not leftovers(tmp_path)


def test_readers_always_see_a_complete_file_while_the_study_runs(tmp_path, reference):
    """Plots and ``texstab info`` may read the file at any time: each read is a whole version."""
    path, log = tmp_path / "study.h5", tmp_path / "log"
    proc = launch(path, log, "--no-fsync")
    assert proc.stdout.readline().strip() == "started"
    counts = []
    while proc.poll() is None:
        store = ResultStore.open_read(path)  # raises if it ever saw a damaged file
        counts.append(len(store))
        assert len(store.records()) >= counts[-1]
    proc.communicate()
    assert proc.returncode == 0
    assert counts == sorted(counts) and len(set(counts)) > 3
    assert_same(comparable(path), reference)
