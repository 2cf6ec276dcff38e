"""A parameter study written in Python: stability over clearance and unbalance, with joblib.

    python examples/joblib_study.py [OUTPUT_DIR]

Each point builds its configuration with ``--set``-style overrides, solves the
synchronous orbit with its Floquet multipliers and returns plain numbers; joblib
runs the points on worker processes. The table is written to ``study.csv``. (For
studies that must survive being interrupted, and be resumed, use a ``study:``
section and :func:`texstab.run_study_file`, which stores each point in HDF5.)
"""

import csv
import itertools
import sys
from pathlib import Path

from joblib import Parallel, delayed

import texstab


def solve(clearance_um: float, unbalance_g_mm: float) -> dict:
    """One point; runs in a worker process (a module-level function, picklable)."""
    texstab.configure_process()  # in the worker: texstab's settings (idempotent)
    cfg = texstab.load_config(overrides=[f"bearings[*].clearance={clearance_um}um",
                                         "solver.harmonics=3", "solver.samples=16"])
    system = texstab.RotorBearingSystem.from_config(cfg)
    op = texstab.solve_operating_point(system, speed=2500.0, unbalance=unbalance_g_mm * 1e-6)
    return {
        "clearance_um": clearance_um,
        "unbalance_g_mm": unbalance_g_mm,
        "ok": op.success,
        "stable": op.stable,
        "spectral_radius": op.spectral_radius if op.success else "",
        "orbit_A": op.amplitudes.bearing("A").orbit_radius if op.success else "",
        "failure": "" if op.success else op.message,
    }


if __name__ == "__main__":
    texstab.configure_process()  # before the workers start: they inherit one BLAS thread
    out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    grid = list(itertools.product([9.0, 10.0, 11.0], [0.5, 1.0]))  # um, g mm
    rows = Parallel(n_jobs=2)(delayed(solve)(c, u) for c, u in grid)

    for r in rows:
        verdict = "failed: " + r["failure"] if not r["ok"] else (
            "stable" if r["stable"] else "unstable")
        print(f"C = {r['clearance_um']:4.1f} um, unbalance {r['unbalance_g_mm']:.1f} g mm: "
              f"{verdict}" + (f", spectral radius {r['spectral_radius']:.4f}" if r["ok"] else ""))
    with open(out / "study.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {out / 'study.csv'}")
