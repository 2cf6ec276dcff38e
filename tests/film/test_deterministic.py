"""Deterministic textures (texstab/film/deterministic.py): the texture drawn on the film grid.

Independent references: a loop assembly of the five-point system with the local gap
written out by hand (not through ``DeterministicTexture.gap``) solved by projected SOR;
the whole-array numpy operator (``reference_*``) for the compiled kernels; central
finite differences for the Jacobians; the homogenized film (closed-form flow factors,
the limit of infinitely many periods) for the convergence in the number of periods; and
exact symmetries of the discrete problem.
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film import FilmBearing, Texture
from texstab.film.deterministic import DeterministicTexture
from texstab.film.errors import FilmContactError
from texstab.film.lcp import psor_lcp
from texstab.film.reynolds import coefficients, reference_coefficients
from texstab.film.reynolds_lcp import (
    jacobians,
    reference_jacobians,
    reference_solve_states,
    solve_states,
)
from texstab.testing import record_validation

R, L, C, MU, OM = 2.5e-3, 5e-3, 10e-6, 0.002, 2500.0
DP = 1e5  # the reference rotor's edges: 1 bar above cavitation (p_a = 0.027 at 2500 rad/s)


def resolved(shape: str, r: float, periods, **params) -> Texture:
    return Texture.deterministic(DeterministicTexture(shape, r, periods, tuple(params.items())))


def bearing(texture: Texture, n_theta: int, n_zeta: int, dp: float = DP, **kw) -> FilmBearing:
    return FilmBearing(
        kw.pop("radius", R), kw.pop("length", L), C, MU, p_ambient=dp, texture=texture,
        n_theta=n_theta, n_zeta=n_zeta, **kw,
    )  # fmt: skip


# the local texture written out independently of DeterministicTexture.gap
HAND = {
    "transverse": lambda t, z: 0.3 * np.sin(4 * t),
    "longitudinal": lambda t, z: 0.3 * np.sin(2 * np.pi * 2 * (z + 0.5)),
    "dimples": lambda t, z: 0.4
    * (
        (((4 * t / (2 * np.pi)) % 1 - 0.5) ** 2 + ((2 * (z + 0.5)) % 1 - 0.5) ** 2 < 0.3**2)
        - np.pi * 0.09
    ),
}
#: (texture, grid, bearing length): dimples on a square cell, 2 pi R / 4 = L / 2
CASES = {
    "transverse": (resolved("sinusoid_transverse", 0.3, (4, 1)), (16, 6), L),
    "longitudinal": (resolved("sinusoid_longitudinal", 0.3, (1, 2)), (12, 8), L),
    "dimples": (resolved("dimples", 0.4, (4, 2), radius=0.3), (16, 8), np.pi * R),
}


def dense_system(b: FilmBearing, gap, q, qdot):
    """Loop assembly (natural ordering) of the smooth-film five-point system with the local
    gap ``h0 + gap(theta, zeta)`` at the face midpoints; squeeze of the plain film."""
    N, M = b.n_theta, b.n_zeta
    dth, dz = 2 * np.pi / N, 1.0 / M
    beta = (b.radius / b.length) ** 2
    pa = b.edge_pressure(OM)
    e = q * b.state_scale
    ed = qdot * b.state_scale / OM

    def h(t, z):
        return 1 - (e[0] + z * e[2]) * np.cos(t) - (e[1] + z * e[3]) * np.sin(t) + gap(t, z)

    n = N * (M - 1)
    H, f = np.zeros((n, n)), np.zeros(n)
    for k in range(1, M):
        z = -0.5 + k * dz
        for j in range(N):
            t, i = j * dth, (k - 1) * N + j
            for dj in (1, -1):
                hf = h(t + dj * 0.5 * dth, z)
                H[i, i] += hf**3 * dz / dth
                H[i, (k - 1) * N + (j + dj) % N] -= hf**3 * dz / dth
                f[i] -= dj * 0.5 * hf * dz
            for dk in (1, -1):
                tr = beta * h(t, z + dk * 0.5 * dz) ** 3 * dth / dz
                H[i, i] += tr
                if 1 <= k + dk <= M - 1:
                    H[i, (k + dk - 1) * N + j] -= tr
                else:
                    f[i] += tr * pa
            f[i] += ((ed[0] + z * ed[2]) * np.cos(t) + (ed[1] + z * ed[3]) * np.sin(t)) * dth * dz
    return H, f


@pytest.mark.parametrize("case", sorted(CASES))
def test_cavitating_film_matches_dense_psor(case: str) -> None:
    texture, (n_theta, n_zeta), length = CASES[case]
    b = bearing(texture, n_theta, n_zeta, length=length)
    q = np.array([4e-6, -1.5e-6, 1e-4, 0.5e-4])
    qd = np.array([1e-3, -1e-3, 0.1, -0.1])
    s = b.solve(q, qd, OM)
    assert s.converged and (~s.active).sum() > 0  # the case cavitates
    # 12 x 8 is long in zeta: unknowns theta-fastest, half bandwidth n_theta (mesh.py)
    assert b.mesh.kd == (12 if case == "longitudinal" else 2 * (n_zeta - 1))
    H, f = dense_system(b, HAND[case], q, qd)
    assert np.allclose(H, H.T, rtol=1e-13, atol=0) and np.all(np.linalg.eigvalsh(H) > 0)
    p_ref = psor_lcp(H, f)
    err = np.max(np.abs(s.pressure[1:-1].ravel() - p_ref)) / np.max(p_ref)
    assert err < 1e-9
    record_validation(err)


def test_kernels_equal_the_reference_path_with_a_resolved_gap() -> None:
    texture, (n_theta, n_zeta), _ = CASES["transverse"]
    b = bearing(texture, n_theta, n_zeta)
    op = b.operator
    rng = np.random.default_rng(3)
    e = np.column_stack([rng.uniform(-0.4, 0.4, (5, 2)), rng.uniform(-0.2, 0.2, (5, 2))])
    ed = rng.normal(0.0, 0.3, (5, 4))
    a = coefficients(op, texture, e, ed, 1.0, 0.03, True)
    r = reference_coefficients(op, texture, e, ed, 1.0, 0.03, True)
    for x, y in zip(a, r, strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-13 * np.abs(y).max())
    act = np.ones((5, op.n), dtype=bool)
    sa = solve_states(op, a, act.copy(), 1e-10, 50)
    sr = reference_solve_states(op, r, act.copy(), 1e-10, 50)
    assert (~sr.active).any() and np.array_equal(sa.active, sr.active)
    np.testing.assert_allclose(sa.p, sr.p, rtol=0, atol=1e-12 * sr.p.max())
    for x, y in zip(jacobians(op, sa), reference_jacobians(op, sr), strict=True):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-11 * np.abs(y).max())
    # the texture enters: the smooth bearing's coefficients differ
    smooth = reference_coefficients(bearing(Texture(), 16, 6).operator, Texture(), e, ed, 1.0,
                                    0.03, False)  # fmt: skip
    assert np.abs(smooth.t - r.t).max() > 0.1 * np.abs(r.t).max()


def test_jacobians_match_finite_differences() -> None:
    texture, (n_theta, n_zeta), _ = CASES["longitudinal"]
    b = bearing(texture, n_theta, n_zeta)
    q = np.array([2.5e-6, -1.5e-6, 3e-4, 1e-4])
    qd = np.array([2e-3, 1e-3, 0.5, -0.3])
    _, jq, jd, act = b.force_and_jacobian(q, qd, OM)
    for x, jac, step in ((q, jq, np.array([1e-9, 1e-9, 1e-7, 1e-7])), (qd, jd, None)):
        h = step if step is not None else np.array([1e-6, 1e-6, 1e-4, 1e-4])
        for c in range(4):
            dx = np.zeros(4)
            dx[c] = h[c]
            args = [(q + dx, qd), (q - dx, qd)] if x is q else [(q, qd + dx), (q, qd - dx)]
            sp, sm = (b.solve(a, v, OM, active=act) for a, v in args)
            assert np.array_equal(sp.active, act) and np.array_equal(sm.active, act)
            fd = (sp.force - sm.force) / (2 * h[c])
            scale = np.abs(jac).max(axis=1) + 1e-300
            assert np.all(np.abs(fd - jac[:, c]) <= 1e-6 * scale)


def test_rotating_the_journal_by_one_period_rotates_the_force() -> None:
    """A transverse texture of k periods on k c cells is invariant under a rotation by one
    period: the journal state rotated by 2 pi / k gives the rotated force, exactly; a texture
    shifted by one whole period is the same texture."""
    k = 4
    tex = resolved("sinusoid_transverse", 0.5, (k, 1))
    b = bearing(tex, 8 * k, 6)
    q = np.array([2.5e-6, -1e-6, 2e-4, -1e-4])
    qd = np.array([1e-3, 2e-3, 0.3, 0.2])
    a = 2 * np.pi / k
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    rq = np.block([[rot, np.zeros((2, 2))], [np.zeros((2, 2)), rot]])
    F0 = b.force(q, qd, OM)
    F1 = b.force(rq @ q, rq @ qd, OM)
    np.testing.assert_allclose(F1, rq @ F0, rtol=0, atol=1e-12 * np.abs(F0).max())
    # not trivially: a rotation by half a period changes the force
    half = np.array([[np.cos(a / 2), -np.sin(a / 2)], [np.sin(a / 2), np.cos(a / 2)]])
    rh = np.block([[half, np.zeros((2, 2))], [np.zeros((2, 2)), half]])
    assert np.abs(b.force(rh @ q, rh @ qd, OM) - rh @ F0).max() > 1e-3 * np.abs(F0).max()
    shifted = Texture.deterministic(
        DeterministicTexture("sinusoid_transverse", 0.5, (k, 1), phase=(1.0, 0.0))
    )
    F2 = bearing(shifted, 8 * k, 6).force(q, qd, OM)
    np.testing.assert_allclose(F2, F0, rtol=0, atol=1e-12 * np.abs(F0).max())


def test_mean_gap_is_the_plain_film() -> None:
    """The homogenized definition: h0 is the mean gap. The sampled sinusoid has zero mean
    on every row of faces and nodes (c equally spaced points per period)."""
    for shape, per, grid in (
        ("sinusoid_transverse", (8, 1), (64, 6)),
        ("sinusoid_longitudinal", (1, 4), (12, 32)),
    ):
        b = bearing(resolved(shape, 0.5, per), *grid)
        op, m = b.operator, b.mesh
        tf = op.gap_face[: op.n_tf].reshape(m.n_zeta - 1, m.n_theta)
        zf = op.gap_face[op.n_tf :].reshape(m.n_zeta, m.n_theta)
        node = m.to_grid(op.gap_node)
        axis = 1 if shape == "sinusoid_transverse" else 0
        for g in (tf, zf, node):
            assert np.abs(g).max() > 0.3
            if axis == 0 and g.shape[0] % per[1]:
                continue  # the interior rows of a longitudinal texture: not whole periods
            assert np.abs(g.mean(axis=axis)).max() < 1e-15
        # the plain film plus the texture: the node film of the operator
        e = np.array([[0.2, -0.1, 0.05, 0.0]])
        from texstab.film.reynolds import node_film

        plain = 1 - (e[0, 0] + m.zeta[1:-1, None] * e[0, 2]) * m.cos_node - (
            e[0, 1] + m.zeta[1:-1, None] * e[0, 3]
        ) * m.sin_node
        np.testing.assert_allclose(m.to_grid(node_film(op, e)[0]), plain + node, atol=1e-15)


def test_refusals() -> None:
    tex = resolved("sinusoid_transverse", 0.3, (8, 1))
    with pytest.raises(ValueError, match="n_theta: 60 cells do not resolve 8"):
        bearing(tex, 60, 6)
    with pytest.raises(ValueError, match="at least 4 cells per period"):
        bearing(tex, 24, 6)
    with pytest.raises(ValueError, match="n_zeta"):
        bearing(resolved("sinusoid_longitudinal", 0.3, (1, 8)), 48, 12)
    with pytest.raises(ValueError, match="does not vary along the axis"):
        DeterministicTexture("sinusoid_transverse", 0.3, (8, 2))
    with pytest.raises(ValueError, match="two integers"):
        DeterministicTexture("sinusoid_transverse", 0.3, (8.5, 1))
    with pytest.raises(ValueError, match="axial_periods"):
        bearing(resolved("dimples", 0.3, (16, 16)), 64, 64)  # 2 pi R/16 vs L/16: not square
    with pytest.raises(ValueError, match="cannot be resolved"):
        DeterministicTexture("chevrons", 0.3, (8, 1))
    with pytest.raises(ValueError, match="only with, kind='deterministic'"):
        Texture("deterministic", 0.3)
    b = bearing(tex, 64, 6)
    with pytest.raises(FilmContactError):  # h0_min = 0.3 = the texture's contact gap
        b.force(np.array([0.71 * C, 0, 0, 0]), np.zeros(4), OM)
    b.force(np.array([0.69 * C, 0, 0, 0]), np.zeros(4), OM)
    grooves = DeterministicTexture("grooves", 0.4, (1, 8), (("direction", 2), ("width", 0.25)))
    assert grooves.varies == (False, True) and grooves.contact_gap == pytest.approx(0.1)


def relative_errors(kind: str, r: float, ecc: float, edot, dp: float, ks, c: int) -> list[float]:
    """|F_det - F_hom| / |F_hom| at ``ks`` periods (``c`` cells per period; the homogenized
    film on the same grid)."""
    shape = {"transverse": "sinusoid_transverse", "longitudinal": "sinusoid_longitudinal"}[kind]
    errs = []
    for k in ks:
        per, grid = ((k, 1), (c * k, 12)) if kind == "transverse" else ((1, k), (24, c * k))
        q, qd = np.array([ecc * C, 0, 0, 0]), np.array([*edot, 0, 0]) * C * OM
        fh = bearing(Texture(kind, r), *grid, dp=dp, max_iter=500).force(q, qd, OM)[:2]
        fd = bearing(resolved(shape, r, per), *grid, dp=dp, max_iter=500).force(q, qd, OM)[:2]
        errs.append(float(np.hypot(*(fd - fh)) / np.hypot(*fh)))
    return errs


@pytest.mark.parametrize("kind", ["transverse", "longitudinal"])
def test_full_film_converges_to_homogenized(kind: str) -> None:
    """Full film (edges 50 bar above cavitation), e = 0.5, hr = 0.3, squeeze and whirl, 16
    cells per period (at 8 the micro-discretisation error, 0.2 %, hides the homogenization
    error beyond 32 periods): the homogenized force is the limit, at second order."""
    errs = relative_errors(kind, 0.3, 0.5, (0.1, -0.1), 50e5, (8, 16, 32), 16)
    order = np.log2(errs[1] / errs[2])
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 5e-3 and order > 1.8
    record_validation(errs[2])


def test_cavitating_film_converges_at_first_order() -> None:
    """The reference rotor's edge pressure (1 bar above cavitation), transverse hr = 0.3,
    e = 0.5 with squeeze and whirl (18 % of the homogenized film cavitated): the
    homogenized force is still the limit, but at first order in the number of periods."""
    errs = relative_errors("transverse", 0.3, 0.5, (0.1, -0.1), DP, (32, 64, 128), 8)
    orders = np.log2(np.array(errs[:-1]) / errs[1:])
    assert errs[0] > errs[1] > errs[2]
    assert np.all((orders > 0.8) & (orders < 1.3))
    assert errs[2] < 0.03
    record_validation(errs[2])


def test_mass_conserving_film_balances_with_a_resolved_texture() -> None:
    """JFO film along a cavitating, tilted orbit with a transverse texture of 3 periods:
    the liquid content of the local gap is conserved (what enters through the edges over
    a period leaves again, to round-off), and the periodic film in a full film is the
    Reynolds film (identical discrete equations)."""
    from texstab.film.periodic import periodic_film

    tex = resolved("sinusoid_transverse", 0.2, (3, 1))
    b = FilmBearing(R, L, C, MU, 0.0, -1e5, texture=tex, n_theta=24, n_zeta=6)
    nt, T = 16, 2 * np.pi / OM
    t = np.arange(nt) * T / nt
    amp = np.array([0.5, 0.3, 0.1, 0.05]) / b.state_scale
    arg = OM * t[:, None] + np.array([0.0, 1.7, 0.3, 2.0])
    Q = np.array([0.1, -0.1, 0, 0]) / b.state_scale + amp * np.cos(arg)
    Qd = -amp * OM * np.sin(arg)
    jfo = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-14)
    assert (~jfo.active).any()
    throughput = np.abs(jfo.edge_outflow).sum()
    residual = abs(jfo.edge_outflow.sum()) / throughput
    assert residual < 1e-12
    full = FilmBearing(R, L, C, MU, 1e8, 0.0, texture=tex, n_theta=24, n_zeta=6)
    a = periodic_film(full, OM, T, Q, Qd, "jfo", derivatives=False)
    r = periodic_film(full, OM, T, Q, Qd, "reynolds", derivatives=False)
    assert a.active.all()
    np.testing.assert_allclose(a.force, r.force, rtol=0, atol=1e-12 * np.abs(r.force).max())


def test_cavitating_longitudinal_film_converges_at_second_order() -> None:
    """The same state with a longitudinal texture (ridges along the sliding direction: no
    Couette micro-pressure), 32 cells per period (at 8 the micro-discretisation, 0.3 %,
    hides it): the cavitating film keeps second order."""
    errs = relative_errors("longitudinal", 0.3, 0.5, (0.1, -0.1), DP, (8, 16, 32), 32)
    orders = np.log2(np.array(errs[:-1]) / errs[1:])
    assert np.all(orders > 1.8)
    assert errs[2] < 4e-3
    record_validation(errs[2])
