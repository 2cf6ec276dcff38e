"""Mass-conserving JFO cavitation against an independent dense Elrod-type iteration."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.flow_factors import Texture, flow_factors
from texstab.film.jfo import reynolds_mass_defect, solve_jfo
from texstab.testing import record_validation

from .test_lcp import dense_fv_system

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0


def dense_void_transport(b: FilmBearing, q, sign: float) -> np.ndarray:
    """Loop assembly of D: Couette flux s/2 dzeta B1(face) theta_upstream, theta = 1 - r."""
    N, M = b.n_theta, b.n_zeta
    dth, dz = 2 * np.pi / N, 1.0 / M
    ex0, ey0 = q[0] / C, q[1] / C
    ex1, ey1 = q[2] * b.length / C, q[3] * b.length / C
    n = N * (M - 1)
    D = np.zeros((n, n))
    for k in range(1, M):
        z = -0.5 + k * dz
        for j in range(N):
            i = (k - 1) * N + j
            for face, out in ((j + 0.5, +1.0), (j - 0.5, -1.0)):  # east face out, west in
                t = face * dth
                h = 1 - (ex0 + z * ex1) * np.cos(t) - (ey0 + z * ey1) * np.sin(t)
                bf = 0.5 * sign * dz * flow_factors(np.array([h]), b.texture).b1[0]
                up = int(np.floor(face)) if sign > 0 else int(np.ceil(face))
                D[i, (k - 1) * N + up % N] += out * bf
    return D


def elrod_reference(H, D, f, sweeps=40000, tol=1e-12):
    """Switch-function Gauss-Seidel on H p - D r = f, p r = 0 (independent of the code)."""
    n = f.size
    p = np.maximum(np.linalg.solve(H, f), 0.0)
    r = np.zeros(n)
    for _ in range(sweeps):
        change = 0.0
        for i in range(n):
            rest = f[i] - H[i] @ p + H[i, i] * p[i] + D[i] @ r - D[i, i] * r[i]
            pi = rest / H[i, i]
            if pi >= 0:
                change = max(change, abs(pi - p[i]), r[i])
                p[i], r[i] = pi, 0.0
            else:
                ri = -rest / D[i, i]
                ri = max(ri, 0.0)
                change = max(change, p[i], abs(ri - r[i]))
                p[i], r[i] = 0.0, ri
        if change < tol:
            return p, r
    raise RuntimeError("reference iteration did not converge")


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("texture", [Texture(), Texture("transverse", 0.3)], ids=["smooth", "tr"])
def test_jfo_matches_dense_reference(sign: float, texture: Texture) -> None:
    b = FilmBearing(R, L, C, MU, 0.0, -1e5, texture=texture, n_theta=16, n_zeta=4)
    q = np.array([0.6 * C, 0.1 * C, 0.0, 0.0])
    sol = solve_jfo(b, q, sign * OM)
    assert sol.converged, sol.message
    H, f = dense_fv_system(b, q, np.zeros(4), sign * OM)
    D = dense_void_transport(b, q, sign)
    p_ref, r_ref = elrod_reference(H, D, f)
    p = sol.pressure[1:-1].ravel()
    r = 1 - sol.saturation.ravel()
    assert np.max(np.abs(p - p_ref)) < 1e-8 * p_ref.max()
    assert np.max(np.abs(r - r_ref)) < 1e-8
    record_validation(float(np.max(np.abs(p - p_ref)) / p_ref.max()))


def test_jfo_conserves_mass_reynolds_does_not() -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5)
    q = np.array([0.6 * C, 0.1 * C, 0.0, 0.0])
    sol = solve_jfo(b, q, OM)
    assert sol.converged
    defect = reynolds_mass_defect(b, q, OM)  # Swift-Stieber creates mass at reformation
    assert defect > 0.05  # units of the Couette flux scale (total Couette flux ~ 1/2)
    assert abs(sol.edge_outflow) < 1e-12 * defect
    assert 0.0 < sol.saturation.min() < 1.0 and sol.saturation.max() <= 1.0
    assert np.all(sol.saturation[sol.active] == 1.0)


def test_jfo_equals_reynolds_in_full_film() -> None:
    b = FilmBearing(R, L, C, MU, 50e5, -1e5)
    q = np.array([0.6 * C, 0.0, 0.0, 0.0])
    sol = solve_jfo(b, q, OM)
    assert sol.active.all()
    np.testing.assert_allclose(sol.force, b.force(q, np.zeros(4), OM), rtol=1e-10, atol=1e-12)
