"""Mass and inertia totals recovered from the assembled matrices vs hand computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from texstab.rotor import (
    Material,
    RigidDisk,
    ShaftSection,
    assemble_rotor,
    disk_from_geometry,
)

STEEL = Material(E=2.11e11, nu=0.3, rho=7800.0)
ALU = 2700.0


def test_disk_from_geometry_matches_difference_of_solid_cylinders() -> None:
    ro, ri, h = 7.5e-3, 2.5e-3, 5e-3

    def solid(r: float) -> tuple[float, float, float]:
        m = ALU * math.pi * r**2 * h
        return m, m * (3 * r**2 + h**2) / 12, m * r**2 / 2

    mo, ido, ipo = solid(ro)
    mi, idi, ipi = solid(ri)
    d = disk_from_geometry(0.065, ro, ri, h, ALU)
    assert d.mass == pytest.approx(mo - mi, rel=1e-14)
    assert d.Id == pytest.approx(ido - idi, rel=1e-14)
    assert d.Ip == pytest.approx(ipo - ipi, rel=1e-14)
    assert d.mass == pytest.approx(2.1206e-3, rel=1e-4)  # 2.12 g: paper's reference disk


def test_rigid_body_quadratic_forms() -> None:
    # two sections (one hollow) + two disks, hand-computed totals below
    s1 = ShaftSection(0.04, 3e-3, 1e-3, STEEL, 0.007)
    s2 = ShaftSection(0.09, 2.5e-3, 0.0, STEEL, 0.006)
    d1 = RigidDisk(0.065, 0.05, 2e-6, 3e-6)
    d2 = RigidDisk(0.13, 0.02, 1e-6, 1.5e-6)
    model = assemble_rotor([s1, s2], [d1, d2], stations=[0.03, 0.1])

    rho = STEEL.rho
    A1, I1 = math.pi * (3e-3**2 - 1e-3**2), math.pi * (3e-3**4 - 1e-3**4) / 4
    A2, I2 = math.pi * 2.5e-3**2, math.pi * 2.5e-3**4 / 4
    m1, m2 = rho * A1 * 0.04, rho * A2 * 0.09
    mass = m1 + m2 + d1.mass + d2.mass
    first = m1 * 0.02 + m2 * (0.04 + 0.045) + d1.mass * 0.065 + d2.mass * 0.13
    # second moment about z = 0: slices m z^2 plus their own rotary inertia rho I dz
    second = (rho * A1 * 0.04**3 / 3 + rho * I1 * 0.04
              + rho * A2 * (0.13**3 - 0.04**3) / 3 + rho * I2 * 0.09
              + d1.mass * 0.065**2 + d1.Id + d2.mass * 0.13**2 + d2.Id)
    polar = 2 * rho * I1 * 0.04 + 2 * rho * I2 * 0.09 + d1.Ip + d2.Ip

    z = model.nodes
    tx = np.zeros(model.n_dof)
    tx[0::4] = 1.0
    rx = np.zeros(model.n_dof)
    rx[0::4], rx[2::4] = z, 1.0  # rigid tilt in the x-z plane: u_x = z, s_x = du_x/dz
    ry = np.zeros(model.n_dof)
    ry[1::4], ry[3::4] = z, 1.0
    M, G = model.M, model.G
    assert tx @ M @ tx == pytest.approx(mass, rel=1e-12)
    assert tx @ M @ rx == pytest.approx(first, rel=1e-12)
    assert rx @ M @ rx == pytest.approx(second, rel=1e-12)
    assert ry @ M @ ry == pytest.approx(second, rel=1e-12)
    assert rx @ G @ ry == pytest.approx(polar, rel=1e-12)
    assert ry @ G @ rx == pytest.approx(-polar, rel=1e-12)
    zcg = first / mass
    assert model.total_mass == pytest.approx(mass, rel=1e-12)
    assert model.center_of_gravity == pytest.approx(zcg, rel=1e-12)
    assert model.diametral_inertia == pytest.approx(second - mass * zcg**2, rel=1e-10)
    assert model.polar_inertia == pytest.approx(polar, rel=1e-12)
    # rigid motions store no strain energy
    for v in (tx, rx, ry):
        assert np.abs(model.K @ v).max() < 1e-9 * np.abs(model.K).max()
