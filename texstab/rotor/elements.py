"""Two-node Timoshenko shaft element (interdependent interpolation), both bending planes.

Element DOF vector (8,), ordered node by node as in the global model:
``[u_x1, u_y1, s_x1, s_y1, u_x2, u_y2, s_x2, s_y2]``. In each bending plane the
per-plane DOF vector is ``[w1, psi1, w2, psi2]`` with ``w`` the lateral
displacement [m] and ``psi`` the cross-section rotation [rad], signed so that
``psi = dw/dz`` when shear deformation vanishes (Euler-Bernoulli limit). The
x-plane uses element DOFs (0, 2, 4, 6) and the y-plane (1, 3, 5, 7); with this
sign choice both planes share the same 4x4 matrices.

The shape functions are the exact static solutions of the homogeneous Timoshenko
equations (Nelson 1980; Friswell et al. 2010, ch. 5): ``w`` cubic, ``psi``
quadratic with ``psi = dw/dz + a3 phi L^2 / 2`` (``a3`` the cubic coefficient of
``w`` in z), so the shear strain ``gamma = dw/dz - psi`` is constant on the element;
``phi = 12 E I / (kappa G A L^2)``. Matrices are integrated exactly by 5-point
Gauss-Legendre quadrature (integrands are polynomials of degree <= 6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from texstab.rotor.materials import SectionProperties

__all__ = [
    "PLANE_X",
    "PLANE_Y",
    "ElementMatrices",
    "element_matrices",
    "shape_functions",
    "shear_parameter",
]

PLANE_X = np.array([0, 2, 4, 6])
"""Element DOFs of the x-z bending plane, per-plane order [w1, psi1, w2, psi2]."""
PLANE_Y = np.array([1, 3, 5, 7])
"""Element DOFs of the y-z bending plane, per-plane order [w1, psi1, w2, psi2]."""

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_XI = 0.5 * (_GAUSS_X + 1.0)  # points on [0, 1]
_WXI = 0.5 * _GAUSS_W  # weights on [0, 1]


def shear_parameter(props: SectionProperties, length: float) -> float:
    """``phi = 12 E I / (kappa G A L^2)`` [-] of an element of length ``length`` [m]."""
    return 12.0 * props.E * props.inertia / (props.kappa * props.G * props.area * length**2)


def shape_functions(
    xi: np.ndarray, length: float, phi: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-plane interdependent Timoshenko shape functions at ``xi = z / L``.

    Args:
        xi: (q,) local coordinates in [0, 1].
        length: element length L [m].
        phi: shear parameter [-].

    Returns:
        ``(N_w, N_psi, dN_psi/dz, N_gamma)``, each (q, 4), mapping the per-plane DOFs
        ``[w1, psi1, w2, psi2]`` to the displacement w [m], the section rotation psi
        [rad], its derivative [1/m] (the curvature) and the shear strain
        ``dw/dz - psi`` [-] at the points.
    """
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    L = length
    # w = b0 + b1 xi + b2 xi^2 + b3 xi^3 and L psi = b1 + 2 b2 xi + 3 b3 xi^2 + b3 phi/2;
    # nodal vector d = [w1, L psi1, w2, L psi2] = T b.
    T = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.5 * phi],
            [1.0, 1.0, 1.0, 1.0],
            [0.0, 1.0, 2.0, 3.0 + 0.5 * phi],
        ]
    )
    B = np.linalg.solve(T, np.diag([1.0, L, 1.0, L]))  # b = B q
    one, zero = np.ones_like(xi), np.zeros_like(xi)
    p_w = np.stack([one, xi, xi**2, xi**3], axis=1)
    p_psi = np.stack([zero, one, 2.0 * xi, 3.0 * xi**2 + 0.5 * phi], axis=1) / L
    p_dpsi = np.stack([zero, zero, 2.0 * one, 6.0 * xi], axis=1) / L**2
    p_gam = np.stack([zero, zero, zero, -0.5 * phi * one], axis=1) / L
    return p_w @ B, p_psi @ B, p_dpsi @ B, p_gam @ B


