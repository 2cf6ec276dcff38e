"""One result vocabulary (docs/results.md): the same field names on every result type,
the deprecated old names as warning read-only aliases, the store's flat amplitude keys,
and the options objects of the continuation and the threshold search."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from texstab._exports import DEPRECATED_ATTRIBUTES
from texstab.hbm import (
    ContinuationOptions,
    CubicSprings,
    Excitation,
    LinearSystem,
    Outcome,
    ThresholdOptions,
    continue_branch,
    find_threshold,
    solve_hbm,
)


def _duffing():
    """One DOF ``x'' + 0.1 x' + x + 0.1 x^3 = 0.1 cos(2 t)``: a converged HBM result."""
    system = LinearSystem([[1.0]], [[0.1]], [[1.0]])
    exc = Excitation.from_components(1, cos={1: [0.1]})
    return solve_hbm(system, exc, CubicSprings.grounded([0.1]), 2.0, 3, 16)


def _branch():
    """``R = x^2 + p^2 - 1`` continued from ``(1, 0)``: the unit circle, a fold at p = 1."""

    def evaluate(x, p):
        return np.array([x[0] ** 2 + p**2 - 1.0]), np.array([[2.0 * x[0]]]), np.array([2.0 * p])

    return continue_branch(evaluate, np.array([1.0]), 0.0, ds=0.05, ds_max=0.1, max_points=10)


def _threshold():
    """``rho(u) = 2 - u``: stable from u = 1 on."""
    return find_threshold(lambda u, _: Outcome(2.0 - u, True), 0.25, rtol=1e-6, stability_tol=0.0)


def _simulation(message: str):
    from texstab.system.simulate import Simulation

    t = np.linspace(0.0, 1.0, 9)
    b = np.zeros((t.size, 1, 4))
    return Simulation(
        2500.0, None, t, b, np.zeros((t.size, 0, 2)), b[::8, :, :2], message,
        np.ones(t.size - 1, int), 0, 0.0, 8, np.array([1e-5]),
    )  # fmt: skip


@pytest.fixture(scope="module")
def operating_points():
    """A solved point and one whose harmonic balance is stopped after one iteration."""
    from texstab import RotorBearingSystem, SolverConfig, load_config, solve_operating_point

    system = RotorBearingSystem.from_config(load_config())
    quick = SolverConfig(harmonics=3, samples=16)
    solved = solve_operating_point(system, 2500.0, 1e-6, quick)
    stopped = solve_operating_point(
        system, 2500.0, 1e-6, dataclasses.replace(quick, max_iterations=1)
    )
    return system, solved, stopped


def test_every_result_type_carries_success_message_and_wall_time(operating_points):
    _, solved, stopped = operating_points
    results = [_duffing(), _branch(), _threshold(), solved, stopped, _simulation("")]
    for r in results:
        assert isinstance(r.success, bool) and isinstance(r.message, str), type(r)
        assert r.wall_s >= 0.0, type(r)
    assert [r.success for r in results] == [True, True, True, True, False, True]
    assert (solved.status, stopped.status) == ("converged", "not converged")
    assert _branch().status == "max points" and _threshold().status == "converged"
    assert "did not converge" in stopped.message and stopped.amplitudes is None
    assert solved.nit > 0 and _duffing().nit > 0 and _duffing().nfev > 0
    assert _simulation("stopped at t = 1 s").success is False


def test_every_deprecated_name_warns_and_reads_the_new_field(operating_points):
    """Each alias of DEPRECATED_ATTRIBUTES, on a success and (where it differs) a failure."""
    _, solved, stopped = operating_points
    threshold = _threshold()
    instances = {
        "HBMResult": [_duffing()],
        "Branch": [_branch()],
        "ThresholdResult": [threshold],
        "Evaluation": list(threshold.evaluations[:1]),
        "OperatingPoint": [solved, stopped],
        "Simulation": [_simulation(""), _simulation("stopped")],
    }
    expected = {
        "failure": lambda r: "" if r.success else r.message,
        "converged": lambda r: r.status in ("converged", "stability failed"),
    }
    seen = set()
    for cls, table in DEPRECATED_ATTRIBUTES.items():
        name = cls.rpartition(".")[2]
        for r in instances[name]:
            assert f"{type(r).__module__}.{type(r).__qualname__}" == cls
            for old, new in table.items():
                with pytest.warns(DeprecationWarning, match=rf"{name}\.{old} is deprecated"):
                    value = getattr(r, old)
                want = getattr(r, new) if isinstance(new, str) else expected[old](r)
                assert value == want or (value is None and want is None), (name, old)
                seen.add((name, old))
    assert len(seen) == sum(len(t) for t in DEPRECATED_ATTRIBUTES.values())
    # not a plain rename: the harmonic balance converged, the Floquet analysis may not have
    with pytest.warns(DeprecationWarning):
        assert solved.converged and not stopped.converged
        assert stopped.failure == stopped.message != ""


