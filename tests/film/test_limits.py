"""Long- and short-bearing limits of the finite-volume solver."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.testing import record_validation

from . import refs

R, C, MU, OM = 1e-2, 1e-5, 0.01, 100.0


def bearing(l_over_d: float, n_theta: int, n_zeta: int, p_edge: float) -> FilmBearing:
    """Bearing with dimensionless edge pressure ``p_edge`` (units of P)."""
    p = 12 * MU * OM * (R / C) ** 2
    return FilmBearing(R, 2 * R * l_over_d, C, MU, p_edge * p, 0.0, n_theta=n_theta, n_zeta=n_zeta)


def load(b: FilmBearing, eps: float, qdot=(0, 0, 0, 0)) -> tuple[float, float, object]:
    s = b.solve([eps * C, 0, 0, 0], qdot, OM)
    f = b.dimensionless_force(s.force, OM)
    w, phi = refs.load_and_attitude(f[0], f[1])
    return w, phi, s


# ---------------------------------------------------------------- references themselves
def test_sommerfeld_pressure_solves_long_bearing_equation() -> None:
    eps = 0.6
    t = np.linspace(0, 2 * np.pi, 2001)
    d = 1e-5
    p = refs.sommerfeld_pressure
    dp = (p(t + d, eps) - p(t - d, eps)) / (2 * d)
    h = 1 - eps * np.cos(t)
    first_integral = h**3 * dp - 0.5 * h  # constant for d/dth(h^3 p') = 1/2 dh/dth
    assert np.ptp(first_integral) < 1e-8
    assert abs(p(0.0, eps) - p(2 * np.pi, eps)) < 1e-15


def test_sommerfeld_load_formula_by_quadrature() -> None:
    for eps in (0.1, 0.5, 0.8):
        t = 2 * np.pi * np.arange(20000) / 20000
        p = refs.sommerfeld_pressure(t, eps)
        fx, fy = -np.mean(p * np.cos(t)) * 2 * np.pi, -np.mean(p * np.sin(t)) * 2 * np.pi
        assert abs(fx) < 1e-12
        assert fy == pytest.approx(refs.sommerfeld_load(eps), rel=1e-10)


def test_ocvirk_load_and_attitude_by_quadrature() -> None:
    for eps in (0.2, 0.5, 0.8):
        fx, fy = refs.short_bearing_force(np.array([eps, 0.0]), np.zeros(2), 0.5)
        w, phi = refs.load_and_attitude(fx, fy)
        assert w == pytest.approx(refs.ocvirk_load(eps, 0.5), rel=1e-10)
        assert phi == pytest.approx(refs.ocvirk_attitude_deg(eps), abs=1e-8)


# ---------------------------------------------------------------- solver in the limits
def test_long_bearing_midplane_pressure_is_sommerfeld() -> None:
    """L/D = 8, full film: mid-plane pressure equals Sommerfeld's to < 0.4 % of its peak."""
    eps = 0.5
    b = bearing(8.0, 96, 96, 10.0)
    _, phi, s = load(b, eps)
    assert s.active.all()
    mid = s.pressure[b.n_zeta // 2] - 10.0
    ref = refs.sommerfeld_pressure(b.mesh.theta, eps)
    err = np.max(np.abs(mid - ref)) / np.max(np.abs(ref))
    assert err < 4e-3
    assert phi == pytest.approx(90.0, abs=1e-8)
    record_validation(float(err))


def test_long_bearing_midplane_load_per_length_is_sommerfeld() -> None:
    """The long-bearing theory describes the load per unit length away from the ends: at
    the mid-plane it tends to Sommerfeld's as L/D grows, < 0.1 % at L/D = 8 (the end
    boundary layers, about R wide, decay like exp(-L/D))."""
    eps = 0.5
    errs = []
    for ld in (1.0, 2.0, 4.0, 8.0):
        b = bearing(ld, 96, 96, 10.0)
        _, _, s = load(b, eps)
        assert s.active.all()
        p_mid = s.pressure[b.n_zeta // 2] - 10.0
        th = b.mesh.theta
        w_mid = np.hypot(np.sum(p_mid * np.cos(th)), np.sum(p_mid * np.sin(th))) * b.mesh.d_theta
        errs.append(abs(w_mid / refs.sommerfeld_load(eps) - 1))
    assert errs[0] > errs[1] > errs[2] > errs[3]
    assert errs[-1] < 1e-3
    record_validation(float(errs[-1]))


def test_long_bearing_load_tends_to_sommerfeld() -> None:
    """Load deficit vs Sommerfeld is side leakage ~ D/L: shrinks as L/D grows."""
    eps = 0.5
    errs = []
    for ld in (2.0, 4.0, 8.0):
        w, phi, s = load(bearing(ld, 64, 64, 10.0), eps)
        assert s.active.all()
        assert phi == pytest.approx(90.0, abs=1e-8)
        errs.append(1 - w / refs.sommerfeld_load(eps))
    assert errs[0] > errs[1] > errs[2] > 0
    # first-order in D/L: error * L/D roughly constant (0.86..0.90)
    scaled = np.array(errs) * np.array([2.0, 4.0, 8.0])
    assert np.ptp(scaled) < 0.1 * scaled.mean()


@pytest.mark.parametrize("l_over_d", [0.25, 1.0, 4.0, 8.0])
def test_small_eccentricity_finite_bearing_exact(l_over_d: float) -> None:
    """Linearised full-film finite bearing (analytic in zeta): load within 0.3 %. At
    L/D = 8 this is the exact side-leakage deficit of the total load against Sommerfeld,
    (D/L) tanh(L/D) = 12.5 %, which is why the total load cannot approach Sommerfeld's
    faster than D/L."""
    eps = 0.01
    w, phi, _ = load(bearing(l_over_d, 48, 96 if l_over_d > 4 else 48, 1.0), eps)
    ref = refs.linear_finite_load(eps, 1 / (2 * l_over_d))
    assert w == pytest.approx(ref, rel=3e-3)
    assert phi == pytest.approx(90.0, abs=1e-6)
    record_validation(abs(w / ref - 1))


def test_short_bearing_tends_to_ocvirk() -> None:
    """Reynolds cavitation, p_a = 0: load and attitude approach Ocvirk as L/D -> 0."""
    eps = 0.5
    errs_w, errs_phi = [], []
    for ld in (0.5, 0.25, 0.125, 0.0625):
        w, phi, _ = load(bearing(ld, 48, 12, 0.0), eps)
        errs_w.append(abs(w / refs.ocvirk_load(eps, 2 * ld) - 1))
        errs_phi.append(abs(phi - refs.ocvirk_attitude_deg(eps)))
    assert errs_w[0] > errs_w[1] > errs_w[2] > errs_w[3]
    assert errs_w[-1] < 0.02
    assert errs_phi[-1] < 0.5
    record_validation(abs(errs_w[-1]))


def test_short_bearing_fine_mesh() -> None:
    """L/D = 1/16 on a 96 x 24 grid: < 1 % load, < 0.1 deg attitude."""
    eps = 0.5
    w, phi, _ = load(bearing(0.0625, 96, 24, 0.0), eps)
    assert w / refs.ocvirk_load(eps, 0.125) - 1 == pytest.approx(0.0, abs=0.01)
    assert phi == pytest.approx(refs.ocvirk_attitude_deg(eps), abs=0.1)
