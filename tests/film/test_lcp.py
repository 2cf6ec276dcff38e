"""Active-set cavitation solver against an independent dense assembly + PSOR."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from texstab.film.bearing import FilmBearing
from texstab.film.errors import FilmConvergenceError
from texstab.film.flow_factors import Texture, flow_factors
from texstab.film.lcp import active_set_lcp, psor_lcp

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0


def dense_fv_system(b: FilmBearing, q, qdot, omega):
    """Independent loop-based assembly of the 5-point FV system (natural ordering k, j).

    ``omega < 0`` mirrors the Couette term; P and the time scale use ``|omega|``.
    """
    sgn = np.sign(omega)
    omega = abs(omega)
    N, M = b.n_theta, b.n_zeta
    dth, dz = 2 * np.pi / N, 1.0 / M
    beta = (b.radius / b.length) ** 2
    pa = (b.p_ambient - b.p_cavitation) / (12 * b.viscosity * omega * (b.radius / C) ** 2)
    ex0, ey0 = q[0] / C, q[1] / C
    ex1, ey1 = q[2] * b.length / C, q[3] * b.length / C
    dex0, dey0 = qdot[0] / C / omega, qdot[1] / C / omega
    dex1, dey1 = qdot[2] * b.length / C / omega, qdot[3] * b.length / C / omega

    def h(t, z):
        return 1 - (ex0 + z * ex1) * np.cos(t) - (ey0 + z * ey1) * np.sin(t)

    def ff(t, z):
        f = flow_factors(np.array([h(t, z)]), b.texture)
        return f.a11[0], f.a22[0], f.b1[0]

    n = N * (M - 1)
    H = np.zeros((n, n))
    f = np.zeros(n)

    def idx(k, j):
        return (k - 1) * N + (j % N)

    for k in range(1, M):
        z = -0.5 + k * dz
        for j in range(N):
            t = j * dth
            i = idx(k, j)
            for dj in (+1, -1):
                a11, _, b1 = ff(t + dj * 0.5 * dth, z)
                tr = a11 * dz / dth
                H[i, i] += tr
                H[i, idx(k, j + dj)] -= tr
                f[i] -= sgn * dj * 0.5 * b1 * dz  # -s (B_e - B_w) dz / 2
            for dk in (+1, -1):
                _, a22, _ = ff(t, z + dk * 0.5 * dz)
                tr = beta * a22 * dth / dz
                H[i, i] += tr
                if 1 <= k + dk <= M - 1:
                    H[i, idx(k + dk, j)] -= tr
                else:
                    f[i] += tr * pa
            hdot = -((dex0 + z * dex1) * np.cos(t) + (dey0 + z * dey1) * np.sin(t))
            f[i] -= hdot * dth * dz
    return H, f


@pytest.mark.parametrize(
    "texture", [Texture(), Texture("transverse", 0.3), Texture("longitudinal", 0.3)]
)
def test_active_set_matches_psor(texture: Texture) -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=texture, n_theta=16, n_zeta=6)
    q = np.array([5e-6, -2e-6, 3e-4, 1e-4])
    qd = np.array([2e-3, 1e-3, 0.5, -0.3])
    s = b.solve(q, qd, OM)
    assert s.converged
    H, f = dense_fv_system(b, q, qd, OM)
    # the matrix is a symmetric M-matrix
    off = H - np.diag(np.diag(H))
    assert np.allclose(H, H.T, rtol=1e-13, atol=0)
    assert np.all(off <= 0) and np.all(np.linalg.eigvalsh(H) > 0)
    p_ref = psor_lcp(H, f)
    p = s.pressure[1:-1].ravel()
    assert np.max(np.abs(p - p_ref)) < 1e-9 * np.max(p_ref)
    assert (~s.active).sum() > 0  # the case cavitates


def test_warm_start_converges_in_few_iterations() -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5)
    q = np.array([6e-6, 2e-6, 0.0, 0.0])
    cold = b.solve(q, np.zeros(4), OM)
    assert cold.converged and cold.iterations > 2
    rng = np.random.default_rng(0)
    for _ in range(5):
        dq = rng.normal(size=4) * np.array([1e-8, 1e-8, 1e-6, 1e-6])
        warm = b.solve(q + dq, np.zeros(4), OM, active=cold.active)
        assert warm.converged and warm.iterations <= 3
    same = b.solve(q, np.zeros(4), OM, active=cold.active)
    assert same.iterations == 1
    np.testing.assert_allclose(same.pressure, cold.pressure, rtol=0, atol=1e-13)


def test_non_convergence_is_reported() -> None:
    b = FilmBearing(R, L, C, MU, 0.0, 0.0, max_iter=1)
    s = b.solve([6e-6, 0, 0, 0], np.zeros(4), OM)
    assert not s.converged and "not converged" in s.message
    assert np.all(np.isfinite(s.pressure))
    with pytest.raises(FilmConvergenceError):
        b.force([6e-6, 0, 0, 0], np.zeros(4), OM)


def test_generic_active_set_on_random_m_matrices_in_lock_step() -> None:
    """Three random M-matrix LCPs solved together vs PSOR one by one; the samples need
    different numbers of solves, so the lock step drops the converged ones."""
    rng = np.random.default_rng(3)
    n = 40
    problems = []
    for _ in range(3):
        off = -rng.random((n, n)) * (rng.random((n, n)) < 0.2)
        off = 0.5 * (off + off.T)
        np.fill_diagonal(off, 0)
        H = off + np.diag(-off.sum(axis=1) + rng.random(n) + 0.1)
        problems.append((H, rng.normal(size=n)))

    def solve(rows, act):
        return np.stack(
            [_solve_restricted(*problems[r], a) for r, a in zip(rows, act, strict=True)]
        )

    def slack(rows, p):
        return np.stack(
            [problems[r][0] @ pr - problems[r][1] for r, pr in zip(rows, p, strict=True)]
        )

    start = np.ones((3, n), bool)
    start[2] = psor_lcp(*problems[2]) > 0  # the exact set: one solve
    res = active_set_lcp(solve, slack, np.stack([np.diag(H) for H, _ in problems]), start)
    assert res.converged.all() and res.iterations[2] == 1 and res.iterations.max() > 1
    for r, (H, f) in enumerate(problems):
        np.testing.assert_allclose(res.p[r], psor_lcp(H, f), atol=1e-10)
    capped = active_set_lcp(solve, slack, res.p * 0 + 1, np.ones((3, n), bool), max_iter=1)
    assert not capped.converged[:2].all() and np.all(capped.violation[~capped.converged] > 0)


def _solve_restricted(H, f, a):
    p = np.zeros(len(f))
    p[a] = np.linalg.solve(H[np.ix_(a, a)], f[a])
    return p


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["smooth", "transverse", "longitudinal"]),
    ecc=st.floats(0.0, 0.97),
    ang=st.floats(0.0, 2 * np.pi),
    tilt=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    vel=st.tuples(*[st.floats(-0.3, 0.3)] * 4),
)
def test_random_states_converge_to_complementary_solutions(kind, ecc, ang, tilt, vel) -> None:
    tex = Texture(kind, 0.0 if kind == "smooth" else 0.4)
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=tex)
    emax = 1 - tex.contact_gap
    e0 = ecc * emax * 0.98
    t = np.array(tilt) * (emax - e0) * 0.98
    q = np.array([e0 * C * np.cos(ang), e0 * C * np.sin(ang), t[0] * C / L, t[1] * C / L])
    qd = np.array(vel) * OM * np.array([C, C, C / L, C / L])
    s = b.solve(q, qd, OM)
    assert s.converged, s.message
    assert np.isfinite(s.pressure).all() and s.pressure.min() >= 0.0
    assert s.iterations <= 15


@pytest.mark.parametrize("texture", [Texture(), Texture("transverse", 0.3)], ids=lambda t: t.kind)
def test_operator_equals_dense_loop_assembly(texture) -> None:
    """The one film operator (:mod:`texstab.film.reynolds`, band order) against the
    independent loop assembly: diagonal, right-hand side and the whole of ``H p - f``."""
    from texstab.film.reynolds import face_flux, node_balance, residual

    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=texture, n_theta=16, n_zeta=6)
    e = np.array([0.3, -0.2, 0.1, 0.05])
    ed = np.array([0.02, 0.01, -0.03, 0.0])
    face = b.coefficients(e[None], ed[None], -OM, True)
    m = b.mesh
    H, f = dense_fv_system(
        b, e * np.array([C, C, C / L, C / L]), ed * OM * np.array([C, C, C / L, C / L]), -OM
    )
    np.testing.assert_allclose(m.to_grid(face.diag[0]).ravel(), np.diag(H), rtol=1e-12)
    np.testing.assert_allclose(m.to_grid(face.rhs[0]).ravel(), f, rtol=1e-12, atol=1e-15)
    p = np.random.default_rng(1).random(m.n_unknowns)
    ref = H @ m.to_grid(p).ravel() - f
    w = residual(b.operator, face, p[None])[0]
    np.testing.assert_allclose(m.to_grid(w).ravel(), ref, rtol=0, atol=1e-12 * np.abs(f).max())
    # the same balance from the face fluxes plus the squeeze storage
    bal = node_balance(b.operator, face_flux(b.operator, face, p[None]))[0]
    bal += ed @ b.operator.rate
    np.testing.assert_allclose(m.to_grid(bal).ravel(), ref, rtol=0, atol=1e-12 * np.abs(f).max())
