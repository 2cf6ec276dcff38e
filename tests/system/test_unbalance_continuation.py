"""Continuation of the reference rotor's orbit in the unbalance (kg m).

The unbalance is ~1e-6 kg m in SI, below any absolute finite-difference floor on the
parameter scale of other continuations: the evaluator builds the condensed problem
once, its excitation affine in the unbalance (texstab.system.continuation
.unbalance_evaluator). Checked against independent single-point solves.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from texstab.config import load_config
from texstab.system.continuation import BranchJob, continue_orbit, unbalance_evaluator
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

SPEED = 2500.0


def _quick():
    cfg = load_config()
    return cfg.replace(solver=dataclasses.replace(cfg.solver, harmonics=3, samples=16))


def test_affine_unbalance_residual_equals_rebuilt_problem():
    """dR/du of the affine evaluator equals the central difference of rebuilt problems."""
    from texstab.hbm.continuation import hbm_parameter_evaluator
    from texstab.hbm.solver import build_problem

    cfg = _quick()
    system = RotorBearingSystem.from_config(cfg)
    forces = system.forces(SPEED)
    s = cfg.solver
    op = solve_operating_point(system, SPEED, 1e-6, solver=s, stability=False)
    x = op.harmonics[:, system.nl_dofs]

    def rebuilt(u):
        return build_problem(system.linear(SPEED), system.excitation(SPEED, u), forces,
                             SPEED, s.harmonics, s.samples, nl_dofs=system.nl_dofs)

    r_a, j_a, dp_a = unbalance_evaluator(system, forces, SPEED, s)(x.ravel(), 8e-7)
    r_b, j_b, dp_b = hbm_parameter_evaluator(rebuilt, fd_floor=1e-9)(x.ravel(), 8e-7)
    assert np.abs(r_a - r_b).max() <= 1e-9 * np.abs(r_b).max()
    assert np.abs(j_a - j_b).max() <= 1e-9 * np.abs(j_b).max()
    assert np.abs(dp_a - dp_b).max() <= 1e-6 * np.abs(dp_b).max()


def test_continuation_in_unbalance_matches_single_points():
    """Each continued point equals the harmonic balance solved afresh at its unbalance."""
    cfg = _quick()
    job = BranchJob(cfg, "unbalance", 1.2e-6, 1.6e-6, 1e-7, 2e-7, 6, SPEED, None,
                    period_doubling=False)
    branch = continue_orbit(job)
    assert branch.success, branch.message
    assert len(branch.p) >= 3 and branch.p.max() > 1.25e-6
    system = RotorBearingSystem.from_config(cfg)
    for p, x, rho in zip(branch.p[1:3], branch.X[1:3], branch.spectral_radius[1:3], strict=True):
        op = solve_operating_point(system, SPEED, float(p), solver=cfg.solver)
        ref = op.harmonics[:, system.nl_dofs].ravel()
        assert np.abs(x - ref).max() <= 1e-6 * np.abs(ref).max()
        assert abs(rho - op.spectral_radius) <= 1e-6
