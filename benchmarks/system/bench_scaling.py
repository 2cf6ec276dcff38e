"""Cost of one HBM solve + Floquet versus Nh, Nt and the film mesh, with fitted exponents.

    python benchmarks/system/bench_scaling.py [--plot docs/figures/cost-scaling.png]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import median_time

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

SPEED = 2500.0
UNBALANCE = 1.0e-6


def timed(cfg, **solver) -> float:
    system = RotorBearingSystem.from_config(cfg)
    settings = dataclasses.replace(cfg.solver, **solver)
    t, op = median_time(lambda: solve_operating_point(system, SPEED, UNBALANCE, settings),
                        repeats=3)
    assert op.success, op.message
    return t


def fit(x, y) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--plot", default=None)
    args = parser.parse_args()
    base = load_config()
    nh = np.array([2, 3, 5, 8, 12])
    t_nh = np.array([timed(base, harmonics=int(h), samples=int(8 * h)) for h in nh])
    nt = np.array([16, 32, 64, 128])
    t_nt = np.array([timed(base, samples=int(n)) for n in nt])
    meshes = [(24, 6), (48, 12), (96, 24), (192, 48)]
    cells = np.array([a * b for a, b in meshes])
    t_mesh = np.array([timed(load_config(None, [f"bearings[{i}].mesh={{n_theta: {a}, "
                                                f"n_zeta: {b}}}" for i in (0, 1)]))
                       for a, b in meshes])
    print("| study | values | time [s] | fitted exponent |")
    print("|---|---|---|---|")
    print(f"| Nh (Nt = 8 Nh) | {', '.join(map(str, nh))} | "
          f"{', '.join(f'{t:.3f}' for t in t_nh)} | {fit(nh, t_nh):.2f} |")
    print(f"| Nt (Nh = 5) | {', '.join(map(str, nt))} | "
          f"{', '.join(f'{t:.3f}' for t in t_nt)} | {fit(nt, t_nt):.2f} |")
    print(f"| film cells per bearing | {', '.join(f'{a}x{b}' for a, b in meshes)} | "
          f"{', '.join(f'{t:.3f}' for t in t_mesh)} | {fit(cells, t_mesh):.2f} |")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 4))
        for ax, x, y, label in ((axes[0], nh, t_nh, "harmonics Nh (Nt = 8 Nh)"),
                                (axes[1], nt, t_nt, "AFT samples Nt (Nh = 5)"),
                                (axes[2], cells, t_mesh, "film cells per bearing")):
            ax.loglog(x, y, "o-")
            ax.set_xlabel(label)
            ax.set_ylabel("solve + Floquet wall time [s]")
            ax.set_title(f"slope {fit(x, y):.2f}")
            ax.grid(alpha=0.3, which="both")
        fig.suptitle("Cost of one operating point (reference rotor, 2500 rad/s, 1 g mm)")
        fig.tight_layout()
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.plot, dpi=120)


if __name__ == "__main__":
    main()
