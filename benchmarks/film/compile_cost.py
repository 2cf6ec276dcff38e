"""First-use cost of the compiled film kernels: compile, then load from the cache.

Runs the same film work (one solve and one linearised solve of the reference bearing) in
fresh processes whose numba cache is an empty temporary directory (``NUMBA_CACHE_DIR``,
so the install's own cache is neither used nor touched): the first process compiles and
writes the cache, the next ones load it. Reports process CPU and wall times of the
import and of the first calls.

    python benchmarks/film/compile_cost.py [--runs 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, time
c0, w0 = time.process_time(), time.perf_counter()
import numba  # noqa: F401
c1, w1 = time.process_time(), time.perf_counter()
import numpy as np
from texstab.film.bearing import FilmBearing
c2, w2 = time.process_time(), time.perf_counter()
b = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5)
q = np.array([0.5e-5, -0.3e-5, 0.0, 0.0])
b.solve(q, np.zeros(4), 2500.0)
b.linearised(q, np.zeros(4), 2500.0)
c3, w3 = time.process_time(), time.perf_counter()
print(json.dumps({"numba import": [c1 - c0, w1 - w0], "texstab.film import": [c2 - c1, w2 - w1],
                  "first calls": [c3 - c2, w3 - w2]}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = os.environ | {"NUMBA_CACHE_DIR": cache}
        print("| process | numba import CPU / wall [s] | texstab.film import | first calls |")
        print("|---|---|---|---|")
        for run in range(args.runs):
            out = subprocess.run([sys.executable, "-c", CHILD], env=env, check=True,
                                 capture_output=True, text=True).stdout
            t = json.loads(out.strip().splitlines()[-1])
            cells = " | ".join(f"{c:.2f} / {w:.2f}" for c, w in t.values())
            print(f"| {'1 (compiles)' if run == 0 else f'{run + 1} (cached)'} | {cells} |")
    load = os.getloadavg()[0]
    print(f"load average {load:.2f}")


if __name__ == "__main__":
    main()
