"""`texstab sweep` killed with SIGKILL at random moments, resumed: nothing lost, nothing redone.

The study is quick-fig5 (4 threshold searches, 5-10 s serially).  Four runs are killed at
random times, each resumed run continuing the same file; the last one runs to
the end.  The final file must hold exactly the points and values of the
committed reference store of an uninterrupted run (compared with `texstab
compare` at rtol 1e-9).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from texstab.store import ResultStore
from texstab.store.compare import compare_stores

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "studies" / "quick-fig5.yaml"
REFERENCE = ROOT / "results" / "reference" / "quick-fig5.h5"


def _sweep(output: Path, resume: bool) -> subprocess.Popen:
    args = [sys.executable, "-m", "texstab.cli.main", "sweep", str(STUDY), "-o", str(output),
            "--quiet", "--backend", "serial"]
    if resume:
        args.append("--resume")
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env=os.environ | {"PYTHONUNBUFFERED": "1"})


def test_sigkilled_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    rng = random.Random(20261212)
    output = tmp_path / "grid.h5"
    kills = 0
    seen = []
    for attempt in range(4):
        proc = _sweep(output, resume=output.exists())
        # start-up ~0.7-1.5 s, then ~1-4 s per search depending on the machine: short
        # enough waits that most runs are killed even where the study takes 5 s in all
        time.sleep(rng.uniform(1.0, 3.0))
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait()
        if output.exists():
            with ResultStore.open_read(output) as store:  # never damaged by a kill
                seen.append(len(store.finished_keys()))
                assert seen[-1] <= 4, attempt
    final = _sweep(output, resume=output.exists())
    _, err = final.communicate(timeout=300)
    assert final.returncode == 0, err.decode()
    print(f"{kills} SIGKILLs; points stored after each run: {seen}")
    assert kills >= 2
    assert seen == sorted(seen)  # finished points are never lost
    # A search resumed mid-chain restarts from its stored neighbour's orbit rather than
    # from the in-memory one of the killed run: the same converged solutions to the
    # Newton tolerance (seen: 1.2e-12 relative), not bit for bit.
    assert compare_stores(output, REFERENCE, rtol=1e-9) == []
    with ResultStore.open_read(output) as store:
        assert len(store.records()) == 4 and store.finished
