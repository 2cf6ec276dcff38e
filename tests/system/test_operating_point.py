"""The synchronous orbit of the reference rotor: HBM vs independent routes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from texstab.hbm.floquet import floquet_hbm
from texstab.hbm.solver import solve_hbm
from texstab.system.operating_point import solve_operating_point
from texstab.testing import record_validation

SPEED = 2500.0
STABLE_U = 1.0e-6  # kg m = 1 g mm: Floquet says stable (rho ~ 0.76)
UNSTABLE_U = 3.0e-7  # 0.3 g mm: unstable (rho ~ 1.03)


def test_condensed_hbm_equals_hbm_on_all_dofs(reference_system):
    """Exact condensation: the bearing-DOF problem and the 108-DOF problem give the same orbit."""
    s = reference_system
    nh = 3
    kwargs = dict(nl_dofs=s.nl_dofs, tol=1e-12)
    exc = s.excitation(SPEED, STABLE_U)
    x0 = np.zeros((2 * nh + 1, s.rotor.n_dof))
    reduced = solve_hbm(
        s.linear(SPEED), exc, s.forces(SPEED), SPEED, nh, 16, x0[:, s.nl_dofs], **kwargs
    )
    full = solve_hbm(
        s.linear(SPEED), exc, s.forces(SPEED), SPEED, nh, 16, x0, condense_linear=False, **kwargs
    )
    assert reduced.success and full.success
    scale = np.abs(full.harmonics).max()
    assert np.abs(reduced.harmonics - full.harmonics).max() < 1e-8 * scale
    record_validation(float(np.abs(reduced.harmonics - full.harmonics).max() / scale))


def test_craig_bampton_multipliers_converge_to_full(reference_system):
    """Floquet on the reduced (bearing DOFs + fixed-interface modes) model vs the full model."""
    s = reference_system
    op = solve_operating_point(s, SPEED, STABLE_U)
    assert op.success and op.stable
    full_cfg = dataclasses.replace(s.config.solver, floquet_modes=None)
    full = solve_operating_point(s, SPEED, STABLE_U, full_cfg)
    errors = {}
    for m in (0, 4, 8, 16):
        cfg = dataclasses.replace(s.config.solver, floquet_modes=m)
        errors[m] = abs(
            solve_operating_point(s, SPEED, STABLE_U, cfg).spectral_radius - full.spectral_radius
        )
    print("CB modes -> |rho_CB - rho_full|:", errors)
    assert errors[16] < 4e-6 * full.spectral_radius
    assert errors[16] <= errors[4] and errors[8] <= errors[0]
    assert abs(op.spectral_radius - full.spectral_radius) < 1e-5
    record_validation(errors[16] / full.spectral_radius)


def test_floquet_multipliers_converge_in_samples(reference_system):
    s = reference_system
    op = solve_operating_point(s, SPEED, STABLE_U)
    forces = s.forces(SPEED)
    rho = {
        nt: floquet_hbm(
            s.linear(SPEED), forces, s.nl_dofs, op.harmonics[:, s.nl_dofs], SPEED, nt
        ).spectral_radius
        for nt in (16, 32, 64, 128)
    }
    print("Nt -> rho:", rho)
    d = [abs(rho[a] - rho[128]) for a in (16, 32, 64)]
    assert d[1] < d[0] and d[2] < d[1]
    assert d[1] < 1e-3  # the default Nt = 32 is within 1e-3 of the Nt = 128 value


def test_orbit_converges_in_harmonics_and_samples(reference_system):
    """Convergence in Nh and Nt; the defaults (Nh = 5, Nt = 32) are within 0.1 %."""
    s = reference_system
    base = s.config.solver

    def amp(nh, nt):
        cfg = dataclasses.replace(base, harmonics=nh, samples=nt)
        op = solve_operating_point(s, SPEED, STABLE_U, cfg, stability=False)
        assert op.success, op.message
        return op.amplitudes.bearing("A").orbit_radius

    ref = amp(10, 80)
    by_nh = {nh: abs(amp(nh, 8 * nh) / ref - 1) for nh in (1, 2, 3, 5, 7)}
    by_nt = {nt: abs(amp(5, nt) / ref - 1) for nt in (12, 16, 32, 64)}
    print("Nh -> rel. error:", by_nh, "\nNt (Nh=5) -> rel. error:", by_nt)
    assert by_nh[1] > by_nh[3] > by_nh[7]
    assert by_nt[32] < 5e-5 and by_nh[5] < 1e-3
    record_validation(by_nt[32])


def test_contact_is_a_failed_point_with_reason(reference_system):
    op = solve_operating_point(reference_system, SPEED, 5e-4)
    assert not op.success and op.status == "not converged"
    assert "contact" in op.message
    assert op.stable is None and op.multipliers.size == 0


def test_small_unbalance_unstable_large_stable(reference_system):
    """DESIGN §3: a larger unbalance forces cavitation and stabilises the orbit."""
    low = solve_operating_point(reference_system, SPEED, UNSTABLE_U)
    high = solve_operating_point(reference_system, SPEED, STABLE_U)
    assert low.success and high.success
    assert low.stable is False and low.spectral_radius > 1.0
    assert low.bifurcation in {"flip", "neimark-sacker", "fold"}
    assert high.stable is True and high.spectral_radius < 1.0
    assert high.amplitudes.bearing("A").orbit_radius > low.amplitudes.bearing("A").orbit_radius


@pytest.mark.parametrize("subharmonic", [2])
def test_period_doubled_frame_contains_the_synchronous_orbit(reference_system, subharmonic):
    """On w = Omega/2 the synchronous orbit is a solution with only even harmonics."""
    s = reference_system
    sync = solve_operating_point(s, SPEED, STABLE_U, stability=False)
    cfg = dataclasses.replace(s.config.solver, harmonics=10, samples=64)
    x0 = np.zeros((21, s.rotor.n_dof))
    x0[0] = sync.harmonics[0]
    x0[3:11] = 0
    for k in range(1, 6):
        x0[4 * k - 1] = sync.harmonics[2 * k - 1]
        x0[4 * k] = sync.harmonics[2 * k]
    doubled = solve_operating_point(
        s, SPEED, STABLE_U, cfg, initial=x0[:, s.nl_dofs], subharmonic=subharmonic, stability=False
    )
    assert doubled.success
    odd = np.abs(doubled.harmonics[1::4]).max() + np.abs(doubled.harmonics[2::4]).max()
    assert odd < 1e-9 * np.abs(doubled.harmonics).max()
    assert doubled.amplitudes.orbit_max == pytest.approx(sync.amplitudes.orbit_max, rel=1e-6)
