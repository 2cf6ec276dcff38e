"""Warm film solve against one factorisation + solve of the same matrix, per mesh.

Reference bearing (paper Table 2: R = 2.5 mm, L = 5 mm, C = 10 um, mu = 0.002 Pa s, edges
1 bar above cavitation) at 2500 rad/s, journal at e = 0.58 below and ahead of the centre
(about a fifth of the film cavitated), on the meshes 48 x 12, 96 x 24, 192 x 48. Timed
(process CPU time, interleaved, see ``_bench.py``):

* ``warm solve``: what one time sample of the harmonic balance costs: assembly of the
  face coefficients with derivatives + the active-set LCP from the converged set (one
  linear solve) + forces + the exact adjoint Jacobians (compiled kernels, on the linear
  solver the bearing selects for the mesh);
* ``warm solve, today's path``: the same with the whole-array numpy definitions
  (``reference_*``), the code path before the compiled kernels;
* ``FilmBearing.linearised``: the public call (argument checks, contact check, the
  above, the grid pressure and the result objects);
* the floor candidates, direct methods on the same restricted matrix: banded Cholesky
  (LAPACK ``dpbtrf`` + ``dpbtrs``), texstab's own sparse Cholesky (nested dissection,
  symbolic analysis once per mesh, timed as refactorisation + solve), sparse LU
  (SuperLU ``splu`` with the fastest of its column orderings, chosen at start-up) +
  solve, and, when the package ``qdldl`` is installed (it is not a texstab dependency:
  ``pip install qdldl``), a sparse LDL^T with its AMD fill-reducing ordering and
  symbolic analysis done once for the film's full-film pattern, timed as the numeric
  refactorisation + solve. The floor is the fastest of them.

Target: ``warm solve`` <= 1.5 x the floor.

    python benchmarks/film/lcp_warm.py [--repeats 15] [--meshes 48x12,96x24,192x48]
"""

from __future__ import annotations

# isort: skip_file
import texstab  # noqa: F401  (first: single-threaded BLAS before numpy loads)

import argparse
import timeit

import numpy as np
import scipy.sparse as sp
from _bench import interleaved, machine_note, median, ratio, spread, table, verdict
from scipy.linalg import get_lapack_funcs
from scipy.sparse.linalg import splu

from texstab.film import sparse_cholesky as spc
from texstab.film.bearing import FilmBearing
from texstab.film.reynolds import coefficients, reference_coefficients
from texstab.film.reynolds_lcp import (
    forces,
    jacobians,
    reference_jacobians,
    reference_solve_states,
    solve_states,
)

_PBTRF, _PBTRS = get_lapack_funcs(("pbtrf", "pbtrs"), dtype=np.float64)

OMEGA = 2500.0
#: calls per repeat, per mesh (about 20 ms of work each)
NUMBER = {48: 200, 96: 20, 192: 3}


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


def sparse_ldl(op, act: np.ndarray, diag: np.ndarray, t: np.ndarray, rhs: np.ndarray):
    """Numeric refactorisation + solve by ``qdldl`` on the fixed full-film pattern (explicit
    zeros where the active set cuts a coupling), or None when qdldl is not installed."""
    try:
        import qdldl
    except ImportError:
        return None
    n = op.n
    keep = act[op.inner_a] & act[op.inner_b]
    rows = np.concatenate([np.arange(n), op.inner_a, op.inner_b])
    cols = np.concatenate([np.arange(n), op.inner_b, op.inner_a])
    off = -t[op.inner] * keep
    data = np.concatenate([np.where(act, diag, 1.0), off, off])
    a = sp.csc_matrix((data, (rows, cols)), shape=(n, n))
    assert a.nnz == rows.size  # the explicit zeros are kept: a fixed pattern
    solver = qdldl.Solver(a)  # AMD ordering + symbolic analysis, once per mesh

    def run():
        solver.update(a)
        return solver.solve(rhs)

    return run


