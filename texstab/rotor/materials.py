"""Shaft materials, shaft sections and their cross-section properties.

All quantities are SI: pascal, kilogram, metre, second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "Material",
    "SectionProperties",
    "ShaftSection",
    "section_properties",
    "shear_coefficient",
]


@dataclass(frozen=True)
class Material:
    """Isotropic linear viscoelastic (Kelvin-Voigt) shaft material.

    Attributes:
        E: Young's modulus [Pa].
        nu: Poisson's ratio [-], 0 <= nu < 0.5.
        rho: density [kg/m^3].
        eta: internal (rotating) viscous damping time constant [s]; the stress is
            ``sigma = E (eps + eta d(eps)/dt)`` (and likewise ``tau = G (gamma +
            eta d(gamma)/dt)``), the strain rate being the material (rotating-frame)
            rate.
    """

    E: float
    nu: float
    rho: float
    eta: float = 0.0

    def __post_init__(self) -> None:
        if not self.E > 0.0:
            raise ValueError(f"Young's modulus E must be > 0, got {self.E!r}")
        if not 0.0 <= self.nu < 0.5:
            raise ValueError(f"Poisson's ratio nu must be in [0, 0.5), got {self.nu!r}")
        if not self.rho > 0.0:
            raise ValueError(f"density rho must be > 0, got {self.rho!r}")
        if not self.eta >= 0.0:
            raise ValueError(f"internal damping eta must be >= 0, got {self.eta!r}")

    @property
    def G(self) -> float:
        """Shear modulus ``E / (2 (1 + nu))`` [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))


@dataclass(frozen=True)
class ShaftSection:
    """A uniform hollow (or solid, ``r_inner = 0``) circular shaft section.

    Sections are laid end to end from the axial coordinate z = 0 (coupling end).

    Attributes:
        length: axial length [m].
        r_outer: outer radius [m].
        r_inner: bore radius [m], 0 for a solid shaft.
        material: the shaft material.
        max_element_length: largest finite element allowed in this section [m].
    """

    length: float
    r_outer: float
    r_inner: float
    material: Material
    max_element_length: float

    def __post_init__(self) -> None:
        if not self.length > 0.0:
            raise ValueError(f"section length must be > 0, got {self.length!r}")
        if not self.r_outer > 0.0:
            raise ValueError(f"r_outer must be > 0, got {self.r_outer!r}")
        if not 0.0 <= self.r_inner < self.r_outer:
            raise ValueError(f"r_inner must satisfy 0 <= r_inner < r_outer, got {self.r_inner!r}")
        if not self.max_element_length > 0.0:
            raise ValueError(f"max_element_length must be > 0, got {self.max_element_length!r}")


@dataclass(frozen=True)
class SectionProperties:
    """Cross-section and material constants used by the beam element.

    Attributes:
        E: Young's modulus [Pa].
        G: shear modulus [Pa].
        rho: density [kg/m^3].
        eta: internal damping time constant [s].
        area: cross-section area A [m^2].
        inertia: diametral second moment of area I [m^4] (polar is 2 I).
        kappa: shear coefficient [-] (Cowper, see :func:`shear_coefficient`).
        r_outer: outer radius [m].
        r_inner: inner radius [m].
    """

    E: float
    G: float
    rho: float
    eta: float
    area: float
    inertia: float
    kappa: float
    r_outer: float
    r_inner: float


def shear_coefficient(r_outer: float, r_inner: float, nu: float) -> float:
    """Cowper's (1966) shear coefficient of a hollow circular section.

    ``kappa = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu) (1 + m^2)^2 + (20 + 12 nu) m^2)``
    with ``m = r_inner / r_outer``; it reduces to ``6 (1 + nu) / (7 + 6 nu)`` for a
    solid circle. Cowper's form is used (rather than Hutchinson's 2001 one)
    because it is a closed form valid for the hollow section and the one used in
    rotordynamics texts (Friswell et al. 2010). Hutchinson's is larger by ~4 % for
    a solid circle at nu = 0.3 (0.925 vs 0.886); for the slender shafts of this
    project that moves the bending frequencies by ~1e-4 or less (5.6e-5 on the
    first pinned-pinned mode of the 130 mm x 2.5 mm reference shaft).

    Args:
        r_outer: outer radius [m].
        r_inner: inner radius [m].
        nu: Poisson's ratio [-].

    Returns:
        kappa [-].
    """
    m2 = (r_inner / r_outer) ** 2
    a = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m2)


def section_properties(section: ShaftSection) -> SectionProperties:
    """Area, second moment of area, shear coefficient and material data of a section.

    ``A = pi (ro^2 - ri^2)``, ``I = pi (ro^4 - ri^4) / 4``.
    """
    ro, ri = section.r_outer, section.r_inner
    mat = section.material
    return SectionProperties(
        E=mat.E,
        G=mat.G,
        rho=mat.rho,
        eta=mat.eta,
        area=math.pi * (ro**2 - ri**2),
        inertia=math.pi * (ro**4 - ri**4) / 4.0,
        kappa=shear_coefficient(ro, ri, mat.nu),
        r_outer=ro,
        r_inner=ri,
    )
