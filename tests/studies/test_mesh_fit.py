"""The least-squares mesh extrapolation of ``benchmarks/mesh/threshold_fit.py``.

Checked against synthetic thresholds of known limit: exact ``T0 + C h^p`` data are
reproduced exactly, and step-like scatter of the size seen on the film meshes (0.1-0.2 %)
leaves the true limit inside the 95 % interval.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "mesh" / "threshold_fit.py"


@pytest.fixture(scope="module")
def fit_module():
    spec = importlib.util.spec_from_file_location("threshold_fit", PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        del sys.modules[spec.name]


N_ZETA = np.array([8, 9, 10, 11, 12, 13, 14, 16, 18, 20, 24, 48])


def test_exact_power_law_is_recovered(fit_module):
    h = 12 / N_ZETA
    f = fit_module.fit_thresholds(h, 0.8 + 0.01 * h**1.5)
    assert f.p == pytest.approx(1.5)
    assert f.t0 == pytest.approx(0.8, rel=1e-10)
    assert f.t0_range[0] <= 0.8 <= f.t0_range[1]
    assert f.noise < 1e-10


def test_step_scatter_keeps_the_limit_inside_the_interval(fit_module):
    h = 12 / N_ZETA
    rng = np.random.default_rng(3)
    misses = 0
    for _ in range(40):
        steps = 0.8 * 1.5e-3 * rng.choice([-1.0, 0.0, 1.0], size=h.size)
        f = fit_module.fit_thresholds(h, 0.8 - 0.004 * h**1.2 + steps)
        misses += not (f.t0_range[0] <= 0.8 <= f.t0_range[1])
        assert 0.5e-3 < f.noise < 3e-3
    assert misses <= 4  # a 95 % interval: about 2 misses in 40


def test_too_few_meshes_are_refused(fit_module):
    with pytest.raises(ValueError, match="at least 5 meshes"):
        fit_module.fit_thresholds([1.0, 0.5, 0.25], [0.8, 0.81, 0.82])
