"""A JFO operating point against the Reynolds one (issue 10 target: <= 3 x).

Reference rotor at 2500 rad/s and 1 g mm, default settings (Nh 5, Nt 32, 48 x 12
films, 16 Craig-Bampton modes), the same mesh and Nt for both models; the two
runs alternate, the medians of each are compared (ratio in one process).  Also
reports the split between the harmonic balance and the Floquet analysis.

    python benchmarks/system/bench_jfo_operating_point.py
"""

from __future__ import annotations

# isort: skip_file
import texstab  # noqa: F401

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

SPEED = 2500.0
UNBALANCE = 1.0e-6
REPEATS = 3


def main() -> None:
    systems = {
        m: RotorBearingSystem.from_config(load_config(None, [f"bearings[*].cavitation={m}"]))
        for m in ("reynolds", "jfo")
    }
    times: dict[str, list[float]] = {m: [] for m in systems}
    hbm_only: dict[str, list[float]] = {m: [] for m in systems}
    for _ in range(REPEATS):
        for m, s in systems.items():
            t = time.perf_counter()
            op = solve_operating_point(s, SPEED, UNBALANCE)
            times[m].append(time.perf_counter() - t)
            assert op.success, op.message
            t = time.perf_counter()
            solve_operating_point(s, SPEED, UNBALANCE, stability=False)
            hbm_only[m].append(time.perf_counter() - t)
    med = {m: float(np.median(v)) for m, v in times.items()}
    med_h = {m: float(np.median(v)) for m, v in hbm_only.items()}
    print("| quantity | Reynolds | JFO | ratio |")
    print("|---|---|---|---|")
    print(f"| solve + Floquet, median of {REPEATS} | {med['reynolds']:.2f} s | {med['jfo']:.2f} s "
          f"| {med['jfo'] / med['reynolds']:.1f} |")
    print(f"| harmonic balance only | {med_h['reynolds']:.2f} s | {med_h['jfo']:.2f} s "
          f"| {med_h['jfo'] / med_h['reynolds']:.1f} |")
    ratio = med["jfo"] / med["reynolds"]
    print(f"| target <= 3 x | | | {'met' if ratio <= 3 else 'MISSED'} |")


if __name__ == "__main__":
    main()
