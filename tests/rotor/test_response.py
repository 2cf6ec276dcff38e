"""Synchronous unbalance response of a Jeffcott rotor vs the closed form.

Massless pinned-pinned shaft (stiffness k at mid-span), disk m at mid-span,
external damper c_e at the disk, internal damping c_i = eta k. Synchronous
forward whirl z = u_x + i u_y = Z e^{i Omega t} under the unbalance force
m_e Omega^2 e^{i (Omega t + phase)}:

    (k - m Omega^2 + i Omega (c_i + c_e) - i Omega c_i) Z = m_e Omega^2 e^{i phase},

so the rotating internal damping cancels for synchronous whirl (the shaft does not
flex in the rotating frame) - a second check of the sign of Kc.
"""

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
    synchronous_response,
    unbalance_force,
)

L, R, ETA = 0.5, 0.01, 3e-5
MAT = Material(E=2.11e11, nu=0.3, rho=0.078, eta=ETA)  # shaft 1e-5 of steel density
DISK = RigidDisk(L / 2, 5.0, 0.01, 0.02)


@pytest.mark.parametrize("ratio", [0.5, 0.98, 1.0, 2.0])
def test_jeffcott_unbalance_response(ratio: float) -> None:
    E, nu = MAT.E, MAT.nu
    A, I = math.pi * R**2, math.pi * R**4 / 4
    kGA = 6 * (1 + nu) / (7 + 6 * nu) * E / (2 * (1 + nu)) * A
    k = 1.0 / (L**3 / (48 * E * I) + L / (4 * kGA))
    wn = math.sqrt(k / DISK.mass)
    c_e = 0.02 * 2 * math.sqrt(k * DISK.mass)  # 2 % of critical
    model = assemble_rotor([ShaftSection(L, R, 0.0, MAT, L / 10)], [DISK],
                           [GroundSpring(L / 2, 0.0, 0.0, c_radial=c_e)])
    w, me, phase = ratio * wn, 1e-5, 0.7
    fc, fs = unbalance_force(model, L / 2, me, phase, w)
    xc, xs = synchronous_response(model, fc, fs, w, supports="rigid",
                                  support_positions=[0.0, L])
    Z = me * w**2 * np.exp(1j * phase) / (k - DISK.mass * w**2 + 1j * w * c_e)
    i = model.node_at(L / 2)
    # x(t) = Re(Z e^{iwt}) = Re Z cos - Im Z sin ; y(t) = Im Z cos + Re Z sin
    got = np.array([xc[4 * i], xs[4 * i], xc[4 * i + 1], xs[4 * i + 1]])
    ref = np.array([Z.real, -Z.imag, Z.imag, Z.real])
    err = np.max(np.abs(got - ref)) / abs(Z)
    print(f"Omega/omega_n = {ratio}: |Z| = {abs(Z):.3e} m, relative error {err:.1e}")
    # shaft mass (1e-5 of steel) shifts omega_n by ~6e-7, amplified by 1/(2 zeta) = 25
    assert err < 1e-4
    assert abs(xc[4 * i + 2]) < 1e-9 * abs(Z) / L  # symmetric mode: no disk tilt