@dataclass(frozen=True, eq=False)
class ElementMatrices:
    """Matrices of one shaft element, all (8, 8) except ``load``.

    Attributes:
        M: consistent mass, translational + rotary inertia [kg, kg m, kg m^2].
        K: stiffness, bending + shear [N/m, N, N m].
        G: gyroscopic matrix (skew), polar inertia ``2 rho I`` per length; enters as
            ``Omega G x'`` [kg m^2 ...].
        Kb: internal (rotating) viscous damping, ``eta K`` [N s/m ...].
        Kc: circulatory matrix (skew) of the internal damping, enters as
            ``Omega Kc x`` [N s/m ...].
        load: (8,) consistent nodal load of a unit distributed lateral force per
            length along +y [m, m^2]; multiply by the force per length [N/m].
    """

    M: np.ndarray
    K: np.ndarray
    G: np.ndarray
    Kb: np.ndarray
    Kc: np.ndarray
    load: np.ndarray


def _to_planes(a: np.ndarray, b: np.ndarray | None = None) -> np.ndarray:
    """8x8 matrix with per-plane block ``a`` in both planes and ``b`` coupling x->y.

    ``out[x, x] = out[y, y] = a``; ``out[x, y] = b``, ``out[y, x] = -b`` if given.
    """
    out = np.zeros((8, 8))
    out[np.ix_(PLANE_X, PLANE_X)] = a
    out[np.ix_(PLANE_Y, PLANE_Y)] = a
    if b is not None:
        out[np.ix_(PLANE_X, PLANE_Y)] = b
        out[np.ix_(PLANE_Y, PLANE_X)] = -b
    return out


def element_matrices(props: SectionProperties, length: float) -> ElementMatrices:
    """Mass, stiffness, gyroscopic, internal damping and load of one element.

    Per plane (4x4, DOFs [w1, psi1, w2, psi2]):

    * ``K1 = int EI N_psi'^T N_psi' + kappa G A N_gamma^T N_gamma dz``
    * ``Mt = int rho A N_w^T N_w dz``, ``Mr = int rho I N_psi^T N_psi dz``,
      ``M1 = Mt + Mr``
    * ``f1 = int N_w^T dz``

    Two planes (8x8): ``M = diag(M1, M1)``, ``K = diag(K1, K1)``,
    ``G[x, y] = 2 Mr``, ``G[y, x] = -2 Mr``, ``Kb = eta K``,
    ``Kc[x, y] = eta K1``, ``Kc[y, x] = -eta K1`` (see docs/theory/rotor.md for the
    derivation of the signs with slope-type rotation DOFs).

    Args:
        props: section properties of the element.
        length: element length [m].
    """
    L = float(length)
    phi = shear_parameter(props, L)
    Nw, Np, dNp, Ng = shape_functions(_XI, L, phi)
    w = _WXI * L
    EI = props.E * props.inertia
    kGA = props.kappa * props.G * props.area
    K1 = EI * (dNp.T * w) @ dNp + kGA * (Ng.T * w) @ Ng
    Mt = props.rho * props.area * (Nw.T * w) @ Nw
    Mr = props.rho * props.inertia * (Np.T * w) @ Np
    K1 = 0.5 * (K1 + K1.T)
    M1 = 0.5 * ((Mt + Mr) + (Mt + Mr).T)
    Mr = 0.5 * (Mr + Mr.T)
    f1 = Nw.T @ w
    K = _to_planes(K1)
    load = np.zeros(8)
    load[PLANE_Y] = f1
    return ElementMatrices(
        M=_to_planes(M1),
        K=K,
        G=_to_planes(np.zeros((4, 4)), 2.0 * Mr),
        Kb=props.eta * K,
        Kc=_to_planes(np.zeros((4, 4)), props.eta * K1),
        load=load,
    )
