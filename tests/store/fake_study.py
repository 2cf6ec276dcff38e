"""A small deterministic fake study, run as a subprocess by the crash tests.

Usage: ``python fake_study.py OUT.h5 [--resume] [--points N] [--log LOG]
[--die-at WHERE:N] [--no-fsync] [--merge-min M]``. Prints ``started`` once the store is open and
``done`` at the end. Each point sleeps a few ms and produces arrays, scalars
and strings that depend only on its parameters; every ninth point fails.
``--die-at`` makes the process SIGKILL itself at a chosen step of the store
(see :func:`_die_at`), to hit those windows deterministically. The journal
is merged into the HDF5 file every ``--merge-min`` (default 8) points at
first, so that merges happen during the run.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from texstab.store import PointRecord, ResultStore, fingerprint
from texstab.studies.dispatch import Task, run_study_points

STUDY_TEXT = "study:\n  kind: fake\n  speeds: [1000, 1100, ...]\n"
SETTINGS = {"harmonics": 8, "tolerance": 1e-10}


def study_tasks(points: int) -> list[Task]:
    """The study's tasks: a speed sweep for two textures."""
    return [
        Task.from_params(
            i,
            {
                "speed": 1000.0 + 12.5 * (i // 2),
                "texture": "transverse" if i % 2 else "longitudinal",
            },
        )
        for i in range(points)
    ]


def compute(task: Task) -> PointRecord:
    """Deterministic results of one point (they depend on its parameters only)."""
    log = os.environ.get("FAKE_STUDY_LOG")
    if log:
        with open(log, "a", encoding="utf-8") as f:
            f.write(f"{os.getpid()} {task.key}\n")
    time.sleep(0.008 + 0.002 * (task.index % 5))  # the study lasts ~0.5 s: kills land mid-run
    if task.index % 9 == 4:
        raise ArithmeticError(f"no convergence at speed {task.params['speed']}")
    rng = np.random.default_rng(task.index)
    harmonics = rng.standard_normal((8, 30)) + 1j * rng.standard_normal((8, 30))
    multipliers = np.exp(1j * np.linspace(0.0, np.pi, 16)) * (0.5 + 0.01 * task.index)
    scalars = {
        "amplitude": float(np.abs(harmonics).max()),
        "spectral_radius": float(np.abs(multipliers).max()),
    }
    if task.index % 3 == 0:
        scalars["threshold"] = 0.25 + 1e-3 * task.index
    strings = {"verdict": "stable" if scalars["spectral_radius"] < 1 else "unstable"}
    if task.index > 20:
        strings["bifurcation"] = "flip" if task.index % 2 else "Neimark-Sacker"
    return PointRecord(
        key=task.key,
        index=task.index,
        params=dict(task.params),
        scalars=scalars,
        strings=strings,
        arrays={
            "harmonics": harmonics,
            "multipliers": multipliers,
            "residuals": np.logspace(-2, -11, 6 + task.index % 4),
        },
    )


def _die_at(spec: str) -> None:
    """SIGKILL this process at the N-th journal append or the N-th atomic file replacement.

    ``append:N`` just before the N-th point reaches the journal, ``appended:N`` just
    after it is on disk (not yet reported), ``torn:N`` with half of its frame
    written; ``merge:N`` just before the N-th replacement of the HDF5 file (the
    first one of a new study creates it), ``merged:N`` just after it, before the
    merged journal segments are deleted.
    """
    where, count = spec.split(":")
    calls = {"append": 0, "replace": 0}
    import texstab.store.atomic as atomic
    import texstab.store.hdf5 as store_module

    def die() -> None:
        os.kill(os.getpid(), signal.SIGKILL)

    original_append = atomic.AppendFile.append

    def append(self: atomic.AppendFile, data: bytes) -> int:
        calls["append"] += 1
        hit = calls["append"] == int(count)
        if hit and where == "append":
            die()
        if hit and where == "torn":
            os.write(self._fd, data[: len(data) // 2])
            die()
        offset = original_append(self, data)
        if hit and where == "appended":
            die()
        return offset

    original_replace = store_module.replace_atomically

    def replace(tmp: Path, target: Path, *, fsync: bool) -> None:
        calls["replace"] += 1
        hit = calls["replace"] == int(count)
        if hit and where == "merge":
            die()
        original_replace(tmp, target, fsync=fsync)
        if hit and where == "merged":
            die()

    atomic.AppendFile.append = append  # type: ignore[method-assign]
    store_module.replace_atomically = replace  # type: ignore[assignment]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("path")
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--points", type=int, default=60)
    parser.add_argument("--backend", default="serial")
    parser.add_argument("--die-at", default="")
    parser.add_argument("--no-fsync", action="store_true")
    parser.add_argument("--merge-min", type=int, default=8)
    args = parser.parse_args(argv)
    if args.die_at:
        _die_at(args.die_at)
    fp = fingerprint(STUDY_TEXT, SETTINGS)
    if args.resume:
        store = ResultStore.open_resume(
            args.path, fp, fsync=not args.no_fsync, merge_min=args.merge_min
        )
    else:
        store = ResultStore.create(
            args.path,
            kind="fake",
            study_text=STUDY_TEXT,
            fingerprint=fp,
            settings=SETTINGS,
            fsync=not args.no_fsync,
            merge_min=args.merge_min,
        )
    print("started", flush=True)
    with store:
        run_study_points(store, study_tasks(args.points), compute, backend=args.backend, workers=2)
        store.write_result("curve", arrays={"speed": np.arange(3.0)}, scalars={"best": 0.25})
        store.mark_finished()
    print("done", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
