"""Film force with its exact Jacobians against the force alone.

Same bearing and journal as ``lcp_warm.py`` (reference bearing, 48 x 12, e = 0.58,
moving journal so that the squeeze term is active). Timed, warm (LCP started from the
converged active set, one linear solve: the harmonic-balance case) and cold (all nodes
pressurised at start):

* force alone: ``FilmBearing.solve(...).force``;
* force + exact ``dF/dq`` and ``dF/dqdot`` (4 x 4 each): ``force_and_jacobian`` (four
  adjoint solves on the factor of the last LCP iteration);
* for scale: the same Jacobians by central finite differences (16 extra solves, warm).

Target: force + exact Jacobian <= 2 x force alone (warm).

    python benchmarks/film/jacobian.py [--repeats 15] [--number 200]
"""

from __future__ import annotations

import argparse

import numpy as np
from _bench import interleaved, machine_note, ratio, table, timing_rows, verdict
from lcp_warm import OMEGA, reference_bearing


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--number", type=int, default=200)
    args = ap.parse_args()

    b = reference_bearing()
    q = np.array([0.5e-5, -0.3e-5, 0.0, 0.0])
    qd = np.array([1e-3, 2e-3, 0.0, 0.0])  # m/s: a whirling journal
    act = b.solve(q, qd, OMEGA).active
    _, jq, jd, _ = b.force_and_jacobian(q, qd, OMEGA, act)
    steps = 1e-4 * b.clearance * np.array([1.0, 1.0, 1 / b.length, 1 / b.length])

    def fd_jacobian():
        out = np.empty((4, 8))
        for j in range(8):
            dq, dqd = np.zeros(4), np.zeros(4)
            if j < 4:
                dq[j] = steps[j]
                h = steps[j]
            else:
                dqd[j - 4] = steps[j - 4] * OMEGA
                h = steps[j - 4] * OMEGA
            fp = b.solve(q + dq, qd + dqd, OMEGA, act).force
            fm = b.solve(q - dq, qd - dqd, OMEGA, act).force
            out[:, j] = (fp - fm) / (2 * h)
        return out

    fd = fd_jacobian()
    err = np.abs(fd - np.hstack([jq, jd])).max() / np.abs(np.hstack([jq, jd])).max()
    funcs = {
        "force alone, warm": lambda: b.solve(q, qd, OMEGA, act).force,
        "force + exact Jacobians, warm": lambda: b.force_and_jacobian(q, qd, OMEGA, act),
        "force alone, cold": lambda: b.solve(q, qd, OMEGA).force,
        "force + exact Jacobians, cold": lambda: b.force_and_jacobian(q, qd, OMEGA),
        "central finite differences (16 warm solves)": fd_jacobian,
    }
    t = interleaved(funcs, args.number, args.repeats)
    rows = timing_rows(t, lambda k: "force alone, cold" if "cold" in k else "force alone, warm")
    print(
        f"grid {b.n_theta} x {b.n_zeta}; exact vs central-FD Jacobian: max deviation "
        f"{err:.1e} of the largest entry"
    )
    print(f"median over {args.repeats} repeats of {args.number} calls")
    print(table(rows, ("operation", "time [us]", "IQR", "ratio to force alone (same start)")))
    r = ratio(t, "force + exact Jacobians, warm", "force alone, warm")
    print(verdict("force + Jacobian / force alone (warm)", r, 2))
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
