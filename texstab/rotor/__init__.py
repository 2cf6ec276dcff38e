"""Timoshenko finite element rotor model (texstab.rotor).

Conventions (see docs/theory/rotor.md): shaft axis z from the coupling end, x
horizontal, y vertical (gravity along -y), spin Omega > 0 about +z (x towards y).
4 DOFs per node ``[u_x, u_y, s_x, s_y]``, global index ``4 i + (0, 1, 2, 3)``,
where ``s_x``, ``s_y`` are the cross-section rotations signed as the slopes
``du_x/dz``, ``du_y/dz`` (equal to them in the Euler-Bernoulli limit). Equation of
motion ``M x'' + (Kb + C_ext + Omega G) x' + (K + Omega Kc) x = f``. SI units.
"""

from texstab.rotor.assembly import DOF_NAMES, RotorModel, assemble_rotor
from texstab.rotor.disk import RigidDisk, disk_from_geometry
from texstab.rotor.elements import ElementMatrices, element_matrices, shape_functions
from texstab.rotor.forcing import unbalance_force
from texstab.rotor.materials import (
    Material,
    SectionProperties,
    ShaftSection,
    section_properties,
    shear_coefficient,
)
from texstab.rotor.mesh import Mesh, build_mesh
from texstab.rotor.modes import (
    CampbellData,
    ModalResult,
    campbell_data,
    critical_speeds,
    modes,
    whirl_components,
)
from texstab.rotor.response import synchronous_response
from texstab.rotor.rigid import free_rigid_motions
from texstab.rotor.springs import GroundSpring
from texstab.rotor.static import StaticResult, static_reactions
from texstab.rotor.supports import SupportKind, support_constraints

__all__ = [
    "DOF_NAMES",
    "CampbellData",
    "ElementMatrices",
    "GroundSpring",
    "Material",
    "Mesh",
    "ModalResult",
    "RigidDisk",
    "RotorModel",
    "SectionProperties",
    "ShaftSection",
    "StaticResult",
    "SupportKind",
    "assemble_rotor",
    "build_mesh",
    "campbell_data",
    "critical_speeds",
    "disk_from_geometry",
    "element_matrices",
    "free_rigid_motions",
    "modes",
    "section_properties",
    "shape_functions",
    "shear_coefficient",
    "static_reactions",
    "support_constraints",
    "synchronous_response",
    "unbalance_force",
    "whirl_components",
]
