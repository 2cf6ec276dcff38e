"""An overflowing operating point is a failed point with its reason (issue 12, review item 4).

A grid used to store ``unbalance 1e160 g mm`` as ok with ``residual_norms = [nan]``.
The job's unbalance is given directly (as a study task does).  Since the configuration
objects validate on construction, the unbalance is refused by its magnitude limit when
the excitation is built; the solver's own non-finite-norm check (which catches what no
limit names) is tested in tests/hbm/test_solver_nonfinite.py.  Either way: a failure
with its reason and finite data.
"""

import numpy as np

from texstab.config import load_config
from texstab.store import point_key
from texstab.studies.dispatch import Task
from texstab.studies.points import OperatingPointJob, operating_point_record
from texstab.system.operating_point import solve_operating_point

REFUSED = ("non-finite residual norm", "exceeds the limit")
ABSURD = 1e154  # kg m = 1e160 g mm: every entry finite, the excitation's 2-norm overflows


def test_overflowing_unbalance_is_a_failure_with_finite_data(reference_system):
    op = solve_operating_point(reference_system, 2500.0, ABSURD)
    assert not op.success and op.status in ("invalid input", "not converged")
    assert any(why in op.message for why in REFUSED)
    assert np.all(np.isfinite(op.residual_norms))


def test_grid_point_with_overflow_is_stored_as_failed():
    params = {"speed": 2500.0, "unbalance": ABSURD}
    job = OperatingPointJob(config=load_config(), speed=2500.0, unbalance=ABSURD)
    record = operating_point_record(Task(key=point_key(params), index=0, params=params,
                                         payload=job))
    assert record.status == "failed" and any(why in record.reason for why in REFUSED)
    assert all(np.all(np.isfinite(a)) for a in record.arrays.values())


def test_non_finite_floquet_multipliers_are_a_failed_point(reference_system, monkeypatch):
    """The monodromy of an orbit can overflow (expm of a hugely unstable state matrix):
    eigvals then raises LinAlgError, or inf multipliers come back; either is a failed
    point with the reason, never an exception or a NaN spectral radius."""
    import dataclasses

    import texstab.system.operating_point as module
    from texstab.hbm.floquet import floquet_hbm

    def overflowing(*args, **kwargs):
        res = floquet_hbm(*args, **kwargs)
        mu = res.multipliers.copy()
        mu[0] = np.inf
        return dataclasses.replace(res, multipliers=mu, spectral_radius=np.inf)

    def raising(*args, **kwargs):
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs")

    for fake, why in ((overflowing, "non-finite multipliers"), (raising, "infs or NaNs")):
        monkeypatch.setattr(module, "floquet_hbm", fake)
        op = solve_operating_point(reference_system, 2500.0, 1e-6)
        assert not op.success and why in op.message and "Floquet" in op.message
        assert op.stable is None and op.spectral_radius == 0.0
