"""Review item 1, as a user saw it: `kill -9` of one loky worker during `texstab sweep
studies/quick-fig5.yaml` used to fail every queued threshold search ("4/4 done, 4 failed").

Now the search that was running is computed again and the study ends with every point ok,
equal to the committed reference (at the tolerance CI uses). Timeouts only turn a hang
into a failure.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from texstab.store import ResultStore
from texstab.store.compare import compare_stores

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "studies" / "quick-fig5.yaml"
REFERENCE = ROOT / "results" / "reference" / "quick-fig5.h5"
TIMEOUT_S = 600

pytestmark = [pytest.mark.slow, pytest.mark.skipif(sys.platform != "linux", reason="/proc")]


def loky_workers(parent: int) -> list[int]:
    """Process ids of the loky worker processes below ``parent``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == parent and b"loky" in cmdline and b"resource_tracker" not in cmdline:
            found.append(int(entry.name))
    return found


def test_a_killed_loky_worker_costs_only_a_retry(tmp_path):
    output = tmp_path / "fig5.h5"
    sweep = subprocess.Popen(
        [sys.executable, "-m", "texstab.cli.main", "sweep", str(STUDY), "-o", str(output),
         "--workers", "2"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    deadline = time.monotonic() + TIMEOUT_S
    while not loky_workers(sweep.pid):  # the searches have started
        assert sweep.poll() is None and time.monotonic() < deadline, "no loky workers seen"
        time.sleep(0.1)
    time.sleep(1.0)  # into the first searches
    victim = loky_workers(sweep.pid)[0]
    os.kill(victim, signal.SIGKILL)
    _, err = sweep.communicate(timeout=TIMEOUT_S)
    assert sweep.returncode == 0, err
    store = ResultStore.open_read(output)
    assert (len(store), store.n_ok, store.n_failed) == (4, 4, 0)
    assert compare_stores(output, REFERENCE, rtol=1e-6) == []
