"""Floquet multipliers of a periodic orbit by the exponentials method.

Linearised first-order system about the orbit, state ``z = [dx, dx']`` (2N)::

    z' = A(t) z,   A(t) = [[0, I], [-M^-1 (K - J_x(t)), -M^-1 (C - J_v(t))]]

with ``J_x = df_nl/dx``, ``J_v = df_nl/dv`` nonzero on the nonlinear DOFs only.
The monodromy matrix is approximated by a product of matrix exponentials
(Peletan, Baguet, Torkhani, Jacquet-Richardet, Nonlinear Dyn. 2013)::

    Phi = expm(A(t_{Nt-1}) dt) ... expm(A(t_1) dt) expm(A(t_0) dt),   dt = T / Nt

Choice: the sample times ``t_j = j T / Nt`` (the AFT samples) are used as the
*midpoints* of the sub-intervals ``[t_j - dt/2, t_j + dt/2]``. This is the
exponential midpoint rule, second order in ``dt`` (the left-point rule is first
order), and it costs no extra force evaluation. ``Phi`` is then the monodromy
over ``[-dt/2, T - dt/2]``; its eigenvalues (the multipliers) do not depend on
the starting time. The product is formed by a pairwise tree reduction of
batched ``expm`` results (no Python loop over samples except over memory chunks).

Stability: ``stable`` if the spectral radius ``rho <= 1 + tol``. If unstable the
critical (largest-modulus) multiplier is classified: real positive -> ``'fold'``,
real negative -> ``'flip'``, complex pair -> ``'neimark-sacker'``. A forced
system has no trivial multiplier at +1.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from texstab.hbm.fourier import nabla_matrix, sample_phases, synthesis_matrix
from texstab.hbm.nonlinear import NonlinearForce, check_force_output
from texstab.hbm.system import LinearSystem

#: Memory budget [bytes] for one batch of state matrices and their exponentials.
_CHUNK_BYTES = 64 * 2**20


@dataclass(frozen=True, eq=False)
class FloquetResult:
    """Floquet multipliers and the stability verdict.

    Attributes
    ----------
    multipliers : ndarray, shape (2N,), complex
        Sorted by decreasing modulus.
    spectral_radius : float
        ``max |multipliers|``.
    stable : bool
        ``spectral_radius <= 1 + tol``.
    bifurcation : str or None
        Type of the critical multiplier when unstable: ``'fold'``, ``'flip'`` or
        ``'neimark-sacker'``; ``None`` if stable.
    monodromy : ndarray, shape (2N, 2N), or None
        Monodromy matrix over ``[-dt/2, T - dt/2]`` (``None`` from Hill's method).
    period : float
        ``T`` [s].
    n_samples : int
        ``Nt`` exponentials in the product (samples of the Jacobians for Hill).
    wall_s : float or None
        Wall time of the analysis [s] (``None`` when the producer did not measure it).
    """

    multipliers: np.ndarray
    spectral_radius: float
    stable: bool
    bifurcation: str | None
    monodromy: np.ndarray | None
    period: float
    n_samples: int
    wall_s: float | None = None


def classify_multipliers(
    multipliers: np.ndarray, tol: float = 1e-6, imag_tol: float = 1e-6
) -> tuple[bool, str | None]:
    """Stability verdict and type of the critical multiplier.

    Parameters
    ----------
    multipliers : ndarray, complex
    tol : float
        Stable if ``max |mu| <= 1 + tol``.
    imag_tol : float
        A multiplier is real if ``|Im mu| <= imag_tol * max(1, |mu|)``.

    Returns
    -------
    (stable, bifurcation) with bifurcation in {None, 'fold', 'flip', 'neimark-sacker'}.
    """
    mu = np.asarray(multipliers)
    crit = mu[np.argmax(np.abs(mu))]
    if abs(crit) <= 1.0 + tol:
        return True, None
    if abs(crit.imag) <= imag_tol * max(1.0, abs(crit)):
        return False, "fold" if crit.real > 0 else "flip"
    return False, "neimark-sacker"


def state_matrix_constant(system: LinearSystem) -> tuple[np.ndarray, np.ndarray]:
    """``A0 = [[0, I], [-M^-1 K, -M^-1 C]]`` (2N, 2N) and ``M^-1`` (N, N)."""
    n = system.n_dofs
    minv = np.linalg.solve(system.M, np.eye(n))
    a0 = np.zeros((2 * n, 2 * n))
    a0[:n, n:] = np.eye(n)
    a0[n:, :n] = -minv @ system.K
    a0[n:, n:] = -minv @ system.C
    return a0, minv


def _tree_product(mats: np.ndarray) -> np.ndarray:
    """``mats[-1] @ ... @ mats[0]`` for a stack of shape (m, d, d)."""
    while mats.shape[0] > 1:
        m = mats.shape[0]
        paired = mats[1 : m - m % 2 : 2] @ mats[0 : m - m % 2 : 2]
        mats = np.concatenate([paired, mats[m - 1 :]]) if m % 2 else paired
    return mats[0]


def monodromy_exponential(
    system: LinearSystem,
    nl_dofs: np.ndarray,
    jac_x: np.ndarray,
    jac_v: np.ndarray,
    period: float,
) -> np.ndarray:
    """Monodromy by the exponential midpoint product.

    Parameters
    ----------
    system : LinearSystem
        ``M`` regular.
    nl_dofs : array of int, shape (n,)
        DOFs on which the force Jacobians act.
    jac_x, jac_v : ndarray, shape (Nt, n, n)
        ``df/dx`` [N/m] and ``df/dv`` [N s/m] at ``t_j = j T / Nt``.
    period : float
        ``T`` [s].

    Returns
    -------
    ndarray, shape (2N, 2N)
        Monodromy over ``[-dt/2, T - dt/2]``.
    """
    nl = np.asarray(nl_dofs, dtype=int).ravel()
    jac_x = np.asarray(jac_x, dtype=float)
    jac_v = np.asarray(jac_v, dtype=float)
    n_samples = jac_x.shape[0]
    if jac_x.shape != (n_samples, nl.size, nl.size) or jac_v.shape != jac_x.shape:
        raise ValueError("jac_x, jac_v must have shape (Nt, n, n) with n = len(nl_dofs)")
    n = system.n_dofs
    a0, minv = state_matrix_constant(system)
    dt = period / n_samples
    m_nl = minv[:, nl]
    chunk = max(1, int(_CHUNK_BYTES // (3 * 8 * (2 * n) ** 2)))
    phi = np.eye(2 * n)
    for start in range(0, n_samples, chunk):
        sl = slice(start, min(start + chunk, n_samples))
        a = np.broadcast_to(a0, (sl.stop - sl.start, 2 * n, 2 * n)).copy()
        a[:, n:, nl] += np.einsum("ia,tab->tib", m_nl, jac_x[sl])
        a[:, n:, n + nl] += np.einsum("ia,tab->tib", m_nl, jac_v[sl])
        phi = _tree_product(sla.expm(a * dt)) @ phi
    return phi


def floquet_from_jacobians(
    system: LinearSystem,
    nl_dofs: np.ndarray,
    jac_x: np.ndarray,
    jac_v: np.ndarray,
    period: float,
    *,
    tol: float = 1e-6,
    imag_tol: float = 1e-6,
) -> FloquetResult:
    """Floquet analysis from sampled force Jacobians (see :func:`monodromy_exponential`)."""
    t0 = time.perf_counter()
    phi = monodromy_exponential(system, nl_dofs, jac_x, jac_v, period)
    return floquet_result(
        np.linalg.eigvals(phi), phi, period, jac_x.shape[0], tol=tol, imag_tol=imag_tol, started=t0
    )


def floquet_result(
    multipliers: np.ndarray,
    monodromy: np.ndarray | None,
    period: float,
    n_samples: int,
    *,
    tol: float = 1e-6,
    imag_tol: float = 1e-6,
    started: float | None = None,
) -> FloquetResult:
    """The :class:`FloquetResult` of ``multipliers`` (any order): sorted by decreasing
    modulus, classified by :func:`classify_multipliers`; ``started`` is the
    ``time.perf_counter()`` at the start of the analysis (its ``wall_s``)."""
    mu = np.asarray(multipliers)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    stable, bif = classify_multipliers(mu, tol, imag_tol)
    return FloquetResult(
        multipliers=mu,
        spectral_radius=float(np.abs(mu[0])),
        stable=stable,
        bifurcation=bif,
        monodromy=monodromy,
        period=float(period),
        n_samples=int(n_samples),
        wall_s=None if started is None else time.perf_counter() - started,
    )


def floquet_hbm(
    system: LinearSystem,
    nonlinear: NonlinearForce,
    nl_dofs: np.ndarray,
    harmonics_nl: np.ndarray,
    w: float,
    n_samples: int,
    *,
    tol: float = 1e-6,
    imag_tol: float = 1e-6,
) -> FloquetResult:
    """Floquet multipliers of a harmonic-balance orbit.

    Parameters
    ----------
    system : LinearSystem
        Full (or Craig-Bampton reduced) model, ``N`` DOFs.
    nonlinear : NonlinearForce
        The force of the orbit.
    nl_dofs : array of int, shape (n,)
        Where ``nonlinear`` acts in ``system``.
    harmonics_nl : ndarray, shape (2Nh+1, n)
        Harmonics of the nonlinear DOFs (``HBMResult.harmonics_nl``).
    w : float
        Base angular frequency [rad/s]; the period is ``2 pi / w``.
    n_samples : int
        ``Nt`` exponentials over the period (independent of the HBM's ``Nt``;
        the orbit is resynthesised exactly from its harmonics).

    Raises
    ------
    ForceEvaluationError
        If the force cannot be evaluated on the orbit.
    """
    t0 = time.perf_counter()
    harmonics_nl = np.atleast_2d(np.asarray(harmonics_nl, dtype=float))
    nh = (harmonics_nl.shape[0] - 1) // 2
    e = synthesis_matrix(nh, sample_phases(n_samples))
    x = e @ harmonics_nl
    v = w * (e @ nabla_matrix(nh)) @ harmonics_nl
    f, jx, jv = nonlinear.evaluate(x, v)
    check_force_output(f, jx, jv, n_samples, harmonics_nl.shape[1])
    res = floquet_from_jacobians(
        system, nl_dofs, jx, jv, 2.0 * np.pi / w, tol=tol, imag_tol=imag_tol
    )
    return dataclasses.replace(res, wall_s=time.perf_counter() - t0)
