"""Sign and layout conventions: DOFs, gravity, unbalance phase, matrix symmetries,
orbit sense of the whirl classification."""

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
    disk_from_geometry,
    modes,
    unbalance_force,
    whirl_components,
)

MAT = Material(E=2.11e11, nu=0.3, rho=7800.0, eta=2e-7)


def _model():
    sections = [ShaftSection(0.13, 2.5e-3, 0.0, MAT, 0.005)]
    disk = disk_from_geometry(0.065, 7.5e-3, 2.5e-3, 5e-3, 2700.0)
    coupling = GroundSpring(0.0, 8400.0, 0.014 * 180 / math.pi, c_radial=0.5)
    return assemble_rotor(sections, [disk], [coupling], stations=[0.03, 0.1])


def test_dof_layout() -> None:
    model = _model()
    i = model.node_at(0.065)
    assert [model.dof(i, n) for n in ("ux", "uy", "sx", "sy")] == [4 * i + k for k in range(4)]
    with pytest.raises(ValueError):
        model.dof(i, "rz")
    with pytest.raises(ValueError):
        model.node_at(0.0651)
    assert model.n_dof == 4 * model.nodes.size


def test_gravity_load_is_total_weight_along_minus_y() -> None:
    model = _model()
    f = model.gravity_load
    assert np.sum(f[1::4]) == pytest.approx(-model.total_mass * 9.81, rel=1e-12)
    np.testing.assert_array_equal(f[0::4], 0.0)
    np.testing.assert_array_equal(f[2::4], 0.0)
    # moment about z = 0 of the consistent loads = weight x centre of gravity
    moment = np.sum(f[1::4] * model.nodes) + np.sum(f[3::4])
    assert moment == pytest.approx(-model.total_mass * 9.81 * model.center_of_gravity,
                                   rel=1e-12)
    g2 = assemble_rotor(model.mesh.sections, model.disks, model.springs, gravity=3.71)
    assert np.sum(g2.gravity_load[1::4]) == pytest.approx(-model.total_mass * 3.71, rel=1e-12)


def test_matrix_symmetries() -> None:
    model = _model()
    for a in (model.M, model.K, model.Kb, model.C_ext):
        np.testing.assert_allclose(a, a.T, rtol=0, atol=1e-14 * np.abs(a).max())
    for a in (model.G, model.Kc):
        np.testing.assert_allclose(a, -a.T, rtol=0, atol=0)
    ev = np.linalg.eigvalsh(model.K)
    assert ev.min() > -1e-12 * ev.max()  # positive semi-definite
    assert np.linalg.eigvalsh(model.M).min() > 0.0
    # Kb is eta times the shaft stiffness only (the coupling spring is excluded)
    K_shaft = model.K.copy()
    i0 = model.node_at(0.0)
    for k, kk in enumerate((8400.0, 8400.0, 0.014 * 180 / math.pi, 0.014 * 180 / math.pi)):
        K_shaft[4 * i0 + k, 4 * i0 + k] -= kk
    np.testing.assert_allclose(model.Kb, MAT.eta * K_shaft, rtol=0,
                               atol=1e-12 * MAT.eta * np.abs(K_shaft).max())
    assert model.C_ext[4 * i0, 4 * i0] == 0.5
    # read-only arrays: the frozen model cannot be altered in place
    with pytest.raises(ValueError):
        model.K[0, 0] = 1.0


def test_unbalance_force_phase_and_direction() -> None:
    model = _model()
    i = model.node_at(0.065)
    me, w = 1e-7, 2500.0  # 0.1 g mm
    F = me * w**2
    for phase in (0.0, 0.3, math.pi / 2, 2.0):
        c, s = unbalance_force(model, 0.065, me, phase, w)
        for wt in np.linspace(0, 2 * math.pi, 9):
            f = c * math.cos(wt) + s * math.sin(wt)
            # the force points at the unbalance: angle wt + phase from +x towards +y
            np.testing.assert_allclose(
                [f[4 * i], f[4 * i + 1]],
                [F * math.cos(wt + phase), F * math.sin(wt + phase)], rtol=0, atol=1e-15 * F)
            assert np.count_nonzero(f) <= 2
    c, s = unbalance_force(model, 0.065, me, 0.0, w)
    assert c[4 * i] == pytest.approx(F) and s[4 * i + 1] == pytest.approx(F)  # x at t=0, then y


def test_forward_mode_orbit_turns_with_the_spin() -> None:
    """Sample the orbit of every classified mode in time: forward means the angle
    of (u_x, u_y) increases (from x towards y, like Omega > 0)."""
    L = 0.3
    disk = disk_from_geometry(L, 0.15, 0.01, 0.03, 7800.0)
    light = Material(E=2.11e11, nu=0.3, rho=0.078)
    model = assemble_rotor([ShaftSection(L, 0.01, 0.0, light, 0.05)], [disk],
                           [GroundSpring(0.0, 1e9, 1e7)])
    res = modes(model, 200.0, n_modes=4)[0]
    tip = model.node_at(L)
    t = np.linspace(0, 1, 200, endpoint=False)
    seen = set()
    for m in range(4):
        lam, v = res.eigenvalues[m], res.shapes[:, m]
        assert lam.imag > 0
        # one period of u(t) = Re(v e^{i omega t}), omega t = 2 pi t
        ux = np.real(v[4 * tip] * np.exp(2j * np.pi * t))
        uy = np.real(v[4 * tip + 1] * np.exp(2j * np.pi * t))
        area = np.sum(ux * np.roll(uy, -1) - uy * np.roll(ux, -1))  # > 0: counter-clockwise
        expected = "forward" if area > 0 else "backward"
        assert res.whirl[m] == expected
        rf, rb = whirl_components(v)
        assert (rf[tip] > rb[tip]) == (area > 0)
        seen.add(expected)
    assert seen == {"forward", "backward"}


def test_disk_and_spring_become_nodes() -> None:
    model = assemble_rotor([ShaftSection(0.1, 3e-3, 0.0, MAT, 0.03)],
                           [RigidDisk(0.0123, 0.01, 1e-7, 2e-7)], [GroundSpring(0.077, 1e3, 0)])
    i = model.node_at(0.0123)
    j = model.node_at(0.077)
    assert model.M[4 * i, 4 * i] > 0.01
    assert model.G[4 * i + 2, 4 * i + 3] > 2e-7 * 0.999  # G[sx, sy] = +Ip
    assert model.K[4 * j, 4 * j] > 1e3
