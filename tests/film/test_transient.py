"""Transient mass-conserving (JFO) film: one time step against independent references.

References: the Reynolds film (full film), the steady JFO film (static journal), a
dense loop assembly of the balance (tests/film/test_lcp.py, test_jfo.py), central and
one-sided finite differences, and self-convergence in the time step (order of accuracy).
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film import FilmBearing, FilmContactError, Texture
from texstab.film.jfo import solve_jfo
from texstab.film.transient import jfo_step
from texstab.testing import record_validation

from .test_jfo import dense_void_transport
from .test_lcp import dense_fv_system

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0
T_REV = 2 * np.pi / OM


SMOOTH = Texture()


def bearing(n_theta=24, n_zeta=6, p_amb=0.0, texture=SMOOTH) -> FilmBearing:
    return FilmBearing(R, L, C, MU, p_amb, -1e5, texture=texture, n_theta=n_theta, n_zeta=n_zeta)


def whirl(t, eps=0.6, nu=1.0, tilt=0.1):
    """Journal on a circular orbit with a tilt (state and rate)."""
    w = nu * OM
    c, s = np.cos(w * t), np.sin(w * t)
    q = np.array([eps * C * c, eps * C * s, tilt * C / L * c, 0.0])
    qd = np.array([-eps * C * w * s, eps * C * w * c, -tilt * C / L * w * s, 0.0])
    return q, qd


def cavitating_history(b: FilmBearing, dt: float, steps: int = 30):
    """Contents v^n, v^{n-1} and partition after ``steps`` BDF2 steps along ``whirl``."""
    shape = (b.n_zeta - 1, b.n_theta)
    v, vp, act = np.zeros(shape), None, None
    for k in range(steps):
        q, qd = whirl((k + 1) * dt)
        s = jfo_step(b, OM, dt, q, qd, v, vp, act)
        vp, v, act = v, s.content, s.active
    return v, vp, act


@pytest.mark.parametrize("texture", [Texture(), Texture("transverse", 0.3)], ids=lambda t: t.kind)
def test_full_film_step_equals_reynolds(texture) -> None:
    """No cavitation anywhere (small eccentricity, edges at 1 bar above cavitation): the
    JFO step is the Reynolds film of the same state and rate, forces and Jacobians."""
    b = bearing(32, 8, 0.0, texture)
    q = np.array([0.05 * C, 0.02 * C, 0.01 * C / L, 0.0])
    qd = np.array([1e-4, -2e-4, 0.01, 0.0])
    sol, jq, jd = b.linearised(q, qd, OM)
    assert sol.active.all()
    z = np.zeros((7, 32))
    s = jfo_step(b, OM, 1e-5, q, qd, z, z, derivatives=True)
    assert s.active.all() and np.all(s.fill_fraction == 1.0)
    err = max(
        np.abs(s.force - sol.force).max() / np.abs(sol.force).max(),
        np.abs(s.dF_dq - jq).max() / np.abs(jq).max(),
        np.abs(s.dF_dqdot - jd).max() / np.abs(jd).max(),
    )
    assert err < 1e-12
    record_validation(err)


def test_static_journal_relaxes_to_steady_jfo() -> None:
    """From a full film at a cavitating position, the film relaxes to the steady JFO
    solution (the scheme's steady states are exactly its solutions)."""
    b = bearing(32, 8, 1e5)
    q = np.array([0.6 * C, 0.1 * C, 0.0, 0.0])
    ref = solve_jfo(b, q, OM)
    assert ref.converged and not ref.active.all()
    v, vp, act = np.zeros((7, 32)), None, None
    for _ in range(300):
        s = jfo_step(b, OM, T_REV / 32, q, np.zeros(4), v, vp, act)
        vp, v, act = v, s.content, s.active
    err = np.abs(s.force - ref.force).max() / np.abs(ref.force).max()
    assert err < 1e-12
    assert np.abs(s.fill_fraction - ref.saturation).max() < 1e-12
    assert np.array_equal(s.active, ref.active)
    record_validation(err)


def test_step_balance_equals_dense_assembly() -> None:
    """The step's solution satisfies the discrete balance of every control volume,
    written with the independent dense loop assembly: ``H p - f - D r - V (3/2 v^{n+1}
    - 2 v^n + 1/2 v^{n-1}) / dtau = 0`` with ``p r = 0``, ``p, r >= 0``."""
    b = bearing(16, 4)
    dt = T_REV / 16
    v, vp, act = cavitating_history(b, dt, 20)
    q, qd = whirl(21 * dt)
    s = jfo_step(b, OM, dt, q, qd, v, vp, act)
    assert (~s.active).sum() > 0
    H, f = dense_fv_system(b, q, qd, OM)
    D = dense_void_transport(b, q, 1.0)
    p = s.pressure[1:-1].ravel()
    r = 1 - s.fill_fraction.ravel()
    vol = (2 * np.pi / 16) * (1 / 4) / (OM * dt)
    storage = vol * (1.5 * s.content - 2 * v + 0.5 * vp).ravel()
    res = H @ p - f - D @ r - storage
    scale = np.abs(f).max()
    assert np.abs(res).max() < 1e-12 * scale
    assert p.min() >= 0 and r.min() >= 0 and np.abs(p * r).max() == 0.0
    record_validation(float(np.abs(res).max() / scale))


@pytest.mark.parametrize("texture", [SMOOTH, Texture("transverse", 0.2)], ids=lambda t: t.kind)
def test_step_derivatives_match_finite_differences(texture) -> None:
    """Every exact derivative of a cavitating BDF2 step (force and new content w.r.t. q,
    qdot, v^n, v^{n-1}) against second-order one-sided differences with the partition
    fixed (the contents must stay >= 0)."""
    b = FilmBearing(R, L, C, MU, 0.0, -0.2e5, texture=texture, n_theta=24, n_zeta=6)
    dt = T_REV / 24
    v, vp, act = cavitating_history(b, dt)
    q, qd = whirl(31 * dt)
    s = jfo_step(b, OM, dt, q, qd, v, vp, act, derivatives=True)
    assert (~s.active).sum() > 5 and v.max() > 0

    def run(**kw):
        args = dict(q=q, qd=qd, v=v, vp=vp) | kw
        r = jfo_step(b, OM, dt, args["q"], args["qd"], args["v"], args["vp"], s.active)
        assert np.array_equal(r.active, s.active)
        return r.force, r.content

    def one_sided(key, x, h):
        cols_f, cols_v = [], []
        for i in range(x.size):
            d = np.zeros(x.size)
            d[i] = h
            d = d.reshape(x.shape)
            (f0, v0), (f1, v1) = run(**{key: x}), run(**{key: x + d})
            f2, v2 = run(**{key: x + 2 * d})
            cols_f.append((-3 * f0 + 4 * f1 - f2) / (2 * h))
            cols_v.append((-3 * v0 + 4 * v1 - v2) / (2 * h))
        return np.stack(cols_f, -1).reshape(4, *x.shape), np.stack(cols_v, -1).reshape(
            *v.shape, *x.shape
        )

    worst = 0.0
    for key, x, h, jf, jv in [
        ("q", q, 1e-6 * C, s.dF_dq, s.dcontent_dq),
        ("qd", qd, 1e-6 * C * OM, s.dF_dqdot, s.dcontent_dqdot),
        ("v", v, 1e-6, s.dF_dcontent, s.dcontent_dcontent),
        ("vp", vp, 1e-6, s.dF_dcontent_prev, s.dcontent_dcontent_prev),
    ]:
        fd_f, fd_v = one_sided(key, x, h)
        worst = max(
            worst,
            np.abs(fd_f - jf).max() / np.abs(jf).max(),
            np.abs(fd_v - jv).max() / np.abs(jv).max(),
        )
    assert worst < 4e-8
    record_validation(worst)


@pytest.mark.parametrize("scheme, order", [("euler", 1.0), ("bdf2", 2.0)])
def test_time_stepping_order(scheme, order) -> None:
    """Self-convergence of the force and the void content at t = T/2 of a cavitating
    motion (squeeze and lateral swing) started from the steady film, against a run with
    16 x smaller steps: backward Euler is first order, BDF2 second order."""
    b = bearing(24, 6)

    def motion(t):
        ex, ey = 0.4 + 0.2 * np.sin(OM * t), 0.1 * np.sin(0.5 * OM * t)
        rate = [0.2 * C * OM * np.cos(OM * t), 0.05 * C * OM * np.cos(0.5 * OM * t), 0, 0]
        return np.array([ex * C, ey * C, 0.0, 0.0]), np.array(rate)

    q0, _ = motion(0.0)
    st0 = solve_jfo(b, q0, OM)
    v0 = (1 - st0.saturation) * (1 - 0.4 * np.cos(b.mesh.theta))[None, :]

    def run(n):
        dt = 0.5 * T_REV / n
        v, vp, act = v0, None, st0.active
        for k in range(n):
            q, qd = motion((k + 1) * dt)
            s = jfo_step(b, OM, dt, q, qd, v, vp if scheme == "bdf2" else None, act)
            vp, v, act = v, s.content, s.active
        return s.force, s.content

    f_ref, v_ref = run(1024)
    errs = []
    for n in (32, 64):
        f, v = run(n)
        errs.append(
            max(
                np.abs(f - f_ref).max() / np.abs(f_ref).max(),
                np.abs(v - v_ref).max() / np.abs(v_ref).max(),
            )
        )
    measured = np.log2(errs[0] / errs[1])
    assert abs(measured - order) < 0.15
    record_validation(abs(measured - order))


def test_contact_and_bad_input_are_refused() -> None:
    b = bearing()
    z = np.zeros((5, 24))
    with pytest.raises(FilmContactError):
        jfo_step(b, OM, 1e-5, [1.01 * C, 0, 0, 0], np.zeros(4), z)
    with pytest.raises(ValueError, match="dt"):
        jfo_step(b, OM, 0.0, np.zeros(4), np.zeros(4), z)
    with pytest.raises(ValueError, match="content"):
        jfo_step(b, OM, 1e-5, np.zeros(4), np.zeros(4), z[:2])
