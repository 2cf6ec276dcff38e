"""Isotropic springs and dampers from a shaft node to ground (couplings, pedestals).

SI units: m, N/m, N m/rad, N s/m, N m s/rad.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["GroundSpring"]


@dataclass(frozen=True)
class GroundSpring:
    """Isotropic linear spring and viscous damper from a shaft node to ground.

    Acts identically on both translations (u_x, u_y) and on both slopes (s_x, s_y).

    Attributes:
        position: axial position [m] (becomes a mesh node).
        k_radial: translational stiffness [N/m].
        k_angular: angular (slope) stiffness [N m/rad].
        c_radial: translational damping [N s/m].
        c_angular: angular damping [N m s/rad].
    """

    position: float
    k_radial: float
    k_angular: float
    c_radial: float = 0.0
    c_angular: float = 0.0

    def __post_init__(self) -> None:
        vals = (self.k_radial, self.k_angular, self.c_radial, self.c_angular)
        if not all(v >= 0.0 for v in vals):
            raise ValueError(f"spring stiffness and damping must be >= 0, got {vals!r}")
