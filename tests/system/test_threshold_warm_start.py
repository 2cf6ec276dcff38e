"""The threshold search's warm start: the orbit interpolated linearly in the unbalance
between the two nearest solved points (:func:`texstab.system.threshold.predicted_orbit`)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import texstab.system.threshold as threshold
from texstab.config import load_config
from texstab.system.threshold import ThresholdJob, predicted_orbit, threshold_search


def _points(us, orbit, ok=None):
    ok = [True] * len(us) if ok is None else ok
    return {u: SimpleNamespace(success=s, harmonics=orbit(u)) for u, s in zip(us, ok, strict=True)}


def test_predicted_orbit_error_is_the_interpolation_remainder():
    """For harmonics quadratic in the unbalance, ``c0 + c1 u + c2 u^2``, linear
    interpolation through the two nearest converged points ``a, b`` misses by exactly
    ``c2 (u - a)(u - b)`` (the Lagrange remainder, closed form); failed points are not
    used, and fewer than two converged points give no prediction."""
    rng = np.random.default_rng(3)
    c0, c1, c2 = (rng.standard_normal((11, 6)) for _ in range(3))
    dofs = np.array([0, 2, 3, 5])

    def orbit(u):
        return c0 + c1 * u + c2 * u * u

    solved = _points([0.3, 0.8, 0.9, 1.5, 0.86], orbit, ok=[True, True, True, True, False])
    for u, (a, b) in ((0.85, (0.8, 0.9)), (0.95, (0.9, 0.8)), (0.5, (0.3, 0.8))):
        got = predicted_orbit(solved, u, dofs)
        want = orbit(u)[:, dofs] - c2[:, dofs] * (u - a) * (u - b)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)
    assert predicted_orbit(_points([0.5, 0.7], orbit, ok=[True, False]), 0.6, dofs) is None


def test_threshold_search_predicted_start_same_threshold_fewer_film_solves(monkeypatch):
    """One search (2500 rad/s, 48 x 12, 0.1 %) warm-started by the prediction against
    the previous path (the nearest stable orbit copied, ``predicted_orbit`` switched
    off): the same threshold to 1e-6 relative (the points differ at the Newton
    tolerance only: 1e-8 on the relative residual) and the same verdicts at every
    unbalance both tried, with fewer film solves."""
    cfg = load_config(None, ["bearings[*].mesh={n_theta: 48, n_zeta: 12}"])
    job = ThresholdJob(config=cfg, speed=2500.0, bracket=(0.3e-6, 1.5e-6), tolerance=1e-3,
                       method="illinois")  # fmt: skip
    new, new_points = threshold_search(job)
    monkeypatch.setattr(threshold, "predicted_orbit", lambda *args: None)
    old, old_points = threshold_search(job)
    assert new.success and old.success
    assert new.threshold == pytest.approx(old.threshold, rel=1e-6)
    for u, op in new_points.items():
        near = [v for v in old_points if abs(v - u) <= 1e-9 * u]
        if near:
            assert op.stable == old_points[near[0]].stable
            assert op.spectral_radius == pytest.approx(old_points[near[0]].spectral_radius,
                                                       rel=1e-5)  # fmt: skip
    film = [sum(op.n_film_solves for op in pts.values()) for pts in (new_points, old_points)]
    print(f"threshold {new.threshold:.9e} vs {old.threshold:.9e}; film solves {film}")
    assert film[0] < 0.85 * film[1]
