"""Structured periodic finite-volume grid of one bearing and its banded ordering.

Nodes: ``theta_j = 2 pi j / N`` (j = 0..N-1, periodic) and ``zeta_k = -1/2 + k / M``
(k = 0..M, the rows k = 0 and k = M are the Dirichlet edges). Each interior node owns the
control volume ``[theta_j -+ dtheta/2] x [zeta_k -+ dzeta/2]``; theta faces sit at
``theta_{j+1/2}`` on the rows of the interior nodes, zeta faces at ``zeta_{k+1/2}``
(k = 0..M-1) on the node columns.

Unknown ordering ("folded" theta, zeta fastest): the interior unknown ``(k, j)`` sits at
position ``fold[j] * (M-1) + (k-1)`` where ``fold`` is the inverse of the zig-zag sequence
``0, N-1, 1, N-2, ...``. Periodic theta neighbours are at most two folded positions
apart, so the symmetric operator is banded with half bandwidth ``kd = 2 (M-1)``.
A grid with more rows than that (``2 (M-1) > N``: e.g. a texture resolved along the
axis) orders theta fastest instead, position ``(k-1) N + fold[j]``, half bandwidth
``kd = N``: the narrower band of the two (the banded Cholesky costs ``n kd^2``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


def folded_sequence(n: int) -> NDArray[np.intp]:
    """Zig-zag order ``0, n-1, 1, n-2, ...`` of ``n`` periodic indices, shape (n,)."""
    seq = np.empty(n, dtype=np.intp)
    seq[0::2] = np.arange((n + 1) // 2)
    seq[1::2] = n - 1 - np.arange(n // 2)
    return seq


@dataclass(frozen=True, eq=False)
class FilmMesh:
    """Grid, trigonometric tables, quadrature weights and band index maps.

    Build with :meth:`FilmMesh.build`. All arrays are read-only. Shapes use
    ``N = n_theta`` and ``M = n_zeta`` (number of axial intervals).
    """

    n_theta: int
    n_zeta: int
    d_theta: float
    d_zeta: float
    theta: NDArray[np.float64]  # (N,) node angles, rad
    zeta: NDArray[np.float64]  # (M+1,) node stations (z/L)
    cos_node: NDArray[np.float64]  # (N,)
    sin_node: NDArray[np.float64]  # (N,)
    cos_face: NDArray[np.float64]  # (N,) at theta_{j+1/2}
    sin_face: NDArray[np.float64]  # (N,)
    zeta_face: NDArray[np.float64]  # (M,) at zeta_{k+1/2}
    weights: NDArray[np.float64]  # (M+1, N) quadrature of the pressure integrals
    pos: NDArray[np.intp]  # (M-1, N) band position of each interior node
    perm: NDArray[np.intp]  # (n,) interior flat index (row-major (M-1, N)) at each position
    kd: int  # half bandwidth
    n_unknowns: int
    j_next: NDArray[np.intp]  # (N,) index of theta_{j+1}
    j_prev: NDArray[np.intp]  # (N,) index of theta_{j-1}
    dh_de: NDArray[np.float64]  # (4, n_pts) dh0/de at theta faces, zeta faces, interior nodes
    force_matrix: NDArray[np.float64]  # (4, (M+1) N) weights x (cos, sin, zeta cos, zeta sin)
    n_tf: int  # number of theta faces, (M-1) N
    n_zf: int  # number of zeta faces, M N

    @classmethod
    def build(cls, n_theta: int, n_zeta: int) -> FilmMesh:
        """Precompute the grid for ``n_theta >= 4`` nodes around and ``n_zeta >= 2`` axial
        intervals (``n_zeta - 1`` interior rows)."""
        n_theta = int(n_theta)
        n_zeta = int(n_zeta)
        if n_theta < 4:
            raise ValueError(f"n_theta must be >= 4, got {n_theta}")
        if n_zeta < 2:
            raise ValueError(f"n_zeta must be >= 2, got {n_zeta}")
        N, M = n_theta, n_zeta
        dth = 2.0 * np.pi / N
        dz = 1.0 / M
        theta = dth * np.arange(N)
        thf = theta + 0.5 * dth
        zeta = -0.5 + dz * np.arange(M + 1)
        zf = 0.5 * (zeta[:-1] + zeta[1:])
        wz = np.full(M + 1, dz)
        wz[0] = wz[-1] = 0.5 * dz
        weights = wz[:, None] * np.full(N, dth)[None, :]

        nz = M - 1
        fold = np.empty(N, dtype=np.intp)
        fold[folded_sequence(N)] = np.arange(N)
        if 2 * nz > N:  # long in zeta: theta fastest, the band is one row wide
            pos = np.arange(nz)[:, None] * N + fold[None, :]
            kd = N
        else:
            pos = fold[None, :] * nz + np.arange(nz)[:, None]
            kd = 2 * nz if N > 2 else nz
        n = N * nz
        perm = np.empty(n, dtype=np.intp)
        perm[pos.ravel()] = np.arange(n)
        zi = zeta[1:-1]
        ones_i = np.ones(nz)
        ct, st = np.cos(thf), np.sin(thf)
        cn, sn = np.cos(theta), np.sin(theta)

        def basis(zz: NDArray, ones: NDArray, c: NDArray, s: NDArray) -> NDArray:
            return -np.stack(
                [np.outer(ones, c), np.outer(ones, s), np.outer(zz, c), np.outer(zz, s)]
            ).reshape(4, -1)

        dh_de = np.concatenate(
            [basis(zi, ones_i, ct, st), basis(zf, np.ones(M), cn, sn), basis(zi, ones_i, cn, sn)],
            axis=1,
        )
        g = np.stack(
            [
                weights * cn[None, :],
                weights * sn[None, :],
                weights * (zeta[:, None] * cn[None, :]),
                weights * (zeta[:, None] * sn[None, :]),
            ]
        )
        arrays = dict(
            theta=theta,
            zeta=zeta,
            cos_node=cn,
            sin_node=sn,
            cos_face=ct,
            sin_face=st,
            zeta_face=zf,
            weights=weights,
            pos=pos,
            perm=perm,
            j_next=(np.arange(N) + 1) % N,
            j_prev=(np.arange(N) - 1) % N,
            dh_de=dh_de,
            force_matrix=g.reshape(4, -1).copy(),
        )
        for v in arrays.values():
            v.setflags(write=False)
        return cls(
            n_theta=N,
            n_zeta=M,
            d_theta=dth,
            d_zeta=dz,
            kd=kd,
            n_unknowns=n,
            n_tf=nz * N,
            n_zf=M * N,
            **arrays,
        )

    def to_vector(self, grid: NDArray[np.float64]) -> NDArray[np.float64]:
        """Interior grid (..., M-1, N) -> band-ordered vectors (..., n)."""
        g = np.asarray(grid)
        return g.reshape(*g.shape[:-2], -1)[..., self.perm]

    def to_grid(self, vec: NDArray[np.float64]) -> NDArray[np.float64]:
        """Band-ordered vector (n,) -> interior grid (M-1, N)."""
        return np.asarray(vec)[self.pos]
