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
        load_config(None, [*extra, f"bearings[*].cavitation={model}"])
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
    assert not run_j.failure and not run_r.failure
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
    assert op.ok and op.stable
    sim = simulate(system, SPEED, 1e-6, revolutions=24, steps_per_revolution=64, start="hbm")
    assert not sim.failure, sim.failure
    amp = sim.revolution_amplitudes(0)
    settled = 0.5 * (amp[-1] + amp[-2])
    err = abs(settled / op.amplitudes["orbit_A"] - 1)
    print(f"settled {settled:.6f} vs HBM {op.amplitudes['orbit_A']:.6f}: {err:.2e}")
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
        assert not sim.failure
        ends.append(sim.bearings[-1, 0, :2])
    d1 = np.linalg.norm(ends[0] - ends[1])
    d2 = np.linalg.norm(ends[1] - ends[2])
    d3 = np.linalg.norm(ends[2] - ends[3])
    orders = np.log2(d1 / d2), np.log2(d2 / d3)
    print(f"observed orders {orders}")
    assert 1.6 < orders[1] < 2.5
    record_validation(abs(orders[1] - 2.0))
