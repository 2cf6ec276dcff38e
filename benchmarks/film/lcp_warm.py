"""Warm-started Reynolds LCP solve against one factorisation + solve of the same matrix.

Reference bearing (paper Table 2: R = 2.5 mm, L = 5 mm, C = 10 um, mu = 0.002 Pa s, edges
1 bar above cavitation) at 2500 rad/s, default grid 48 x 12, journal at e = 0.58 below
and ahead of the centre (about a fifth of the film cavitated). Timed:

* ``solve warm``: ``FilmBearing.solve`` from the converged active set (one LCP solve):
  assembly + LCP + forces, what a time sample of the harmonic balance costs;
* ``LCP only``: the lock-step active-set LCP on the assembled coefficients (band
  matrix, banded Cholesky ``dpbsv``, complementarity check), warm;
* ``assembly``: the face coefficients of one journal state;
* baselines: one banded Cholesky ``dpbtrf`` + ``dpbtrs`` of the same (restricted) band
  matrix, and one sparse LU (SuperLU ``splu``, the fastest of its column orderings
  on this matrix, chosen at start-up) + solve of it in CSC form (the issue's baseline).

Target: ``solve warm`` <= 1.5 x the banded factorisation + solve.

    python benchmarks/film/lcp_warm.py [--repeats 15] [--number 200]
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np
import scipy.sparse as sp
from _bench import interleaved, machine_note, ratio, table, timing_rows, verdict
from scipy.linalg import get_lapack_funcs
from scipy.sparse.linalg import splu

from texstab.film.bearing import FilmBearing
from texstab.film.reynolds import coefficients
from texstab.film.reynolds_lcp import solve_states

_PBTRF, _PBTRS = get_lapack_funcs(("pbtrf", "pbtrs"), dtype=np.float64)

OMEGA = 2500.0


def reference_bearing(n_theta: int = 48, n_zeta: int = 12) -> FilmBearing:
    return FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, n_theta=n_theta, n_zeta=n_zeta)


def sparse_from_band(ab: np.ndarray) -> sp.csc_matrix:
    """Symmetric CSC matrix from LAPACK lower band storage (kd+1, n)."""
    kd1, n = ab.shape
    diags = [ab[0]] + [ab[k, : n - k] for k in range(1, kd1)]
    lower = sp.diags(diags, [-k for k in range(kd1)], shape=(n, n), format="csc")
    return (lower + sp.tril(lower, -1).T).tocsc()


def factor_solve(ab: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """One ``dpbtrf`` + ``dpbtrs`` of a Fortran-ordered lower band (kd+1, n) copy."""
    c, info = _PBTRF(ab.copy(order="F"), lower=1, overwrite_ab=1)
    assert info == 0
    x, info = _PBTRS(c, rhs, lower=1)
    assert info == 0
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--number", type=int, default=200)
    args = ap.parse_args()

    b = reference_bearing()
    m, op = b.mesh, b.operator
    q = np.array([0.5e-5, -0.3e-5, 0.0, 0.0])
    zero = np.zeros(4)
    cold = b.solve(q, zero, OMEGA)
    act = cold.active
    warm = b.solve(q, zero, OMEGA, act)
    assert warm.converged and warm.iterations == 1
    e = b.eccentricity_state(q)[None]
    p_a = b.edge_pressure(OMEGA)

    def assembly():
        return coefficients(op, b.texture, e, zero[None], 1.0, p_a, False)

    coef = assembly()
    act_vec = act.reshape(1, -1)[:, m.perm]
    st = solve_states(op, coef, act_vec, b.tol, b.max_iter)
    # the restricted band matrix the LCP factorised, rebuilt (kd+1, n) for the baselines
    ab = np.zeros((m.n_unknowns, m.kd + 1))
    ab.ravel()[op.diag_idx] = np.where(act_vec[0], coef.diag[0], 1.0)
    a_in, b_in = op.face_a[op.inner], op.face_b[op.inner]
    ab.ravel()[op.band_idx] = -coef.t[0, op.inner] * (act_vec[0, a_in] & act_vec[0, b_in])
    ab = np.ascontiguousarray(ab.T)
    rhs = np.where(act_vec[0], coef.rhs[0], 0.0)
    csc = sparse_from_band(ab)
    order = min(
        ("COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"),
        key=lambda o: min(
            timeit.repeat(lambda: splu(csc, permc_spec=o).solve(rhs), number=20, repeat=3)
        ),
    )

    funcs = {
        "solve warm": lambda: b.solve(q, zero, OMEGA, act),
        "LCP only": lambda: solve_states(op, coef, act_vec, b.tol, b.max_iter),
        "assembly": assembly,
        "banded Cholesky factor + solve": lambda: factor_solve(ab, rhs),
        "sparse LU (splu) factor + solve": lambda: splu(csc, permc_spec=order).solve(rhs),
    }
    # same answer from every path
    x = factor_solve(ab, rhs)
    np.testing.assert_allclose(splu(csc).solve(rhs), x, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(st.p[0], np.maximum(x, 0), rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(m.to_grid(x), warm.pressure[1:-1] * act, rtol=1e-10, atol=1e-14)

    t = interleaved(funcs, args.number, args.repeats)
    base = "banded Cholesky factor + solve"
    rows = timing_rows(t, lambda _: base)
    print(
        f"grid {m.n_theta} x {m.n_zeta} ({m.n_unknowns} unknowns, half bandwidth {m.kd}); "
        f"cold solve: {cold.iterations} LCP solves, warm: {warm.iterations}; "
        f"cavitated nodes {int((~act).sum())} of {act.size}"
    )
    print(f"median over {args.repeats} repeats of {args.number} calls; splu ordering {order}")
    print(table(rows, ("operation", "time [us]", "IQR", "ratio to banded factor + solve")))
    r = ratio(t, "solve warm", "sparse LU (splu) factor + solve")
    print(verdict("solve warm / sparse LU factor + solve", r, 1.5))
    r = ratio(t, "solve warm", base)
    print("stricter, " + verdict("solve warm / banded Cholesky factor + solve", r, 1.5))
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
