"""Floquet multipliers by Hill's method (a second opinion to the exponentials method).

A perturbation ``y(t) = exp(lambda t) p(t)`` with ``p`` ``T``-periodic, expanded on
``Nh`` harmonics (real layout, all ``N`` DOFs, harmonic-major flattening),
satisfies the quadratic eigenvalue problem ::

    [ R_J + lambda (C_h + 2 w (nabla (x) M) - Jv_h) + lambda^2 M_h ] p = 0

with ``R_J`` the harmonic-balance Jacobian on all DOFs (linear part
``K + w nabla C + w^2 nabla^2 M`` minus the AFT Jacobian), ``M_h = I (x) M``,
``C_h = I (x) C`` and ``Jv_h`` the harmonic operator of multiplication by
``J_v(t)``. It is solved in companion form (size ``2 N (2Nh+1)``). Each Floquet
exponent appears ``2Nh+1`` times, shifted by ``i k w``; the ``2N`` eigenvalues
kept are those whose eigenvectors, written on complex exponentials
``exp(i k w t)``, ``k = -Nh..Nh``, have the smallest energy-weighted mean ``|k|``
(the centred copies, Lazarus & Thomas 2010), and the multipliers are
``exp(lambda T)``.

Cost grows as ``(2 N (2Nh+1))^3``: meant for small models (or Craig-Bampton
reduced ones), not the full rotor.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from texstab.hbm.aft import sample_states, time_jacobian_to_harmonic
from texstab.hbm.floquet import FloquetResult, floquet_result
from texstab.hbm.fourier import FourierBasis
from texstab.hbm.nonlinear import NonlinearForce, check_force_output
from texstab.hbm.system import LinearSystem


def _embed(blocks: np.ndarray, nl: np.ndarray, n_coef: int, n: int) -> np.ndarray:
    """Place a ((H n_nl), (H n_nl)) harmonic-major matrix into ((H N), (H N))."""
    idx = (np.arange(n_coef)[:, None] * n + nl[None, :]).ravel()
    out = np.zeros((n_coef * n, n_coef * n))
    out[np.ix_(idx, idx)] = blocks
    return out


def hill_exponents(
    system: LinearSystem,
    nl_dofs: np.ndarray,
    jac_x: np.ndarray,
    jac_v: np.ndarray,
    w: float,
    n_harmonics: int,
) -> np.ndarray:
    """Floquet exponents [1/s] (the centred ``2N`` Hill eigenvalues).

    Parameters
    ----------
    system : LinearSystem
        ``N`` DOFs, ``M`` regular.
    nl_dofs : array of int, shape (n,)
    jac_x, jac_v : ndarray, shape (Nt, n, n)
        Force Jacobians at ``t_j = j T / Nt``, ``Nt >= 2 n_harmonics + 1``.
    w : float
        Base angular frequency [rad/s].
    n_harmonics : int
        Harmonics of the perturbation basis.

    Returns
    -------
    ndarray, shape (2N,), complex
    """
    nl = np.asarray(nl_dofs, dtype=int).ravel()
    n = system.n_dofs
    basis = FourierBasis(n_harmonics, jac_x.shape[0])
    h = basis.n_coefficients
    eye_h = np.eye(h)
    nab = basis.nabla * w
    jxv = _embed(time_jacobian_to_harmonic(basis, jac_x, jac_v, w), nl, h, n)
    jv0 = _embed(time_jacobian_to_harmonic(basis, jac_v, np.zeros_like(jac_v), w), nl, h, n)
    r_j = np.kron(eye_h, system.K) + np.kron(nab, system.C) + np.kron(nab @ nab, system.M) - jxv
    b = np.kron(eye_h, system.C) + 2.0 * np.kron(nab, system.M) - jv0
    m_h = np.kron(eye_h, system.M)
    size = h * n
    a_mat = np.block([[np.zeros((size, size)), np.eye(size)], [-r_j, -b]])
    b_mat = np.block([[np.eye(size), np.zeros((size, size))], [np.zeros((size, size)), m_h]])
    lam, vec = sla.eig(a_mat, b_mat)
    p = vec[:size].reshape(h, n, -1)  # displacement part, real layout per harmonic
    # complex-exponential coefficients: e^{+ikwt}: (c - i s)/2, e^{-ikwt}: (c + i s)/2
    c, s = p[1::2], p[2::2]
    energy_pos = np.sum(np.abs(c - 1j * s) ** 2, axis=1)  # (Nh, modes)
    energy_neg = np.sum(np.abs(c + 1j * s) ** 2, axis=1)
    energy_0 = 4.0 * np.sum(np.abs(p[0]) ** 2, axis=0)
    k = np.arange(1, n_harmonics + 1)[:, None]
    total = energy_0 + energy_pos.sum(axis=0) + energy_neg.sum(axis=0)
    signed = (k * (energy_pos - energy_neg)).sum(axis=0) / total
    order = np.argsort(np.abs(signed), kind="stable")
    return _select_distinct(lam[order], w, 2 * n)


def _select_distinct(candidates: np.ndarray, w: float, count: int) -> np.ndarray:
    """First ``count`` candidates, skipping the conjugate copy of a kept exponent.

    When ``Im lambda = w/2 (mod w)`` (period-doubling multipliers, real and
    negative) the conjugate ``conj(lambda) = lambda - i m w`` is a shifted copy of
    the same exponent and equally centred; keeping both would duplicate one
    multiplier and lose another.
    """
    kept: list[complex] = []
    for lam in candidates:
        half = 2.0 * lam.imag / w
        on_half_line = abs(half - np.round(half)) < 1e-6 and int(np.round(half)) % 2 == 1
        if on_half_line and any(abs(k - np.conj(lam)) <= 1e-6 * max(1.0, abs(lam)) for k in kept):
            continue
        kept.append(complex(lam))
        if len(kept) == count:
            break
    return np.asarray(kept)


def floquet_hill(
    system: LinearSystem,
    nonlinear: NonlinearForce,
    nl_dofs: np.ndarray,
    harmonics_nl: np.ndarray,
    w: float,
    n_harmonics: int,
    n_samples: int,
    *,
    tol: float = 1e-6,
    imag_tol: float = 1e-6,
) -> FloquetResult:
    """Floquet multipliers of a harmonic-balance orbit by Hill's method.

    Parameters
    ----------
    system : LinearSystem
        ``N`` DOFs (small, or reduced).
    nonlinear : NonlinearForce
    nl_dofs : array of int, shape (n,)
    harmonics_nl : ndarray, shape (2Nh_o+1, n)
        Orbit harmonics of the nonlinear DOFs.
    w : float
        Base angular frequency [rad/s].
    n_harmonics : int
        Harmonics of the perturbation basis (may exceed the orbit's ``Nh_o``).
    n_samples : int
        Samples for the Jacobian harmonics, ``>= 2 n_harmonics + 1``.

    Returns
    -------
    FloquetResult
        With ``monodromy=None``.
    """
    t0 = time.perf_counter()
    harmonics_nl = np.atleast_2d(np.asarray(harmonics_nl, dtype=float))
    nh_orbit = (harmonics_nl.shape[0] - 1) // 2
    padded = np.zeros((2 * max(nh_orbit, n_harmonics) + 1, harmonics_nl.shape[1]))
    padded[: harmonics_nl.shape[0]] = harmonics_nl
    basis = FourierBasis((padded.shape[0] - 1) // 2, n_samples)
    x, v = sample_states(basis, padded, w)
    f, jx, jv = nonlinear.evaluate(x, v)
    check_force_output(f, jx, jv, n_samples, harmonics_nl.shape[1])
    lam = hill_exponents(system, nl_dofs, jx, jv, w, n_harmonics)
    mu = np.exp(lam * (2.0 * np.pi / w))
    return floquet_result(
        mu, None, 2.0 * np.pi / w, n_samples, tol=tol, imag_tol=imag_tol, started=t0
    )
