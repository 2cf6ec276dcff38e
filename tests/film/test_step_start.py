"""Starting partitions of marched JFO steps (``texstab.film.step_start``).

References: the grid roll of ``numpy`` (band-order gathers), a cavitation zone turned
by a known number of cells (closed form), a zone of a smooth field turned by a
fraction of a cell (the field evaluated at the turned positions), and the periodic film
from a cold start (the start changes the number of solves, never the film).
"""

from __future__ import annotations

import numpy as np
import pytest

import texstab.film.periodic as periodic
from texstab.film import FilmBearing, periodic_film
from texstab.film.step_start import (
    SHIFTS,
    carried_start,
    journal_advance,
    theta_rolls,
    turned_partition,
)

from .test_periodic import ELLIPSE, OM, orbit


def _bearing(n_theta: int = 24, n_zeta: int = 6) -> FilmBearing:
    return FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, n_theta=n_theta, n_zeta=n_zeta)


def test_theta_rolls_are_the_grid_roll() -> None:
    """Every gather of :func:`theta_rolls` equals rolling the grid of the vector."""
    mesh = _bearing(24, 6).mesh
    v = np.random.default_rng(0).random(mesh.n_unknowns)
    rolls = theta_rolls(mesh)
    for j, s in enumerate(SHIFTS):
        assert np.array_equal(v[rolls[j]], mesh.to_vector(np.roll(mesh.to_grid(v), s, axis=1)))


def test_carried_start_turns_the_zone_by_its_shift() -> None:
    """A ruptured blob turning by 2 cells a step: the carried start of the next step
    is the blob turned once more (exact), chosen because the default guess (the
    zone not turned) was wrong at the previous step; with a right guess, ``None``."""
    mesh = _bearing(24, 6).mesh
    grid = np.ones((5, 24), dtype=bool)
    grid[1:4, 3:9] = False

    def turned(k: int) -> np.ndarray:
        return mesh.to_vector(np.roll(grid, 2 * k, axis=1))

    rolls = theta_rolls(mesh)
    start = carried_start(turned(0), turned(1), turned(0), rolls)
    assert start is not None and np.array_equal(start, turned(2))
    assert carried_start(turned(1), turned(1), turned(0), rolls) is None
    # a static zone: shift 0, the previous partition itself
    still = carried_start(np.ones_like(turned(0)), turned(0), turned(0), rolls)
    assert still is not None and np.array_equal(still, turned(0))


def test_periodic_film_from_a_far_film_is_the_cold_one(monkeypatch) -> None:
    """Started from the periodic film of an orbit 2.5 times as large (a much larger
    cavitation zone: its partitions are poor guesses, the carried starts take over),
    the periodic film equals the one from a full film to the periodicity tolerance."""
    b = _bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    far = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    Q, Qd = Q * 0.4, Qd * 0.4
    used = []

    def counted(*args):
        out = carried_start(*args)
        used.append(out is not None)
        return out

    monkeypatch.setattr(periodic, "carried_start", counted)
    warm = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, start=far, tol=1e-13)
    cold = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    assert any(used)
    assert np.array_equal(warm.active, cold.active)
    err = np.abs(warm.force - cold.force).max() / np.abs(cold.force).max()
    assert err < 1e-10


def test_nearby_predictor_changes_only_the_start() -> None:
    """A step of an orbit 2 % larger started from the partition of the same sample of
    this film, with and without that sample's factors as a predictor
    (``step(..., nearby=)``): the same partition and unknowns to round-off, in no more
    solves (one fewer where the predicted flips are the ones needed)."""
    from texstab.film.transient import SCHEMES, step

    b = _bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    pf = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False)
    sq = b.state_scale
    dtau = OM * T / 16
    fewer = 0
    for k in range(16):
        e, ed = 1.02 * Q[k] * sq, 1.02 * Qd[k] * sq / OM
        prev1, prev2 = pf.steps[k - 1].void, pf.steps[k - 2].void
        start = pf.steps[k].solved.active
        args = (b, OM, dtau, SCHEMES["bdf2"], e, ed, prev1, prev2, start)
        plain = step(*args)
        pred = step(*args, nearby=pf.steps[k].solved)
        assert np.array_equal(pred.solved.active, plain.solved.active)
        assert np.abs(pred.solved.p - plain.solved.p).max() <= 1e-12 * plain.solved.p.max()
        assert np.abs(pred.solved.r - plain.solved.r).max() <= 1e-12
        assert pred.solved.iterations <= plain.solved.iterations
        fewer += plain.solved.iterations - pred.solved.iterations
    assert fewer > 0


def test_turned_partition_follows_a_zone_by_fractions_of_a_cell() -> None:
    """A whole-cell angle turns the zone as the grid roll does (exact); a fractional one
    gives the zone of the smooth field ``cos(theta - a) + 0.3 z`` evaluated at the
    turned positions, but for nodes within the interpolation error of its zero line;
    and the journal's angle advance is the polar angle difference, wrapped."""
    mesh = _bearing(24, 6).mesh
    theta = mesh.theta[None, :]
    z = np.linspace(-0.5, 0.5, mesh.n_zeta - 1)[:, None]

    def field(a: float) -> np.ndarray:
        return mesh.to_vector(np.cos(theta - a) + 0.3 * z)

    f0 = field(0.0)
    whole = turned_partition(mesh, f0, 2 * mesh.d_theta)
    assert np.array_equal(whole, mesh.to_vector(np.roll(mesh.to_grid(f0 > 0), 2, axis=1)))
    a = 1.5 * mesh.d_theta
    turned = turned_partition(mesh, f0, a)
    exact = field(a)
    wrong = turned != (exact > 0)
    assert np.all(np.abs(exact[wrong]) < 0.5 * (1 - np.cos(mesh.d_theta)) + 1e-12)
    assert np.count_nonzero(turned != (field(mesh.d_theta) > 0)) > 0  # a roll is off
    e0 = np.array([0.3 * np.cos(3.0), 0.3 * np.sin(3.0), 0, 0])
    e1 = np.array([0.3 * np.cos(-3.0), 0.3 * np.sin(-3.0), 0, 0])
    assert journal_advance(e0, e1) == pytest.approx(2 * np.pi - 6.0)
