"""Gyroscopic splitting of an overhung disk on a (nearly) massless cantilever.

Reference: the analytic 4-DOF (2 per plane) problem built independently here from
the cantilever flexibility matrix (bending + shear + the compliance of the
clamp springs) and the disk inertia. In complex coordinates z = u_x + i u_y,
psi = s_x + i s_y, a whirl z = Z e^{i w t} (w > 0 forward, w < 0 backward) solves

    det([[k11 - m w^2, k12], [k12, k22 - Id w^2 + Ip Omega w]]) = 0,

a quartic in w with two positive (forward) and two negative (backward) roots.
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
    critical_speeds,
    disk_from_geometry,
    modes,
)
from texstab.testing import record_validation

L, R = 0.3, 0.01
LIGHT = Material(E=2.11e11, nu=0.3, rho=7800.0 * 1e-5)  # shaft mass 1e-5 of steel
K_CLAMP_R, K_CLAMP_A = 1e9, 1e7  # stiff but finite clamp (N/m, N m/rad)


def _analytic(speed: float, m: float, Id: float, Ip: float) -> tuple[np.ndarray, np.ndarray]:
    """(forward, backward) whirl frequencies [rad/s], each ascending (2,)."""
    E, nu = LIGHT.E, LIGHT.nu
    I = math.pi * R**4 / 4
    A = math.pi * R**2
    kGA = 6 * (1 + nu) / (7 + 6 * nu) * E / (2 * (1 + nu)) * A
    EI = E * I
    # tip [u, s] = F_mat @ [force, moment]
    F_mat = np.array(
        [
            [L**3 / (3 * EI) + L / kGA + 1 / K_CLAMP_R + L**2 / K_CLAMP_A,
             L**2 / (2 * EI) + L / K_CLAMP_A],
            [L**2 / (2 * EI) + L / K_CLAMP_A, L / EI + 1 / K_CLAMP_A],
        ]
    )
    k = np.linalg.inv(F_mat)
    k11, k12, k22 = k[0, 0], k[0, 1], k[1, 1]
    coeffs = [m * Id, -m * Ip * speed, -(m * k22 + Id * k11), k11 * Ip * speed,
              k11 * k22 - k12**2]
    roots = np.roots(coeffs)
    assert np.allclose(roots.imag, 0.0, atol=1e-6 * np.abs(roots).max())
    w = np.sort(roots.real)
    return np.sort(w[w > 0]), np.sort(-w[w < 0])


@pytest.mark.parametrize("n_el", [10, 60])
def test_overhung_disk_gyroscopic_splitting(n_el: int) -> None:
    """60 elements: highest (shear) frequency ~1e7 x the lowest, so (w_max/w_1)^2 is
    near 1/eps - the eigen solution must still resolve the disk modes."""
    disk = disk_from_geometry(L, r_outer=0.15, r_inner=R, length=0.03, rho=7800.0)
    assert disk.Ip > disk.Id  # flat disk: the forward branch stiffens without bound
    model = assemble_rotor([ShaftSection(L, R, 0.0, LIGHT, L / n_el)], [disk],
                           [GroundSpring(0.0, K_CLAMP_R, K_CLAMP_A)])
    f0, _ = _analytic(0.0, disk.mass, disk.Id, disk.Ip)
    speeds = np.linspace(0.0, 3.0, 7) * f0[0]
    worst = 0.0
    fw_prev = bw_prev = None
    for res in modes(model, speeds, n_modes=4):
        fw_ref, bw_ref = _analytic(res.speed, disk.mass, disk.Id, disk.Ip)
        fw = res.frequencies[np.array([w == "forward" for w in res.whirl])]
        bw = res.frequencies[np.array([w == "backward" for w in res.whirl])]
        assert fw.size == 2 and bw.size == 2, res.whirl
        err = max(np.max(np.abs(fw / fw_ref - 1)), np.max(np.abs(bw / bw_ref - 1)))
        worst = max(worst, err)
        if fw_prev is not None:
            assert np.all(fw > fw_prev)  # forward whirl rises with speed
            assert np.all(bw < bw_prev)  # backward whirl falls with speed
        fw_prev, bw_prev = fw, bw
    print(f"overhung disk ({n_el} el.): worst relative error vs analytic 2-DOF whirl:", worst)
    assert worst < 5e-7
    record_validation(float(worst))


def test_overhung_disk_critical_speed() -> None:
    """Synchronous forward critical speed: the quartic with w = Omega,
    m (Id - Ip) w^4 + (k11 (Ip - Id) - m k22) w^2 + det k = 0 (one root for Ip > Id)."""
    disk = disk_from_geometry(L, r_outer=0.15, r_inner=R, length=0.03, rho=7800.0)
    model = assemble_rotor([ShaftSection(L, R, 0.0, LIGHT, L / 10)], [disk],
                           [GroundSpring(0.0, K_CLAMP_R, K_CLAMP_A)])
    f0, _ = _analytic(0.0, disk.mass, disk.Id, disk.Ip)
    speeds = np.linspace(0.5, 2.0, 31) * f0[0]
    crit = critical_speeds(modes(model, speeds, n_modes=4))
    E, nu = LIGHT.E, LIGHT.nu
    I = math.pi * R**4 / 4
    kGA = 6 * (1 + nu) / (7 + 6 * nu) * E / (2 * (1 + nu)) * math.pi * R**2
    EI = E * I
    F_mat = np.array(
        [[L**3 / (3 * EI) + L / kGA + 1 / K_CLAMP_R + L**2 / K_CLAMP_A,
          L**2 / (2 * EI) + L / K_CLAMP_A],
         [L**2 / (2 * EI) + L / K_CLAMP_A, L / EI + 1 / K_CLAMP_A]])
    k = np.linalg.inv(F_mat)
    m, Id, Ip = disk.mass, disk.Id, disk.Ip
    w2 = np.roots([m * (Id - Ip), k[0, 0] * (Ip - Id) - m * k[1, 1], np.linalg.det(k)])
    ref = np.sqrt(w2[w2 > 0].real)
    assert ref.size == 1 and crit.size == 1
    print("overhung disk critical speed relative error (linear interpolation on a "
          "31-point grid):", crit[0] / ref[0] - 1)
    assert crit[0] == pytest.approx(ref[0], rel=1e-3)


def test_free_spinning_rotor_nutation() -> None:
    """Free-free rotor: rigid motions deflated; the rigid tilt keeps its forward
    nutation at Omega Ip / Id_cg (free axisymmetric rigid body)."""
    Ls, rs = 0.1, 0.02  # short thick shaft: elastic modes far above
    steel = Material(E=2.11e11, nu=0.3, rho=7800.0)
    disk = RigidDisk(Ls / 2, mass=2.0, Id=4e-3, Ip=8e-3)
    model = assemble_rotor([ShaftSection(Ls, rs, 0.0, steel, Ls / 8)], [disk])
    ms = steel.rho * math.pi * rs**2 * Ls
    Is = math.pi * rs**4 / 4
    Id_cg = ms * Ls**2 / 12 + steel.rho * Is * Ls + disk.Id
    Ip = 2 * steel.rho * Is * Ls + disk.Ip
    for speed in (100.0, 1000.0):
        res = modes(model, speed)[0]
        assert res.n_rigid == 4
        w = res.frequencies[0]
        assert res.whirl[0] == "forward"
        # the shaft is not perfectly rigid: relative shift ~ (w / omega_elastic)^2
        w_el = res.frequencies[1]
        err = w / (speed * Ip / Id_cg) - 1
        print(f"nutation at {speed} rad/s: relative deviation from rigid body {err:.2e}, "
              f"(w/w_el)^2 = {(w / w_el) ** 2:.2e}")
        assert abs(err) < 2 * (w / w_el) ** 2
        assert np.all(np.abs(res.eigenvalues.real) < 1e-9 * w_el)  # undamped: no drift
