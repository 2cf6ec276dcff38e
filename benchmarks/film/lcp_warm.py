"""Warm-started Reynolds LCP solve against one factorisation + solve of the same matrix.

Reference bearing (paper Table 2: R = 2.5 mm, L = 5 mm, C = 10 um, mu = 0.002 Pa s, edges
1 bar above cavitation) at 2500 rad/s, default grid 48 x 12, journal at e = 0.58 below
and ahead of the centre (about a fifth of the film cavitated). Timed:

* ``solve warm``: ``FilmBearing.solve`` from the converged active set (one LCP solve):
  assembly + LCP + forces, what a time sample of the harmonic balance costs;
* ``LCP only``: the active-set LCP on the assembled coefficients (band matrix, banded
  Cholesky, solve, complementarity check), warm;
* baselines: one banded Cholesky ``dpbtrf`` + ``dpbtrs`` of the same (restricted) band
  matrix, and one sparse LU (``splu``) + solve of it in CSC form.

Target: ``solve warm`` <= 1.5 x the banded factorisation + solve.

    python benchmarks/film/lcp_warm.py [--repeats 15] [--number 200]
"""

from __future__ import annotations

import argparse

import numpy as np
import scipy.sparse as sp
from _bench import interleaved, machine_note, median, ratio, spread, table
from scipy.sparse.linalg import splu

from texstab.film.bearing import FilmBearing
from texstab.film.lcp import active_set_lcp
from texstab.film.reynolds import (
    assemble,
    band_matrix,
    cholesky_banded,
    residual,
    solve_cholesky,
)

OMEGA = 2500.0


def reference_bearing(n_theta: int = 48, n_zeta: int = 12) -> FilmBearing:
    return FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, n_theta=n_theta, n_zeta=n_zeta)


def dense_from_band(ab: np.ndarray) -> sp.csc_matrix:
    """Symmetric CSC matrix from LAPACK lower band storage (kd+1, n)."""
    kd1, n = ab.shape
    diags = [ab[0]] + [ab[k, : n - k] for k in range(1, kd1)]
    lower = sp.diags(diags, [-k for k in range(kd1)], shape=(n, n), format="csc")
    return (lower + sp.tril(lower, -1).T).tocsc()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--number", type=int, default=200)
    args = ap.parse_args()

    b = reference_bearing()
    m = b.mesh
    q = np.array([0.5e-5, -0.3e-5, 0.0, 0.0])
    zero = np.zeros(4)
    cold = b.solve(q, zero, OMEGA)
    act = cold.active
    warm = b.solve(q, zero, OMEGA, act)
    assert warm.converged and warm.iterations == 1
    e = b.eccentricity_state(q)
    coef = assemble(m, b.texture, b.beta, b.edge_pressure(OMEGA), e, zero)
    ab = band_matrix(m, coef, act)
    rhs = np.where(m.to_vector(act), m.to_vector(coef.rhs), 0.0)
    csc = dense_from_band(ab)

    def solve_active(a):
        c = cholesky_banded(band_matrix(m, coef, a))
        bb = np.where(m.to_vector(a), m.to_vector(coef.rhs), 0.0)
        return m.to_grid(solve_cholesky(c, bb)), c

    def lcp_only():
        return active_set_lcp(solve_active, lambda p: residual(m, coef, p), coef.diag, act)

    funcs = {
        "solve warm": lambda: b.solve(q, zero, OMEGA, act),
        "LCP only": lcp_only,
        "banded Cholesky factor + solve": lambda: solve_cholesky(cholesky_banded(ab.copy()), rhs),
        "sparse LU (splu) factor + solve": lambda: splu(csc).solve(rhs),
    }
    # same answer from every path
    x = solve_cholesky(cholesky_banded(ab.copy()), rhs)
    np.testing.assert_allclose(splu(csc).solve(rhs), x, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(m.to_grid(x), warm.pressure[1:-1] * act, rtol=1e-10, atol=1e-14)

    t = interleaved(funcs, args.number, args.repeats)
    base = "banded Cholesky factor + solve"
    rows = [
        (name, f"{median(v) * 1e6:.0f}", spread(v), f"{ratio(t, name, base):.2f}")
        for name, v in t.items()
    ]
    print(f"grid {m.n_theta} x {m.n_zeta} ({m.n_unknowns} unknowns, half bandwidth {m.kd}); "
          f"cold solve: {cold.iterations} LCP solves, warm: {warm.iterations}; "
          f"cavitated nodes {int((~act).sum())} of {act.size}")
    print(f"median over {args.repeats} repeats of {args.number} calls")
    print(table(rows, ("operation", "time [us]", "IQR", "ratio to banded factor + solve")))
    r = ratio(t, "solve warm", base)
    print(f"target solve warm <= 1.5 x banded factor + solve: {'met' if r <= 1.5 else 'MISSED'}"
          f" ({r:.2f} x)")
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
