"""Period-doubled branches in continuation studies: record, plot, and on the rotor the
doubled orbit checked by time integration."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from texstab.config import load_config
from texstab.plots.studies import continuation_figure
from texstab.store import PointRecord
from texstab.studies.branch import BranchJob, continue_orbit, period_doublings
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.simulate import simulate

QUICK = Path(__file__).resolve().parents[2] / "studies" / "quick-fig4.yaml"


def test_figure_draws_the_doubled_branch():
    """A synthetic record (plots never solve): primary branch with one flip, doubled branch."""
    p = np.linspace(2500.0, 3000.0, 11)
    pd = np.linspace(2700.0, 2600.0, 6)
    record = PointRecord(
        key="texture=smooth", index=0, params={"texture": "smooth"},
        scalars={"n_doubled": 1.0},
        strings={"parameter": "speed", "bifurcation_kinds": "flip",
                 "doubled_0_criticality": "supercritical", "doubled_0_bifurcation_kinds": "",
                 "flip_criticality": "supercritical"},
        arrays={"parameter": p, "orbit_max": 0.1 + 0.0 * p, "stable": p > 2700,
                "bifurcation_parameter": np.array([2700.0]),
                "doubled_0_parameter": pd, "doubled_0_orbit_max": 0.1 + 0.01 * (2700 - pd),
                "doubled_0_stable": np.ones(6, dtype=bool),
                "doubled_0_bifurcation_parameter": np.zeros(0)},
    )
    fig = continuation_figure([record], "synthetic")
    ax = fig.axes[0]
    doubled = [line for line in ax.lines if np.allclose(line.get_xdata(), pd)]
    assert len(doubled) == 1 and doubled[0].get_linestyle() == "-"
    assert any("supercritical" in t.get_text() for t in ax.texts)


@pytest.mark.slow
def test_doubled_branch_of_the_rotor_matches_time_integration():
    """quick-fig4 settings (Nh = 3, Nt = 16), 0.7 g mm: the flip near 2714 rad/s where the
    orbit stabilises; the doubled branch born there, and its stability, checked by
    simulating from a doubled HBM orbit: a stable one stays 2T-periodic, an unstable
    one departs."""
    cfg = dataclasses.replace(load_config(QUICK), study=None)
    job = BranchJob(config=cfg, parameter="speed", start=2690.0, stop=2740.0, step=10.0,
                    max_step=15.0, max_points=45, speed=2690.0, unbalance=0.7e-6)
    primary = continue_orbit(job)
    flips = [b for b in primary.bifurcations if b.kind == "flip"]
    assert primary.success and len(flips) == 1 and 2700 < flips[0].p < 2730
    (pd,) = period_doublings(job, primary)
    d = pd.branch
    print(f"flip at {pd.flip.p:.2f} rad/s: {pd.criticality}, direction {pd.direction:+.0f}, "
          f"primary unstable on side {pd.unstable_side:+.0f}, doubled stable "
          f"{pd.doubled_stable}; {d.n_points} points, {d.message}")
    assert pd.criticality in ("supercritical", "subcritical") and pd.consistent
    i = min(pd.departure_index + 2, d.n_points - 1)
    speed = float(d.p[i])
    system = RotorBearingSystem.from_config(cfg)
    nh = cfg.solver.harmonics
    doubled = dataclasses.replace(  # the doubled problem's discretisation
        cfg.solver, harmonics=2 * nh, samples=2 * cfg.solver.samples,
        floquet_samples=2 * (cfg.solver.floquet_samples or cfg.solver.samples))
    op = solve_operating_point(system, speed, 0.7e-6, doubled, subharmonic=2,
                               initial=d.X[i].reshape(4 * nh + 1, -1))
    assert op.success and op.stable == bool(d.stable[i])  # the same orbit, all DOFs recovered
    # time integration from the doubled orbit (state at t = 0)
    k = np.arange(1, 2 * nh + 1)
    x0 = op.harmonics[0] + op.harmonics[1::2].sum(axis=0)
    v0 = (speed / 2) * (k[:, None] * op.harmonics[2::2]).sum(axis=0)
    sim = simulate(system, speed, 0.7e-6, revolutions=24, steps_per_revolution=32,
                   state0=(x0, v0), rho_inf=1.0)
    assert sim.success
    u = sim.poincare[:, 0] / system.films[0].clearance  # (r + 1, 2) once per revolution
    split = np.hypot(*(u[1:] - u[:-1]).T)  # large: period 2, not 1
    drift = np.hypot(*(u[2:] - u[:-2]).T)  # small while on the 2T orbit
    print("once-per-revolution split", split[[0, -1]], "2T drift", drift[[0, -1]])
    assert split[0] > 1e-3
    if op.stable:
        assert drift[-1] < 0.05 * split[0]
    else:
        assert drift[-1] > 10 * drift[0]