def nested_dissection_cholesky(op, act: np.ndarray, diag: np.ndarray, t: np.ndarray,
                               rhs: np.ndarray):  # fmt: skip
    """Numeric refactorisation + solve by texstab's sparse Cholesky
    (:mod:`texstab.film.sparse_cholesky`, symbolic analysis once per mesh) on the fixed
    full-film pattern, the restricted matrix assembled into its storage."""
    n_theta = op.edge_faces.shape[1]
    sym = spc.with_faces(spc.mesh_analysis(n_theta, op.n // n_theta + 1), op.inner_a,
                         op.inner_b)  # fmt: skip
    keep = act[op.inner_a] & act[op.inner_b]
    dmap, fmap, arrays = sym.arrays[spc._DIAG], sym.arrays[spc._FACE], sym.arrays
    dg, off = np.where(act, diag, 1.0), -t[op.inner] * keep
    val, stack, x = np.empty(sym.nnz), np.empty(sym.stack), np.empty((op.n, 1))

    def run():
        val.fill(0.0)
        val[dmap] = dg
        val[fmap] = off
        assert spc.factorise(val, arrays, stack) == 0
        x[:, 0] = rhs[sym.perm]
        spc.forward(val, arrays, x)
        spc.backward(val, arrays, x)
        out = np.empty(op.n)
        out[sym.perm] = x[:, 0]
        return out

    return run


def mesh_rows(n_theta: int, n_zeta: int, repeats: int) -> tuple[list[tuple[str, ...]], dict]:
    b = reference_bearing(n_theta, n_zeta)
    m, op = b.mesh, b.operator
    q = np.array([0.5e-5, -0.3e-5, 0.0, 0.0])
    zero = np.zeros(4)
    cold = b.solve(q, zero, OMEGA)
    act = cold.active
    e = b.eccentricity_state(q)[None]
    p_a = b.edge_pressure(OMEGA)
    act_vec = act.reshape(1, -1)[:, m.perm]

    def warm(coef_fn=coefficients, lcp=solve_states, jac=jacobians, factor=b.factor):
        coef = coef_fn(op, b.texture, e, zero[None], 1.0, p_a, True)
        st = lcp(op, coef, act_vec, b.tol, b.max_iter, factor=factor)
        return st, forces(op, st), jac(op, st)

    def today():
        def lcp(op, coef, act, tol, max_iter, factor):
            return reference_solve_states(op, coef, act, tol, max_iter)

        return warm(reference_coefficients, lcp, reference_jacobians)

    st, f_new, j_new = warm()
    _, f_old, j_old = today()
    assert st.converged.all() and (st.iterations == 1).all()
    np.testing.assert_allclose(f_new, f_old, rtol=1e-12, atol=1e-12 * np.abs(f_old).max())
    for a, c in zip(j_new, j_old, strict=True):
        np.testing.assert_allclose(a, c, rtol=1e-10, atol=1e-12 * np.abs(c).max())
    coef = st.coef
    # the restricted band matrix the LCP factorised, rebuilt (kd+1, n) for the floor
    ab = np.zeros((m.n_unknowns, m.kd + 1))
    ab.ravel()[op.diag_idx] = np.where(act_vec[0], coef.diag[0], 1.0)
    ab.ravel()[op.band_idx] = -coef.t[0, op.inner] * (
        act_vec[0, op.inner_a] & act_vec[0, op.inner_b]
    )
    ab = np.ascontiguousarray(ab.T)
    rhs = np.where(act_vec[0], coef.rhs[0], 0.0)
    csc = sparse_from_band(ab)
    order = min(
        ("COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"),
        key=lambda o: min(
            timeit.repeat(lambda: splu(csc, permc_spec=o).solve(rhs), number=2, repeat=3)
        ),
    )
    x = factor_solve(ab, rhs)
    np.testing.assert_allclose(splu(csc, permc_spec=order).solve(rhs), x, rtol=1e-9)
    np.testing.assert_allclose(st.p[0], np.maximum(x, 0), rtol=1e-10, atol=1e-14)
    solver = "band Cholesky" if b.factor is None else "sparse Cholesky"
    funcs = {
        f"warm solve (assembly + LCP + forces + Jacobians), {solver}": warm,
        "warm solve, today's path": today,
        "FilmBearing.linearised, warm": lambda: b.linearised(q, zero, OMEGA, act),
        "banded Cholesky dpbtrf + dpbtrs": lambda: factor_solve(ab, rhs),
        f"sparse LU splu ({order}) + solve": lambda: splu(csc, permc_spec=order).solve(rhs),
    }
    nd = nested_dissection_cholesky(op, act_vec[0], coef.diag[0], coef.t[0], rhs)
    np.testing.assert_allclose(nd(), x, rtol=1e-9, atol=1e-12 * np.abs(x).max())
    funcs["sparse Cholesky, nested dissection (texstab, refactorisation) + solve"] = nd
    ldl = sparse_ldl(op, act_vec[0], coef.diag[0], coef.t[0], rhs)
    if ldl is None:
        print("qdldl not installed: the sparse LDL^T candidate is left out")
    else:
        np.testing.assert_allclose(ldl(), x, rtol=1e-9, atol=1e-12 * np.abs(x).max())
        funcs["sparse LDL^T qdldl (AMD, refactorisation) + solve"] = ldl
    t = interleaved(funcs, NUMBER.get(n_theta, 3), repeats)
    names = list(funcs)
    floor = min(names[3:], key=lambda k: median(t[k]))
    rows = [
        (
            f"{n_theta} x {n_zeta}",
            name,
            f"{median(v) * 1e6:.0f}",
            spread(v),
            f"{ratio(t, name, floor):.2f}",
        )
        for name, v in t.items()
    ]
    info = dict(
        mesh=f"{n_theta} x {n_zeta}",
        n=m.n_unknowns,
        kd=m.kd,
        cavitated=int((~act).sum()),
        floor=floor,
        new=ratio(t, names[0], floor),
        old=ratio(t, names[1], floor),
    )
    return rows, info


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--meshes", default="48x12,96x24,192x48")
    args = ap.parse_args()
    rows, infos = [], []
    for spec in args.meshes.split(","):
        nt, nz = (int(v) for v in spec.split("x"))
        r, info = mesh_rows(nt, nz, args.repeats)
        rows += r
        infos.append(info)
        print(
            f"grid {info['mesh']}: {info['n']} unknowns, half bandwidth {info['kd']}, "
            f"{info['cavitated']} nodes cavitated; floor: {info['floor']}",
            flush=True,
        )
    print(f"process CPU time, median over {args.repeats} interleaved repeats")
    print(table(rows, ("mesh", "operation", "time [us]", "IQR", "ratio to the floor")))
    for info in infos:
        print(f"{info['mesh']}: today's path {info['old']:.2f} x the floor; " + verdict(
            "warm solve / floor", info["new"], 1.5))
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
