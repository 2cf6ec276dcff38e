"""Kind of a settled motion from its section, against attractors known independently.

* the logistic map ``x -> r x (1 - x)``: period 2 at r = 3.2 with the closed-form
  cycle ``(r + 1 +- sqrt((r - 3)(r + 1))) / (2 r)``, period 4 at r = 3.5 (the second
  doubling is at r = 1 + sqrt(6) = 3.449), chaos at r = 3.9 (positive Lyapunov exponent);
* a rotation by an irrational angle (the golden one) on an ellipse: a quasi-periodic
  section filling a closed curve;
* the forced van der Pol oscillator ``x'' - 0.2 (1 - x^2) x' + x = F cos(0.8 t)``
  integrated by ``solve_ivp``: entrained (period 1) at F = 0.7, quasi-periodic at
  F = 0.3 (entrainment is lost below F = 0.52, tests/hbm/test_criticality.py).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from texstab.hbm.motion import classify_section


def logistic(r, n, skip=2000):
    x = 0.3
    for _ in range(skip):
        x = r * x * (1 - x)
    out = []
    for _ in range(n):
        x = r * x * (1 - x)
        out.append(x)
    x = np.array(out)
    return np.stack([x, np.roll(x, -1)], axis=1)[:-1]  # delay embedding (x_k, x_k+1)


def test_logistic_period_two_and_its_closed_form_cycle():
    r = 3.2
    pts = logistic(r, 81)
    res = classify_section(pts, 1e-9)
    cycle = sorted((r + 1 + s * math.sqrt((r - 3) * (r + 1))) / (2 * r) for s in (-1, 1))
    assert res.kind == "period-2" and res.period == 2
    np.testing.assert_allclose(sorted(pts[:2, 0]), cycle, rtol=1e-12)


def test_logistic_period_four_and_chaos():
    assert classify_section(logistic(3.5, 81), 1e-9).kind == "period-4"
    chaos = classify_section(logistic(3.9, 200), 1e-6)
    assert chaos.kind == "unclassified" and chaos.period == 0


def test_golden_rotation_on_an_ellipse_is_quasi_periodic():
    k = np.arange(80)
    phi = 2 * np.pi * k * (math.sqrt(5) - 1) / 2
    pts = np.stack([0.2 + 0.1 * np.cos(phi), 0.05 * np.sin(phi), 0.03 * np.cos(phi + 1)], axis=1)
    res = classify_section(pts, 1e-4)
    assert res.kind == "quasi-periodic" and res.curve_jump < 0.25


def test_a_point_cloud_is_not_a_curve():
    rng = np.random.default_rng(1)
    assert classify_section(rng.normal(size=(80, 2)), 1e-3).kind == "unclassified"


def test_refuses_a_bad_section():
    with pytest.raises(ValueError):
        classify_section(np.zeros((10, 1)), 1e-3)


def vdp_section(force, periods=300, keep=80):
    w = 0.8
    period = 2 * np.pi / w
    sol = solve_ivp(
        lambda t, y: [y[1], 0.2 * (1 - y[0] ** 2) * y[1] - y[0] + force * math.cos(w * t)],
        (0, periods * period), [0.1, 0.0], t_eval=np.arange(periods + 1) * period,
        rtol=1e-10, atol=1e-12, method="DOP853",
    )
    return sol.y.T[-keep:]


@pytest.mark.slow
def test_forced_van_der_pol_entrained_and_quasi_periodic():
    assert classify_section(vdp_section(0.7), 1e-5).kind == "periodic"
    assert classify_section(vdp_section(0.3), 1e-5).kind == "quasi-periodic"


def test_a_torus_near_the_half_resonance_drifts_steadily():
    """Rotation number 1/2 + 0.002 (a whirl at nearly half speed): 40 points cover two
    short arcs of the curve only, yet the motion is quasi-periodic near period 2."""
    k = np.arange(41)
    phi = 2 * np.pi * k * (0.5 + 0.002)
    pts = np.stack([0.2 * np.cos(phi), 0.1 * np.sin(phi)], axis=1)
    res = classify_section(pts, 1e-4)
    assert res.kind == "quasi-periodic" and res.near_period == 2


def test_settling_onto_a_period_two_orbit_is_not_a_drift():
    k = np.arange(41)
    cycle = np.array([[0.1, 0.0], [-0.1, 0.02]])
    pts = cycle[k % 2] + (0.9 ** k)[:, None] * np.array([0.01, 0.004])
    assert classify_section(pts, 1e-6).kind == "unclassified"
