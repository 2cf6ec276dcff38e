"""Mass-conserving (Jakobsson-Floberg-Olsson) cavitation: the mixed complementarity
problem of one film state, and the steady film.

Homogenized Reynolds equation with the void fraction ``r = 1 - theta_f`` (the part of the
gap not filled by liquid) carried by the Couette flux (:mod:`~texstab.film.reynolds`)::

    d/dtheta(A11 dp/dtheta) + beta d/dzeta(A22 dp/dzeta) = s/2 d((1 - r) B1)/dtheta + ...,
    p >= 0,   r >= 0,   p r = 0,

as the mixed complementarity problem of Giacopini et al. (J. Tribol. 2010): unknowns
``p`` and ``r`` on every interior node, ``H p - f = (D + diag(c)) r + g`` with the
Reynolds operator ``H, f``, the first-order upwind Couette transport of the void
``(D r)_i = B_e r_up(e) - B_w r_up(w)`` (:func:`~texstab.film.reynolds.mixed_band`), and
for a time step (:mod:`~texstab.film.transient`) the implicit void storage ``c`` and the
history ``g``; a steady film has ``c = g = 0``. In a full film (r = 0) the scheme is
exactly the Reynolds one; in a ruptured zone it transports the liquid fraction, so the
discrete mass balance holds on every control volume (the net flow through the edges of a
steady film vanishes to round-off, whereas the Swift-Stieber condition creates mass where
the film reforms).

Solver (:func:`solve_mixed`): active-set iteration on the partition (pressurised nodes
carry ``p``, ruptured nodes carry ``r``), each step one LU (the mixed matrix is not
symmetric, but with ``-r`` as unknown it is a column diagonally dominant M-matrix):
banded, LAPACK ``dgbtrf``, on small meshes, from the crossover on the sparse LU without
pivoting of :mod:`~texstab.film.sparse_lu` (nested dissection; the same solution to
round-off), started from a given partition (the Reynolds one for a steady film, the
previous step's in time).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import get_lapack_funcs

from texstab.film.bearing import FilmBearing
from texstab.film.jfo_kernels import CONVERGED, LU_FAILED, SOLVE_FAILED, mixed_active_set
from texstab.film.reynolds import (
    FaceCoefficients,
    FaceOperator,
    edge_outflow,
    face_flux,
)
from texstab.film.sparse_cholesky import NO_FACTOR
from texstab.film.sparse_lu import mark, operator_factor, solve, stored_factor

_GBTRS = get_lapack_funcs(("gbtrs",), dtype=np.float64)[0]


class MixedSolve(NamedTuple):
    """Solved mixed complementarity problem of one state (band order).

    ``p``, ``r`` (n,) pressure and void fraction (``p r = 0``, both >= 0 when
    converged); ``active`` (n,) pressurised nodes; ``lu``, ``piv`` the LU factors of the
    final mixed matrix (for tangents and adjoints, :func:`mixed_solve_again`): LAPACK's
    band and pivots (0-based), or, where the mesh takes the sparse LU
    (:func:`~texstab.film.sparse_lu.mixed_factor`), ``lu`` the same buffer holding the
    sparse factors at the start of its C-order transpose and ``piv`` their mark
    (:func:`~texstab.film.sparse_lu.mark`, less 1);
    ``iterations`` linear solves; ``converged``; ``message``.
    """

    p: NDArray[np.float64]
    r: NDArray[np.float64]
    active: NDArray[np.bool_]
    lu: NDArray[np.float64]
    piv: NDArray[np.int32]
    iterations: int
    converged: bool
    message: str


def solve_mixed(
    op: FaceOperator,
    coef: FaceCoefficients,
    rhs: NDArray[np.float64],
    storage: NDArray[np.float64] | float,
    active: NDArray[np.bool_],
    max_iter: int,
    factors: tuple[NDArray[np.float64], NDArray[np.int32]] | None = None,
    factored: bool = False,
) -> MixedSolve:
    """Mixed complementarity problem ``H p - (D + diag(storage)) r = rhs`` of one state
    (``coef`` with S = 1), ``rhs`` (n,), from the starting partition ``active`` (n,).
    ``factors``: buffers ``(n, 3 kd + 1)`` float and ``(n,)`` int32 to hold the LU
    factors and LAPACK's (1-based) pivots (e.g. rows of a period's stacks, for
    :func:`~texstab.film.jfo_kernels.linear_period`); allocated when not given.
    ``factored``: they already hold the factors of this state's matrix with the
    partition ``active`` (the first solve reuses them). The linear solver is the band
    LU or the sparse one by the mesh rule (:func:`~texstab.film.sparse_lu.mixed_factor`),
    recorded in the pivots (:func:`~texstab.film.sparse_lu.mark`).

    Never raises on non-convergence: check ``converged`` (a void fraction above 1, i.e. a
    negative liquid content, is reported as not converged).
    """
    nt = op.n_tf
    b0 = coef.b[0]
    b_abs = np.abs(b0)
    sign = coef.sign
    d_self = b_abs.take(op.east if sign > 0 else op.west)
    diag_r = np.broadcast_to(-(d_self + storage), (op.n)).astype(float)
    if factors is None:
        factors = (np.empty((op.n, 3 * op.kd + 1)), np.empty(op.n, dtype=np.int32))
    ab, piv_1 = factors
    sparse = operator_factor(op)
    idx = (op.gb_diag, op.gb_ab, op.gb_ba) if sparse is None else sparse.indices
    x, act, it, status, info = mixed_active_set(
        op.kd,
        idx[0],
        idx[1],
        idx[2],
        idx[2][:nt] if sign > 0 else idx[1][:nt],
        op.upstream(sign),
        coef.diag[0],
        diag_r,
        coef.t[0][op.inner],
        op.face_a[op.inner],
        op.face_b[op.inner],
        b_abs,
        np.ascontiguousarray(rhs, dtype=float),
        np.array(active, dtype=bool),
        max_iter,
        ab,
        piv_1,
        factored,
        NO_FACTOR if sparse is None else sparse.chol.arrays,
    )
    if sparse is not None:
        mark(piv_1, sparse)
    lu = ab.T  # LAPACK's (3 kd + 1, n) Fortran layout
    piv = piv_1 - 1  # scipy's wrappers take 0-based pivots
    converged = status == CONVERGED
    if status in (LU_FAILED, SOLVE_FAILED) or it == 0:  # no solve to report
        x = np.zeros(op.n)
    p = np.where(act, x, 0.0)
    r = np.where(act, 0.0, x)
    if status == CONVERGED:
        message = f"converged in {it} solve(s)"
    elif status == LU_FAILED and sparse is not None:
        message = f"JFO sparse LU failed (a pivot below the tolerance, factor row {info - 1})"
    elif status == LU_FAILED:
        message = f"JFO banded LU failed (dgbtrf info={info})"
    elif status == SOLVE_FAILED:
        message = f"JFO banded solve failed (dgbtrs info={info})"
    else:
        message = f"JFO active set not converged after {max_iter} solves"
    if converged and (r > 1.0 + 1e-9).any():
        converged = False
        message = f"negative liquid fraction (max void {float(r.max()):.3g}); {message}"
    p, r = np.maximum(p, 0.0), np.clip(r, 0.0, None)
    return MixedSolve(p, r, act, lu, piv, it, converged, message)


def mixed_solve_again(
    op: FaceOperator, solved: MixedSolve, rhs: NDArray[np.float64], transpose: bool = False
) -> NDArray[np.float64]:
    """Solve with the final mixed matrix of ``solved`` (or its transpose) for ``rhs``
    (n,) or (n, k): the unknowns are ``p`` on the pressurised nodes, ``r`` elsewhere."""
    sparse = stored_factor(solved.piv[:3] + 1)
    if sparse is not None:
        b = np.asarray(rhs, dtype=float)
        vec = b.ndim == 1
        x = solve(solved.lu.T.reshape(-1), sparse.chol.arrays, sparse.chol.nnz,
                  b[:, None] if vec else b, transpose)  # fmt: skip
        return x[:, 0] if vec else x
    x, info = _GBTRS(solved.lu, op.kd, op.kd, rhs, solved.piv, trans=1 if transpose else 0)
    if info != 0:
        raise np.linalg.LinAlgError(f"banded solve failed (dgbtrs info={info})")
    return x


@dataclass(frozen=True, eq=False)
class JfoSolution:
    """Steady mass-conserving film.

    ``pressure`` (n_zeta+1, n_theta) in units of P (edges hold p_a); ``saturation``
    (n_zeta-1, n_theta) liquid fraction of the interior nodes (1 where pressurised);
    ``active`` pressurised interior nodes; ``force`` (4,) generalised force (N, N, N m,
    N m); ``edge_outflow`` net dimensionless flux out through both edges (0 for a
    mass-conserving steady film); ``iterations``, ``converged``, ``message``.
    """

    pressure: NDArray[np.float64]
    saturation: NDArray[np.float64]
    active: NDArray[np.bool_]
    force: NDArray[np.float64]
    edge_outflow: float
    iterations: int
    converged: bool
    message: str


def solve_jfo(
    bearing: FilmBearing,
    q: ArrayLike,
    omega: float,
    active: NDArray[np.bool_] | None = None,
    max_iter: int = 100,
) -> JfoSolution:
    """Steady JFO film at journal state ``q`` (4,), speed ``omega`` (rad/s).

    ``active`` (n_zeta-1, n_theta) initial pressurised set (default: that of the
    Reynolds solution). Raises :class:`FilmContactError` on contact.
    """
    om = float(omega)
    if not (np.isfinite(om) and om != 0.0):
        raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
    mesh, op = bearing.mesh, bearing.operator
    e = bearing.eccentricity_state(q)
    bearing.check_contact(e[None])
    coef = bearing.coefficients(e[None], np.zeros((1, 4)), om, derivatives=False)
    if active is None:
        active = bearing.solve(q, np.zeros(4), om).active
    act = mesh.to_vector(np.asarray(active, dtype=bool))
    sol = solve_mixed(op, coef, coef.rhs[0], 0.0, act, max_iter)
    pressure = np.empty((mesh.n_zeta + 1, mesh.n_theta))
    pressure[0] = pressure[-1] = coef.p_a
    pressure[1:-1] = mesh.to_grid(sol.p)
    force = bearing.force_from_pressure(pressure, om)
    outflow = float(edge_outflow(op, face_flux(op, coef, sol.p[None])).sum())
    return JfoSolution(
        pressure,
        1.0 - mesh.to_grid(sol.r),
        mesh.to_grid(sol.active),
        force,
        outflow,
        sol.iterations,
        sol.converged,
        sol.message,
    )


def reynolds_mass_defect(bearing: FilmBearing, q: ArrayLike, omega: float) -> float:
    """Net dimensionless edge outflow of the Swift-Stieber solution (the mass it creates)."""
    om = float(omega)
    op = bearing.operator
    e = bearing.eccentricity_state(q)
    coef = bearing.coefficients(e[None], np.zeros((1, 4)), om, derivatives=False)
    sol = bearing.solve(q, np.zeros(4), om)
    p = bearing.mesh.to_vector(sol.pressure[1:-1])
    return float(edge_outflow(op, face_flux(op, coef, p[None])).sum())
