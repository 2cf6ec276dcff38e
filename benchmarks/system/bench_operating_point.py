"""One synchronous solution + Floquet of the reference rotor at 2500 rad/s (defaults).

Reports the median wall time (target <= 0.5 s on one core) and its ratio to the
floor: the number of film solves it made times the median time of one warm
film solve with its exact Jacobian, measured in the same process.

    python benchmarks/system/bench_operating_point.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import median_time

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

SPEED = 2500.0
UNBALANCE = 1.0e-6  # 1 g mm, a stable point


def main() -> None:
    system = RotorBearingSystem.from_config(load_config())
    t_point, op = median_time(lambda: solve_operating_point(system, SPEED, UNBALANCE), repeats=7)
    assert op.ok and op.stable
    # one warm film solve + exact Jacobian at a state of the converged orbit
    film = system.films[0]
    q = op.harmonics[0, system.nl_dofs[:4]] + op.harmonics[1, system.nl_dofs[:4]]
    _, _, _, active = film.force_and_jacobian(q, np.zeros(4), SPEED)
    t_film, _ = median_time(lambda: film.force_and_jacobian(q, np.zeros(4), SPEED, active),
                            repeats=200, warmup=5)
    floor = op.n_film_solves * t_film
    print("| quantity | value |")
    print("|---|---|")
    print(f"| solve + Floquet, median of 7 | {t_point * 1e3:.0f} ms |")
    print(f"| Newton iterations / film solves | {op.iterations} / {op.n_film_solves} |")
    print(f"| one warm film solve + Jacobian (48x12), median | {t_film * 1e6:.0f} us |")
    print(f"| floor = film solves x one film solve | {floor * 1e3:.0f} ms |")
    print(f"| ratio to the floor | {t_point / floor:.2f} |")
    print(f"| target <= 0.5 s | {'met' if t_point <= 0.5 else 'MISSED'} |")


if __name__ == "__main__":
    main()
