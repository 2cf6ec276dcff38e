"""Periodic film along a prescribed journal motion (``texstab.film.periodic_film``).

References: the Reynolds film (full film), the steady JFO film in the whirling frame
(circular whirl), the discrete mass balance, central finite differences of the
periodic forces, the public one-step function marching one more period, and for the
compressed step maps of the periodic period the step tangent on full vectors.
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film import FilmBearing, jfo_step, periodic_film, solve_jfo
from texstab.film.step_map import march_maps
from texstab.film.transient import tangent
from texstab.testing import record_validation

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0
SCALE = np.array([C, C, C / L, C / L])


def bearing(n_theta=24, n_zeta=6, p_amb=0.0) -> FilmBearing:
    return FilmBearing(R, L, C, MU, p_amb, -1e5, n_theta=n_theta, n_zeta=n_zeta)


def plain_film(b: FilmBearing, q) -> np.ndarray:
    """h0 at the interior nodes (n_zeta-1, n_theta) of journal state ``q``."""
    z = b.mesh.zeta[1:-1, None]
    ex, ey = q[0] / C + z * q[2] * L / C, q[1] / C + z * q[3] * L / C
    return 1 - ex * np.cos(b.mesh.theta) - ey * np.sin(b.mesh.theta)


def orbit(nt, amp, phase, offset=(0.0, 0.0, 0.0, 0.0), w=OM):
    """Samples of ``q = offset + amp cos(w t + phase)`` (dimensionless amplitudes in units
    of C and C/L) over one period ``2 pi / w``."""
    t = np.arange(nt) * (2 * np.pi / w) / nt
    a = np.asarray(amp) * SCALE
    arg = w * t[:, None] + np.asarray(phase)
    return np.asarray(offset) * SCALE + a * np.cos(arg), -a * w * np.sin(arg), 2 * np.pi / w


ELLIPSE = dict(amp=[0.5, 0.3, 0.1, 0.05], phase=[0.0, 1.7, 0.3, 2.0], offset=[0.1, -0.1, 0, 0])


def circular(nt, eps, nu):
    w = nu * OM
    Q, Qd, T = orbit(nt, [eps, eps, 0, 0], [0.0, -np.pi / 2, 0, 0], w=w)
    return Q, Qd, T, w * np.arange(nt) * T / nt


def test_full_film_periodic_equals_reynolds() -> None:
    """A small orbit that never cavitates (edges 1 bar above cavitation): the JFO
    periodic forces and dense Jacobians are the Reynolds ones (block-diagonal)."""
    b = bearing(24, 6)
    Q, Qd, T = orbit(12, [0.05, 0.04, 0.02, 0.0], [0.0, 1.0, 0.5, 0.0])
    jfo = periodic_film(b, OM, T, Q, Qd, "jfo")
    rey = periodic_film(b, OM, T, Q, Qd, "reynolds")
    assert rey.active.all() and jfo.active.all() and np.all(jfo.fill_fraction == 1.0)
    scale_f = np.abs(rey.force).max()
    err = max(
        np.abs(jfo.force - rey.force).max() / scale_f,
        np.abs(jfo.dF_dq - rey.dF_dq).max() / np.abs(rey.dF_dq).max(),
        np.abs(jfo.dF_dqdot - rey.dF_dqdot).max() / np.abs(rey.dF_dqdot).max(),
    )
    assert err < 1e-12
    assert jfo.memory == 0.0 and jfo.cavitated_fraction.max() == 0.0
    record_validation(err)


def test_periodic_jacobian_matches_finite_differences() -> None:
    """The dense-in-time Jacobian of the periodic JFO forces (tangent through the periodic
    problem) against central differences of periodic solutions, along random directions
    of all sample states (and single columns), and the derivative w.r.t. the period; the
    film has memory: off-diagonal blocks are a sizeable part."""
    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    pf = periodic_film(b, OM, T, Q, Qd, "jfo")
    assert 0.3 < pf.cavitated_fraction.mean() < 0.7
    idx = np.arange(16)
    off = pf.dF_dq.copy()
    off[idx, :, idx, :] = 0
    assert np.abs(off).max() > 0.05 * np.abs(pf.dF_dq[idx, :, idx, :]).max()
    rng = np.random.default_rng(0)
    worst = 0.0
    for trial in range(4):
        dq = rng.normal(size=(16, 4)) * SCALE * 1e-7
        dqd = rng.normal(size=(16, 4)) * SCALE * 1e-7 * OM
        if trial == 0:
            dqd[:] = 0.0
        elif trial == 1:
            dq[:] = 0.0
        elif trial == 2:  # one column: the x position of sample 5
            dq[:], dqd[:] = 0.0, 0.0
            dq[5, 0] = 1e-7 * C
        plus = periodic_film(b, OM, T, Q + dq, Qd + dqd, "jfo", derivatives=False, tol=1e-13)
        minus = periodic_film(b, OM, T, Q - dq, Qd - dqd, "jfo", derivatives=False, tol=1e-13)
        assert np.array_equal(plus.active, pf.active) and np.array_equal(minus.active, pf.active)
        fd = (plus.force - minus.force) / 2
        exact = np.einsum("kijl,jl->ki", pf.dF_dq, dq) + np.einsum("kijl,jl->ki", pf.dF_dqdot, dqd)
        worst = max(worst, np.abs(fd - exact).max() / np.abs(exact).max())
    # the period at fixed samples (the time step of the film's memory)
    dt = 1e-7 * T
    plus = periodic_film(b, OM, T + dt, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    minus = periodic_film(b, OM, T - dt, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    assert np.array_equal(plus.active, pf.active) and np.array_equal(minus.active, pf.active)
    fd = (plus.force - minus.force) / (2 * dt)
    worst = max(worst, np.abs(fd - pf.dF_dperiod).max() / np.abs(pf.dF_dperiod).max())
    assert worst < 8e-8
    record_validation(worst)


def test_derivatives_along_directions_are_the_dense_jacobian_applied() -> None:
    """Linear-algebra identity (not a regression): the derivatives along K directions
    (the harmonic balance's path) equal the dense Jacobian contracted with them, and
    dF_dperiod is the same, for both models; a film started from one with its state
    sensitivity (a first-order predicted start) gives the cold-started periodic forces
    and settles in fewer marched periods."""
    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    rng = np.random.default_rng(5)
    dq = rng.normal(size=(16, 4, 5)) * SCALE[None, :, None]
    dqd = rng.normal(size=(16, 4, 5)) * SCALE[None, :, None] * OM
    dq[..., 4], dqd[..., 4] = Q, Qd  # the orbit's own scaling is one direction
    for model in ("jfo", "reynolds"):
        dense = periodic_film(b, OM, T, Q, Qd, model)
        along = periodic_film(b, OM, T, Q, Qd, model, directions=(dq, dqd))
        ref = np.einsum("kijl,jlm->kim", dense.dF_dq, dq) + np.einsum(
            "kijl,jlm->kim", dense.dF_dqdot, dqd
        )
        assert np.abs(along.dF_ddirections - ref).max() < 1e-12 * np.abs(ref).max()
        scale = max(np.abs(dense.dF_dperiod).max(), 1e-300)
        assert np.abs(along.dF_dperiod - dense.dF_dperiod).max() <= 1e-12 * scale
    near = periodic_film(b, OM, T, Q * 1.01, Qd * 1.01, "jfo", directions=(dq, dqd))
    assert near.sensitivity is not None and near.dF_dq is None
    warm = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, start=near, tol=1e-13)
    cold = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    assert np.abs(warm.force - cold.force).max() < 1e-10 * np.abs(cold.force).max()
    assert warm.periods < cold.periods


def test_mass_balance_over_one_period() -> None:
    """Over one period of a cavitating, tilted, off-centre orbit, what the JFO film takes
    in through the edges it gives back, to round-off; the Swift-Stieber film creates
    mass (net outflow)."""
    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    jfo = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-14)
    rey = periodic_film(b, OM, T, Q, Qd, "reynolds", derivatives=False)
    throughput = np.abs(jfo.edge_outflow).sum()
    assert np.ptp(jfo.edge_outflow) > 0.1 * throughput / 16  # a real in/out exchange
    residual = abs(jfo.edge_outflow.sum()) / throughput
    assert residual < 1e-12
    assert rey.edge_outflow.sum() > 0.1 * np.abs(rey.edge_outflow).sum()
    record_validation(residual)


def test_periodic_state_is_periodic_and_forgets_its_start() -> None:
    """The periodic film does not depend on the start (full film, the steady JFO void of
    sample 0, the periodic film of a nearby orbit), and marching one more period with the
    public step function from the last two sample contents reproduces the forces at every
    sample."""
    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    pf = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, tol=1e-13)
    steady = solve_jfo(b, Q[0], OM)
    start = (1 - steady.saturation) * plain_film(b, Q[0])
    other = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, start=start, tol=1e-13)
    scale = np.abs(pf.force).max()
    err_start = np.abs(other.force - pf.force).max() / scale
    assert err_start < 1e-10
    # warm start from the periodic film of a nearby orbit (a harmonic-balance iterate)
    near = periodic_film(b, OM, T, Q * 1.01, Qd * 1.01, "jfo", derivatives=False, tol=1e-13)
    warm = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False, start=near, tol=1e-13)
    err_start = max(err_start, np.abs(warm.force - pf.force).max() / scale)
    assert err_start < 1e-10
    content = [(1 - pf.fill_fraction[k]) * plain_film(b, Q[k]) for k in (-1, -2)]
    v, vp, act = content[0], content[1], pf.active[-1]
    err_march = 0.0
    for k in range(16):
        s = jfo_step(b, OM, T / 16, Q[k], Qd[k], v, vp, act)
        err_march = max(err_march, np.abs(s.force - pf.force[k]).max() / scale)
        vp, v, act = v, s.content, s.active
    assert err_march < 1e-10
    assert pf.periodicity < 1e-13 and pf.periods <= 10
    record_validation(max(err_start, err_march))


def whirl_errors(n_theta, n_zeta, cases):
    """Max over ``cases`` of the force error in the whirling frame against the steady JFO
    film at shaft speed Omega (1 - 2 nu) (same dimensional edge pressure), and the spread
    of that force over the period; Nt = n_theta steps per whirl period, so each step turns
    the journal by one grid cell."""
    b = bearing(n_theta, n_zeta)
    out = []
    for eps, nu in cases:
        Q, Qd, T, phase = circular(n_theta, eps, nu)
        pf = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False)
        c, s = np.cos(phase), np.sin(phase)
        fx, fy = pf.force[:, 0], pf.force[:, 1]
        rot = np.stack([c * fx + s * fy, -s * fx + c * fy], 1)
        ref = solve_jfo(b, [eps * C, 0, 0, 0], OM * (1 - 2 * nu))
        assert ref.converged and not ref.active.all()
        size = np.hypot(*ref.force[:2])
        out.append((np.abs(rot - ref.force[:2]).max() / size, np.ptp(rot, axis=0).max() / size))
    return np.array(out)


CASES = [(0.3, 0.25), (0.3, 1.0), (0.6, 0.25), (0.6, 1.0)]


def test_circular_whirl_equals_steady_jfo_in_whirling_frame() -> None:
    """Circular whirl of radius eps C at nu Omega: once periodic, the force is constant in
    the whirling frame (to round-off: every step turns the journal by one grid cell) and
    equals the steady JFO force at shaft speed Omega (1 - 2 nu), nu = 1 turning the steady
    problem the other way; the difference (discretisation error) shrinks on a finer mesh
    with a proportionally smaller step (all four cases on three meshes: the slow test)."""
    coarse = whirl_errors(24, 6, CASES)
    assert coarse[:, 1].max() < 1e-10
    assert coarse[:, 0].max() < 0.05
    refined = [CASES[0], CASES[3]]
    fine = whirl_errors(48, 12, refined)
    assert fine[:, 1].max() < 1e-10
    assert np.all(fine[:, 0] < 0.5 * coarse[[0, 3], 0])
    record_validation(float(fine[:, 0].max()))


@pytest.mark.slow
def test_circular_whirl_converges_with_mesh_and_step() -> None:
    """The whirl check of the default suite on three meshes (Nt = n_theta): the error
    against the steady JFO force falls by about 2 per refinement (first-order upwind
    transport; the rate varies between the cases and meshes)."""
    errs = [whirl_errors(n, m, CASES)[:, 0] for n, m in ((24, 6), (48, 12), (96, 24))]
    print("whirl errors (rows: 24x6, 48x12, 96x24; columns: CASES)", np.array(errs))
    assert np.all(errs[1] < 0.7 * errs[0]) and np.all(errs[2] < 0.7 * errs[1])
    assert np.all(errs[2] < 0.35 * errs[0])
    assert errs[2].max() < 0.006
    record_validation(float(errs[2].max()))


def test_bad_arguments_are_named() -> None:
    b = bearing()
    Q, Qd, T = orbit(8, [0.1, 0.1, 0, 0], [0, 1, 0, 0])
    with pytest.raises(ValueError, match="cavitation"):
        periodic_film(b, OM, T, Q, Qd, "elrod")
    with pytest.raises(ValueError, match="period"):
        periodic_film(b, OM, 0.0, Q, Qd)
    with pytest.raises(ValueError, match="Qdot"):
        periodic_film(b, OM, T, Q, Qd[:4])


def test_reversed_rotation_mirrors_the_periodic_film() -> None:
    """Omega -> -Omega with the orbit mirrored in y (theta -> -theta maps the grid onto
    itself and reverses the upwind transport): the JFO periodic forces and Jacobians are
    the mirrored ones, to round-off."""
    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    mirror = np.array([1.0, -1.0, 1.0, -1.0])
    plus = periodic_film(b, OM, T, Q, Qd, "jfo")
    minus = periodic_film(b, -OM, T, Q * mirror, Qd * mirror, "jfo")
    assert plus.cavitated_fraction.min() > 0.1
    d = mirror[None, :, None, None] * mirror[None, None, None, :]
    err = max(
        np.abs(minus.force - plus.force * mirror).max() / np.abs(plus.force).max(),
        np.abs(minus.dF_dq - plus.dF_dq * d).max() / np.abs(plus.dF_dq).max(),
        np.abs(minus.dF_dqdot - plus.dF_dqdot * d).max() / np.abs(plus.dF_dqdot).max(),
    )
    assert err < 1e-10
    mirrored = plus.fill_fraction[:, :, (-np.arange(24)) % 24]
    np.testing.assert_allclose(minus.fill_fraction, mirrored, rtol=0, atol=1e-12)


# compressed step maps (texstab.film.step_map) against the step tangent of
# texstab.film.transient.tangent (forward solves on full vectors)


def _film():
    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    return b, periodic_film(b, OM, T, Q, Qd, "jfo")


def test_step_map_equals_the_step_tangent() -> None:
    """Random void tangents on the previous steps' ruptured nodes and random motion
    (e, de/dtau, dtau): the map's force and new-void tangents equal ``tangent``'s, and
    the new void vanishes off the step's ruptured nodes."""
    b, pf = _film()
    rng = np.random.default_rng(3)
    steps, maps = pf.steps, pf.step_maps
    assert maps is not None and len(maps) == len(steps)
    n, k, nt = b.operator.n, 5, len(steps)
    worst = 0.0
    for j in range(nt):
        r1, r2 = maps[j - 1].rows, maps[(j - 2) % nt].rows
        assert np.array_equal(r1, np.flatnonzero(~steps[j - 1].solved.active))
        dv1, dv2 = np.zeros((n, k)), np.zeros((n, k))
        dv1[r1] = rng.standard_normal((r1.size, k))
        dv2[r2] = rng.standard_normal((r2.size, k))
        mo = rng.standard_normal((9, k))
        df, dv = tangent(b, steps[j], dv1, dv2, k, de=mo[:4], dedot=mo[4:8], ddtau=mo[8])
        g1, g2 = maps[j].previous(r1, r2)
        y = g1 @ dv1[r1] + g2 @ dv2[r2] + maps[j].motion @ mo
        rows = maps[j].rows
        off = np.setdiff1d(np.arange(n), rows)
        assert np.all(dv[off] == 0.0)
        worst = max(
            worst,
            np.abs(y[rows.size :] - df).max() / np.abs(df).max(),
            np.abs(y[: rows.size] - dv[rows]).max() / np.abs(dv).max(),
        )
    assert worst < 1e-11


def test_step_maps_march_the_period_map() -> None:
    """The film's period map (its memory; from the maps) against unit state columns
    marched through the period by ``tangent`` on full vectors, with the force tangents."""
    b, pf = _film()
    maps, steps, n = list(pf.step_maps), pf.steps, b.operator.n
    s1, s2 = maps[-1].rows, maps[-2].rows
    m1, m = s1.size, s1.size + s2.size
    dv1, dv2 = np.zeros((n, m)), np.zeros((n, m))
    dv1[s1, np.arange(m1)] = 1.0
    dv2[s2, m1 + np.arange(s2.size)] = 1.0
    w1, w2 = dv1[s1].copy(), dv2[s2].copy()
    forces = []
    for st in steps:
        df, dv = tangent(b, st, dv1, dv2, m)
        forces.append(df)
        dv2, dv1 = dv1, dv
    mm = np.concatenate([dv1[s1], dv2[s2]])
    assert np.abs(mm - pf.period_map).max() <= 1e-12 * np.abs(mm).max()
    _, _, f_maps = march_maps(maps, w1, w2)
    f_ref = np.array(forces)
    assert np.abs(np.array(f_maps) - f_ref).max() <= 1e-11 * np.abs(f_ref).max()


def test_march_maps_equals_the_two_products_per_step() -> None:
    """Regression against the previous formulation (2026-12-18): ``march_maps`` (one
    product per step with the map's columns on the union of the two previous ruptured
    zones and the combined right-hand side) against the two products of
    ``StepMap.previous`` per step, random state and motion columns."""
    _, pf = _film()
    maps = list(pf.step_maps)
    nt, k = len(maps), 7
    rng = np.random.default_rng(11)
    w1 = rng.standard_normal((maps[-1].rows.size, k))
    w2 = rng.standard_normal((maps[-2].rows.size, k))
    motion = rng.standard_normal((nt, 9, k))
    e1, e2, forces = march_maps(maps, w1, w2, motion)
    r1, r2, ref = w1, w2, []
    for j, mp in enumerate(maps):
        g1, g2 = mp.previous(maps[j - 1].rows, maps[(j - 2) % nt].rows)
        y = g1 @ r1 + g2 @ r2 + mp.motion @ motion[j]
        ref.append(y[mp.rows.size :])
        r2, r1 = r1, y[: mp.rows.size]
    f_ref = np.array(ref)
    assert np.abs(np.array(forces) - f_ref).max() <= 1e-12 * np.abs(f_ref).max()
    assert np.abs(e1 - r1).max() <= 1e-12 * np.abs(r1).max()
    assert np.abs(e2 - r2).max() <= 1e-12 * np.abs(r2).max()


def test_linear_period_equals_marching_the_same_partitions() -> None:
    """The compiled linear period (a period marched from a perturbed state by
    back-substitutions on the steps' factors) against marching the steps again with
    ``transient.step`` from that state: same partitions, unknowns to round-off; a
    perturbation that breaks the complementarity conditions is refused."""
    from texstab.film.periodic import _march, _shifted_period
    from texstab.film.transient import SCHEMES, step

    b = bearing(24, 6)
    Q, Qd, T = orbit(16, **ELLIPSE)
    pf = periodic_film(b, OM, T, Q, Qd, "jfo", derivatives=False)
    sq, nt = b.state_scale, 16
    E, Ed, dtau = Q * sq, Qd * sq / OM, OM * T / nt
    parts = np.array([st.solved.active for st in pf.steps])
    state = (pf.steps[-1].void, pf.steps[-2].void)
    steps, factors = _march(b, OM, dtau, E, Ed, state, parts[-1], parts)
    rng = np.random.default_rng(5)
    new = tuple(v * (1.0 + 0.01 * rng.random(v.size)) for v in state)
    shifted = _shifted_period(b, steps, factors, state, new)
    assert shifted is not None
    v1, v2 = new
    for k in range(nt):
        ref = step(b, OM, dtau, SCHEMES["bdf2"], E[k], Ed[k], v1, v2, parts[k])
        assert ref.solved.iterations == 1 and np.array_equal(ref.solved.active, parts[k])
        got = shifted[k]
        assert np.abs(got.solved.p - ref.solved.p).max() <= 1e-12 * ref.solved.p.max()
        assert np.abs(got.void - ref.void).max() <= 1e-12 * max(ref.void.max(), 1e-300)
        assert np.abs(got.fint - ref.fint).max() <= 1e-12 * np.abs(ref.fint).max()
        v2, v1 = v1, ref.void
    assert _shifted_period(b, steps, factors, state, (state[0] + 0.5, state[1])) is None
