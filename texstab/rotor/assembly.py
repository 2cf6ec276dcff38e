"""Assembly of the rotor finite element model.

Global DOFs: 4 per node, node ``i`` owns ``4 i + (0, 1, 2, 3) = (u_x, u_y, s_x, s_y)``.
Equation of motion (fixed frame, spin ``Omega > 0`` about +z)::

    M x'' + (Kb + C_ext + Omega G) x' + (K + Omega Kc) x = f
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from texstab.rotor.disk import RigidDisk
from texstab.rotor.elements import element_matrices
from texstab.rotor.materials import ShaftSection
from texstab.rotor.mesh import Mesh, build_mesh
from texstab.rotor.springs import GroundSpring

__all__ = ["DOF_NAMES", "RotorModel", "assemble_rotor"]

DOF_NAMES: tuple[str, ...] = ("ux", "uy", "sx", "sy")
"""Names of the 4 DOFs of a node, in their order."""

_DOF_INDEX = {name: k for k, name in enumerate(DOF_NAMES)}


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class RotorModel:
    """Assembled linear rotor model (dense, read-only arrays; N = 4 n DOFs).

    Attributes:
        nodes: (n,) axial node positions [m].
        M: (N, N) mass matrix (shaft + disks).
        G: (N, N) gyroscopic matrix (skew; shaft + disks), damping term ``Omega G``.
        K: (N, N) stiffness (shaft + ground springs), symmetric.
        Kb: (N, N) internal viscous damping of the shaft, ``eta K_shaft``.
        Kc: (N, N) circulatory matrix of the internal damping (skew), stiffness
            term ``Omega Kc``.
        C_ext: (N, N) external (non-rotating) damping of the ground springs.
        gravity_load: (N,) consistent static load of gravity ``gravity`` along -y [N, N m].
        gravity: gravitational acceleration used for ``gravity_load`` [m/s^2].
        total_mass: shaft + disks mass [kg].
        center_of_gravity: axial position of the centre of mass [m].
        diametral_inertia: diametral moment of inertia about the centre of mass
            [kg m^2] (shaft slices with their own rotary inertia, plus disks).
        polar_inertia: polar moment of inertia about the axis [kg m^2].
        mesh: the shaft mesh.
        disks: the rigid disks.
        springs: the ground springs.
    """

    nodes: np.ndarray
    M: np.ndarray
    G: np.ndarray
    K: np.ndarray
    Kb: np.ndarray
    Kc: np.ndarray
    C_ext: np.ndarray
    gravity_load: np.ndarray
    gravity: float
    total_mass: float
    center_of_gravity: float
    diametral_inertia: float
    polar_inertia: float
    mesh: Mesh
    disks: tuple[RigidDisk, ...]
    springs: tuple[GroundSpring, ...]

    @property
    def n_nodes(self) -> int:
        """Number of nodes n."""
        return int(self.nodes.size)

    @property
    def n_dof(self) -> int:
        """Number of DOFs N = 4 n."""
        return 4 * int(self.nodes.size)

    def node_at(self, position: float, tol: float = 1e-9) -> int:
        """Index of the node at axial ``position`` [m], within ``tol * length``.

        Raises:
            ValueError: no node there.
        """
        length = float(self.nodes[-1])
        i = int(np.argmin(np.abs(self.nodes - position)))
        if abs(self.nodes[i] - position) > tol * length:
            raise ValueError(f"no node at z = {position!r} m (nearest {self.nodes[i]!r} m)")
        return i

    def dof(self, node: int, name: str) -> int:
        """Global index of DOF ``name`` in {'ux', 'uy', 'sx', 'sy'} of ``node``."""
        if not 0 <= node < self.n_nodes:
            raise ValueError(f"node {node!r} out of range [0, {self.n_nodes})")
        try:
            return 4 * node + _DOF_INDEX[name]
        except KeyError:
            raise ValueError(f"unknown DOF name {name!r}, expected one of {DOF_NAMES}") from None

    def damping(self, speed: float) -> np.ndarray:
        """(N, N) velocity matrix ``Kb + C_ext + speed G`` at spin ``speed`` [rad/s]."""
        return self.Kb + self.C_ext + speed * self.G

    def stiffness(self, speed: float) -> np.ndarray:
        """(N, N) displacement matrix ``K + speed Kc`` at spin ``speed`` [rad/s]."""
        return self.K + speed * self.Kc


def assemble_rotor(
    sections: Sequence[ShaftSection],
    disks: Sequence[RigidDisk] = (),
    springs: Sequence[GroundSpring] = (),
    stations: Sequence[float] = (),
    gravity: float = 9.81,
) -> RotorModel:
    """Mesh and assemble the rotor.

    Disk and spring positions are added to ``stations`` automatically, so each is
    a node. Disks contribute ``m`` on u_x, u_y, ``Id`` on s_x, s_y and
    ``G[s_x, s_y] = Ip = -G[s_y, s_x]``; springs add ``k_radial`` / ``k_angular``
    on the diagonal of K and ``c_radial`` / ``c_angular`` on that of C_ext.

    Args:
        sections: shaft sections from z = 0.
        disks: rigid disks.
        springs: isotropic springs/dampers to ground.
        stations: further positions [m] that must be nodes (bearings, unbalances...).
        gravity: gravitational acceleration along -y [m/s^2].
    """
    disks = tuple(disks)
    springs = tuple(springs)
    all_stations = [
        *map(float, stations),
        *(d.position for d in disks),
        *(s.position for s in springs),
    ]
    mesh = build_mesh(sections, all_stations)
    n = mesh.n_nodes
    N = 4 * n
    M = np.zeros((N, N))
    G = np.zeros((N, N))
    K = np.zeros((N, N))
    Kb = np.zeros((N, N))
    Kc = np.zeros((N, N))
    C = np.zeros((N, N))
    f = np.zeros(N)

    mass = first = second = polar = 0.0
    for e, (props, L) in enumerate(zip(mesh.element_properties, mesh.element_lengths, strict=True)):
        em = element_matrices(props, float(L))
        sl = slice(4 * e, 4 * e + 8)
        M[sl, sl] += em.M
        G[sl, sl] += em.G
        K[sl, sl] += em.K
        Kb[sl, sl] += em.Kb
        Kc[sl, sl] += em.Kc
        f[sl] -= gravity * props.rho * props.area * em.load
        za, zb = float(mesh.nodes[e]), float(mesh.nodes[e + 1])
        mA = props.rho * props.area
        mass += mA * (zb - za)
        first += mA * (zb**2 - za**2) / 2.0
        second += mA * (zb**3 - za**3) / 3.0 + props.rho * props.inertia * (zb - za)
        polar += 2.0 * props.rho * props.inertia * (zb - za)

    model_nodes = mesh.nodes

    def node_of(z: float) -> int:
        return int(np.argmin(np.abs(model_nodes - z)))

    for d in disks:
        i = node_of(d.position)
        ux, uy, sx, sy = 4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3
        M[ux, ux] += d.mass
        M[uy, uy] += d.mass
        M[sx, sx] += d.Id
        M[sy, sy] += d.Id
        G[sx, sy] += d.Ip
        G[sy, sx] -= d.Ip
        f[uy] -= gravity * d.mass
        z = float(model_nodes[i])
        mass += d.mass
        first += d.mass * z
        second += d.mass * z**2 + d.Id
        polar += d.Ip
    for s in springs:
        i = node_of(s.position)
        for k, (kk, cc) in enumerate(
            (
                (s.k_radial, s.c_radial),
                (s.k_radial, s.c_radial),
                (s.k_angular, s.c_angular),
                (s.k_angular, s.c_angular),
            )
        ):
            K[4 * i + k, 4 * i + k] += kk
            C[4 * i + k, 4 * i + k] += cc

    zcg = first / mass
    return RotorModel(
        nodes=model_nodes,
        M=_frozen(M),
        G=_frozen(G),
        K=_frozen(K),
        Kb=_frozen(Kb),
        Kc=_frozen(Kc),
        C_ext=_frozen(C),
        gravity_load=_frozen(f),
        gravity=float(gravity),
        total_mass=mass,
        center_of_gravity=zcg,
        diametral_inertia=second - mass * zcg**2,
        polar_inertia=polar,
        mesh=mesh,
        disks=disks,
        springs=springs,
    )
