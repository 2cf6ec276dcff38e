"""One synchronous solution + Floquet of the reference rotor at 2500 rad/s (defaults),
with the compiled film kernel against today's numpy film path, per film mesh (and, on
the meshes where the kernel factorises with the sparse Cholesky, against the same kernel
on the band Cholesky: ``_baseline.band_kernel``).

For each mesh the two paths are run alternately (new, today, new, today, ...) in this
process and timed in process CPU time (everything is single-threaded; on a shared
machine the wall clock mostly measures the scheduler) and in wall time; ratios are the
median of the per-pair ratios. Both paths give the same orbit (checked). Also reported:
the film solves, LCP linear systems and Cholesky factorisations of one point (today's
path factorises every system; the kernel about once per film solve), and the fitted
exponent of the cost per point against the number of film cells (with ``--meshes``
covering several meshes).

Targets: <= 0.45 x today's time at 48 x 12, <= 0.2 x at 96 x 24; exponent <= 1.15 up to
192 x 48; <= 0.5 s per point at the default mesh.

Also timed, as a lower bound of the kernel with this factorisation: the same point with
every LCP started from its exact final set (``exact_starts``: the sets recorded in a
first run of the point, replayed, no predicted starts), i.e. one linear system and one
factorisation per film state. A measurement hook of this benchmark only. And the
kernel with the starting sets of the code before the predicted starts
(``_baseline.unpredicted_kernel``: each sample from its cached set, or from the first
sample's set rotated with the journal), i.e. what the predicted starts gained.

    python benchmarks/system/bench_operating_point.py [--meshes 24x6,48x12,96x24,192x48]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import argparse
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "film"))

from _baseline import band_kernel, todays_kernel, unpredicted_kernel
from _bench import machine_note

from texstab.config import load_config
from texstab.film.bearing import FilmBearing
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

SPEED = 2500.0
UNBALANCE = 1.0e-6  # 1 g mm, a stable point
TARGETS = {(48, 12): 0.45, (96, 24): 0.2}
REPEATS = {24: 7, 48: 7, 96: 5, 192: 1}


def linear_solves(point) -> tuple[int, int]:
    """LCP linear systems solved and Cholesky factorisations of one call of
    ``point()``."""
    count = [0, 0]
    states = FilmBearing._states

    def counting(*args, **kwargs):
        st = states(*args, **kwargs)
        count[0] += int(st.iterations.sum())
        count[1] += int(st.factorisations.sum())
        return st

    FilmBearing._states = counting
    try:
        point()
    finally:
        FilmBearing._states = states
    return count[0], count[1]


def final_sets(point: Callable[[], object]) -> dict[int, list[np.ndarray]]:
    """The final active sets (grid layout) of every LCP batch of one call of ``point()``,
    in order, per bearing (``id``)."""
    finals: dict[int, list[np.ndarray]] = {}
    states = FilmBearing._states

    def recording(self, e, qdot, omega, active, derivatives, chain=None):
        st = states(self, e, qdot, omega, active, derivatives, chain)
        finals.setdefault(id(self), []).append(st.active[:, self.mesh.pos].copy())
        return st

    FilmBearing._states = recording
    try:
        point()
    finally:
        FilmBearing._states = states
    return finals


@contextmanager
def exact_starts(finals: dict[int, list[np.ndarray]]) -> Iterator[None]:
    """Replay ``finals`` (:func:`final_sets`): every LCP batch of the block starts from its
    recorded final sets (no predicted starts)."""
    queue = {k: list(v) for k, v in finals.items()}
    states = FilmBearing._states

    def replayed(self, e, qdot, omega, active, derivatives, chain=None):
        start = queue[id(self)].pop(0)
        if start.shape != active.shape:
            raise RuntimeError(f"replay out of step: sets {start.shape}, call {active.shape}")
        return states(self, e, qdot, omega, start, derivatives)

    FilmBearing._states = replayed
    try:
        yield
    finally:
        FilmBearing._states = states
    if any(queue.values()):
        raise RuntimeError("replay out of step: recorded sets left over")


def measure(n_theta: int, n_zeta: int, repeats: int) -> dict:
    mesh = [f"bearings[{i}].mesh={{n_theta: {n_theta}, n_zeta: {n_zeta}}}" for i in (0, 1)]
    system = RotorBearingSystem.from_config(load_config(None, mesh))

    def new():
        return solve_operating_point(system, SPEED, UNBALANCE)

    def today():
        with todays_kernel():
            return solve_operating_point(system, SPEED, UNBALANCE)

    def band():
        with band_kernel():
            return solve_operating_point(system, SPEED, UNBALANCE)

    def unpredicted():
        with unpredicted_kernel():
            return solve_operating_point(system, SPEED, UNBALANCE)

    finals = final_sets(new)

    def exact():
        with exact_starts(finals):
            return solve_operating_point(system, SPEED, UNBALANCE)

    sparse = any(getattr(f, "factor", None) is not None for f in system.films)
    runs = {"new": new, "today": today, "exact": exact, "unpredicted": unpredicted}
    runs |= {"band": band} if sparse else {}
    a, b = new(), today()
    assert a.success and b.success and a.stable
    scale = np.abs(b.harmonics).max()
    for other in [b, exact(), unpredicted()] + ([band()] if sparse else []):
        assert np.abs(a.harmonics - other.harmonics).max() <= 1e-9 * scale
        assert abs(a.spectral_radius - other.spectral_radius) <= 1e-9
    cpu = {name: [] for name in runs}
    wall = {name: [] for name in runs}
    names = list(runs)
    for k in range(repeats):  # each round in a rotated order: no path always after another
        for name in names[k % len(names):] + names[: k % len(names)]:
            f = runs[name]
            c0, w0 = time.process_time(), time.perf_counter()
            f()
            cpu[name].append(time.process_time() - c0)
            wall[name].append(time.perf_counter() - w0)
    med = statistics.median
    return dict(
        mesh=(n_theta, n_zeta),
        cells=n_theta * n_zeta,
        cpu_new=med(cpu["new"]),
        cpu_today=med(cpu["today"]),
        wall_new=med(wall["new"]),
        wall_today=med(wall["today"]),
        ratio_cpu=med(x / y for x, y in zip(cpu["new"], cpu["today"], strict=True)),
        ratio_wall=med(x / y for x, y in zip(wall["new"], wall["today"], strict=True)),
        cpu_exact=med(cpu["exact"]),
        cpu_unpredicted=med(cpu["unpredicted"]),
        ratio_unpredicted=med(
            x / y for x, y in zip(cpu["unpredicted"], cpu["today"], strict=True)),
        ratio_predicted=med(
            x / y for x, y in zip(cpu["new"], cpu["unpredicted"], strict=True)),
        ratio_exact=med(x / y for x, y in zip(cpu["exact"], cpu["today"], strict=True)),
        cpu_band=med(cpu["band"]) if sparse else None,
        ratio_band=med(x / y for x, y in zip(cpu["new"], cpu["band"], strict=True))
        if sparse else None,
        film_solves=a.n_film_solves,
        solves=linear_solves(new),
        solves_exact=linear_solves(exact),
        solves_unpredicted=linear_solves(unpredicted),
        iterations=a.nit,
        spectral_radius=a.spectral_radius,
    )


def band_cell(r: dict) -> str:
    """The band-kernel column: its CPU and the new / band ratio, or '-' on band meshes."""
    if r["cpu_band"] is None:
        return "- (band mesh)"
    return f"{r['cpu_band']:.3f} ({r['ratio_band']:.2f})"


def fit(x, y) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default="48x12,96x24")
    args = ap.parse_args()
    rows = []
    for spec in args.meshes.split(","):
        nt, nz = (int(v) for v in spec.split("x"))
        rows.append(measure(nt, nz, REPEATS.get(nt, 3)))
        r = rows[-1]
        print(f"{nt} x {nz}: {r['cpu_new']:.3f} s vs {r['cpu_today']:.3f} s CPU", flush=True)
    print("| mesh | Newton its / film solves / LCP systems / factorisations | new CPU [s] "
          "| today CPU [s] | ratio CPU | new wall [s] | today wall [s] | ratio wall "
          "| band kernel CPU [s] (new / band) "
          "| unpredicted starts: LCP systems / factorisations, CPU [s] (/ today) "
          "| new / unpredicted CPU "
          "| exact starts: LCP systems / factorisations, CPU [s] (/ today) | target |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        limit = TARGETS.get(r["mesh"])
        verdict = "" if limit is None else (
            f"<= {limit}: {'met' if r['ratio_cpu'] <= limit else 'MISSED'}")
        print(f"| {r['mesh'][0]} x {r['mesh'][1]} | {r['iterations']} / {r['film_solves']} / "
              f"{r['solves'][0]} / {r['solves'][1]} | {r['cpu_new']:.3f} | {r['cpu_today']:.3f} | "
              f"{r['ratio_cpu']:.2f} | {r['wall_new']:.3f} | {r['wall_today']:.3f} | "
              f"{r['ratio_wall']:.2f} | {band_cell(r)} | {r['solves_unpredicted'][0]} / "
              f"{r['solves_unpredicted'][1]}, {r['cpu_unpredicted']:.3f} "
              f"({r['ratio_unpredicted']:.2f}) | {r['ratio_predicted']:.2f} "
              f"| {r['solves_exact'][0]} / "
              f"{r['solves_exact'][1]}, {r['cpu_exact']:.3f} "
              f"({r['ratio_exact']:.2f}) | {verdict} |")
    if len(rows) > 2:
        cells = [r["cells"] for r in rows]
        for key in ("cpu_new", "cpu_today"):
            e = fit(cells, [r[key] for r in rows])
            tail = fit(cells[-2:], [r[key] for r in rows[-2:]])
            print(f"cost exponent ({key}): {e:.2f} over all meshes, {tail:.2f} between the "
                  f"two finest" + (f"; target <= 1.15: {'met' if e <= 1.15 else 'MISSED'}"
                                   if key == "cpu_new" else ""))
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
