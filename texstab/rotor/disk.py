"""Rigid disks (SI units: m, kg, kg m^2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["RigidDisk", "disk_from_geometry"]


@dataclass(frozen=True)
class RigidDisk:
    """A rigid axisymmetric disk whose centre of mass sits on the shaft axis.

    Attributes:
        position: axial position of the disk centre [m] (becomes a mesh node).
        mass: mass [kg].
        Id: diametral moment of inertia about the disk centre [kg m^2].
        Ip: polar moment of inertia about the shaft axis [kg m^2].
    """

    position: float
    mass: float
    Id: float
    Ip: float

    def __post_init__(self) -> None:
        if not self.mass >= 0.0 or not self.Id >= 0.0 or not self.Ip >= 0.0:
            raise ValueError(
                f"disk mass and inertias must be >= 0, got {self.mass!r}, {self.Id!r}, {self.Ip!r}"
            )


def disk_from_geometry(
    position: float, r_outer: float, r_inner: float, length: float, rho: float
) -> RigidDisk:
    """Rigid disk of a homogeneous hollow cylinder (the shaft bore is ``r_inner``).

    ``m = rho pi (ro^2 - ri^2) L``, ``Id = m (3 (ro^2 + ri^2) + L^2) / 12`` about a
    diameter through its own centre, ``Ip = m (ro^2 + ri^2) / 2``.

    Args:
        position: axial position of the disk centre [m].
        r_outer: outer radius [m].
        r_inner: bore radius [m].
        length: axial length of the disk [m].
        rho: density [kg/m^3].
    """
    if not (0.0 <= r_inner < r_outer and length > 0.0 and rho > 0.0):
        raise ValueError(
            f"invalid disk geometry r_outer={r_outer!r}, r_inner={r_inner!r}, "
            f"length={length!r}, rho={rho!r}"
        )
    mass = rho * math.pi * (r_outer**2 - r_inner**2) * length
    s = r_outer**2 + r_inner**2
    return RigidDisk(
        position=position,
        mass=mass,
        Id=mass * (3.0 * s + length**2) / 12.0,
        Ip=mass * s / 2.0,
    )
