"""Time integration with mass-conserving (JFO) films: the void content integrated with the rotor.

Independent references:

* a full film: the JFO film step is exactly the Reynolds film, so a run with JFO
  bearings equals, to round-off, the run through the same end-of-step film path with
  Reynolds bearings, and that path agrees with the original alpha-point evaluation
  of the Reynolds film to the second-order error of the scheme;
* the settled orbit against the harmonic balance with the periodic JFO film (a
  different algorithm: periodic film + Newton in the frequency domain) (slow);
* the order of accuracy in the time step, observed on a fixed stretch of motion
  (slow).
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.config import load_config
from texstab.system.jfo import FilmHistory
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.simulate import simulate
from texstab.testing import record_validation

SPEED = 2500.0


def _system(model: str, extra: tuple[str, ...] = ()) -> RotorBearingSystem:
    return RotorBearingSystem.from_config(
        load_config(None, [*extra, f"bearings[*].cavitation={model}",
                           "bearings[*].mesh={n_theta: 48, n_zeta: 12}"])  # its numbers' mesh
    )


def test_full_film_jfo_run_equals_the_reynolds_film():
    """0.001 g mm from the HBM orbit: no node cavitates, the JFO step is the Reynolds film."""
    jfo = _system("jfo", ("solver.harmonics=3", "solver.samples=16"))
    op = solve_operating_point(jfo, SPEED, 1e-9, stability=False)
    n = jfo.rotor.n_dof
    x0 = op.harmonics[0] + op.harmonics[1]  # the orbit at t = 0
    v0 = SPEED * op.harmonics[2]
    state = (x0 + 2e-8, np.zeros(n) + v0)  # a small kick off the orbit
    run_j = simulate(jfo, SPEED, 1e-9, revolutions=2, steps_per_revolution=32, state0=state)
    rey = _system("reynolds")
    run_r = simulate(rey, SPEED, 1e-9, revolutions=2, steps_per_revolution=32, state0=state)
    assert run_j.success and run_r.success
    scale = np.abs(run_r.bearings[..., :2]).max()
    # the Reynolds run evaluates its film at the alpha point, the JFO run at the end of
    # the step with the force averaged: equal up to the scheme's O(dt^2)
    diff = np.abs(run_j.bearings[..., :2] - run_r.bearings[..., :2]).max() / scale
    assert diff < 2e-3
    # the same end-of-step path with Reynolds films: equal to round-off
    hist = FilmHistory(rey.films, ("reynolds",) * len(rey.films))
    hist_j = FilmHistory(jfo.films, ("jfo",) * len(jfo.films))
    q = state[0][rey.nl_dofs]
    qd = state[1][rey.nl_dofs]
    f_r, jx_r, jv_r = hist.trial(q, qd, SPEED, 1e-5)
    f_j, jx_j, jv_j = hist_j.trial(q, qd, SPEED, 1e-5)
    err = max(np.abs(f_j - f_r).max() / np.abs(f_r).max(),
              np.abs(jx_j - jx_r).max() / np.abs(jx_r).max(),
              np.abs(jv_j - jv_r).max() / np.abs(jv_r).max())
    print(f"JFO vs Reynolds film in the integrator, full film: {err:.2e}")
    assert err < 1e-12
    record_validation(err)


@pytest.mark.slow
def test_settled_jfo_run_matches_the_harmonic_balance_orbit():
    """1 g mm, 2500 rad/s: the run from the HBM orbit settles on it within 0.5 %.

    The orbit's least damped multipliers are real and negative (about -0.9): the
    run alternates about the orbit from one revolution to the next, so the settled
    radius is the mean of two consecutive revolutions.
    """
    system = _system("jfo")
    op = solve_operating_point(system, SPEED, 1e-6)
    assert op.success and op.stable
    sim = simulate(system, SPEED, 1e-6, revolutions=24, steps_per_revolution=64, start="hbm")
    assert sim.success, sim.message
    amp = sim.revolution_amplitudes(0)
    settled = 0.5 * (amp[-1] + amp[-2])
    err = abs(settled / op.amplitudes.bearing("A").orbit_radius - 1)
    print(f"settled {settled:.6f} vs HBM {op.amplitudes.bearing('A').orbit_radius:.6f}: {err:.2e}")
    assert err < 5e-3
    record_validation(err)
    # the alternation decays: the run is attracted by the (stable) orbit
    alt = np.abs(np.diff(amp))
    assert alt[-1] < 0.3 * alt[2]


@pytest.mark.slow
def test_jfo_run_is_second_order_in_the_time_step():
    system = _system("jfo")
    op = solve_operating_point(system, SPEED, 1e-6, stability=False)
    x0 = op.harmonics[0] + op.harmonics[1]
    v0 = SPEED * op.harmonics[2]
    ends = []
    for spr in (32, 64, 128, 256):
        sim = simulate(system, SPEED, 1e-6, revolutions=1, steps_per_revolution=spr,
                       state0=(x0, v0))
        assert sim.success
        ends.append(sim.bearings[-1, 0, :2])
    d1 = np.linalg.norm(ends[0] - ends[1])
    d2 = np.linalg.norm(ends[1] - ends[2])
    d3 = np.linalg.norm(ends[2] - ends[3])
    orders = np.log2(d1 / d2), np.log2(d2 / d3)
    print(f"observed orders {orders}")
    assert 1.6 < orders[1] < 2.5
    record_validation(abs(orders[1] - 2.0))


def _dmd_eigenvalues(points: np.ndarray, start: int, delays: int = 4, rank: int = 8) -> np.ndarray:
    """Eigenvalues of the linear map that advances the Poincare increments (exact DMD).

    ``points`` (revolutions + 1, m): the journal positions once per revolution.  Their
    increments ``d_k = P_{k+1} - P_k`` follow the linearised one-revolution map about
    the orbit (the unknown fixed point cancels), so the DMD of the delay-embedded
    increments estimates its dominant multipliers without the harmonic balance.
    """
    inc = np.diff(points, axis=0)[start:]
    rows = inc.shape[0] - delays + 1
    hankel = np.hstack([inc[i : i + rows] for i in range(delays)])
    a, b = hankel[:-1].T, hankel[1:].T
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    r = min(rank, int(np.sum(s > s[0] * 1e-8)))
    reduced = u[:, :r].T @ b @ vt[:r].T / s[:r]
    return np.linalg.eigvals(reduced)


@pytest.mark.slow
@pytest.mark.parametrize("unbalance_g_mm", [0.8, 0.9])
def test_jfo_floquet_multiplier_is_the_simulated_growth_either_side_of_the_threshold(
    unbalance_g_mm,
):
    """2500 rad/s: JFO threshold between 0.8 g mm (unstable, a pair near -1: the
    half-speed whirl) and 0.9 g mm (stable).  The critical Floquet multiplier of the
    hybrid rotor + film monodromy is found, within 1 %, among the multipliers that the
    time integration shows (DMD of its Poincare increments, revolutions 10-40, from the
    HBM orbit kicked by 2e-3 C), and the run grows or decays as Floquet says."""
    system = _system("jfo")
    u = unbalance_g_mm * 1e-6
    op = solve_operating_point(system, SPEED, u)
    assert op.success
    critical = op.multipliers[0]
    sim = simulate(system, SPEED, u, revolutions=40, steps_per_revolution=64, start="hbm",
                   perturbation=2e-3)
    assert sim.success, sim.message
    points = sim.poincare.reshape(sim.poincare.shape[0], -1)
    ev = _dmd_eigenvalues(points, start=10)
    err = float(np.min(np.abs(ev - critical)) / abs(critical))
    print(f"{unbalance_g_mm} g mm: Floquet {critical:.4f}, DMD {np.round(ev[:4], 4)}: {err:.2e}")
    assert err < 0.01
    inc = np.linalg.norm(np.diff(points, axis=0), axis=1)
    grows = inc[-5:].mean() > inc[5:10].mean()
    assert grows == (not op.stable)
    record_validation(err)
