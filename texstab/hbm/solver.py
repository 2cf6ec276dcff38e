"""Harmonic balance residual and its Newton solver.

Unknowns: the harmonics ``X_r`` (2Nh+1, nr) of the retained DOFs — the nonlinear
DOFs when the linear ones are condensed (default), all DOFs otherwise —
flattened harmonic-major (``X_r.ravel()``, index ``h * nr + a``). Residual::

    R(X_r) = S X_r - G - P^T F_nl(P X_r)        shape (2Nh+1, nr)

with ``S`` the (condensed) dynamic stiffness in the real sine-cosine layout, ``G``
the (condensed) excitation, ``P`` the selection of the nonlinear DOFs among the
retained ones and ``F_nl`` the force harmonics by AFT. ``dR/dX`` is exact
(AFT Jacobian) and ``dR/dw`` (at fixed matrices and force harmonics) is returned
for continuation.

Scaling: each residual row is divided by the infinity norm of the same row of
the Jacobian at the initial guess, so the scaled residual ``s * R`` has the units
of the unknowns (a displacement error). Convergence:
``||s R||_2 <= tol * max(||X_r||_2, ||s G||_2) + atol``; ``residual_norms``
records ``||s R||_2 / max(||X_r||_2, ||s G||_2)``.  A non-finite norm (overflow of
absurd magnitudes, NaN forces) is never a convergence: at the initial guess the
result is ``converged=False`` with the reason (and no norm recorded), at a trial
point the step is rejected.

Globalisation: Newton direction, then backtracking line search on ``||s R||_2``
(Armijo sufficient decrease with ``c = 1e-4``, safeguarded quadratic
interpolation of the step in ``[0.1, 0.5]`` of the previous one, down to
``min_step``). A trial point where the force cannot be evaluated
(:class:`ForceEvaluationError`) is treated as a rejected step, so the search
retreats from e.g. film contact; at the initial point or after the line search
fails, the result is returned with ``converged=False`` and the reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from texstab._exports import deprecated_attributes
from texstab.hbm.aft import aft
from texstab.hbm.condensation import CondensedSystem, complex_to_real_blocks, condense
from texstab.hbm.fourier import FourierBasis, from_complex
from texstab.hbm.nonlinear import ForceEvaluationError, NonlinearForce
from texstab.hbm.system import Excitation, LinearSystem


@dataclass(frozen=True, eq=False)
class HBMProblem:
    """Everything fixed at one operating point: condensed linear part, basis, force.

    Attributes
    ----------
    condensed : CondensedSystem
        Linear part on the retained DOFs.
    basis : FourierBasis
        ``Nh`` harmonics, ``Nt`` samples.
    nonlinear : NonlinearForce
        Acting on ``nl_dofs``.
    nl_dofs : ndarray of int, shape (n_nl,)
        Nonlinear DOFs in the full model.
    nl_positions : ndarray of int, shape (n_nl,)
        Their positions among the retained DOFs.
    w : float
        Base angular frequency [rad/s].
    linear_matrix, linear_matrix_dw : ndarray, shape ((2Nh+1) nr, (2Nh+1) nr)
        Real ``S`` and ``dS/dw``.
    excitation, excitation_dw : ndarray, shape (2Nh+1, nr)
        Real ``G`` and ``dG/dw``.
    """

    condensed: CondensedSystem
    basis: FourierBasis
    nonlinear: NonlinearForce
    nl_dofs: np.ndarray
    nl_positions: np.ndarray
    w: float
    linear_matrix: np.ndarray
    linear_matrix_dw: np.ndarray
    excitation: np.ndarray
    excitation_dw: np.ndarray

    @property
    def n_unknowns(self) -> int:
        """``(2Nh+1) nr``."""
        return self.excitation.size

    @property
    def shape(self) -> tuple[int, int]:
        """Shape ``(2Nh+1, nr)`` of the unknown harmonics."""
        return self.excitation.shape

    def flat_nl_index(self) -> np.ndarray:
        """Positions of the nonlinear unknowns in the flattened vector, ``((2Nh+1) n_nl,)``."""
        h, nr = self.shape
        return (np.arange(h)[:, None] * nr + self.nl_positions[None, :]).ravel()


def build_problem(
    system: LinearSystem,
    excitation: Excitation,
    nonlinear: NonlinearForce,
    w: float,
    n_harmonics: int,
    n_samples: int,
    *,
    nl_dofs: np.ndarray | None = None,
    condense_linear: bool = True,
) -> HBMProblem:
    """Prepare the residual at one operating point.

    Parameters
    ----------
    system, excitation : LinearSystem, Excitation
        ``N`` DOFs.
    nonlinear : NonlinearForce
        ``nonlinear.n_dofs == len(nl_dofs)``.
    w : float
        Base angular frequency [rad/s] (``Omega``, or ``Omega/2`` for period doubling).
    n_harmonics, n_samples : int
        ``Nh`` and ``Nt >= 2Nh+1`` (recommended ``>= 4 Nh``).
    nl_dofs : array of int, optional
        Nonlinear DOFs; default all DOFs (requires ``nonlinear.n_dofs == N``).
    condense_linear : bool
        Condense the linear DOFs (unknowns: nonlinear DOFs only) or keep all DOFs.
    """
    if not (np.isfinite(w) and w > 0.0):
        raise ValueError(f"base frequency w must be positive and finite, got {w}")
    n = system.n_dofs
    nl = np.arange(n) if nl_dofs is None else np.asarray(nl_dofs, dtype=int).ravel()
    if nonlinear.n_dofs != nl.size:
        raise ValueError(f"nonlinear force has {nonlinear.n_dofs} DOFs, nl_dofs {nl.size}")
    retained = nl if condense_linear else np.arange(n)
    cond = condense(system, excitation, retained, w, n_harmonics)
    positions = np.searchsorted(retained, nl) if not condense_linear else np.arange(nl.size)
    return HBMProblem(
        condensed=cond,
        basis=FourierBasis(n_harmonics, n_samples),
        nonlinear=nonlinear,
        nl_dofs=nl,
        nl_positions=positions,
        w=float(w),
        linear_matrix=cond.linear_matrix(),
        linear_matrix_dw=cond.linear_matrix_dw(),
        excitation=cond.real_excitation(),
        excitation_dw=cond.real_excitation_dw(),
    )


@dataclass(frozen=True, eq=False)
class Residual:
    """Residual of the harmonic balance and its derivatives.

    Attributes
    ----------
    value : ndarray, shape (2Nh+1, nr)
        ``R`` [N].
    jacobian : ndarray, shape ((2Nh+1) nr, (2Nh+1) nr)
        ``dR.ravel()/dX.ravel()`` [N/m].
    d_dw : ndarray, shape (2Nh+1, nr), or None
        ``dR/dw`` at fixed harmonics, matrices and excitation [N s/rad]; ``None``
        when the nonlinear force cannot give it (a force with memory, see
        :mod:`texstab.hbm.memory`).
    force : ndarray, shape (2Nh+1, n_nl)
        Nonlinear force harmonics [N].
    """

    value: np.ndarray
    jacobian: np.ndarray
    d_dw: np.ndarray | None
    force: np.ndarray


def residual(harmonics: np.ndarray, problem: HBMProblem) -> Residual:
    """Evaluate ``R``, ``dR/dX`` and ``dR/dw`` at the retained harmonics.

    Parameters
    ----------
    harmonics : ndarray, shape (2Nh+1, nr) or ((2Nh+1) nr,)
        Retained unknowns (harmonic-major when flat).
    problem : HBMProblem

    Raises
    ------
    ForceEvaluationError
        If the nonlinear force cannot be evaluated there.
    """
    x = np.asarray(harmonics, dtype=float).reshape(problem.shape)
    pos = problem.nl_positions
    res_aft = aft(problem.basis, x[:, pos], problem.w, problem.nonlinear)
    value = (problem.linear_matrix @ x.ravel()).reshape(problem.shape) - problem.excitation
    value[:, pos] -= res_aft.force
    jac = problem.linear_matrix.copy()
    idx = problem.flat_nl_index()
    jac[np.ix_(idx, idx)] -= res_aft.jacobian
    d_dw = None
    if res_aft.d_force_dw is not None:
        d_dw = (problem.linear_matrix_dw @ x.ravel()).reshape(problem.shape)
        d_dw -= problem.excitation_dw
        d_dw[:, pos] -= res_aft.d_force_dw
    return Residual(value=value, jacobian=jac, d_dw=d_dw, force=res_aft.force)


def linear_parameter_derivative(
    harmonics: np.ndarray,
    problem: HBMProblem,
    d_system: LinearSystem,
    d_excitation: Excitation | None = None,
) -> np.ndarray:
    """``dR/dp`` of the linear part, ``dS/dp X - dG/dp``, at fixed ``w`` and harmonics.

    For a continuation in a parameter ``p`` on which the matrices and the
    excitation depend (speed: gyroscopic, circulatory, unbalance). Add
    ``dR/dw dw/dp`` (``Residual.d_dw``) if the base frequency follows ``p`` and
    ``-P^T dF_nl/dp`` if the nonlinear force depends on ``p``.

    Parameters
    ----------
    harmonics : ndarray, shape (2Nh+1, nr) or flat
        Retained unknowns.
    problem : HBMProblem
    d_system : LinearSystem
        ``dM/dp, dC/dp, dK/dp`` (N, N).
    d_excitation : Excitation, optional
        ``d f_ext/dp``.

    Returns
    -------
    ndarray, shape (2Nh+1, nr)
    """
    x = np.asarray(harmonics, dtype=float).reshape(problem.shape)
    d_stiff, d_exc = problem.condensed.parameter_derivative(d_system, d_excitation)
    d_lin = complex_to_real_blocks(d_stiff) @ x.ravel()
    return d_lin.reshape(problem.shape) - from_complex(d_exc)


@deprecated_attributes
@dataclass(frozen=True, eq=False)
class HBMResult:
    """Outcome of :func:`solve_hbm` (scipy-style: check ``success``, read ``message``).

    The field names are the result vocabulary of ``docs/results.md``; the old names
    ``converged``, ``iterations``, ``n_force_evaluations``, ``time_total`` and
    ``time_force`` are deprecated read-only aliases.

    Attributes
    ----------
    harmonics : ndarray, shape (2Nh+1, N)
        Harmonics of all DOFs [m], layout ``[X0, Xc1, Xs1, ...]``.
    harmonics_nl : ndarray, shape (2Nh+1, n_nl)
        Harmonics of the nonlinear DOFs.
    nl_dofs : ndarray of int, shape (n_nl,)
    w : float
        Base angular frequency [rad/s].
    n_harmonics, n_samples : int
    success : bool
        The Newton iteration converged.
    message : str
        Why the iteration stopped.
    nit : int
        Newton iterations done.
    residual_norms : ndarray, shape (nit + 1,)
        Relative scaled residual norm at each iterate (see module docstring).
    jacobian : ndarray or None, shape ((2Nh+1) nr, (2Nh+1) nr)
        ``dR/dX`` of the retained residual at the returned harmonics
        (``None`` if the force could never be evaluated).
    d_residual_dw : ndarray or None, shape (2Nh+1, nr)
        ``dR/dw`` at the returned harmonics.
    retained_dofs : ndarray of int, shape (nr,)
        DOFs that were unknowns (nonlinear DOFs if condensed, else all).
    nfev : int
        Calls of ``nonlinear.evaluate`` (each with ``Nt`` states).
    wall_s, force_wall_s : float
        Wall time of the solve and of the AFT evaluations [s].
    """

    harmonics: np.ndarray
    harmonics_nl: np.ndarray
    nl_dofs: np.ndarray
    w: float
    n_harmonics: int
    n_samples: int
    success: bool
    message: str
    nit: int
    residual_norms: np.ndarray
    jacobian: np.ndarray | None
    d_residual_dw: np.ndarray | None
    retained_dofs: np.ndarray
    nfev: int
    wall_s: float
    force_wall_s: float


def _initial_guess(problem: HBMProblem, x0: np.ndarray | None) -> np.ndarray:
    shape = problem.shape
    h, nr = shape
    if x0 is None:
        try:
            sol = np.linalg.solve(problem.linear_matrix, problem.excitation.ravel())
        except np.linalg.LinAlgError:
            return np.zeros(shape)
        return sol.reshape(shape) if np.all(np.isfinite(sol)) else np.zeros(shape)
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    if x0.ndim != 2 or x0.shape[0] % 2 != 1:
        raise ValueError("x0 must have shape (2Nh'+1, N), (2Nh'+1, nr) or (2Nh'+1, n_nl)")
    if x0.shape[1] == problem.condensed.n_dofs:
        x0 = x0[:, problem.condensed.retained]
    elif x0.shape[1] == problem.nl_dofs.size and nr != problem.nl_dofs.size:
        raise ValueError("x0 given on the nonlinear DOFs only: pass all DOFs when not condensing")
    elif x0.shape[1] != nr:
        raise ValueError(f"x0 has {x0.shape[1]} columns, expected {problem.condensed.n_dofs}")
    out = np.zeros(shape)
    m = min(h, x0.shape[0])
    out[:m] = x0[:m]
    if not np.all(np.isfinite(out)):
        raise ValueError("x0 contains non-finite values")
    return out


def solve_hbm(
    system: LinearSystem,
    excitation: Excitation,
    nonlinear: NonlinearForce,
    w: float,
    n_harmonics: int,
    n_samples: int,
    x0: np.ndarray | None = None,
    *,
    nl_dofs: np.ndarray | None = None,
    tol: float = 1e-10,
    atol: float = 0.0,
    max_iter: int = 50,
    min_step: float = 1.0 / 1024.0,
    condense_linear: bool = True,
) -> HBMResult:
    """Periodic response by harmonic balance (Newton + line search, exact Jacobian).

    Parameters
    ----------
    system : LinearSystem
        ``M, C, K`` (N, N) at the current speed.
    excitation : Excitation
        Harmonics of ``f_ext`` on the base frequency ``w``.
    nonlinear : NonlinearForce
        Acting on ``nl_dofs``.
    w : float
        Base angular frequency [rad/s].
    n_harmonics : int
        ``Nh``.
    n_samples : int
        ``Nt >= 2Nh+1`` AFT samples per period (recommended ``>= 4 Nh``).
    x0 : ndarray, shape (2Nh'+1, N) or (2Nh'+1, n_nl), optional
        Initial harmonics (all DOFs, or nonlinear DOFs when condensing); any number
        of harmonics (zero padded / truncated). Default: the linear response.
    nl_dofs : array of int, optional
        Nonlinear DOFs (default: all).
    tol : float
        Relative tolerance on the scaled residual.
    atol : float
        Absolute floor on the scaled residual [m].
    max_iter : int
        Maximum Newton iterations.
    min_step : float
        Smallest line-search step before giving up.
    condense_linear : bool
        Solve on the nonlinear DOFs after exact condensation (default) or on all DOFs.

    Returns
    -------
    HBMResult
        Never raises on non-convergence or force evaluation failure.

    Raises
    ------
    ValueError, SingularDynamicStiffnessError
        On invalid input (shapes, ``Nt < 2Nh+1``, singular condensed part).
    """
    t_start = time.perf_counter()
    problem = build_problem(
        system,
        excitation,
        nonlinear,
        w,
        n_harmonics,
        n_samples,
        nl_dofs=nl_dofs,
        condense_linear=condense_linear,
    )
    x = _initial_guess(problem, x0)
    counters = {"n": 0, "t": 0.0}

    def evaluate(xk: np.ndarray) -> Residual:
        counters["n"] += 1
        t0 = time.perf_counter()
        try:
            return residual(xk, problem)
        finally:
            counters["t"] += time.perf_counter() - t0

    def finish(
        xk: np.ndarray, ok: bool, msg: str, it: int, norms: list[float], res: Residual | None
    ) -> HBMResult:
        full = problem.condensed.recover(xk)
        return HBMResult(
            harmonics=full,
            harmonics_nl=full[:, problem.nl_dofs],
            nl_dofs=problem.nl_dofs,
            w=problem.w,
            n_harmonics=n_harmonics,
            n_samples=n_samples,
            success=ok,
            message=msg,
            nit=it,
            residual_norms=np.asarray(norms),
            jacobian=None if res is None else res.jacobian,
            d_residual_dw=None if res is None else res.d_dw,
            retained_dofs=problem.condensed.retained,
            nfev=counters["n"],
            wall_s=time.perf_counter() - t_start,
            force_wall_s=counters["t"],
        )

    try:
        res = evaluate(x)
    except ForceEvaluationError as err:
        return finish(x, False, f"nonlinear force failed at the initial guess: {err}", 0, [], None)

    row_norm = np.max(np.abs(res.jacobian), axis=1)
    scale = 1.0 / np.where(row_norm > 0.0, row_norm, 1.0)
    with np.errstate(over="ignore"):
        ref_exc = np.linalg.norm(scale * problem.excitation.ravel())

    def measure(xk: np.ndarray, rk: Residual) -> tuple[float, float]:
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite: handled by the caller
            ref = max(np.linalg.norm(xk), ref_exc)
            phi = float(np.linalg.norm(scale * rk.value.ravel()))
        return phi, ref

    phi, ref = measure(x, res)
    if not (np.isfinite(phi) and np.isfinite(ref)):
        return finish(x, False, _non_finite(phi, ref, "at the initial guess"), 0, [], res)
    norms = [phi / ref if ref > 0 else phi]
    for it in range(max_iter + 1):
        if phi <= tol * ref + atol:
            return finish(x, True, f"converged in {it} iterations", it, norms, res)
        if it == max_iter:
            break
        try:
            step = sla.solve(
                scale[:, None] * res.jacobian, -scale * res.value.ravel(), check_finite=True
            )
        except (np.linalg.LinAlgError, ValueError) as err:
            return finish(x, False, f"singular Jacobian at iteration {it}: {err}", it, norms, res)
        if not np.all(np.isfinite(step)):
            return finish(x, False, f"non-finite Newton step at iteration {it}", it, norms, res)
        alpha, reason = 1.0, ""
        while True:
            trial = x + alpha * step.reshape(problem.shape)
            try:
                res_t = evaluate(trial)
                phi_t, ref_t = measure(trial, res_t)
                if np.isfinite(phi_t) and np.isfinite(ref_t):
                    accept = phi_t <= (1.0 - 1e-4 * alpha) * phi
                    reason = f"residual {phi_t / ref_t:.3e} did not decrease"
                else:  # overflow or NaN at the trial point: a rejected step, never a solution
                    reason = _non_finite(phi_t, ref_t, "at the trial point")
                    accept, phi_t = False, np.inf
            except ForceEvaluationError as err:
                accept, phi_t = False, np.inf
                reason = f"nonlinear force failed: {err}"
            if accept:
                break
            if np.isfinite(phi_t) and phi_t > 0.0:
                # minimiser of the quadratic through phi(0)^2 (slope -2 phi(0)^2, exact
                # for a Newton direction) and phi(alpha)^2
                denom = phi_t**2 - phi**2 * (1.0 - 2.0 * alpha)
                a_new = phi**2 * alpha**2 / denom if denom > 0 else 0.5 * alpha
                alpha = float(np.clip(a_new, 0.1 * alpha, 0.5 * alpha))
            else:
                alpha *= 0.5
            if alpha < min_step:
                return finish(
                    x,
                    False,
                    f"line search failed at iteration {it + 1} ({reason})",
                    it,
                    norms,
                    res,
                )
        x, res, phi, ref = trial, res_t, phi_t, ref_t
        norms.append(phi / ref if ref > 0 else phi)
    return finish(
        x,
        False,
        f"not converged in {max_iter} iterations (relative residual {norms[-1]:.3e})",
        max_iter,
        norms,
        res,
    )


def _non_finite(phi: float, ref: float, where: str) -> str:
    """Why a residual measure cannot decide convergence (overflow or NaN)."""
    return (
        f"non-finite residual norm {phi:g} (reference norm {ref:g}) {where}: the "
        "excitation or the unknowns overflow (absurd magnitudes?) or the force is NaN"
    )
