"""Craig-Bampton reduction keeping the nonlinear DOFs as boundary DOFs.

Reduced coordinates ``q = [x_b, eta]`` (``nb + m``) with ``x = T q``::

    T = [[ I_bb          0     ],      (rows: boundary DOFs b)
         [ -K_ii^-1 K_ib  Phi_im ]]    (rows: interior DOFs i)

* static constraint modes ``-K_ii^-1 K_ib`` use the full (possibly
  non-symmetric) ``K``;
* fixed-interface modes ``Phi`` are the ``m`` lowest eigenvectors of
  ``(K_ii + K_ii^T)/2 phi = lambda M_ii phi`` (symmetric part of ``K``, since the
  circulatory part has no real modal basis), mass-normalised.

The reduced matrices are ``T^T M T``, ``T^T C T``, ``T^T K T`` (Galerkin). With
``m = N - nb`` the transformation is square and regular, so the reduced model is
equivalent to the full one (same Floquet multipliers). ``K_ii`` must be regular
(the structure with the boundary clamped is statically determined).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from texstab.hbm.system import LinearSystem


@dataclass(frozen=True, eq=False)
class CraigBampton:
    """A Craig-Bampton reduced model.

    Attributes
    ----------
    system : LinearSystem
        Reduced matrices, ``nb + m`` coordinates ``[x_b, eta]``.
    transformation : ndarray, shape (N, nb + m)
        ``x = T q``.
    boundary_dofs : ndarray of int, shape (nb,)
        Boundary DOFs in the full model; they are reduced coordinates ``0..nb-1``
        in this order.
    frequencies : ndarray, shape (m,)
        Fixed-interface natural angular frequencies [rad/s] (symmetric part of K).
    """

    system: LinearSystem
    transformation: np.ndarray
    boundary_dofs: np.ndarray
    frequencies: np.ndarray

    @property
    def n_modes(self) -> int:
        """``m``."""
        return self.frequencies.size

    def positions(self, dofs: np.ndarray) -> np.ndarray:
        """Reduced-coordinate indices of boundary DOFs ``dofs`` (full-model indices)."""
        lookup = {int(d): i for i, d in enumerate(self.boundary_dofs)}
        try:
            return np.array([lookup[int(d)] for d in np.ravel(dofs)], dtype=int)
        except KeyError as err:
            raise ValueError(f"DOF {err.args[0]} is not a boundary DOF") from None

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Full-model vectors from reduced ones, shape ``(..., nb+m) -> (..., N)``."""
        return np.asarray(q) @ self.transformation.T


def craig_bampton(system: LinearSystem, boundary_dofs: np.ndarray, n_modes: int) -> CraigBampton:
    """Reduce ``system`` to ``boundary_dofs`` plus ``n_modes`` fixed-interface modes.

    Parameters
    ----------
    system : LinearSystem
        ``N`` DOFs; ``M`` symmetric positive definite.
    boundary_dofs : array of int, shape (nb,)
        Kept physical DOFs (the nonlinear DOFs).
    n_modes : int
        ``0 <= m <= N - nb``.

    Returns
    -------
    CraigBampton
    """
    n = system.n_dofs
    b = np.asarray(boundary_dofs, dtype=int).ravel()
    if len(set(b.tolist())) != b.size or b.min() < 0 or b.max() >= n:
        raise ValueError("boundary DOFs must be distinct indices in 0..N-1")
    i = np.setdiff1d(np.arange(n), b)
    if not 0 <= n_modes <= i.size:
        raise ValueError(f"n_modes must be in 0..{i.size}, got {n_modes}")
    k, m = system.K, system.M
    k_ii = k[np.ix_(i, i)]
    psi = -np.linalg.solve(k_ii, k[np.ix_(i, b)])
    if n_modes > 0:
        ks = 0.5 * (k_ii + k_ii.T)
        lam, phi = sla.eigh(ks, m[np.ix_(i, i)], subset_by_index=[0, n_modes - 1])
    else:
        lam, phi = np.zeros(0), np.zeros((i.size, 0))
    t = np.zeros((n, b.size + n_modes))
    t[b, : b.size] = np.eye(b.size)
    t[np.ix_(i, np.arange(b.size))] = psi
    t[np.ix_(i, np.arange(b.size, b.size + n_modes))] = phi
    reduced = LinearSystem(t.T @ m @ t, t.T @ system.C @ t, t.T @ k @ t)
    return CraigBampton(
        system=reduced,
        transformation=t,
        boundary_dofs=b,
        frequencies=np.sqrt(np.clip(lam, 0.0, None)),
    )
