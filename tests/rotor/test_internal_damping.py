"""Rotating internal damping: stable below the first critical speed, unstable above.

Reference: the Jeffcott reduction of a symmetric rotor (disk at mid-span of a
pinned-pinned shaft). For a massless shaft it is exact: the shaft DOFs other than
the disk translation carry no inertia, so in the rotating frame they follow the
disk with the condensed stiffness k = 1 / (L^3/(48 EI) + L/(4 kappa G A)) acting
on (x + eta dx/dt): the disk sees c_i = eta k, rotating. In complex form,
m z'' + (c_i + c_e) z' + (k - i Omega c_i) z = 0, whose forward root crosses the
imaginary axis at Omega = omega_n (1 + c_e / c_i), omega_n = sqrt(k/m).
The shaft here has 1e-3 of steel's density, so the reduction is exact to ~1e-4.
"""

from __future__ import annotations

import math

import pytest
import scipy.optimize

from texstab.rotor import GroundSpring, Material, RigidDisk, ShaftSection, assemble_rotor, modes
from texstab.testing import record_validation

L, R = 0.5, 0.01
ETA = 3e-5  # s
MAT = Material(E=2.11e11, nu=0.3, rho=7.8, eta=ETA)
DISK = RigidDisk(position=L / 2, mass=5.0, Id=0.01, Ip=0.02)


def _jeffcott() -> tuple[float, float]:
    """(k [N/m], omega_n [rad/s]) of the disk on the massless pinned-pinned shaft."""
    E, nu = MAT.E, MAT.nu
    A, I = math.pi * R**2, math.pi * R**4 / 4
    kGA = 6 * (1 + nu) / (7 + 6 * nu) * E / (2 * (1 + nu)) * A
    k = 1.0 / (L**3 / (48 * E * I) + L / (4 * kGA))
    return k, math.sqrt(k / DISK.mass)


def _growth(c_ext: float):
    springs = [GroundSpring(L / 2, 0.0, 0.0, c_radial=c_ext)] if c_ext else []
    model = assemble_rotor([ShaftSection(L, R, 0.0, MAT, L / 10)], [DISK], springs)

    def f(speed: float) -> float:
        res = modes(model, speed, supports="rigid", support_positions=[0.0, L])[0]
        return res.growth_rate  # largest real part over all eigenvalues [1/s]

    return f


def test_onset_at_first_critical_speed_without_external_damping() -> None:
    _, wn = _jeffcott()
    f = _growth(0.0)
    assert f(0.9 * wn) < 0.0  # stable below the critical speed
    assert f(1.1 * wn) > 0.0  # unstable above
    onset = scipy.optimize.brentq(f, 0.95 * wn, 1.05 * wn, xtol=1e-6 * wn)
    print("internal damping only: onset / omega_n - 1 =", onset / wn - 1)
    assert onset == pytest.approx(wn, rel=5e-4)
    record_validation(abs(onset / wn - 1))


def test_external_damping_raises_onset() -> None:
    k, wn = _jeffcott()
    c_i = ETA * k
    c_e = 0.5 * c_i
    expected = wn * (1.0 + c_e / c_i)
    f = _growth(c_e)
    assert f(1.2 * wn) < 0.0  # now stable above omega_n
    onset = scipy.optimize.brentq(f, 1.3 * wn, 1.7 * wn, xtol=1e-6 * wn)
    # Tolerance a few %: the Jeffcott reduction neglects the shaft's mass (1e-3 of
    # steel here, ~1e-4 effect) and the damped frequency shift (zeta ~ eta wn/2 ~ 1e-2)
    # is second order; observed agreement is far better than the bound.
    print("with c_e = c_i/2: onset / (omega_n (1 + c_e/c_i)) - 1 =", onset / expected - 1)
    assert onset == pytest.approx(expected, rel=5e-4)
    record_validation(abs(onset / expected - 1))
