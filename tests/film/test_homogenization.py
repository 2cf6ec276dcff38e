"""Deterministic textured bearing (many texture periods, fine grid) vs the homogenized one.

The deterministic reference is an independent sparse finite-volume solve of the plain
Reynolds equation (A11 = A22 = h^3, B1 = h) with the full local gap
h = h0 + r sin(k theta) (transverse) or h0 + r sin(2 pi k zeta) (longitudinal).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from texstab.film.bearing import FilmBearing
from texstab.film.flow_factors import Texture
from texstab.testing import record_validation

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0


def deterministic_force(ex: float, texture_fn, n_theta: int, n_zeta: int, p_a: float):
    """Full-film (p_a large) dimensionless force (F_x, F_y)/(P R L) on a fine grid."""
    N, M = n_theta, n_zeta
    dth, dz = 2 * np.pi / N, 1.0 / M
    beta = (R / L) ** 2
    th = dth * np.arange(N)
    z = -0.5 + dz * np.arange(M + 1)

    def h(t, zz):
        return 1 - ex * np.cos(t) + texture_fn(t, zz)

    zi = z[1:-1]
    T, Z = np.meshgrid(th, zi)  # (M-1, N)
    idx = np.arange(N * (M - 1)).reshape(M - 1, N)
    ht = h(T + 0.5 * dth, Z)  # theta faces j+1/2
    tt = ht**3 * dz / dth
    bt = 0.5 * ht * dz
    zf = 0.5 * (z[:-1] + z[1:])
    Tz, Zf = np.meshgrid(th, zf)  # (M, N)
    tz = beta * h(Tz, Zf) ** 3 * dth / dz
    diag = tt + np.roll(tt, 1, axis=1) + tz[:-1] + tz[1:]
    rows = [idx.ravel()]
    cols = [idx.ravel()]
    vals = [diag.ravel()]
    nxt = np.roll(idx, -1, axis=1)
    for a, b, v in (
        (idx, nxt, tt),
        (nxt, idx, tt),
        (idx[:-1], idx[1:], tz[1:-1]),
        (idx[1:], idx[:-1], tz[1:-1]),
    ):
        rows.append(a.ravel())
        cols.append(b.ravel())
        vals.append(-v.ravel())
    H = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))))
    f = np.roll(bt, 1, axis=1) - bt
    f[0] += p_a * tz[0]
    f[-1] += p_a * tz[-1]
    p = spsolve(H, f.ravel()).reshape(M - 1, N)
    assert p.min() > 0  # full film: no cavitation in the reference
    w = dth * dz
    return -w * np.array([(p * np.cos(T)).sum(), (p * np.sin(T)).sum()])


def homogenized_force(ex: float, texture: Texture, n_theta: int, n_zeta: int, p_a: float):
    P = 12 * MU * OM * (R / C) ** 2
    b = FilmBearing(R, L, C, MU, p_a * P, 0.0, texture=texture, n_theta=n_theta, n_zeta=n_zeta)
    s = b.solve([ex * C, 0, 0, 0], np.zeros(4), OM)
    assert s.active.all()
    return b.dimensionless_force(s.force, OM)[:2]


@pytest.mark.parametrize("kind", ["transverse", "longitudinal"])
def test_many_periods_converge_to_homogenized(kind: str) -> None:
    ex, r, p_a = 0.5, 0.3, 5.0
    ref = homogenized_force(ex, Texture(kind, r), 192, 48, p_a)
    errs = []
    for k in (8, 16, 32):
        if kind == "transverse":
            fn = lambda t, z, k=k: r * np.sin(k * t)  # noqa: E731
            n, m = 16 * k, 24
        else:
            fn = lambda t, z, k=k: r * np.sin(2 * np.pi * k * (z + 0.5))  # noqa: E731
            n, m = 96, 16 * k
        f = deterministic_force(ex, fn, n, m, p_a)
        errs.append(np.hypot(*(f - ref)) / np.hypot(*ref))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.02
    # texture effect is large compared with the homogenization error
    smooth = homogenized_force(ex, Texture(), 192, 48, p_a)
    assert np.hypot(*(smooth - ref)) / np.hypot(*ref) > 5 * errs[2]
    record_validation(float(errs[2]))
