"""Finite-volume homogenized Reynolds operator on the grid (the readable form; the
film solves use the same operator written on faces in band order,
:mod:`texstab.film.solver`).

Dimensionless problem on the grid of :class:`~texstab.film.mesh.FilmMesh`::

    d/dtheta(A11 dp/dtheta) + beta d/dzeta(A22 dp/dzeta) = s/2 dB1/dtheta + dh0/dtau,

with ``beta = (R/L)^2``, ``s = sign(Omega)``, ``tau = |Omega| t``, ``p = p_a`` on the
edges and periodicity in theta. The journal enters through the dimensionless state
``e = (ex0, ey0, ex1, ey1)`` with ``ex(zeta) = ex0 + zeta ex1`` (same in y) so that
``h0 = 1 - ex(zeta) cos(theta) - ey(zeta) sin(theta)``, and its rate ``edot = de/dtau``.

Discrete balance of the control volume of interior node i (two-point fluxes, face
transmissibilities ``T = A11(h0_face) dzeta/dtheta`` or ``beta A22(h0_face) dtheta/dzeta``
with the flow factor evaluated at the exact plain film of the face midpoint)::

    r_i = sum_faces T_f (p_i - p_nb) + s/2 (B1_e - B1_w) dzeta + hdot_i dtheta dzeta = 0,

i.e. ``H p = f`` with ``H`` symmetric, weakly diagonally dominant with positive diagonal
and non-positive off-diagonals, irreducibly dominant through the Dirichlet rows: a
symmetric positive definite M-matrix for every film ``h0 > hr``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from texstab.film.flow_factors import Texture, flow_factors
from texstab.film.mesh import FilmMesh


class Coefficients(NamedTuple):
    """Per-position data of the discrete operator (all dimensionless).

    Shapes with ``N = n_theta``, ``M = n_zeta``: theta-face arrays ``(M-1, N)`` (face
    ``j`` between nodes ``j`` and ``j+1`` of each interior row), zeta-face arrays
    ``(M, N)`` (face ``k`` between rows ``k`` and ``k+1``), node arrays ``(M-1, N)``.
    """

    t_theta: NDArray[np.float64]
    t_zeta: NDArray[np.float64]
    dt_theta: NDArray[np.float64]  # d t_theta / d h0
    dt_zeta: NDArray[np.float64]  # d t_zeta / d h0
    db_theta: NDArray[np.float64]  # s/2 dzeta dB1/dh0 at theta faces
    diag: NDArray[np.float64]
    t_prev: NDArray[np.float64]  # t_theta of the face j-1/2 of each node
    rhs: NDArray[np.float64]  # f, interior nodes
    p_a: float


def plain_film(mesh: FilmMesh, e: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Plain film at theta faces (M-1, N), zeta faces (M, N) and interior nodes (M-1, N)."""
    h = 1.0 + np.asarray(e, dtype=float) @ mesh.dh_de
    nt, nz = mesh.n_tf, mesh.n_zf
    n_th = mesh.n_theta
    return (
        h[:nt].reshape(-1, n_th),
        h[nt : nt + nz].reshape(-1, n_th),
        h[nt + nz :].reshape(-1, n_th),
    )


def min_plain_film(e: NDArray[np.float64]) -> NDArray[np.float64]:
    """Exact minimum over the bearing of ``h0`` for states ``e`` (..., 4), shape (...)
    (attained on an edge: h0 is linear in zeta)."""
    e = np.asarray(e, dtype=float)
    lo = np.hypot(e[..., 0] - 0.5 * e[..., 2], e[..., 1] - 0.5 * e[..., 3])
    hi = np.hypot(e[..., 0] + 0.5 * e[..., 2], e[..., 1] + 0.5 * e[..., 3])
    return 1.0 - np.maximum(lo, hi)


def assemble(
    mesh: FilmMesh,
    texture: Texture,
    beta: float,
    p_a: float,
    e: NDArray[np.float64],
    edot: NDArray[np.float64],
    sign: float = 1.0,
) -> Coefficients:
    """Face coefficients, diagonal and right-hand side at state ``e`` (4,), rate ``edot`` (4,).

    ``beta = (R/L)^2``, ``p_a`` the dimensionless edge pressure, ``sign = sign(Omega)``.
    The caller checks contact beforehand (see :func:`min_plain_film`).
    """
    nt, nz = mesh.n_tf, mesh.n_zf
    n_th = mesh.n_theta
    faces = mesh.dh_de[:, : nt + nz]
    h = 1.0 + np.asarray(e, dtype=float) @ faces
    ff = flow_factors(h, texture, check=False)
    ct = mesh.d_zeta / mesh.d_theta
    cz = beta * mesh.d_theta / mesh.d_zeta
    half = 0.5 * sign * mesh.d_zeta
    t_t = (ct * ff.a11[:nt]).reshape(-1, n_th)
    t_z = (cz * ff.a22[nt:]).reshape(-1, n_th)
    t_prev = t_t[:, mesh.j_prev]
    diag = t_t + t_prev + t_z[:-1] + t_z[1:]
    b = (half * ff.b1[:nt]).reshape(-1, n_th)
    hdot = (np.asarray(edot, dtype=float) @ mesh.dh_de[:, nt + nz :]).reshape(-1, n_th)
    rhs = b[:, mesh.j_prev] - b - (mesh.d_theta * mesh.d_zeta) * hdot
    rhs[0] += p_a * t_z[0]
    rhs[-1] += p_a * t_z[-1]
    return Coefficients(
        t_theta=t_t,
        t_zeta=t_z,
        dt_theta=(ct * ff.da11[:nt]).reshape(-1, n_th),
        dt_zeta=(cz * ff.da22[nt:]).reshape(-1, n_th),
        db_theta=(half * ff.db1[:nt]).reshape(-1, n_th),
        diag=diag,
        t_prev=t_prev,
        rhs=rhs,
        p_a=float(p_a),
    )