def test_orbit_amplitudes_flat_form_is_the_stored_keys(operating_points):
    """Regression on the layout: the flat keys of the store (docs/results-format.md), in
    the order the amplitudes were stored before they were typed."""
    system, solved, _ = operating_points
    amp = solved.amplitudes
    flat = amp.flat()
    names = [b.name for b in system.config.bearings]
    disks = [d.name for d in system.config.disks]
    keys = [f"{k}_{n}" for n in names for k in ("ecc_max", "orbit", "p2p_x", "p2p_y", "h_min")]
    assert list(flat) == keys + [f"disk_orbit_{d}" for d in disks] + ["h_min", "orbit_max"]
    a = amp.bearing(names[0])
    assert flat[f"ecc_max_{names[0]}"] == a.max_eccentricity
    assert flat[f"orbit_{names[0]}"] == a.orbit_radius
    assert amp.orbit_max == max(b.orbit_radius for b in amp.bearings)
    assert amp.h_min == min(b.h_min for b in amp.bearings)
    # the journal's eccentricity bounds its vibration about the mean: |u - u0| <= |u| + |u0|
    assert a.orbit_radius <= 2 * a.max_eccentricity
    with pytest.warns(DeprecationWarning, match="mapping"):
        assert amp[f"orbit_{names[0]}"] == a.orbit_radius
    with pytest.warns(DeprecationWarning):
        assert dict(amp.items()) == flat and amp.get("nothing", -1.0) == -1.0
    with pytest.raises(KeyError, match="no bearing 'Z'"):
        amp.bearing("Z")


def test_new_names_do_not_warn(operating_points):
    _, solved, _ = operating_points
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        b, t, h = _branch(), _threshold(), _duffing()
        read = [
            (solved.success, solved.status, solved.message, solved.bifurcation, solved.nit),
            (b.success, b.status, b.message, b.bifurcation, b.nfev, b.nit, b.wall_s),
            (t.success, t.status, t.message, t.nfev, t.wall_s, t.evaluations[0].success),
            (h.success, h.nit, h.nfev, h.wall_s, h.force_wall_s),
            solved.amplitudes.flat(),
        ]
    assert len(read) == 5


def test_options_objects_equal_the_keyword_settings():
    """The keyword form and the options object are one setting: bit-identical branches."""

    def evaluate(x, p):
        return np.array([x[0] ** 3 - x[0] - p]), np.array([[3 * x[0] ** 2 - 1]]), np.array([-1.0])

    kw = dict(ds=0.02, ds_max=0.05, p_min=-1.0, p_max=1.0, max_points=200, direction=-1.0)
    by_kw = continue_branch(evaluate, np.array([1.2]), 0.5, **kw)
    by_opts = continue_branch(evaluate, np.array([1.2]), 0.5, options=ContinuationOptions(**kw))
    np.testing.assert_array_equal(by_kw.p, by_opts.p)
    np.testing.assert_array_equal(by_kw.X, by_opts.X)
    # x^3 - x = p has folds at x = +-1/sqrt(3), p = -+2/(3 sqrt(3)) (closed form)
    folds = sorted(f.p for f in by_kw.folds)
    np.testing.assert_allclose(folds, [-2 / (3 * math.sqrt(3)), 2 / (3 * math.sqrt(3))], atol=1e-7)
    with pytest.raises(TypeError, match=r"unknown continuation option.*'step'"):
        continue_branch(evaluate, np.array([1.2]), 0.5, step=0.1)
    with pytest.raises(ValueError, match="ds_min <= ds <= ds_max"):
        ContinuationOptions(ds=1.0, ds_max=0.1)

    rho = lambda u, _: Outcome(2.0 - u, True)  # noqa: E731
    a = find_threshold(rho, 0.25, method="bisection", rtol=1e-5)
    b = find_threshold(rho, 0.25, options=ThresholdOptions(method="bisection", rtol=1e-5))
    assert a.bracket == b.bracket and a.nfev == b.nfev
    assert abs(a.threshold - (1.0 + 1e-6)) <= 1e-5 * a.threshold  # rho = 1 + stability_tol
    with pytest.raises(TypeError, match=r"unknown threshold option.*'tolerance'"):
        find_threshold(rho, 0.25, tolerance=1e-3)
    with pytest.raises(ValueError, match="method must be one of"):
        ThresholdOptions(method="newton")
