"""Steady operating points of one bearing with either cavitation model (texstab.film.steady)
against closed forms (finite-bearing linear load, Ocvirk, Petroff), the exact Reynolds
Jacobian, independent film solves and the bearing's mirror symmetry."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import characteristics, equilibrium
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.flow_factors import Texture
from texstab.film.jfo import solve_jfo
from texstab.film.steady import (
    bearing_characteristics,
    design_chart,
    jfo_stiffness,
    journal_state,
    load_equilibrium,
    vertical_load_angle,
)

from . import refs

R, C, MU, OM = 1e-2, 1e-5, 0.01, 100.0
P = 12 * MU * OM * (R / C) ** 2  # pressure scale (Pa)
MODELS = ("reynolds", "jfo")
SUPPLY = 0.05  # edge pressure (units of P) feeding a mass-conserving film that ruptures


def bearing(l_over_d: float, n_theta: int = 48, n_zeta: int = 12, p_edge: float = 0.0,
            texture: Texture | None = None) -> FilmBearing:
    """Bearing with edge pressure ``p_edge`` (units of P) above the cavitation pressure."""
    return FilmBearing(R, 2 * R * l_over_d, C, MU, p_edge * P, 0.0,
                       texture=texture or Texture(), n_theta=n_theta, n_zeta=n_zeta)


@pytest.mark.parametrize("model", MODELS)
def test_small_eccentricity_full_film_is_the_exact_finite_bearing(model: str) -> None:
    """Full film (edge pressure P): both models give the linearised finite-bearing load
    (analytic in zeta) and the 90 deg attitude of a full film, placed with the load
    vertical."""
    b = bearing(1.0, 48, 48, p_edge=1.0)
    ch = bearing_characteristics(b, OM, eccentricity=0.01, cavitation=model)
    assert ch.cavitation == model and ch.cavitated_fraction == 0.0
    w = ch.load_magnitude / b.force_scale(OM)
    assert w == pytest.approx(refs.linear_finite_load(0.01, 0.5), rel=3e-3)
    assert ch.attitude_deg == pytest.approx(90.0, abs=1e-6)
    assert abs(ch.load[0]) < 1e-8 * ch.load_magnitude and ch.load[1] < 0  # along -y


def test_short_bearing_placed_vertically_is_ocvirk() -> None:
    """Reynolds cavitation, L/D = 1/16, e/C = 0.5 on the line of centres where the load is
    vertical: Ocvirk's load, attitude and the Sommerfeld number S = 1 / (12 pi W/(P R L))
    of the definition mu N / Pm (R/C)^2."""
    b = bearing(0.0625)
    ch = bearing_characteristics(b, OM, eccentricity=0.5)
    w_ref = refs.ocvirk_load(0.5, 0.125)
    assert ch.load_magnitude / b.force_scale(OM) == pytest.approx(w_ref, rel=0.02)
    assert ch.attitude_deg == pytest.approx(refs.ocvirk_attitude_deg(0.5), abs=0.5)
    assert ch.sommerfeld == pytest.approx(1 / (12 * np.pi * w_ref), rel=0.02)
    assert abs(ch.load[0]) < 1e-8 * ch.load_magnitude
    assert ch.position_angle_deg == pytest.approx(ch.attitude_deg - 90.0, abs=1e-6)


@pytest.mark.parametrize("model", MODELS)
def test_friction_of_a_nearly_centred_journal_is_petroff(model: str) -> None:
    """Full film at e/C = 1e-3: the shear torque is Petroff's 2 pi mu Omega R^3 L / C to
    O(e^2) (Sommerfeld: (1 + 2 e^2) / ((2 + e^2) sqrt(1 - e^2)) x 2 for a long bearing)."""
    b = bearing(1.0, p_edge=1.0)
    petroff = 2 * np.pi * MU * OM * R**3 * b.length / C
    ch = bearing_characteristics(b, OM, eccentricity=1e-3, attitude_deg=0.0, cavitation=model)
    assert ch.petroff_torque == pytest.approx(petroff, rel=1e-14)
    assert ch.friction_torque == pytest.approx(petroff, rel=1e-5)
    assert ch.friction_coefficient == pytest.approx(
        ch.friction_torque / (ch.load_magnitude * R), rel=1e-14
    )


def test_jfo_stiffness_is_the_exact_reynolds_jacobian_in_full_film() -> None:
    """No rupture (edge pressure 2 P): the JFO film is the Reynolds film, so the tangent
    of the mixed problem equals the adjoint Jacobian of the LCP, tilt columns too."""
    b = bearing(0.5, p_edge=2.0)
    q = np.array([0.3 * C, -0.2 * C, 0.1 * C / b.length, 0.05 * C / b.length])
    assert solve_jfo(b, q, OM).active.all()
    _, jq, _, _ = b.force_and_jacobian(q, np.zeros(4), OM)
    np.testing.assert_allclose(jfo_stiffness(b, q, OM), -jq, rtol=1e-9,
                               atol=1e-12 * np.abs(jq).max())


@pytest.mark.parametrize("tilted", [False, True])
def test_jfo_stiffness_with_cavitation_is_minus_the_central_differences(tilted) -> None:
    """Ruptured film: the exact tangent against central differences of independent JFO
    solves (steps 1e-5 C and 1e-5 C/L, each warm-started from the partition at q)."""
    b = bearing(0.5, p_edge=SUPPLY)
    tilt = (0.7, 0.4) if tilted else None
    q = journal_state(b, 0.55, -0.9, tilt)
    sol = solve_jfo(b, q, OM)
    assert not sol.active.all()
    k = jfo_stiffness(b, q, OM)
    fd = np.empty((4, 4))
    for j, h in enumerate(1e-5 * C * np.array([1, 1, 1 / b.length, 1 / b.length])):
        dq = np.zeros(4)
        dq[j] = h
        fp = solve_jfo(b, q + dq, OM, sol.active).force
        fm = solve_jfo(b, q - dq, OM, sol.active).force
        fd[:, j] = -(fp - fm) / (2 * h)
    scale = np.abs(fd).max(axis=0)  # per column: N/m, N/rad
    np.testing.assert_allclose(k / scale, fd / scale, atol=5e-7)  # FD round-off ~1e-7


def test_load_equilibrium_carries_the_load_with_either_model() -> None:
    """The JFO equilibrium balances the load in an independent JFO solve; in a full film
    it is the Reynolds equilibrium."""
    b = bearing(0.5, p_edge=SUPPLY)
    load = np.array([0.0, -0.3 * b.force_scale(OM)])
    q = load_equilibrium(b, load, OM, cavitation="jfo")
    f = solve_jfo(b, q, OM).force
    np.testing.assert_allclose(f[:2], -load, rtol=0, atol=1e-8 * abs(load[1]))
    assert q[2] == q[3] == 0.0
    full = bearing(0.5, p_edge=2.0)
    np.testing.assert_allclose(
        load_equilibrium(full, load, OM, cavitation="jfo"), equilibrium(full, load, OM),
        rtol=1e-6, atol=1e-6 * C,
    )


def test_load_placement_is_the_equilibrium() -> None:
    b = bearing(0.5, p_edge=SUPPLY)
    w = 0.3 * b.force_scale(OM)
    for model in MODELS:
        ch = bearing_characteristics(b, OM, load=w, cavitation=model)
        np.testing.assert_allclose(ch.load, [0.0, -w], atol=1e-8 * w)


@pytest.mark.parametrize("model", MODELS)
def test_tilted_journal_mirror_symmetry_and_aligned_limit(model: str) -> None:
    """Swapping the edge eccentricities mirrors the bearing in z: the same force, opposite
    moments; equal edges are the aligned journal (a different code path for Reynolds)."""
    b = bearing(0.5, p_edge=SUPPLY)
    a = bearing_characteristics(b, OM, tilt=(0.5, 0.2), attitude_deg=40.0, cavitation=model)
    m = bearing_characteristics(b, OM, tilt=(0.2, 0.5), attitude_deg=40.0, cavitation=model)
    np.testing.assert_allclose(a.load, m.load, rtol=1e-9)
    np.testing.assert_allclose(a.moment, -m.moment, rtol=1e-9, atol=1e-12)
    assert a.edge_eccentricities == (0.5, 0.2) and a.eccentricity == pytest.approx(0.35)
    assert a.h_min_ratio == pytest.approx(0.5) and a.friction_torque is None
    assert a.side_flow is None and "tilted" in " ".join(a.sources.values())
    assert a.stiffness_full.shape == (4, 4)
    even = bearing_characteristics(b, OM, tilt=(0.3, 0.3), cavitation=model)
    aligned = bearing_characteristics(b, OM, eccentricity=0.3, cavitation=model)
    np.testing.assert_allclose(even.load, aligned.load, rtol=1e-9)
    np.testing.assert_allclose(even.stiffness, aligned.stiffness, rtol=1e-6,
                               atol=1e-9 * np.abs(aligned.stiffness).max())
    np.testing.assert_allclose(np.abs(even.moment), 0.0, atol=1e-9 * aligned.load_magnitude * R)
    if model == "jfo":
        assert aligned.damping is None and aligned.damping_dimensionless is None
        assert "exact" in aligned.sources["stiffness"]
    else:
        np.testing.assert_allclose(even.damping, aligned.damping, rtol=1e-9)


def test_vertical_load_angle_and_the_characteristics_there() -> None:
    b = bearing(0.5, p_edge=SUPPLY)
    for model in MODELS:
        angle = vertical_load_angle(b, 0.5, OM, cavitation=model)
        f = (solve_jfo(b, journal_state(b, 0.5, angle), OM).force if model == "jfo"
             else b.force(journal_state(b, 0.5, angle), np.zeros(4), OM))
        assert abs(f[0]) < 1e-8 * abs(f[1]) and f[1] > 0
    ch = characteristics(b, 0.5, vertical_load_angle(b, 0.5, OM), OM)
    same = bearing_characteristics(b, OM, eccentricity=0.5)
    assert same.load_magnitude == ch.load_magnitude  # the one placement, the same numbers


def test_design_chart_points_and_failures() -> None:
    b = bearing(0.5, p_edge=SUPPLY)
    chart = design_chart(b, [0.2, 0.4, 0.6], OM, "jfo")
    assert [p.eccentricity for p in chart] == pytest.approx([0.2, 0.4, 0.6])
    s = [p.sommerfeld for p in chart]
    assert s[0] > s[1] > s[2]
    textured = bearing(0.5, texture=Texture("transverse", 0.5))
    with pytest.raises(FilmContactError, match=r"at eccentricity 0\.6: film contact"):
        design_chart(textured, [0.3, 0.6], OM)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, "exactly one of"),
        ({"eccentricity": 0.3, "load": 1.0}, "exactly one of"),
        ({"eccentricity": 1.2}, "eccentricity ratio must lie in (0, 1)"),
        ({"tilt": (0.2, 1.0)}, "edge eccentricity ratios"),
        ({"load": -1.0}, "load must be positive"),
        ({"load": 1.0, "attitude_deg": 10.0}, "attitude_deg goes with"),
        ({"eccentricity": 0.3, "cavitation": "gumbel"}, "cavitation must be one of"),
    ],
)
def test_refusals(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        bearing_characteristics(bearing(0.5), OM, **kwargs)


def test_a_centred_journal_has_no_load_direction() -> None:
    b = bearing(0.5)
    with pytest.raises(FilmConvergenceError, match="the journal is centred"):
        bearing_characteristics(b, OM, tilt=(0.0, 0.0))
    with pytest.raises(FilmConvergenceError, match="carries no load"):
        bearing_characteristics(b, OM, eccentricity=1e-13, cavitation="jfo")
