"""A small deterministic fake study, run as a subprocess by the crash tests.

Usage: ``python fake_study.py OUT.h5 [--resume] [--points N] [--log LOG]
[--die-at copy:N|replace:N] [--no-fsync]``. Prints ``started`` once the store is open and
``done`` at the end. Each point sleeps a few ms and produces arrays, scalars
and strings that depend only on its parameters; every ninth point fails.
``--die-at`` makes the process SIGKILL itself during its N-th store update,
just before the temporary copy replaces the file (``copy``) or just after
(``replace``), to hit those windows deterministically.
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
    time.sleep(0.002 + 0.001 * (task.index % 5))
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
    where, count = spec.split(":")
    calls = {"n": 0}
    import texstab.store.hdf5 as store_module

    original = store_module.os.replace

    def replace(src: os.PathLike[str] | str, dst: os.PathLike[str] | str) -> None:
        if ".tmp-" in Path(src).name:  # the store's atomic replacement of the study file
            calls["n"] += 1
            if calls["n"] == int(count) and where == "copy":
                os.kill(os.getpid(), signal.SIGKILL)
            original(src, dst)
            if calls["n"] == int(count) and where == "replace":
                os.kill(os.getpid(), signal.SIGKILL)
            return
        original(src, dst)

    store_module.os.replace = replace


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("path")
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--points", type=int, default=60)
    parser.add_argument("--backend", default="serial")
    parser.add_argument("--die-at", default="")
    parser.add_argument("--no-fsync", action="store_true")
    args = parser.parse_args(argv)
    if args.die_at:
        _die_at(args.die_at)
    fp = fingerprint(STUDY_TEXT, SETTINGS)
    if args.resume:
        store = ResultStore.open_resume(args.path, fp, fsync=not args.no_fsync)
    else:
        store = ResultStore.create(
            args.path,
            kind="fake",
            study_text=STUDY_TEXT,
            fingerprint=fp,
            settings=SETTINGS,
            fsync=not args.no_fsync,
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
