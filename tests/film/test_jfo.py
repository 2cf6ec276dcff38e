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


def _numpy_active_set(op, coef, rhs, storage, active, max_iter):
    """The active-set loop in numpy (numpy band assembly ``mixed_band``, scipy's LAPACK
    wrappers): what the compiled loop of ``texstab.film.jfo_kernels`` must reproduce."""
    from scipy.linalg import get_lapack_funcs

    from texstab.film.reynolds import mixed_band

    gbtrf, gbtrs = get_lapack_funcs(("gbtrf", "gbtrs"), dtype=np.float64)
    act = np.array(active, dtype=bool)
    for it in range(1, max_iter + 1):
        lu, piv, info = gbtrf(mixed_band(op, coef, act, storage), op.kd, op.kd)
        assert info == 0
        x, info = gbtrs(lu, op.kd, op.kd, rhs, piv)
        p, r = np.where(act, x, 0.0), np.where(act, 0.0, x)
        tol = 1e-10 * max(float(np.max(np.abs(p), initial=0.0)), 1e-300)
        leave, join = act & (p < -tol), ~act & (r < -1e-10)
        if not (leave.any() or join.any()):
            return x, act, lu, piv, it
        act = (act & ~leave) | join
    raise AssertionError("reference loop did not converge")


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_compiled_active_set_equals_the_numpy_loop(sign: float) -> None:
    """The compiled active-set loop (``solve_mixed``) against the numpy loop, from the
    Swift-Stieber set of a cavitating state with an implicit void storage (a time step):
    same partition, iterations, unknowns and factors (the tangents' solves)."""
    from texstab.film.jfo import mixed_solve_again, solve_mixed

    b = FilmBearing(R, L, C, MU, 0.0, -1e5, n_theta=48, n_zeta=12)
    op, om = b.operator, sign * OM
    q = np.array([0.5 * C, 0.2 * C, 0.1 * C / L, 0.0])
    e = b.eccentricity_state(q)
    coef = b.coefficients(e[None], np.array([[0.02, -0.01, 0.0, 0.0]]), om, derivatives=False)
    start = b.mesh.to_vector(b.solve(q, np.zeros(4), om).active)
    storage = 0.02 * np.linspace(1.0, 2.0, op.n)
    rhs = coef.rhs[0] - storage * 0.3  # the history of a time step
    x, act, lu, piv, it = _numpy_active_set(op, coef, rhs, storage, start, 100)
    sol = solve_mixed(op, coef, rhs, storage, start, 100)
    assert sol.converged and it > 1 and sol.iterations == it
    assert np.array_equal(sol.active, act) and (~act).sum() > 20
    assert np.abs(sol.p - np.maximum(np.where(act, x, 0.0), 0.0)).max() <= 1e-14 * x.max()
    assert np.abs(sol.r - np.clip(np.where(act, 0.0, x), 0.0, None)).max() <= 1e-14
    rhs2 = np.random.default_rng(0).standard_normal((op.n, 3))
    for trans in (False, True):
        ref = mixed_solve_again(op, sol._replace(lu=lu, piv=piv), rhs2, trans)
        got = mixed_solve_again(op, sol, rhs2, trans)
        assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()
    short = solve_mixed(op, coef, rhs, storage, start, 1)
    assert not short.converged and "not converged after 1 solves" in short.message


def test_reused_factors_give_the_same_solve() -> None:
    """``solve_mixed(..., factored=True)`` with the factors of the starting partition's
    matrix (those of an earlier solve of the same state) against the same solve from
    scratch: bit-equal unknowns, partition and factors, one factorisation fewer."""
    from texstab.film.jfo import solve_mixed

    b = FilmBearing(R, L, C, MU, 0.0, -1e5, n_theta=48, n_zeta=12)
    op = b.operator
    q = np.array([0.5 * C, 0.2 * C, 0.1 * C / L, 0.0])
    e = b.eccentricity_state(q)
    coef = b.coefficients(e[None], np.array([[0.02, -0.01, 0.0, 0.0]]), OM, derivatives=False)
    start = b.mesh.to_vector(b.solve(q, np.zeros(4), OM).active)
    storage = 0.02 * np.linspace(1.0, 2.0, op.n)
    rhs = coef.rhs[0] - storage * 0.3
    ref = solve_mixed(op, coef, rhs, storage, start, 100)
    assert ref.iterations > 1
    # the factors of ``start``'s matrix: one solve from it
    buf = (np.empty((op.n, 3 * op.kd + 1)), np.empty(op.n, dtype=np.int32))
    solve_mixed(op, coef, rhs, storage, start, 1, buf)
    # reused: the same iterations, bit-equal results ...
    again = solve_mixed(op, coef, rhs, storage, start, 100, buf, factored=True)
    assert again.iterations == ref.iterations
    for a, b_ in ((again.p, ref.p), (again.r, ref.r), (again.lu, ref.lu), (again.piv, ref.piv)):
        assert np.array_equal(a, b_)
    # ... and the final factors reused: converged in one solve, no factorisation
    final = solve_mixed(op, coef, rhs, storage, ref.active, 100, (ref.lu.T.copy(), ref.piv + 1),
                        factored=True)  # fmt: skip
    assert final.iterations == 1 and np.array_equal(final.p, ref.p)
    assert np.array_equal(final.r, ref.r)
