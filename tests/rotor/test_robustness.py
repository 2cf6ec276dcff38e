"""Fine meshes of the project's small rotor (DESIGN.md section 3): eigenvalues of the
physical modes converge with the mesh although the shear modes of short elements
reach ~1e7 rad/s and are nearly critically damped by the internal damping; no
spurious low mode appears, and static solutions stay regular.

References: mesh self-convergence (h = 5 mm vs 1.3 mm) and static equilibrium."""

from __future__ import annotations

import math

import numpy as np
import pytest

from texstab.rotor import (
    GroundSpring,
    Material,
    ShaftSection,
    assemble_rotor,
    disk_from_geometry,
    modes,
    static_reactions,
)

STEEL = Material(E=211e9, nu=0.3, rho=7800.0, eta=2e-7)
DISK = disk_from_geometry(0.065, 7.5e-3, 2.5e-3, 5e-3, 2700.0)
COUPLING = GroundSpring(0.0, 8400.0, 0.014 * 180.0 / math.pi)  # 0.014 N m/deg


def _model(h: float):
    return assemble_rotor([ShaftSection(0.13, 2.5e-3, 0.0, STEEL, h)], [DISK], [COUPLING],
                          stations=[0.03, 0.1])


def _low_modes(h: float) -> np.ndarray:
    res = modes(_model(h), 2500.0, supports="springs", support_positions=[0.03, 0.1],
                support_stiffness=1e5, max_damping_ratio=0.5)[0]
    assert res.n_rigid == 0
    return res.eigenvalues[:6]


def test_fine_mesh_modes_converge_without_spurious_modes() -> None:
    coarse, fine = _low_modes(5e-3), _low_modes(1.3e-3)
    assert np.all(fine.imag > 2900.0)  # nothing spurious below the film-supported modes
    rel_im = np.abs(fine.imag / coarse.imag - 1)
    rel_re = np.abs(fine.real / coarse.real - 1)
    print("h 5 mm vs 1.3 mm: |d omega|/omega", rel_im.max(), "|d sigma|/sigma", rel_re.max())
    assert rel_im.max() < 1e-5
    assert rel_re.max() < 1e-3  # the growth rates are ~1e-6 of the frequencies


def test_fine_mesh_static() -> None:
    model = _model(5e-4)
    res = static_reactions(model, [0.03, 0.1])
    i0 = model.node_at(0.0)
    f_coupling = -COUPLING.k_radial * res.displacement[model.dof(i0, "uy")]
    total = np.sum(res.reactions[:, 1]) + f_coupling
    assert total == pytest.approx(model.total_mass * 9.81, rel=1e-9)
    assert res.reactions[0, 1] == pytest.approx(0.108, rel=0.02)  # ~0.11 N per bearing
