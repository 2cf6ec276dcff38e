"""A JFO operating point against the Reynolds one (issue 10 target: <= 3 x).

Reference rotor at 2500 rad/s and 1 g mm, default settings (Nh 5, Nt 32, 16
Craig-Bampton modes) on each film mesh of ``--meshes`` (default the default 48 x 24
and the former default 48 x 12), the same mesh and Nt for both models; each repeat
solves the point (harmonic balance + Floquet) with Reynolds films, then with JFO
films, then each again without the Floquet analysis, in this process, after one
warm-up of each.  Timed in process CPU time (single-threaded: the process is
configured as the ``texstab`` command configures it, one BLAS thread) and in wall
time; ratios are the medians of the per-repeat ratios.  The load average is printed
with the table.  Also reports the split of the JFO point's CPU time (marched
periods, linear periods, step maps, Floquet) from wrapped functions, and its work:
marched periods, marched steps, active-set solves and banded LUs (a solve that reuses
the factors of an earlier march of the same motion is no LU).

    python benchmarks/system/bench_jfo_operating_point.py [--repeats 5] [--meshes 48x24,48x12]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import argparse
import os
import statistics
import time
from collections import defaultdict

import texstab.film.jfo as jfo
import texstab.film.periodic as periodic
import texstab.system.operating_point as operating_point
from texstab.config import load_config
from texstab.film.jfo_kernels import factorisations
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

SPEED = 2500.0
UNBALANCE = 1.0e-6
#: (module, function, label) of the JFO point's parts timed by :func:`_split`
PARTS = (
    (periodic, "_march", "marched periods"),
    (periodic, "_settle", "linear periods (and closure)"),
    (periodic, "step_maps", "step maps (tangent solves)"),
    (periodic, "_step_maps", "step maps (tangent solves)"),
    (periodic, "_state_tangent", "tangent period (dense products)"),
    (operating_point, "orbit_stability", "Floquet analysis"),
)


def _timed(
    points: dict[str, RotorBearingSystem], stability: bool
) -> dict[str, tuple[float, float]]:
    out = {}
    for m, s in points.items():
        c, w = time.process_time(), time.perf_counter()
        op = solve_operating_point(s, SPEED, UNBALANCE, stability=stability)
        out[m] = (time.process_time() - c, time.perf_counter() - w)
        assert op.success, op.message
    return out


def _split(system: RotorBearingSystem) -> tuple[float, dict[str, float], dict[str, int]]:
    """CPU time of one JFO point and of its parts (outermost calls only), and its work
    (marched periods, steps, active-set solves, LUs)."""
    acc: dict[str, float] = defaultdict(float)
    work = dict(marched_periods=0, steps=0, active_set_solves=0, lus=0)
    depth = [0]
    saved = []
    for mod, name, label in PARTS:
        f = getattr(mod, name)
        saved.append((mod, name, f))

        def wrapped(*a, _f=f, _label=label, _name=name, **k):
            if _name == "_march":
                work["marched_periods"] += 1
            if depth[0]:
                return _f(*a, **k)
            depth[0] += 1
            t = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                acc[_label] += time.process_time() - t
                depth[0] -= 1

        setattr(mod, name, wrapped)
    active_set = jfo.mixed_active_set
    saved.append((jfo, "mixed_active_set", active_set))

    def counted(*a):
        out = active_set(*a)
        work["steps"] += 1
        work["active_set_solves"] += out[2]
        work["lus"] += factorisations(a, out)
        return out

    jfo.mixed_active_set = counted
    try:
        t = time.process_time()
        solve_operating_point(system, SPEED, UNBALANCE)
        total = time.process_time() - t
    finally:
        for mod, name, f in saved:
            setattr(mod, name, f)
    return total, dict(acc), work


def _systems(mesh: str) -> dict[str, RotorBearingSystem]:
    n_theta, n_zeta = (int(v) for v in mesh.split("x"))
    grid = [f"bearings[*].mesh={{n_theta: {n_theta}, n_zeta: {n_zeta}}}"]
    return {
        m: RotorBearingSystem.from_config(load_config(None, [*grid, f"bearings[*].cavitation={m}"]))
        for m in ("reynolds", "jfo")
    }


def _report(mesh: str, systems: dict[str, RotorBearingSystem], repeats: int) -> None:
    _timed(systems, True)  # warm-up: Floquet models, compiled kernels
    load0 = os.getloadavg()[0]
    full: list[dict[str, tuple[float, float]]] = []
    hbm: list[dict[str, tuple[float, float]]] = []
    for _ in range(repeats):
        full.append(_timed(systems, True))
        hbm.append(_timed(systems, False))
    load1 = os.getloadavg()[0]

    def med(rows, m, i):
        return statistics.median(r[m][i] for r in rows)

    def rat(rows, i):
        return statistics.median(r["jfo"][i] / r["reynolds"][i] for r in rows)

    print(f"\n{mesh}: load average {load0:.2f} -> {load1:.2f}, {repeats} repeats, medians")
    print("| quantity | Reynolds | JFO | ratio |")
    print("|---|---|---|---|")
    for name, rows in (("solve + Floquet", full), ("harmonic balance only", hbm)):
        for i, clock in ((0, "CPU"), (1, "wall")):
            print(f"| {name}, {clock} | {med(rows, 'reynolds', i):.3f} s | "
                  f"{med(rows, 'jfo', i):.3f} s | {rat(rows, i):.1f} |")
    ratio = rat(full, 0)
    print(f"target <= 3 x (solve + Floquet, CPU): {'met' if ratio <= 3 else 'MISSED'} "
          f"({ratio:.1f} x)")
    total, parts, work = _split(systems["jfo"])
    print(f"\nJFO point, CPU {total:.3f} s (split timed with counters, not the table's run); work: "
          + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in work.items()))
    for label, t in parts.items():
        print(f"  {label}: {t:.3f} s ({100 * t / total:.0f} %)")
    rest = total - sum(parts.values())
    print(f"  rest (harmonic balance algebra, film set-up): {rest:.3f} s "
          f"({100 * rest / total:.0f} %)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--meshes", default="48x24,48x12", help="film meshes n_theta x n_zeta")
    args = ap.parse_args()
    for mesh in args.meshes.split(","):
        _report(mesh, _systems(mesh), args.repeats)


if __name__ == "__main__":
    main()
