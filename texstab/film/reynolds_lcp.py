"""Reynolds (Swift-Stieber) cavitation of ``S`` journal states at once: the hot path of
every dynamic computation (one state per time step of ``simulate``, ``Nt`` states per
harmonic-balance residual), on the operator of :mod:`~texstab.film.reynolds`.

* the restricted matrix of the primal-dual active-set LCP (:mod:`~texstab.film.lcp`)
  zeroes the couplings of cavitated nodes and puts 1 on their diagonal, stored directly
  in LAPACK lower band layout (``(n, kd+1)`` C order, i.e. Fortran ``(kd+1, n)``) and
  factorised in place by LAPACK ``dpbtrf`` (the fastest direct method on the film meshes
  up to 96 x 24: docs/performance.md) once per state: the later iterations, whose sets
  differ from the factorised one by a few nodes, are solved exactly on that factor by a
  capacitance (bordered-system) correction, and a fresh factorisation is made only when
  the sets have drifted by more than :func:`capacitance_columns` nodes;
* forces are the pressure integrals ``G p``; the exact Jacobians come from four adjoint
  solves with the same factor and correction: ``lam = H_AA^-1 G_A^T`` and
  ``dF/de_k = lam^T dr/de_k`` with ``dr/dh0_f = dq_f/dh0 (lam_a - lam_b)``
  (:func:`~texstab.film.reynolds.flux_sensitivity`) summed against ``dh0_f/de_k``,
  computed in the same pass over the state as its LCP.

The hot path runs in the compiled kernels of :mod:`~texstab.film.kernels`, state after
state; ``reference_solve_states`` and ``reference_jacobians`` are the same computation
in whole-array numpy (a factorisation per iteration), kept as the kernels' test oracle
and the benchmarks' baseline.

Shapes: ``S`` states, ``n`` interior unknowns in band order. Everything is dimensionless.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import get_lapack_funcs

from texstab.film import kernels
from texstab.film.lcp import active_set_lcp
from texstab.film.reynolds import FaceCoefficients, FaceOperator, flux_sensitivity, residual
from texstab.film.sparse_cholesky import NO_FACTOR, SparseCholesky

_PBSV, _PBTRS = get_lapack_funcs(("pbsv", "pbtrs"), dtype=np.float64)


class FilmStates(NamedTuple):
    """Solved LCPs of ``S`` states (band order)."""

    p: NDArray[np.float64]  # (S, n) interior pressure, >= 0
    active: NDArray[np.bool_]  # (S, n) pressurised nodes
    iterations: NDArray[np.intp]  # (S,) linear systems solved (LCP iterations)
    converged: NDArray[np.bool_]  # (S,)
    violation: NDArray[np.float64]  # (S,) complementarity violation / max p (unconverged)
    factors: NDArray[np.float64] | None  # (S, n, kd+1) factors of the final H_AA (reference)
    coef: FaceCoefficients
    factorisations: NDArray[np.intp]  # (S,) Cholesky factorisations
    d_de: NDArray[np.float64] | None = None  # (S, 4, 4) d int / de (compiled path)
    d_dedot: NDArray[np.float64] | None = None  # (S, 4, 4) d int / dedot


#: Default :attr:`ChainStarts.keep`: on the Newton residuals of the reference rotor's
#: operating point (48 x 12 and 96 x 24 alike) a cached start of residual up to 0.017 was
#: the closer one (1.0-1.25 LCP systems per state against 1.1-1.4 predicted), one of 0.29
#: or more the farther (2.1-3.7 against 1.1-1.4).
KEEP_WARM = 0.07


class ChainStarts(NamedTuple):
    """Starting sets of :func:`solve_states` predicted state by state (S states, n nodes).

    Every state after the first starts from the solved state before it, rotated with the
    journal (node ``j`` of state ``s - 1`` is at band position
    ``positions[offsets[j] + step[s]]`` of state ``s``: ``step`` (S,) the change of the
    journal's angle in grid columns, ``positions`` the band positions of the grid twice
    around in theta, flat, ``offsets`` (n,) the place of every band position in it), by
    one stale-factor step (:func:`texstab.film.kernels._chain_start`): the rotated
    pressure corrected by the factor of the state before applied to the new state's
    residual, then the active-set test. Where ``warm[s]`` the state's own start
    (``active[s]`` with its ``pressure[s]``, e.g. the previous Newton iterate's) is kept
    if the residual of that pressure, ``n max |f - H p| / H_ii`` on its set, is at most
    ``keep`` times ``max p`` (``pressure`` None: kept wherever ``warm[s]``; the factor
    ``n`` makes it about mesh-independent: the residual of a smooth pressure error
    shrinks like the square of the grid spacing).

    ``keep`` (default :data:`KEEP_WARM`): above it the predicted start is the closer one
    in the Newton iterations of an operating point (docs/performance.md).
    """

    step: NDArray[np.intp]  # (S,) in [0, n_theta)
    positions: NDArray[np.intp]  # (2 n,)
    offsets: NDArray[np.intp]  # (n,)
    warm: NDArray[np.bool_]  # (S,)
    pressure: NDArray[np.float64] | None = None  # (S, n) pressures of the own starts
    keep: float = KEEP_WARM

    def rotation(self, s: int) -> NDArray[np.intp]:
        """Band position (n,) in state ``s`` of every node of state ``s - 1``."""
        return self.positions[self.offsets + self.step[s]]


def capacitance_columns(kd: int, factor: SparseCholesky | None = None) -> int:
    """Most nodes by which the active set may differ from the factorised one before
    :func:`solve_states` factorises afresh, for half bandwidth ``kd`` (band Cholesky) or
    the sparse ``factor``: each such node costs one forward solve on the factor and its
    Gram products, against one factorisation. Band: ``max(8, kd // 4)``, the fastest of
    the tried rules for whole operating points on the 48 x 12 to 192 x 48 meshes
    (docs/performance.md), i.e. half the ratio of a factorisation's flops to a forward
    solve's. Sparse: a column is cheap (its forward solve, Gram products and corrections
    run over its elimination-tree path only, stored in the factor ordering), so the dense
    ``k x k`` capacitance LU of every LCP iteration bounds them: ``k^3 / 3`` flops at most
    1/200 of a factorisation's, ``max(8, round((3 flops / 200)^(1/3)))`` (31 at 96 x 24,
    62 at 192 x 48; a whole operating point at 192 x 48 took 2.65 s of CPU with 29
    columns, 2.28 s with 64, 2.38 s with 128 and 2.45 s with 256, which halved the
    factorisations but spent more in the LU)."""
    if factor is not None:
        return max(8, round((3 * factor.flops / 200) ** (1 / 3)))
    return max(8, kd // 4)


def solve_states(
    op: FaceOperator,
    coef: FaceCoefficients,
    active: NDArray[np.bool_],
    tol: float,
    max_iter: int,
    columns: int | None = None,
    factor: SparseCholesky | None = None,
    chain: ChainStarts | None = None,
) -> FilmStates:
    """Reynolds LCP of every state from the starting sets ``active`` (S, n), and with
    ``derivatives=True`` coefficients the exact Jacobians of its forces (:func:`jacobians`).
    With ``chain`` the states after the first start from the prediction of the state
    before them (:class:`ChainStarts`); the solutions are the same.

    Each state runs the primal-dual active-set iteration of
    :func:`~texstab.film.lcp.active_set_lcp` on its restricted band matrix, factorised
    once for the starting set and corrected for the later sets by capacitance updates
    while they differ from it by at most ``columns`` nodes (default
    :func:`capacitance_columns`; 0 factorises every set) (compiled:
    :func:`texstab.film.kernels.solve_lcp`; reference: :func:`reference_solve_states`).
    The factorisation is LAPACK's band Cholesky, or with ``factor`` (the analysis of
    :func:`texstab.film.sparse_cholesky.film_factor` for this operator) the sparse
    nested-dissection Cholesky. Never raises on non-convergence: check ``converged``.
    """
    if max_iter < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")
    if columns is None:
        columns = capacitance_columns(op.kd, factor)
    elif columns < 0:
        raise ValueError(f"columns must be >= 0, got {columns}")
    act = np.array(active, dtype=np.bool_, order="C", copy=True)
    deriv = coef.dt is not None and coef.db is not None
    empty = np.empty((0, 0))
    n_s, n = act.shape
    if chain is None:
        none = np.empty(0, dtype=np.intp)
        chain = ChainStarts(none, none, none, np.ones(n_s, dtype=np.bool_))
    elif (
        chain.step.shape != (n_s,) or chain.warm.shape != (n_s,)
        or chain.offsets.shape != (n,) or chain.positions.shape != (2 * n,)
        or (chain.pressure is not None and chain.pressure.shape != (n_s, n))
    ):  # fmt: skip
        raise ValueError(f"chain starts do not match {n_s} states of {n} nodes")
    # C order always: one compiled signature (a gather such as p[:, perm] is F order)
    p_prev = np.empty((0, n)) if chain.pressure is None else np.ascontiguousarray(chain.pressure)
    p, its, nfac, conv, viol, ds, dr, info = kernels.solve_lcp(
        coef.t, coef.diag, coef.rhs, act, float(tol), int(max_iter), op.kd,
        int(columns), op.forces, deriv,
        coef.dt if deriv else empty, coef.db if deriv else empty, coef.p_a,
        op.face_a, op.face_b, op.n_tf, op.dh_face, op.rate,
        op.inner, op.inner_a, op.inner_b, op.band_idx, op.node_faces, op.node_nbrs,
        NO_FACTOR if factor is None else factor.arrays,
        chain.step, chain.positions, chain.offsets, p_prev, chain.warm, float(chain.keep),
    )  # fmt: skip
    if info.any():
        code = int(info[info != 0][0])
        if code < 0:
            raise np.linalg.LinAlgError("singular capacitance matrix of an active-set update")
        if factor is None:
            raise np.linalg.LinAlgError(
                f"banded Cholesky failed (leading minor {code} not positive)"
            )
        raise np.linalg.LinAlgError(f"sparse Cholesky failed (pivot {code} not positive)")
    return FilmStates(p, act, its, conv, viol, None, coef, nfac,
                      ds if deriv else None, dr if deriv else None)  # fmt: skip


def jacobians(op: FaceOperator, states: FilmStates) -> tuple[NDArray, NDArray]:
    """Derivatives of the pressure integrals (:func:`forces`) w.r.t. ``e`` and ``edot``,
    each (S, 4, 4), exact for the discrete problem with the converged active sets held
    fixed: ``d int/de = -lam^T dr/de`` with ``lam = H_AA^-1 G_A^T``. The compiled
    :func:`solve_states` computes them with the solve (requires ``derivatives=True``
    coefficients and converged states; reference: :func:`reference_jacobians`)."""
    if states.d_de is None or states.d_dedot is None:
        raise ValueError("jacobians need coefficients assembled with derivatives=True")
    if not states.converged.all():
        raise ValueError("jacobians need converged states")
    return states.d_de.copy(), states.d_dedot.copy()


def reference_solve_states(
    op: FaceOperator,
    coef: FaceCoefficients,
    active: NDArray[np.bool_],
    tol: float,
    max_iter: int,
) -> FilmStates:
    """:func:`solve_states` in whole-array numpy, all states in lock step on the generic
    :func:`~texstab.film.lcp.active_set_lcp` with LAPACK ``dpbsv``: the reference the
    compiled kernel is tested against, and today's code path of the benchmarks."""
    s, n = coef.diag.shape
    ab = np.empty((s, n, op.kd + 1))
    inner = op.inner
    a_in, b_in = op.face_a[inner], op.face_b[inner]
    t_inner = coef.t.take(inner, axis=1)
    np.negative(t_inner, out=t_inner)

    def solve(rows: NDArray[np.intp], act: NDArray[np.bool_]) -> NDArray[np.float64]:
        full = rows.size == s
        keep = act.take(a_in, axis=1)
        keep &= act.take(b_in, axis=1)
        off = (t_inner if full else t_inner[rows]) * keep
        dg = np.where(act, coef.diag if full else coef.diag[rows], 1.0)
        x = np.where(act, coef.rhs if full else coef.rhs[rows], 0.0)
        for k, r in enumerate(rows):
            band = ab[r]
            flat = band.reshape(-1)
            flat.fill(0.0)
            flat.put(op.diag_idx, dg[k])
            flat.put(op.band_idx, off[k])
            _, _, info = _PBSV(band.T, x[k], lower=1, overwrite_ab=1, overwrite_b=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"banded Cholesky failed (dpbsv info={info})")
        return x

    def slack(rows: NDArray[np.intp], p: NDArray[np.float64]) -> NDArray[np.float64]:
        return residual(op, coef, p, rows)

    res = active_set_lcp(solve, slack, coef.diag, active, max_iter=max_iter, tol=tol)
    return FilmStates(
        res.p, res.active, res.iterations, res.converged, res.violation, ab, coef, res.iterations
    )


