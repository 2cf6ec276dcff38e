"""Harmonic balance vs time integration reaching the same periodic steady state.

At a generic stable point (1 g mm at 2500 rad/s) and at a stable point close to
the stability boundary (the threshold x 1.05, where transients decay slowly),
``simulate`` (generalized-alpha, rho_inf = 0.8, fixed 32 steps per revolution,
Newton on the exact film Jacobians to 1e-10 C, started from the static
equilibrium) runs until the orbit radius of every revolution stays within
0.5 % of the HBM orbit; its time to get there is compared with one HBM solve
at the default Newton tolerance (1e-8 on the relative residual), with HBM +
Floquet, and with the HBM solve at the accuracy asked of ``simulate``: the
loosest Newton tolerance of 1e-3, 1e-4, 1e-5, ... whose orbit lies within 0.5 %
of the tight one (both methods then stop once their orbit is within 0.5 % of
the steady state).

    python benchmarks/system/bench_hbm_vs_simulate.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import sys
import time
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import median_time

from dataclasses import replace

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.simulate import simulate

SPEED = 2500.0
STEPS = 32


def compare(system, unbalance: float, revolutions: int) -> dict[str, float]:
    t_hbm, op = median_time(lambda: solve_operating_point(system, SPEED, unbalance,
                                                          stability=False), repeats=3)
    t_full, full = median_time(lambda: solve_operating_point(system, SPEED, unbalance),
                               repeats=3)
    assert full.stable, "the benchmark point must be stable"
    for tol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
        loose = replace(system.config.solver, tolerance=tol)
        rough = solve_operating_point(system, SPEED, unbalance, loose, stability=False)
        radius = op.amplitudes.bearing("A").orbit_radius
        dev = abs(rough.amplitudes.bearing("A").orbit_radius / radius - 1)
        if rough.converged and dev < 5e-3:
            break
    t_loose, _ = median_time(lambda: solve_operating_point(system, SPEED, unbalance, loose,
                                                           stability=False), repeats=3)
    t0 = time.perf_counter()
    sim = simulate(system, SPEED, unbalance, revolutions=revolutions, steps_per_revolution=STEPS)
    t_sim_total = time.perf_counter() - t0
    assert not sim.message, sim.message
    n = sim.settled_after([op.amplitudes.bearing("A").orbit_radius], 5e-3)
    if n is None:
        raise RuntimeError(f"not settled within {revolutions} revolutions")
    t_sim = t_sim_total * n / revolutions
    return {"unbalance_g_mm": unbalance * 1e6, "rho": full.spectral_radius,
            "revolutions": n, "t_sim": t_sim, "t_hbm": t_hbm, "t_hbm_floquet": t_full,
            "t_loose": t_loose, "loose_iterations": rough.iterations, "loose_dev": dev,
            "loose_tol": tol}


def main() -> None:
    system = RotorBearingSystem.from_config(load_config())
    # threshold at 2500 rad/s by bisection on the spectral radius (coarse, benchmark only)
    lo, hi = 0.5e-6, 1.0e-6
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if solve_operating_point(system, SPEED, mid).stable else (mid, hi)
    rows = [("generic stable point", compare(system, 1.0e-6, 60)),
            ("near the boundary (1.05 x threshold)", compare(system, 1.05 * hi, 400))]
    print(f"stability threshold at {SPEED:g} rad/s ~ {hi * 1e6:.4f} g mm")
    print("| point | unbalance [g mm] | spectral radius | revolutions to 0.5 % | simulate [s] "
          "| HBM [s] | HBM + Floquet [s] | simulate / HBM | simulate / (HBM + Floquet) "
          "| HBM to 0.5 % [s] (tolerance, iterations, orbit error) "
          "| simulate / HBM, both to 0.5 % |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in rows:
        print(f"| {name} | {r['unbalance_g_mm']:.4f} | {r['rho']:.4f} | {r['revolutions']} | "
              f"{r['t_sim']:.2f} | {r['t_hbm']:.3f} | {r['t_hbm_floquet']:.3f} | "
              f"{r['t_sim'] / r['t_hbm']:.0f} | {r['t_sim'] / r['t_hbm_floquet']:.0f} | "
              f"{r['t_loose']:.3f} ({r['loose_tol']:.0e}, {r['loose_iterations']}, "
              f"{r['loose_dev']:.1e}) | "
              f"{r['t_sim'] / r['t_loose']:.0f} |")


if __name__ == "__main__":
    main()
