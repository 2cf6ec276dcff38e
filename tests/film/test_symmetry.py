"""Symmetries and sign conventions of the film force."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.errors import FilmContactError
from texstab.film.flow_factors import Texture, flow_factors

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0
TEXTURES = [Texture(), Texture("transverse", 0.3), Texture("longitudinal", 0.3)]


@pytest.mark.parametrize("texture", TEXTURES, ids=lambda t: t.kind)
def test_centred_journal_gives_zero_force(texture) -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=texture)
    s = b.solve(np.zeros(4), np.zeros(4), OM)
    assert np.all(np.abs(s.force) < 1e-12)
    # the pressure is uniform in theta (edges only drive it)
    assert np.ptp(s.pressure, axis=1).max() < 1e-12


@pytest.mark.parametrize("p_amb", [1e5, 0.0])
def test_aligned_journal_gives_zero_moment(p_amb) -> None:
    b = FilmBearing(R, L, C, MU, p_amb, -1e5)
    F = b.force(np.array([6e-6, -3e-6, 0, 0]), np.array([1e-3, 2e-3, 0, 0]), OM)
    assert np.all(np.abs(F[2:]) < 1e-12 * np.abs(F[:2]).max() * L)
    # and the pressure field is even in zeta
    s = b.solve(np.array([6e-6, -3e-6, 0, 0]), np.zeros(4), OM)
    np.testing.assert_allclose(s.pressure, s.pressure[::-1], atol=1e-12)


@pytest.mark.parametrize("texture", TEXTURES, ids=lambda t: t.kind)
def test_reversing_speed_mirrors_the_attitude(texture) -> None:
    """Omega -> -Omega is the reflection y -> -y: (F_x, F_y) -> (F_x, -F_y) for e on x."""
    b = FilmBearing(R, L, C, MU, 0.0, -1e5, texture=texture)
    q = np.array([5e-6, 0.0, 0.0, 0.0])
    fp = b.force(q, np.zeros(4), OM)
    fm = b.force(q, np.zeros(4), -OM)
    np.testing.assert_allclose(fm[:2], [fp[0], -fp[1]], rtol=1e-10)
    assert fp[1] > 0  # force on the journal is ahead (towards +y) for e along +x


@pytest.mark.parametrize("p_amb", [-1e5, 0.0, 1e5])
def test_pure_tilt_gives_restoring_moment_and_no_force(p_amb) -> None:
    """Edges at the cavitation pressure: the film cavitates and the moment has a direct
    (restoring) part; edges 1 or 2 bar above it: a full film at this tilt, whose moment
    is purely cross-coupled (its direct part is round-off, of either sign)."""
    b = FilmBearing(R, L, C, MU, p_amb, -1e5)
    sx = 0.6 * C / L  # edges at e = -+0.3
    sol = b.solve(np.array([0, 0, sx, 0]), np.zeros(4), OM)
    F = sol.force
    assert sol.converged and sol.active.all() == (p_amb > -1e5)
    assert np.all(np.abs(F[:2]) < 1e-10 * np.abs(F[2:]).max() / L)
    if p_amb == -1e5:  # cavitating film: direct (restoring) moment
        assert F[2] * sx < 0
    else:  # full film: purely cross-coupled
        assert abs(F[2]) < 1e-8 * abs(F[3])


def test_squeeze_resists_motion() -> None:
    """A centred journal moving along +x is pushed back: F_x < 0 (damping)."""
    b = FilmBearing(R, L, C, MU, 1e5, -1e5)
    F = b.force(np.zeros(4), np.array([1e-3, 0, 0, 0]), OM)
    assert F[0] < 0 and abs(F[1]) < 1e-10 * abs(F[0])


def test_contact_raises() -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=Texture("longitudinal", 0.4))
    with pytest.raises(FilmContactError, match=r"hr/C = 0\.4"):
        b.solve(np.array([0.7 * C, 0, 0, 0]), np.zeros(4), OM)
    with pytest.raises(FilmContactError):  # edge touches through the tilt only
        b.force(np.array([0.3 * C, 0, 0.7 * C / L, 0]), np.zeros(4), OM)
    smooth = FilmBearing(R, L, C, MU)
    with pytest.raises(FilmContactError):
        smooth.force(np.array([1.0001 * C, 0, 0, 0]), np.zeros(4), OM)
    with pytest.raises(ValueError):
        smooth.force(np.array([np.nan, 0, 0, 0]), np.zeros(4), OM)
    with pytest.raises(ValueError):
        smooth.force(np.zeros(4), np.zeros(4), 0.0)


def test_bearing_pickles_for_parallel_studies() -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=Texture("transverse", 0.2))
    b2 = pickle.loads(pickle.dumps(b))
    q = np.array([3e-6, 1e-6, 1e-4, 0.0])
    np.testing.assert_array_equal(b.force(q, np.zeros(4), OM), b2.force(q, np.zeros(4), OM))


@pytest.mark.parametrize("texture", TEXTURES, ids=lambda t: t.kind)
@pytest.mark.parametrize("omega", [OM, -0.5 * OM])
def test_centred_full_film_is_half_frequency_whirl(texture, omega) -> None:
    """At the centre the linearised film sees only g = s/2 B1'(1) dh/dtheta + dh/dtau, so
    K = (Omega B1'(1) / 2) kappa D J with J (x, y) -> (y, -x): no direct stiffness and the
    whirl ratio B1'(1) / 2 (1/2 for smooth and longitudinal textures). kappa =
    sin(dtheta/2) / (dtheta/2) is the discrete Couette difference of the FV scheme."""
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=texture)
    _, Jq, Jd, act = b.force_and_jacobian(np.zeros(4), np.zeros(4), omega)
    assert act.all()
    K, D = -Jq, -Jd
    db1 = float(flow_factors(np.array([1.0]), texture).db1[0])
    dth = 2 * np.pi / b.n_theta
    kappa = np.sin(dth / 2) / (dth / 2)
    J = np.zeros((4, 4))
    J[0, 1] = J[2, 3] = 1.0
    J[1, 0] = J[3, 2] = -1.0
    np.testing.assert_allclose(K, omega * db1 / 2 * kappa * D @ J, atol=1e-10 * np.abs(K).max())
    assert abs(K[0, 0]) < 1e-10 * abs(K[0, 1]) and abs(K[1, 1]) < 1e-10 * abs(K[0, 1])
    assert np.all(np.linalg.eigvalsh(0.5 * (D + D.T)) > 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"clearance": -1e-5}, "clearance must be a positive"),
        ({"viscosity": 0.0}, "viscosity must be a positive"),
        ({"p_ambient": -1.0, "p_cavitation": 0.0}, "p_ambient >= p_cavitation"),
        ({"max_iter": 0}, "max_iter >= 1"),
        ({"tol": 0.0}, "tol > 0"),
    ],
)
def test_bad_bearing_arguments_are_named(kwargs, match) -> None:
    args = {"radius": R, "length": L, "clearance": C, "viscosity": MU} | kwargs
    with pytest.raises(ValueError, match=match):
        FilmBearing(**args)
