"""Fig. 4 on the reference rotor: the stability change found by continuation agrees
with time integration on either side of it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from texstab.config import load_config
from texstab.hbm.floquet import floquet_hbm
from texstab.studies.branch import BranchJob, continue_orbit
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.simulate import initial_state, simulate

UNBALANCE = 0.7e-6  # 0.7 g mm, plain bearings: unstable at 2500 rad/s, stable at 3000 rad/s


def _growth_per_revolution(system, speed: float) -> tuple[float, float]:
    """Floquet spectral radius and the simulated growth of a perturbation of the HBM orbit."""
    op = solve_operating_point(system, speed, UNBALANCE)
    assert op.success
    n = system.rotor.n_dof
    fl = floquet_hbm(system.linear(speed), system.forces(speed), system.nl_dofs,
                     op.harmonics[:, system.nl_dofs], speed, 64)
    mu, vectors = np.linalg.eig(fl.monodromy)
    v = vectors[:, np.argmax(np.abs(mu))]
    z = (v * 1e-3 * system.films[0].clearance / np.abs(v[system.nl_dofs[:2]]).max()).real
    x0, v0 = initial_state(system, speed, UNBALANCE, "hbm")
    runs = [simulate(system, speed, UNBALANCE, revolutions=16, steps_per_revolution=32,
                     rho_inf=1.0, state0=s) for s in ((x0 + z[:n], v0 + z[n:]), (x0, v0))]
    d = np.hypot(*(runs[0].poincare[:, 0] - runs[1].poincare[:, 0]).T)
    return op.spectral_radius, float(np.exp(np.polyfit(np.arange(d.size), np.log(d), 1)[0]))


@pytest.mark.slow
def test_continuation_bifurcation_agrees_with_simulation_either_side():
    cfg = load_config(None, ["bearings[*].mesh={n_theta: 48, n_zeta: 12}"])  # its numbers' mesh
    job = BranchJob(config=cfg, parameter="speed", start=2500.0, stop=3000.0, step=25.0,
                    max_step=60.0, max_points=60, speed=2500.0, unbalance=UNBALANCE)
    branch = continue_orbit(job)
    assert branch.success
    # the branch is unstable at 2500 rad/s and stable at 3000 rad/s; on the unstable part
    # further multipliers cross the circle too (also located); the stability change is
    # the crossing where the stable flag switches
    changes = np.flatnonzero(np.diff(branch.stable.astype(int)) != 0)
    assert changes.size == 1 and branch.stable[-1] and not branch.stable[0]
    bif = min(branch.bifurcations, key=lambda b: abs(b.index - changes[0]))
    assert bif.kind == "flip"
    system = RotorBearingSystem.from_config(dataclasses.replace(cfg, study=None))
    below = _growth_per_revolution(system, bif.p - 40.0)
    above = _growth_per_revolution(system, bif.p + 40.0)
    print(f"flip at {bif.p:.2f} rad/s; below: Floquet {below[0]:.4f}, simulated {below[1]:.4f}; "
          f"above: Floquet {above[0]:.4f}, simulated {above[1]:.4f}")
    assert below[0] > 1 and below[1] > 1
    assert above[0] < 1 and above[1] < 1
