"""Cost of candidate default film meshes and Floquet samplings against today's default.

One operating point as a threshold search solves it (reference rotor, 2500 rad/s, plain
bearings, 0.82 g mm, Newton from the orbit at 0.80 g mm of the same setting: the
dichotomy's warm start) for each candidate ``n_theta x n_zeta / floquet_samples``, timed
in this process in alternation with today's default 48 x 12 / 32 (candidate, default,
candidate, default, ...) in process CPU time; the ratio is the median of the per-pair
ratios.  Also: the CPU and solves of a whole threshold search (the Fig. 5 study's bracket
0.3-1.5 g mm, Illinois) at the default mesh for the study tolerances 1e-2 (today) and
1e-3, since the search tolerance bounds the threshold as much as the mesh does.

    nice -n 10 python benchmarks/mesh/default_cost.py [--candidates 48x12/128 96x24/128]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import argparse
import json
import os
import statistics
import time
from pathlib import Path

from texstab.config import load_config
from texstab.studies.points import ThresholdJob, threshold_search
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

HERE = Path(__file__).resolve().parent
SPEED = 2500.0
START, POINT = 0.80e-6, 0.82e-6  # kg m: warm start and the point timed
DEFAULT = "48x12/32"
CANDIDATES = ("48x12/64", "48x12/128", "64x12/128", "96x12/128", "48x16/64", "48x16/128",
              "48x20/128", "36x24/128", "48x24/32", "48x24/64", "48x24/128", "64x16/64",
              "64x16/128", "96x16/128", "80x20/128", "96x24/32", "96x24/128")


def overrides(candidate: str) -> list[str]:
    mesh, samples = candidate.split("/")
    nt, nz = (int(v) for v in mesh.split("x"))
    return [f"bearings[*].mesh={{n_theta: {nt}, n_zeta: {nz}}}",
            f"solver.floquet_samples={int(samples)}"]


def point(candidate: str):
    """A function solving the timed point of ``candidate`` (system and warm start built
    once, outside the timing)."""
    system = RotorBearingSystem.from_config(load_config(None, overrides(candidate)))
    warm = solve_operating_point(system, SPEED, START)
    assert warm.success, candidate

    def solve():
        op = solve_operating_point(system, SPEED, POINT, initial=warm.harmonics)
        assert op.success, candidate
        return op

    return solve


def cpu(f) -> float:
    c0 = time.process_time()
    f()
    return time.process_time() - c0


def search_cost(tolerance: float) -> dict:
    cfg = load_config(None, overrides(DEFAULT))
    job = ThresholdJob(config=cfg, speed=SPEED, bracket=(0.3e-6, 1.5e-6), tolerance=tolerance,
                       method="illinois")
    c0 = time.process_time()
    result, _ = threshold_search(job)
    return {"tolerance": tolerance, "cpu_s": time.process_time() - c0, "solves": result.nfev,
            "threshold_g_mm": result.bracket[1] * 1e6,
            "bracket_g_mm": [b * 1e6 for b in result.bracket]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--candidates", nargs="+", default=list(CANDIDATES))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--output", type=Path, default=HERE / "default_cost.json")
    args = ap.parse_args()
    base = point(DEFAULT)
    base()  # warm-up (compiled kernels, caches)
    rows = []
    for cand in args.candidates:
        f = point(cand)
        f()
        pairs = [(cpu(f), cpu(base)) for _ in range(args.repeats)]
        rows.append({"candidate": cand, "cpu_s": statistics.median(a for a, _ in pairs),
                     "default_cpu_s": statistics.median(b for _, b in pairs),
                     "ratio": statistics.median(a / b for a, b in pairs),
                     "load": os.getloadavg()[0]})
        r = rows[-1]
        print(f"{cand}: {r['cpu_s']:.3f} s vs {r['default_cpu_s']:.3f} s CPU, "
              f"ratio {r['ratio']:.2f} (load {r['load']:.1f})", flush=True)
    searches = [search_cost(t) for t in (1e-2, 1e-3)]
    for s in searches:
        print(f"threshold search at {DEFAULT}, tolerance {s['tolerance']:g}: {s['solves']} "
              f"solves, {s['cpu_s']:.1f} s CPU, threshold {s['threshold_g_mm']:.5f} g mm "
              f"(bracket {s['bracket_g_mm'][0]:.5f}-{s['bracket_g_mm'][1]:.5f})", flush=True)
    args.output.write_text(json.dumps({"points": rows, "searches": searches}, indent=1))
    print("| candidate (mesh / Floquet samples) | CPU per point (s) | default CPU (s) | "
          "ratio | load |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['candidate']} | {r['cpu_s']:.3f} | {r['default_cpu_s']:.3f} | "
              f"{r['ratio']:.2f} | {r['load']:.1f} |")


if __name__ == "__main__":
    main()
