"""Mesh convergence of load and attitude (observed order by Richardson)."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0


def load_attitude(n_theta: int, n_zeta: int, p_amb: float, eps: float = 0.6):
    b = FilmBearing(R, L, C, MU, p_amb, -1e5, n_theta=n_theta, n_zeta=n_zeta)
    f = b.force(np.array([eps * C, 0, 0, 0]), np.zeros(4), OM)
    return np.hypot(f[0], f[1]), np.degrees(np.arctan2(f[1], f[0]))


def observed_order(values: list[float]) -> float:
    e1 = abs(values[0] - values[1])
    e2 = abs(values[1] - values[2])
    return float(np.log2(e1 / e2))


def test_full_film_second_order() -> None:
    """No cavitation (edges at 50 bar): smooth solution, order 2."""
    grids = [(24, 6), (48, 12), (96, 24)]
    res = [load_attitude(n, m, 50e5) for n, m in grids]
    order = observed_order([r[0] for r in res])
    assert 1.8 < order < 2.2


def test_cavitating_film_converges() -> None:
    """Reynolds cavitation (edges 1 bar above p_cav): free boundary, order > 1.4."""
    grids = [(24, 6), (48, 12), (96, 24)]
    res = [load_attitude(n, m, 0.0) for n, m in grids]
    w = [r[0] for r in res]
    assert observed_order(w) > 1.4
    # 48 x 12 within 1.5 % of 96 x 24 in load, 1 deg in attitude
    assert abs(w[1] / w[-1] - 1) < 0.015
    assert abs(res[1][1] - res[-1][1]) < 1.0


@pytest.mark.slow
def test_cavitating_film_converges_fine() -> None:
    """Four grids up to 192 x 48: observed order on the three finest > 1.4."""
    grids = [(24, 6), (48, 12), (96, 24), (192, 48)]
    res = [load_attitude(n, m, 0.0) for n, m in grids]
    w = [r[0] for r in res]
    assert observed_order(w[1:]) > 1.4
    assert abs(w[1] / w[-1] - 1) < 0.01
    assert abs(res[1][1] - res[-1][1]) < 1.0
