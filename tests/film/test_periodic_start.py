"""Starts of the periodic JFO film that change its cost, never its result.

References: the steady JFO film (:func:`texstab.film.solve_jfo`) for a static journal,
the public one-step function marching a period, and the same film computed the way it
was before (marched periods, the static shortcut switched off; the cold start from a
full film, the whirling-frame start switched off).
"""

from __future__ import annotations

import numpy as np
import pytest

import texstab.film.periodic as periodic
from texstab.film import FilmBearing, jfo_step, periodic_film, solve_jfo
from texstab.film.reynolds import node_film
from texstab.film.whirl_start import whirl_rate, whirl_start

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0
SCALE = np.array([C, C, C / L, C / L])


def bearing(n_theta=24, n_zeta=6) -> FilmBearing:
    return FilmBearing(R, L, C, MU, 0.0, -1e5, n_theta=n_theta, n_zeta=n_zeta)


def static_samples(nt, q):
    Q = np.repeat(np.asarray(q, dtype=float)[None] * SCALE, nt, axis=0)
    return Q, np.zeros_like(Q), 2 * np.pi / OM


def harmonic_directions(nt, k=6, seed=3):
    """``k`` random smooth directions (first harmonic of every DOF) with their rates."""
    rng = np.random.default_rng(seed)
    t = np.arange(nt) * 2 * np.pi / nt
    a, b = rng.normal(size=(2, 4, k)) * SCALE[:, None] * 0.01
    dq = a * np.cos(t)[:, None, None] + b * np.sin(t)[:, None, None]
    dqd = OM * (-a * np.sin(t)[:, None, None] + b * np.cos(t)[:, None, None])
    return dq, dqd


@pytest.mark.parametrize("q", [[0.6, 0.2, 0.05, 0.0], [0.05, 0.02, 0.0, 0.0]])
def test_static_journal_is_the_steady_film_without_a_march(monkeypatch, jfo_lus, q) -> None:
    """A static journal (cavitating at e = 0.63, full film at e = 0.05): the periodic
    film is the steady JFO film at every sample (forces to 1e-12), one marched step
    reproduces it, and forces and derivatives along motion directions equal those of
    the marched periods of the same samples to 1e-10 (forces) and 1e-9 (derivatives),
    bit-equal for the full film; one LU for the full film, the steady film's few and one
    for the other."""
    b = bearing()
    nt = 12
    Q, Qd, T = static_samples(nt, q)
    dirs = harmonic_directions(nt)
    pf = periodic_film(b, OM, T, Q, Qd, "jfo", directions=dirs)
    assert jfo_lus[0] <= (1 if q[0] < 0.1 else nt // 2)  # a march: nt or more
    steady = solve_jfo(b, Q[0], OM)
    scale = np.abs(steady.force).max()
    err = np.abs(pf.force - steady.force[None]).max() / scale
    assert err < 1e-12
    assert np.array_equal(pf.active[0], steady.active) and (pf.active == pf.active[0]).all()
    content = pf.content[-1]
    s = jfo_step(b, OM, T / nt, Q[0], Qd[0], content, content, pf.active[-1])
    assert np.abs(s.force - pf.force[0]).max() / scale < 1e-12
    monkeypatch.setattr(periodic, "_static_step", lambda *a: None)  # march instead
    marched = periodic_film(b, OM, T, Q, Qd, "jfo", directions=dirs)
    assert marched.periods >= 1
    assert np.abs(marched.force - pf.force).max() / scale < 1e-10
    d_ref = marched.dF_ddirections
    assert np.abs(pf.dF_ddirections - d_ref).max() / np.abs(d_ref).max() < 1e-9
    assert np.abs(pf.dF_dperiod - marched.dF_dperiod).max() <= 1e-9 * np.abs(
        marched.dF_dperiod
    ).max() + 1e-12 * scale
    if q[0] < 0.1:  # a full film: bit-equal to the march (its first step is this one)
        assert pf.active.all()
        assert np.array_equal(marched.force, pf.force)
        assert np.array_equal(marched.dF_ddirections, pf.dF_ddirections)


def circle(nt, eps, nu, offset=(0.0, 0.0)):
    t = np.arange(nt) / nt * 2 * np.pi / (nu * OM)
    w = nu * OM
    Q = np.zeros((nt, 4))
    Qd = np.zeros((nt, 4))
    Q[:, 0] = (offset[0] + eps * np.cos(w * t)) * C
    Q[:, 1] = (offset[1] + eps * np.sin(w * t)) * C
    Qd[:, 0] = -eps * C * w * np.sin(w * t)
    Qd[:, 1] = eps * C * w * np.cos(w * t)
    return Q, Qd, 2 * np.pi / w


def test_first_cavitating_film_from_the_whirling_frame_equals_the_cold_start(
    monkeypatch, jfo_lus
) -> None:
    """The first cavitating film after a full one (an elliptic synchronous whirl started
    from no void): started from the whirling-frame steady films it equals the film
    marched from a full film (the start switched off) to 1e-11, with fewer LUs."""
    b = bearing(24, 6)
    nt = 16
    Q, Qd, T = circle(nt, 0.5, 1.0, offset=(0.05, -0.1))
    Q[:, 0] *= 1.2
    Qd[:, 0] *= 1.2
    new = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    n_new = jfo_lus[0]
    monkeypatch.setattr(periodic, "whirl_start", lambda *a: None)
    jfo_lus[0] = 0
    cold = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    assert 0.1 < cold.cavitated_fraction.mean() < 0.9
    err = np.abs(new.force - cold.force).max() / np.abs(cold.force).max()
    assert err < 1e-11
    assert np.array_equal(new.active, cold.active)
    assert n_new < jfo_lus[0]


def test_whirl_start_is_the_whirling_frame_steady_film() -> None:
    """For a circular synchronous whirl (eps = 0.5) the start is the steady JFO film at
    -Omega turned to the journal's position: its void content at the last sample is
    within 25 % of the periodic film's (the discretisation error of the whirling-frame
    equivalence on this mesh and step), where the steady film at +Omega has its void on
    the other side; ``None`` near the centre and at half-frequency whirl."""
    b = bearing(24, 6)
    nt = 24
    Q, Qd, T = circle(nt, 0.5, 1.0)
    sq = b.state_scale
    E, Ed = Q * sq, Qd * sq / OM
    assert whirl_rate(E[0], Ed[0]) == pytest.approx(1.0)
    v1, v2 = whirl_start(b, OM, Q, E, Ed)
    pf = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False)
    ref = b.mesh.to_vector(pf.content[-1])
    assert np.abs(v1 - ref).max() < 0.25 * ref.max()
    plain = solve_jfo(b, Q[-1], OM)
    h = node_film(b.operator, E[-1][None])[0]
    wrong = b.mesh.to_vector(1 - plain.saturation) * h
    assert np.abs(wrong - ref).max() > 0.5 * ref.max()
    assert v2.shape == v1.shape and np.abs(v2 - b.mesh.to_vector(pf.content[-2])).max() < (
        0.25 * ref.max()
    )
    small = circle(nt, 0.01, 1.0)
    assert whirl_start(b, OM, small[0], small[0] * sq, small[1] * sq / OM) is None
    half = circle(nt, 0.5, 0.5)
    assert whirl_start(b, OM, half[0], half[0] * sq, half[1] * sq / OM) is None
