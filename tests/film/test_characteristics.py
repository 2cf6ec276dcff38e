"""Bearing characteristics against short-bearing closed forms and classical identities."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import characteristics, characteristics_at, equilibrium
from texstab.film.errors import FilmConvergenceError
from texstab.film.flow_factors import Texture
from texstab.testing import record_validation

from . import refs

R, C, MU, OM = 1e-2, 1e-5, 0.01, 100.0


def short(l_over_d: float, n_theta: int = 96, n_zeta: int = 24) -> FilmBearing:
    return FilmBearing(R, 2 * R * l_over_d, C, MU, 0.0, 0.0, n_theta=n_theta, n_zeta=n_zeta)


@pytest.mark.parametrize("eps", [0.3, 0.6])
def test_published_short_bearing_coefficients_match_quadrature(eps: float) -> None:
    """Two independent references agree: closed forms vs FD of the half-Sommerfeld force."""
    k, d = refs.short_bearing_lund(eps)
    kxy, dxy = refs.short_bearing_coefficients_fd(eps, 0.5)
    f = refs.short_bearing_force(np.array([eps, 0.0]), np.zeros(2), 0.5)
    T = refs.load_frame(-f)
    np.testing.assert_allclose(T @ kxy @ T.T, k, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(T @ dxy @ T.T, d, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("eps", [0.3, 0.6])
def test_stiffness_damping_tend_to_short_bearing(eps: float) -> None:
    k_ref, d_ref = refs.short_bearing_lund(eps)
    errs = []
    for ld in (0.125, 0.0625):
        ch = characteristics(short(ld), eps, 0.0, OM)
        T = refs.load_frame(ch.load)
        k = T @ ch.stiffness_dimensionless @ T.T
        d = T @ ch.damping_dimensionless @ T.T
        errs.append(
            max(
                np.abs(k - k_ref).max() / np.abs(k_ref).max(),
                np.abs(d - d_ref).max() / np.abs(d_ref).max(),
            )
        )
    assert errs[1] < errs[0]
    assert errs[1] < 0.02
    record_validation(float(errs[1]))


def test_side_flow_and_sommerfeld_short_bearing() -> None:
    """Short bearing: side flow -> eps Omega R C L; S from the Ocvirk load."""
    eps, ld = 0.5, 0.0625
    b = short(ld)
    ch = characteristics(b, eps, 0.3, OM)
    assert ch.side_flow == pytest.approx(eps * OM * R * C * b.length, rel=0.02)
    w_ref = refs.ocvirk_load(eps, 2 * ld) * 12 * MU * OM * (R / C) ** 2 * R * b.length
    s_ref = MU * OM / (2 * np.pi) / (w_ref / (2 * R * b.length)) * (R / C) ** 2
    assert ch.sommerfeld == pytest.approx(s_ref, rel=0.02)
    assert ch.attitude_deg == pytest.approx(refs.ocvirk_attitude_deg(eps), abs=0.3)
    assert ch.position_angle_deg == pytest.approx(np.degrees(0.3))
    assert ch.h_min == pytest.approx(0.5 * C)
    assert 0.4 < ch.cavitated_fraction < 0.6  # about half the film ruptures
    assert ch.p_max > 0 and np.pi < ch.p_max_theta + 0.3 < 2 * np.pi  # peak ahead of h_min


def test_petroff_friction_for_centred_journal() -> None:
    b = FilmBearing(R, 2 * R, C, MU, 1e5, 0.0)
    ch = characteristics(b, 0.0, 0.0, OM)
    assert ch.friction_torque == pytest.approx(ch.petroff_torque, rel=1e-12)
    assert ch.petroff_torque == pytest.approx(2 * np.pi * MU * OM * R**3 * 2 * R / C)


def test_full_film_friction_long_bearing() -> None:
    """Journal torque of the full-Sommerfeld film: 4 pi mu Omega R^3 L/C (1 + 2e^2)/((2 + e^2)
    sqrt(1 - e^2)) — checked by quadrature of the Sommerfeld pressure, then vs the solver's
    mid-plane-dominated long bearing (side leakage lowers only the Poiseuille part)."""
    eps = 0.5
    t = 2 * np.pi * np.arange(4096) / 4096
    h = 1 - eps * np.cos(t)
    p = refs.sommerfeld_pressure(t, eps)
    dp = np.real(np.fft.ifft(1j * np.fft.fftfreq(t.size, 1 / t.size) * np.fft.fft(p)))
    integral = 2 * np.pi * np.mean(1 / h + 6 * h * dp)  # torque / (mu Omega R^3 L / C)
    closed = 4 * np.pi * (1 + 2 * eps**2) / ((2 + eps**2) * np.sqrt(1 - eps**2))
    assert integral == pytest.approx(closed, rel=1e-10)
    b = FilmBearing(R, 16 * R, C, MU, 10 * 12 * MU * OM * (R / C) ** 2, 0.0, n_theta=96, n_zeta=48)
    ch = characteristics(b, eps, 0.0, OM)
    unit = MU * OM * R**3 * b.length / C
    couette = 2 * np.pi / np.sqrt(1 - eps**2)
    # bounded by the pure Couette value and the long-bearing value
    assert couette < ch.friction_torque / unit < closed
    # side leakage scales the Poiseuille part by the linear end factor 1 - 2 (R/L) tanh(L/2R)
    leak = 1 - 2 * (1 / 16) * np.tanh(8.0)
    expected = couette + leak * (closed - couette)
    assert ch.friction_torque / unit == pytest.approx(expected, rel=0.01)


def test_equilibrium_round_trip() -> None:
    b = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 1e5, -1e5)
    om = 2500.0
    target = np.array([0.3, -2.0])  # N
    q = equilibrium(b, target, om)
    F = b.force(q, np.zeros(4), om)
    np.testing.assert_allclose(-F[:2], target, rtol=1e-8, atol=1e-10)
    assert q[2] == 0 and q[3] == 0
    # heavier load -> larger eccentricity
    q2 = equilibrium(b, 3 * target, om, q0=q)
    assert np.hypot(*q2[:2]) > np.hypot(*q[:2])


def test_equilibrium_reports_load_beyond_contact() -> None:
    b = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, texture=Texture("transverse", 0.5))
    with pytest.raises(FilmConvergenceError, match="not carried before contact"):
        equilibrium(b, np.array([0.0, -50.0]), 2500.0)


def test_reversed_rotation_mirrors_friction_and_side_flow() -> None:
    """Omega -> -Omega with the journal mirrored in y: same load magnitude, friction torque
    and side flow (the striated film of the ruptured zone runs downstream of the rupture
    line in the direction of rotation)."""
    b = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5)
    q = np.array([4e-6, 3e-6, 0.0, 0.0])
    a = characteristics_at(b, q, 2500.0)
    m = characteristics_at(b, q * np.array([1, -1, 1, -1]), -2500.0)
    assert 0.05 < a.cavitated_fraction < 0.5
    assert m.friction_torque == pytest.approx(a.friction_torque, rel=1e-12)
    assert m.side_flow == pytest.approx(a.side_flow, rel=1e-12)
    assert m.load_magnitude == pytest.approx(a.load_magnitude, rel=1e-12)
    assert m.attitude_deg == pytest.approx(a.attitude_deg, abs=1e-9)
