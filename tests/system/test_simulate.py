"""Time integration vs harmonic balance, Floquet and the equilibrium eigenvalues."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from texstab.config import load_config
from texstab.hbm.floquet import floquet_hbm
from texstab.system.equilibrium import linear_modes, static_equilibrium, whirl_onset
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.simulate import initial_state, simulate
from texstab.testing import record_validation

SPEED = 2500.0


def test_stable_orbit_attracts_the_simulation(reference_system):
    """Floquet says stable: simulate from the static equilibrium converges to the HBM orbit."""
    s = reference_system
    u = 1.0e-6
    op = solve_operating_point(s, SPEED, u)
    assert op.stable
    sim = simulate(s, SPEED, u, revolutions=30, steps_per_revolution=32, start="equilibrium")
    assert sim.success
    for i, name in enumerate(s.bearing_names):
        rel = sim.last_revolution_amplitude(i) / op.amplitudes.bearing(name).orbit_radius - 1
        print(f"bearing {name}: simulated / HBM orbit radius - 1 = {rel:.2e}")
        assert abs(rel) < 5e-3
    assert sim.periodicity_defect() < 1e-3
    record_validation(abs(rel))


def test_unstable_orbit_repels_at_the_floquet_rate(reference_system):
    """Floquet says unstable: a perturbation of the HBM orbit along the critical Floquet
    vector grows by the spectral radius per revolution in the time integration.

    The growth is measured as the distance between a perturbed and an unperturbed run,
    both started on the HBM orbit, at the once-per-revolution Poincare points (the
    difference removes the small mismatch between the HBM and the time-discrete orbit).
    """
    s = reference_system
    u = 3.0e-7
    op = solve_operating_point(s, SPEED, u)
    assert op.stable is False
    n = s.rotor.n_dof
    fl = floquet_hbm(
        s.linear(SPEED), s.forces(SPEED), s.nl_dofs, op.harmonics[:, s.nl_dofs], SPEED, 64
    )
    mu, vectors = np.linalg.eig(fl.monodromy)
    v = vectors[:, np.argmax(np.abs(mu))]
    z = (v * 1e-3 * s.films[0].clearance / np.abs(v[s.nl_dofs[:2]]).max()).real
    x0, v0 = initial_state(s, SPEED, u, "hbm")
    runs = [
        simulate(s, SPEED, u, revolutions=20, steps_per_revolution=32, rho_inf=1.0, state0=state)
        for state in ((x0 + z[:n], v0 + z[n:]), (x0, v0))
    ]
    assert runs[0].success and runs[1].success
    d = np.hypot(*(runs[0].poincare[:, 0] - runs[1].poincare[:, 0]).T)
    rate = np.exp(np.polyfit(np.arange(d.size), np.log(d), 1)[0])
    print(f"growth per revolution {rate:.5f}, Floquet spectral radius {op.spectral_radius:.5f}")
    assert d[-1] > 1.5 * d[0]
    assert rate == pytest.approx(op.spectral_radius, abs=5e-4)
    record_validation(abs(rate - op.spectral_radius))


def _simulated_growth_rate(system, speed: float) -> tuple[float, float]:
    """Eigenvalue growth rate and the one measured by simulate, started on the least stable
    eigenvector of the linearised equilibrium (amplitude 1e-4 C: linear regime)."""
    eq = static_equilibrium(system, speed)
    lam, vectors = linear_modes(system, speed, eq.stiffness, eq.damping)
    phi = vectors[:, 0]
    n = system.rotor.n_dof
    z = (phi * 1e-4 * system.films[0].clearance / np.abs(phi[system.nl_dofs[0]])).real
    sim = simulate(
        system,
        speed,
        0.0,
        revolutions=12,
        steps_per_revolution=32,
        rho_inf=1.0,
        state0=(eq.displacement + z[:n], z[n:]),
    )
    assert sim.success
    d = np.hypot(*(sim.bearings[:, 0, :2] - eq.journal[0, :2]).T)
    k = 64  # the whirl is near half speed: two revolutions per window
    env = np.array([d[i : i + k].max() for i in range(0, d.size - k + 1, k)])
    t = sim.t[: env.size * k : k]
    return float(lam[0].real), float(np.polyfit(t, np.log(env), 1)[0])


def test_whirl_onset_from_eigenvalues_agrees_with_simulation(reference_system):
    """The balanced rotor: whirl decays below the eigenvalue onset speed, grows above it,
    at the rate the eigenvalues give."""
    s = reference_system
    onset = whirl_onset(s, [60.0, 150.0, 300.0]).onset_speeds
    assert onset.size == 1
    print(f"whirl onset speed from the eigenvalues: {onset[0]:.2f} rad/s")
    for w, sign in ((0.7 * onset[0], -1), (1.4 * onset[0], +1)):
        eig, sim = _simulated_growth_rate(s, w)
        print(f"{w:.1f} rad/s: growth rate eigenvalue {eig:+.5f} 1/s, simulation {sim:+.5f} 1/s")
        assert np.sign(eig) == sign and np.sign(sim) == sign
        assert sim == pytest.approx(eig, rel=0.02)
    record_validation(abs(sim / eig - 1))


def _radau_reference(system, speed, unbalance, x0, v0, t_end):
    """Independent integrator: scipy Radau on the first-order form with the film Jacobian."""
    rotor = system.rotor
    n, nl = rotor.n_dof, system.nl_dofs
    M, C, K = rotor.M, rotor.damping(speed), rotor.stiffness(speed)
    Minv = sla.inv(M)
    f0 = system.static_excitation().harmonics[0]
    fc, fs = system.unbalance_harmonics(speed, unbalance)

    def film(x, v):
        f = np.zeros(n)
        jx = np.zeros((n, n))
        jv = np.zeros((n, n))
        for i, b in enumerate(system.films):
            idx = nl[4 * i : 4 * i + 4]
            fi, jq, jd, _ = b.force_and_jacobian(x[idx], v[idx], speed)
            f[idx], jx[np.ix_(idx, idx)], jv[np.ix_(idx, idx)] = fi, jq, jd
        return f, jx, jv

    def rhs(t, z):
        x, v = z[:n], z[n:]
        f, _, _ = film(x, v)
        ext = f0 + fc * np.cos(speed * t) + fs * np.sin(speed * t)
        return np.concatenate([v, Minv @ (ext + f - C @ v - K @ x)])

    def jac(t, z):
        _, jx, jv = film(z[:n], z[n:])
        return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ (K - jx), -Minv @ (C - jv)]])

    return solve_ivp(
        rhs,
        (0.0, t_end),
        np.concatenate([x0, v0]),
        method="Radau",
        jac=jac,
        rtol=1e-7,
        atol=1e-14,
        dense_output=True,
    )


@pytest.mark.slow
def test_generalized_alpha_matches_radau():
    """Against scipy's Radau (rtol 1e-7) on a coarse-mesh rotor over one revolution.

    Radau needs ~40 000 right-hand sides for this revolution (about 4 minutes) because
    the film force is only piecewise smooth; generalized-alpha takes 1 s.
    """
    s = RotorBearingSystem.from_config(
        load_config(None, ["shaft.max_element_length=35 mm",
                           "bearings[*].mesh={n_theta: 48, n_zeta: 12}"])
    )
    u = 1.0e-6
    x0, v0 = initial_state(s, SPEED, u, "hbm")
    x0 = x0.copy()
    x0[0::4] += 0.05 * s.films[0].clearance
    errors = {}
    for steps in (64, 128):
        sim = simulate(s, SPEED, u, revolutions=1, steps_per_revolution=steps, state0=(x0, v0))
        assert sim.success
        if steps == 64:
            ref = _radau_reference(s, SPEED, u, x0, v0, sim.t[-1])
            assert ref.success
        z = ref.sol(sim.t)[s.nl_dofs[:2]].T
        errors[steps] = np.abs(sim.bearings[:, 0, :2] - z).max() / s.films[0].clearance
    print("steps per revolution -> max |generalized-alpha - Radau| / C:", errors)
    assert errors[128] < errors[64] and errors[128] < 5e-4
    record_validation(errors[128])


def test_revolution_amplitudes_and_settling_on_a_synthetic_history() -> None:
    """A circular orbit whose radius relaxes like 1 + 0.5 * 0.5**r: amplitude per
    revolution by hand, and the revolution after which it stays within 1 %."""
    from texstab.system.simulate import Simulation

    k, n_rev = 16, 12
    t = np.arange(n_rev * k + 1) / k
    r = 1e-6 * (1 + 0.5 * 0.5 ** np.floor(t))
    b = np.zeros((t.size, 1, 4))
    b[:, 0, 0] = r * np.cos(2 * np.pi * t) + 3e-6
    b[:, 0, 1] = r * np.sin(2 * np.pi * t)
    sim = Simulation(
        2500.0,
        None,
        t,
        b,
        np.zeros((t.size, 0, 2)),
        b[::k, :, :2],
        "",
        np.ones(t.size - 1, int),
        0,
        0.0,
        k,
        np.array([1e-5]),
    )
    amp = sim.revolution_amplitudes(0)
    assert amp.shape == (n_rev,)
    np.testing.assert_allclose(amp, 0.1 * (1 + 0.5 * 0.5 ** np.arange(n_rev)), rtol=1e-12)
    # 0.5 * 0.5**r < 0.01 from r = 6 on: settled after 7 revolutions
    assert sim.settled_after([0.1], 0.01) == 7
    assert sim.settled_after([0.2], 0.01) is None


def test_newton_stopping_rule_keeps_the_step_within_its_tolerance(reference_system):
    """The Newton loop of a step stops on the error estimated from its contraction
    (Hairer-Wanner) after a linearly extrapolated first iterate: the trajectory agrees
    with a run whose tolerance is 1000 x tighter (so converged by far more iterations)
    to the order of the tolerance, over 10 revolutions of an unstable, cavitating
    orbit (0.9 g mm, below the threshold: errors grow there at the whirl's rate)."""
    s = reference_system
    runs = [simulate(s, SPEED, 0.9e-6, revolutions=10, steps_per_revolution=32, tol=tol)
            for tol in (1e-10, 1e-13)]
    assert all(r.success for r in runs)
    clear = runs[0].clearances[None, :, None]
    diff = np.max(np.abs(runs[0].bearings[..., :2] - runs[1].bearings[..., :2]) / clear)
    print(f"max journal difference {diff:.2e} C; Newton iterations "
          f"{runs[0].newton_iterations.mean():.2f} vs {runs[1].newton_iterations.mean():.2f}")
    assert diff < 1e-10  # the Newton tolerance (a fraction of C)
    assert runs[0].newton_iterations.mean() < runs[1].newton_iterations.mean()


def test_a_kicked_start_is_integrated_from_the_constant_velocity_predictor(reference_system):
    """A state kicked by 0.05 C (as the run-up benchmark starts its whirl) has a huge
    initial acceleration: the first steps must not extrapolate it (doing so put the
    second step's first iterate 0.1 C into the wall, and the run stopped at once). The
    kicked run completes and agrees with a 1000 x tighter tolerance to the tolerance."""
    s = reference_system
    runs = [simulate(s, 1500.0, 0.7e-6, revolutions=3, steps_per_revolution=32, start="hbm",
                     perturbation=0.05, tol=tol) for tol in (1e-10, 1e-13)]
    assert all(r.success for r in runs), [r.message for r in runs]
    clear = runs[0].clearances[None, :, None]
    diff = np.max(np.abs(runs[0].bearings[..., :2] - runs[1].bearings[..., :2]) / clear)
    assert diff < 1e-10