def forces(op: FaceOperator, states: FilmStates) -> NDArray[np.float64]:
    """Pressure integrals ``(int p cos, int p sin, int p zeta cos, int p zeta sin)``
    over ``dtheta dzeta``, shape (S, 4)."""
    f = states.p @ op.forces.T
    f += states.coef.p_a * op.forces_edge
    return f


def reference_jacobians(op: FaceOperator, states: FilmStates) -> tuple[NDArray, NDArray]:
    """:func:`jacobians` in whole-array numpy with LAPACK ``dpbtrs`` (the reference of the
    compiled kernel, today's code path of the benchmarks)."""
    coef = states.coef
    if coef.dt is None or coef.db is None:
        raise ValueError("jacobians need coefficients assembled with derivatives=True")
    s, n = states.p.shape
    lam = np.zeros((s, 4, n + 1))
    rhs_all = op.forces * states.active[:, None, :]  # (S, 4, n): G restricted to A
    for k in range(s):
        x, info = _PBTRS(states.factors[k].T, rhs_all[k].T, lower=1, overwrite_b=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"banded solve failed (dpbtrs info={info})")
        lam[k, :, :n] = x.T
    weight = flux_sensitivity(op, coef, states.p)
    dlam = lam.take(op.face_a, axis=2)  # (S, 4, F)
    dlam -= lam.take(op.face_b, axis=2)
    dlam *= weight[:, None, :]
    ds = dlam @ op.dh_face.T
    dr = lam[:, :, :n] @ op.rate.T
    np.negative(ds, out=ds)
    np.negative(dr, out=dr)
    return ds, dr
