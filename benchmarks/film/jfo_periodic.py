"""Periodic JFO film along a synchronous orbit against the Reynolds film of the same samples.

Reference bearing (as ``lcp_warm.py``, 48 x 12), 2500 rad/s, ``Nt`` samples of a
synchronous elliptic orbit offset from the centre (cavitating): the harmonic balance's
"nonlinear force" evaluation of one bearing. Timed:

* Reynolds: ``periodic_film(..., "reynolds")`` (``batch_full`` of the samples, cold, and
  warm from the previous active sets as in a Newton loop) with block-diagonal Jacobians;
* JFO: ``periodic_film(..., "jfo")`` from a full film (the first call of an orbit) and
  from the periodic film of an orbit 1 % larger (``start=``: a Newton iterate), with and
  without the dense-in-time Jacobian, and with the derivatives along the harmonic
  directions a harmonic balance asks for (Nh = 5: 44 harmonics of the 4 DOFs and the
  frequency), from that film with its state sensitivity (the predicted start).

    python benchmarks/film/jfo_periodic.py [--nt 32] [--repeats 5]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, before numpy: one BLAS thread, as the command runs

import argparse

import numpy as np
from _bench import interleaved, machine_note, table, timing_rows
from lcp_warm import OMEGA, reference_bearing

from texstab.film import periodic_film
from texstab.hbm.fourier import FourierBasis
from texstab.hbm.memory import harmonic_directions


def orbit(b, nt: int) -> tuple[np.ndarray, np.ndarray, float]:
    c, ll = b.clearance, b.length
    t = np.arange(nt) * (2 * np.pi / OMEGA) / nt
    amp = np.array([0.35 * c, 0.25 * c, 0.05 * c / ll, 0.03 * c / ll])
    ph = np.array([0.0, -1.4, 0.3, -1.0])
    arg = OMEGA * t[:, None] + ph
    q = np.array([0.1 * c, -0.15 * c, 0, 0]) + amp * np.cos(arg)
    return q, -amp * OMEGA * np.sin(arg), 2 * np.pi / OMEGA


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nt", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    b = reference_bearing()
    Q, Qd, T = orbit(b, args.nt)
    rey = periodic_film(b, OMEGA, T, Q, Qd, "reynolds")
    jfo = periodic_film(b, OMEGA, T, Q, Qd, "jfo")
    near = periodic_film(b, OMEGA, T, Q * 1.01, Qd * 1.01, "jfo")  # a previous iterate
    act = rey.active
    basis = FourierBasis(5, args.nt)
    dirs = harmonic_directions(basis, basis.to_harmonics(Q), 2 * np.pi / T)
    near_h = periodic_film(b, OMEGA, T, Q * 1.01, Qd * 1.01, "jfo", directions=dirs)

    def reynolds_warm():
        return b.batch_full(Q, Qd, OMEGA, act)

    funcs = {
        "Reynolds, cold (periodic_film)": lambda: periodic_film(b, OMEGA, T, Q, Qd, "reynolds"),
        "Reynolds, warm (batch_full with the previous sets)": reynolds_warm,
        "JFO from a full film, with Jacobian": lambda: periodic_film(b, OMEGA, T, Q, Qd, "jfo"),
        "JFO from a full film, forces only": lambda: periodic_film(
            b, OMEGA, T, Q, Qd, "jfo", derivatives=False
        ),
        "JFO from a nearby periodic film, with Jacobian": lambda: periodic_film(
            b, OMEGA, T, Q, Qd, "jfo", start=near
        ),
        "JFO from a nearby periodic film, forces only": lambda: periodic_film(
            b, OMEGA, T, Q, Qd, "jfo", derivatives=False, start=near
        ),
        "JFO from a nearby periodic film with its sensitivity, harmonic directions":
            lambda: periodic_film(b, OMEGA, T, Q, Qd, "jfo", start=near_h, directions=dirs),
    }
    t = interleaved(funcs, 1, args.repeats)
    base = "Reynolds, warm (batch_full with the previous sets)"
    rows = timing_rows(t, lambda k: base)
    rows = [(name, f"{float(ms) / 1e3:.1f}", iqr, r) for name, ms, iqr, r in rows]
    print(
        f"grid {b.n_theta} x {b.n_zeta}, Nt = {args.nt}; cavitated fraction "
        f"{rey.cavitated_fraction.mean():.3f} (Reynolds), {jfo.cavitated_fraction.mean():.3f} "
        f"(JFO); JFO periods {jfo.periods}, memory {jfo.memory:.3g}; force difference JFO vs "
        f"Reynolds {np.abs(jfo.force - rey.force).max() / np.abs(rey.force).max():.3f} of max"
    )
    print(f"median over {args.repeats} repeats")
    print(table(rows, ("evaluation (one bearing, Nt samples)", "time [ms]", "IQR",
                       "ratio to Reynolds warm")))
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
