"""Sparse LU of the mixed (JFO) matrix against LAPACK's band LU, on the matrices of real steps.

For each mesh: the steps of the periodic JFO film of the synchronous elliptic orbit of
``jfo_periodic.py`` (reference bearing, 2500 rad/s, 16 samples); on every fourth step's
final partition, timed in alternation (process CPU time, medians of the per-repeat
ratios):

* LU + 1 solve: ``texstab.film.sparse_lu.factorise`` + ``solve1`` against ``dgbtrf`` +
  ``dgbtrs`` (scipy's wrappers, the matrix copied into the LU buffer for both);
* one active-set iteration as the JFO kernel does it (``solve_mixed(..., max_iter=1)``:
  assembly, LU, solve), sparse against band;
* the transposed solve with 35 right-hand sides of a step map
  (``mixed_solve_again(..., transpose=True)``), sparse against band;
* the whole periodic film with its dense Jacobian (``periodic_film``), sparse against
  band, and the largest difference of its forces and Jacobian.

Both solvers on every mesh, whatever the mesh rule (``jfo.operator_factor``, replaced
in this process by one answering "sparse" or "band"; the solves after it follow the
factors); the "rule" column says which one the rule takes.

    python benchmarks/film/sparse_lu.py [--meshes 48x12,48x24,96x24] [--repeats 7]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, before numpy: one BLAS thread, as the command runs

import argparse
import contextlib
from collections.abc import Iterator

import numpy as np
from _bench import interleaved, machine_note, ratio, table
from jfo_periodic import orbit
from lcp_warm import OMEGA, reference_bearing
from scipy.linalg import get_lapack_funcs

from texstab.film import jfo, periodic_film
from texstab.film.jfo import mixed_solve_again, solve_mixed
from texstab.film.reynolds import mixed_band
from texstab.film.sparse_lu import PIVOT_TOL, factorise, mesh_lu, operator_factor, solve1

_GBTRF, _GBTRS = get_lapack_funcs(("gbtrf", "gbtrs"), dtype=np.float64)


@contextlib.contextmanager
def solver(sparse: bool) -> Iterator[None]:
    """The JFO kernels on the sparse or the band LU whatever the mesh (this process)."""
    saved = jfo.operator_factor
    jfo.operator_factor = lambda op: mesh_lu(*_mesh(op)) if sparse else None
    try:
        yield
    finally:
        jfo.operator_factor = saved


def _mesh(op) -> tuple[int, int]:
    n_theta = op.edge_faces.shape[1]
    return n_theta, op.n // n_theta + 1


def sparse_values(lu, op, ab):
    """The entries of the band matrix ``ab`` (3 kd + 1, n) at the sparse LU's storage."""
    kd = op.kd
    val = np.zeros(lu.size)
    n = op.n
    val[lu.diag] = ab[2 * kd, np.arange(n)]
    a, b = op.inner_a, op.inner_b
    val[lu.ab] = ab[2 * kd + a - b, b]
    val[lu.ba] = ab[2 * kd + b - a, a]
    return val


