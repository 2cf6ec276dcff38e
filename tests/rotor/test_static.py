"""Static deflection under self weight and support reactions vs beam formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from texstab.rotor import (
    GroundSpring,
    Material,
    RigidDisk,
    ShaftSection,
    assemble_rotor,
    static_reactions,
)
from texstab.testing import record_validation

STEEL = Material(E=2.11e11, nu=0.3, rho=7800.0)
G_ACC = 9.81


def _simply_supported_midspan(L: float, r: float, ne: int, shear: bool) -> tuple[float, float]:
    model = assemble_rotor([ShaftSection(L, r, 0.0, STEEL, L / ne)], stations=[L / 2])
    res = static_reactions(model, [0.0, L])
    mid = model.node_at(L / 2)
    got = res.displacement[model.dof(mid, "uy")]
    A, I = math.pi * r**2, math.pi * r**4 / 4
    w = STEEL.rho * A * G_ACC  # N/m
    kappa = 6 * (1 + STEEL.nu) / (7 + 6 * STEEL.nu)
    Gs = STEEL.E / (2 * (1 + STEEL.nu))
    ref = -5 * w * L**4 / (384 * STEEL.E * I)
    if shear:
        ref -= w * L**2 / (8 * kappa * Gs * A)
    return got, ref


def test_self_weight_slender_euler_bernoulli() -> None:
    got, ref = _simply_supported_midspan(1.0, 2e-3, 10, shear=False)  # L/D = 250
    err = abs(got / ref - 1)
    print("slender self-weight deflection, relative error vs 5wL^4/384EI:", err)
    assert got < 0.0  # sags along -y
    assert err < 1e-4  # shear correction is ~ 5e-5 here
    record_validation(float(err))


def test_self_weight_stubby_with_shear() -> None:
    got, ref = _simply_supported_midspan(0.1, 0.01, 6, shear=True)  # L/D = 5
    _got_eb, ref_eb = _simply_supported_midspan(0.1, 0.01, 6, shear=False)
    err = abs(got / ref - 1)
    print("stubby self-weight deflection, relative error vs EB + shear:", err,
          "| shear term share:", ref / ref_eb - 1)
    # nodal values of the interdependent element are exact for a distributed load
    assert err < 1e-10
    assert ref / ref_eb - 1 > 0.05


def test_reactions_balance_weight_and_moments() -> None:
    """Shaft + offset disk on two pinned supports and a soft coupling spring."""
    L = 0.13
    disk = RigidDisk(position=0.065, mass=0.1, Id=1e-5, Ip=2e-5)
    spring = GroundSpring(position=0.0, k_radial=8400.0, k_angular=0.8)
    model = assemble_rotor([ShaftSection(L, 2.5e-3, 0.0, STEEL, 0.005)], [disk], [spring],
                           stations=[0.03, 0.1])
    res = static_reactions(model, [0.03, 0.1])
    m_shaft = STEEL.rho * math.pi * 2.5e-3**2 * L
    m_tot = m_shaft + disk.mass
    assert res.total_mass == pytest.approx(m_tot, rel=1e-12)
    zcg = (m_shaft * L / 2 + disk.mass * 0.065) / m_tot
    assert res.center_of_gravity == pytest.approx(zcg, rel=1e-12)
    x = res.displacement
    i0 = model.node_at(0.0)
    f_spring = -spring.k_radial * x[model.dof(i0, "uy")]  # spring force on rotor, +y
    m_spring = -spring.k_angular * x[model.dof(i0, "sy")]
    # vertical force balance and moment balance about z = 0 (moment of +y forces)
    assert np.sum(res.reactions[:, 1]) + f_spring == pytest.approx(m_tot * G_ACC, rel=1e-10)
    moment = np.sum(res.reactions[:, 1] * res.support_positions) + m_spring
    assert moment == pytest.approx(m_tot * G_ACC * zcg, rel=1e-9)
    np.testing.assert_allclose(res.reactions[:, 0], 0.0, atol=1e-12)
    # spring at z = 0 barely loaded vs the supports; per-support load ~ weight/2
    assert np.all(res.reactions[:, 1] > 0.3 * m_tot * G_ACC)


def test_static_requires_enough_supports() -> None:
    model = assemble_rotor([ShaftSection(1.0, 0.01, 0.0, STEEL, 0.1)])
    with pytest.raises(ValueError, match="singular"):
        static_reactions(model, [0.5])


def test_slope_dofs_are_du_dz() -> None:
    """Cantilever (stiff ground spring as clamp) with a tip force +y.

    Pins the slope convention: s_y = +du_y/dz, tip slope F L^2/(2EI) > 0, and the
    nodal slopes match finite differences of the nodal deflections.
    """
    L, r, F = 1.0, 2e-3, 1.0
    k_clamp = 1e6 * 3 * STEEL.E * math.pi * r**4 / 4 / L**3
    model = assemble_rotor([ShaftSection(L, r, 0.0, STEEL, L / 50)],
                           springs=[GroundSpring(0.0, k_clamp, k_clamp * L**2)])
    tip = model.node_at(L)
    load = np.zeros(model.n_dof)
    load[model.dof(tip, "uy")] = F
    res = static_reactions(model, [], gravity=0.0, extra_load=load)
    x = res.displacement
    EI = STEEL.E * math.pi * r**4 / 4
    s_tip = x[model.dof(tip, "sy")]
    assert s_tip == pytest.approx(F * L**2 / (2 * EI), rel=1e-5)
    kGA = 6 * (1 + STEEL.nu) / (7 + 6 * STEEL.nu) * STEEL.E / (2 * (1 + STEEL.nu)) * math.pi * r**2
    u_ref = F * L**3 / (3 * EI) + F * L / kGA
    assert x[model.dof(tip, "uy")] == pytest.approx(u_ref, rel=1e-5)
    uy, sy = x[1::4], x[3::4]
    z = model.nodes
    fd = np.gradient(uy, z, edge_order=2)
    # central differences of a cubic err by h^2 u'''/6 ~ 1.3e-4 s_tip here
    np.testing.assert_allclose(fd[1:-1], sy[1:-1], rtol=0.0, atol=1e-3 * s_tip)
