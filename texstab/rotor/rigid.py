"""Rigid-body motions of the rotor left free by supports and ground springs."""

from __future__ import annotations

import numpy as np

from texstab.rotor.assembly import RotorModel

__all__ = ["free_rigid_motions"]


def free_rigid_motions(
    model: RotorModel, free: np.ndarray, K_add: np.ndarray, rel_tol: float
) -> np.ndarray:
    """M-orthonormal basis of the rigid-body motions left free by constraints and springs.

    Args:
        model: the rotor.
        free: (nf,) indices of the unconstrained DOFs (the others are held at 0).
        K_add: (N, N) extra support stiffness (on top of the model's ground springs).
        rel_tol: relative tolerance of the null-space tests [-].

    Returns:
        (nf, n0) basis over the free DOFs, ``Nr^T M_ff Nr = I``, 0 <= n0 <= 4.

    Rigid motions of the shaft are spanned by the translations (u = 1) and tilts
    (u = z, s = 1) in both planes; those compatible with the constraints (zero on
    the eliminated DOFs) and storing no energy in the springs (null space, relative
    to its largest eigenvalue, of the <= 4x4 ``R^T (K_springs + K_add) R``) span the
    null space of the stiffness exactly.
    """
    N = model.n_dof
    R = np.zeros((N, 4))
    z = model.nodes
    R[0::4, 0] = 1.0
    R[1::4, 1] = 1.0
    R[0::4, 2] = z
    R[2::4, 2] = 1.0
    R[1::4, 3] = z
    R[3::4, 3] = 1.0
    R /= np.linalg.norm(R, axis=0)
    fixed = np.setdiff1d(np.arange(N), free)

    def null(a: np.ndarray, scale: float) -> np.ndarray:
        if a.shape[0] == 0:
            return np.eye(a.shape[1])
        _, s, vh = np.linalg.svd(a)
        rank = int(np.sum(s > rel_tol * scale))
        return vh[rank:].conj().T

    basis = null(R[fixed], 1.0)
    R1 = R @ basis
    # Energy of the rigid motions: the shaft stores none (exactly, in exact arithmetic),
    # so only the ground springs and the added supports are summed - no rounding of the
    # (much stiffer) shaft matrix can hide a soft spring.
    Kg = K_add.copy()
    for s in model.springs:
        i = model.node_at(s.position)
        for k, kk in enumerate((s.k_radial, s.k_radial, s.k_angular, s.k_angular)):
            Kg[4 * i + k, 4 * i + k] += kk
    S = R1.T @ Kg @ R1
    scale = float(np.max(np.abs(np.linalg.eigvalsh(S)))) if S.size and S.any() else 1.0
    basis = null(S, scale)
    Nr = (R1 @ basis)[free]
    if Nr.shape[1] == 0:
        return Nr
    L = np.linalg.cholesky(Nr.T @ model.M[np.ix_(free, free)] @ Nr)
    return np.linalg.solve(L, Nr.T).T