def mesh_rows(n_theta: int, n_zeta: int, repeats: int) -> list[tuple[str, ...]]:
    b = reference_bearing(n_theta, n_zeta)
    op = b.operator
    Q, Qd, T = orbit(b, 16)
    with solver(False):
        ref = periodic_film(b, OMEGA, T, Q, Qd, "jfo")
    with solver(True):
        new = periodic_film(b, OMEGA, T, Q, Qd, "jfo")
    diff = max(
        np.abs(new.force - ref.force).max() / np.abs(ref.force).max(),
        np.abs(new.dF_dq - ref.dF_dq).max() / np.abs(ref.dF_dq).max(),
    )
    lu = mesh_lu(n_theta, n_zeta)
    chol = lu.chol
    stack = np.empty(chol.stack)
    rng = np.random.default_rng(0)
    rhs1 = rng.normal(size=op.n)
    rhs35 = rng.normal(size=(op.n, 35))
    work, x1 = np.empty(op.n), np.empty(op.n)
    t_lu, t_it, t_tr = [], [], []
    for st in ref.steps[::4]:
        storage = (op.volume / st.dtau * st.alpha[0]) * st.h
        act = st.solved.active
        ab = mixed_band(op, st.coef, act, storage)
        val0 = sparse_values(lu, op, ab)
        tol = PIVOT_TOL * np.abs(val0[lu.diag]).max()

        def sparse_lu(val0=val0, tol=tol):
            val = val0.copy()
            if factorise(val, chol.arrays, chol.nnz, stack, tol):
                raise RuntimeError("sparse LU failed")
            solve1(val, chol.arrays, chol.nnz, rhs1, x1, work)

        def band_lu(ab=ab):
            lub, piv, _ = _GBTRF(ab, op.kd, op.kd)
            _GBTRS(lub, op.kd, op.kd, rhs1, piv)

        def iteration(st=st, act=act, storage=storage):
            with solver(True):
                return solve_mixed(op, st.coef, rhs1, storage, act, 1)

        def band_iteration(st=st, act=act, storage=storage):
            with solver(False):
                return solve_mixed(op, st.coef, rhs1, storage, act, 1)

        s_sp, s_bd = iteration(), band_iteration()

        def transposed(s=s_sp):
            return mixed_solve_again(op, s, rhs35, transpose=True)

        def band_transposed(s=s_bd):
            return mixed_solve_again(op, s, rhs35, transpose=True)

        err = np.abs(transposed() - band_transposed()).max() / np.abs(band_transposed()).max()
        diff = max(diff, err)
        t = interleaved({"s": sparse_lu, "b": band_lu}, 20, repeats)
        t_lu.append((np.median(t["s"]), np.median(t["b"]), ratio(t, "b", "s")))
        t = interleaved({"s": iteration, "b": band_iteration}, 20, repeats)
        t_it.append((np.median(t["s"]), np.median(t["b"]), ratio(t, "b", "s")))
        t = interleaved({"s": transposed, "b": band_transposed}, 10, repeats)
        t_tr.append((np.median(t["s"]), np.median(t["b"]), ratio(t, "b", "s")))

    def film():
        with solver(True):
            return periodic_film(b, OMEGA, T, Q, Qd, "jfo")

    def band_film():
        with solver(False):
            return periodic_film(b, OMEGA, T, Q, Qd, "jfo")

    t = interleaved({"s": film, "b": band_film}, 1, max(3, repeats // 2))
    mesh = f"{n_theta} x {n_zeta}"
    rule = "sparse" if operator_factor(op) is not None else "band"
    rows = []
    for what, tt, unit in (("LU + 1 solve", t_lu, 1e6), ("active-set iteration", t_it, 1e6),
                           ("transposed solve, 35 rhs", t_tr, 1e6)):  # fmt: skip
        s, bd, r = (np.median([v[i] for v in tt]) for i in range(3))
        rows.append((mesh, rule, what, f"{s * unit:.0f} us", f"{bd * unit:.0f} us", f"{r:.2f}"))
    rows.append((mesh, rule, "periodic film with Jacobian", f"{np.median(t['s']) * 1e3:.0f} ms",
                 f"{np.median(t['b']) * 1e3:.0f} ms", f"{ratio(t, 'b', 's'):.2f}"))  # fmt: skip
    print(f"{mesh}: n = {op.n}, kd = {op.kd}, nnz = {chol.nnz}, sparse vs band results "
          f"differ by {diff:.1e} (relative to the largest)", flush=True)  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default="48x12,48x24,96x24")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rows = []
    for spec in args.meshes.split(","):
        nt, nz = (int(v) for v in spec.split("x"))
        rows += mesh_rows(nt, nz, args.repeats)
    print(table(rows, ("mesh", "rule", "operation", "sparse", "band", "band / sparse")))
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
