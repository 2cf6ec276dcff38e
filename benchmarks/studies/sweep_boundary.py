"""Quasi-static sweep of the unbalance through one stored Fig. 5 boundary, both ways.

The independent check of a criticality verdict (docs/reproduction.md, "On the new
default mesh"): from the harmonic-balance orbit kicked by 0.04 C along its critical
eigenvector at the first offset, each step integrates ``--revolutions`` revolutions
(32 steps each) from the previous step's end state and prints the settled distance
from that step's orbit and its period-2 part (half the difference of consecutive
Poincare points, journal displacements of both bearings / C).  A supercritical
boundary shows a small motion shrinking towards the boundary, decaying past it and
growing again on the way back; a subcritical one keeps a large motion on the stable
side (hysteresis).

    python benchmarks/studies/sweep_boundary.py FIG5.h5 "speed=2500.0|texture=smooth" \\
        --steps=-2.5,-1.25,-0.5,-0.2,0.2,0.5,-0.2,-0.5 --revolutions 150
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()

import argparse

import numpy as np

from texstab.store import ResultStore
from texstab.studies.criticality import boundary_tasks
from texstab.system.criticality import IntegrationSettings, RotorSection, offset_for_growth
from texstab.system.model import RotorBearingSystem


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("store")
    parser.add_argument("key", help="the boundary's point key, e.g. 'speed=2500.0|texture=smooth'")
    parser.add_argument("--steps", default="-2.5,-1.25,-0.5,-0.2,0.2,0.5,-0.2,-0.5",
                        help="unbalance steps, per cent of the boundary value")
    parser.add_argument("--revolutions", type=int, default=150)
    args = parser.parse_args()
    with ResultStore.open_read(args.store, verify=False) as store:
        tasks = [t for t in boundary_tasks(store, IntegrationSettings()) if t.key == args.key]
    if not tasks:
        raise SystemExit(f"no located boundary {args.key!r} in {args.store}")
    job = tasks[0].payload
    p_star, _, _ = offset_for_growth(job.p_stable, job.rho_stable, job.p_unstable,
                                     job.rho_unstable, 0.03)
    system = RotorBearingSystem.from_config(job.config)
    section = RotorSection(system, job.parameter, job.speed, job.unbalance, 32, job.warm)
    state = None
    n = args.revolutions
    for step in (float(s) for s in args.steps.split(",")):
        p = p_star * (1.0 + step / 100.0)
        z = section.fixed_point(p)
        if state is None:
            state = z + section.critical_kick(p, 0.04)
        points = section.poincare(p, state, n)
        state = points[-1]
        u = section.journals(points) - section.journals(z[None])
        d = np.linalg.norm(u, axis=1)
        p2 = 0.5 * np.linalg.norm(u[1:] - u[:-1], axis=1)
        print(f"u/u* - 1 = {step:+.2f} %: spectral radius {section.orbit(p).spectral_radius:.4f}; "
              f"distance (median of 5) at the start {np.median(d[:5]):.4f}, half-way "
              f"{np.median(d[n // 2 - 5 : n // 2 + 5]):.4f}, last 20 {np.median(d[-20:]):.4f} C; "
              f"period-2 part (last 20) {np.median(p2[-20:]):.4f} C", flush=True)


if __name__ == "__main__":
    main()
