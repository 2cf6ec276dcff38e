"""Work-precision: the cheapest HBM and the cheapest time integration that reach the
periodic steady state to 0.5 %, at the generic stable point (1 g mm, 2500 rad/s).

Reference orbit: HBM at the default settings (Nh = 5, Nt = 32, tolerance 1e-8),
itself within 3e-4 of ``simulate`` at 64 steps per revolution
(``docs/validation.md``). Candidates:

* HBM: (Nh, Nt) in (3, 12), (3, 16), (4, 16), (5, 16), (5, 32) and Newton tolerance
  1e-4, 1e-5, 1e-6; error = largest relative error of the two journal orbit radii;
* ``simulate`` (generalized-alpha, rho_inf = 0.8, from the static equilibrium):
  16, 24, 32 steps per revolution and Newton tolerance 1e-10 or 1e-6 C; its time
  is the time until every later revolution's orbit radius (both journals) stays
  within 0.5 % of the reference; a run that never settles is out.

Each method's fastest candidate within 0.5 % is compared (median of 3 timings
for HBM).

    python benchmarks/system/bench_work_precision.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import itertools
import sys
import time
from dataclasses import replace
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import median_time

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.simulate import simulate

SPEED = 2500.0
UNBALANCE = 1.0e-6
TOL = 5e-3
REVOLUTIONS = 40


def main() -> None:
    system = RotorBearingSystem.from_config(load_config())
    base = system.config.solver
    ref = solve_operating_point(system, SPEED, UNBALANCE, stability=False)
    names = [b.name for b in system.config.bearings]
    targets = [ref.amplitudes[f"orbit_{n}"] for n in names]

    hbm_rows = []
    for (nh, nt), tol in itertools.product(
        [(3, 12), (3, 16), (4, 16), (5, 16), (5, 32)], [1e-4, 1e-5, 1e-6]
    ):
        settings = replace(base, harmonics=nh, samples=nt, tolerance=tol)
        t, op = median_time(
            lambda s=settings: solve_operating_point(system, SPEED, UNBALANCE, s, stability=False),
            repeats=3,
        )
        err = max(
            abs(op.amplitudes[f"orbit_{n}"] / r - 1) for n, r in zip(names, targets, strict=True)
        )
        hbm_rows.append((f"Nh {nh}, Nt {nt}, tol {tol:.0e}", t, err, op.nit))

    sim_rows = []
    for steps, tol in itertools.product([16, 24, 32], [1e-10, 1e-6]):
        t0 = time.perf_counter()
        sim = simulate(
            system, SPEED, UNBALANCE, revolutions=REVOLUTIONS, steps_per_revolution=steps, tol=tol
        )
        total = time.perf_counter() - t0
        n = sim.settled_after(targets, TOL)
        last = max(abs(sim.revolution_amplitudes(b)[-1] / t - 1) for b, t in enumerate(targets))
        sim_rows.append(
            (
                f"{steps} steps/rev, tol {tol:.0e} C",
                None if n is None else total * n / REVOLUTIONS,
                last,
                n,
            )
        )

    print(f"reference orbit radii / C: {', '.join(f'{t:.5f}' for t in targets)}")
    print("| method | settings | time [s] | orbit error | iterations / revolutions to 0.5 % |")
    print("|---|---|---|---|---|")
    for name, t, err, it in hbm_rows:
        print(f"| HBM | {name} | {t:.3f} | {err:.1e} | {it} |")
    for name, t, err, n in sim_rows:
        ts = "never within 0.5 %" if t is None else f"{t:.2f}"
        print(f"| simulate | {name} | {ts} | {err:.1e} | {n if n is not None else '-'} |")
    best_h = min((r for r in hbm_rows if r[2] < TOL), key=lambda r: r[1])
    best_s = min((r for r in sim_rows if r[1] is not None and r[2] < TOL), key=lambda r: r[1])
    print(
        f"fastest HBM within 0.5 %: {best_h[0]} ({best_h[1]:.3f} s); fastest simulate: "
        f"{best_s[0]} ({best_s[1]:.2f} s); ratio {best_s[1] / best_h[1]:.0f}"
    )


if __name__ == "__main__":
    main()
