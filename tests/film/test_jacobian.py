"""Exact film Jacobians against central finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.bearing import FilmBearing
from texstab.film.errors import FilmContactError
from texstab.film.flow_factors import Texture

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0

TILTED = np.array([0.25 * C, 0.0, 0.3 * C / L, 0.0])  # e = 0.1 at zeta=-1/2, 0.4 at +1/2
STATES = {
    "offset": (np.array([5e-6, 2e-6, 0.0, 0.0]), np.array([1e-3, -2e-3, 0.0, 0.0])),
    "tilted": (TILTED, np.zeros(4)),
    "tilted-moving": (TILTED + np.array([0, 1e-6, 0, 2e-4]), np.array([3e-3, 1e-3, 0.4, -0.2])),
}
TEXTURES = [Texture(), Texture("transverse", 0.4), Texture("longitudinal", 0.4)]


def central(fun, x, steps):
    J = np.empty((4, 4))
    for k in range(4):
        d = np.zeros(4)
        d[k] = steps[k]
        J[:, k] = (fun(x + d) - fun(x - d)) / (2 * steps[k])
    return J


@pytest.mark.parametrize("texture", TEXTURES, ids=lambda t: t.kind)
@pytest.mark.parametrize("state", list(STATES), ids=str)
@pytest.mark.parametrize("p_amb", [1e5, 0.0])
def test_jacobian_matches_finite_differences(texture, state, p_amb) -> None:
    b = FilmBearing(R, L, C, MU, p_amb, -1e5, texture=texture)
    q, qd = STATES[state]
    F, Jq, Jd, act = b.force_and_jacobian(q, qd, OM)
    hq = np.array([1e-6 * C, 1e-6 * C, 1e-6 * C / L, 1e-6 * C / L])
    hd = hq * OM

    def fq(x):
        s = b.solve(x, qd, OM, active=act)
        return s.force

    def fd(x):
        return b.solve(q, x, OM, active=act).force

    Jq_fd = central(fq, q, hq)
    Jd_fd = central(fd, qd, hd)
    scale_q = np.abs(Jq_fd).max(axis=0)
    scale_d = np.abs(Jd_fd).max(axis=0)
    assert np.all(np.abs(Jq - Jq_fd) <= 1e-5 * scale_q)
    assert np.all(np.abs(Jd - Jd_fd) <= 1e-5 * scale_d)
    # the steps do not cross an active-set change: the FD is that of the true force
    for k in range(4):
        d = np.zeros(4)
        d[k] = hq[k]
        assert np.array_equal(b.solve(q + d, qd, OM).active, act)
        assert np.array_equal(b.solve(q - d, qd, OM).active, act)
    np.testing.assert_allclose(F, b.force(q, qd, OM), rtol=1e-12)


def test_velocity_jacobian_is_independent_of_velocity_in_full_film() -> None:
    """Full film: the force is affine in qdot, so dF/dqdot is exact for finite steps."""
    b = FilmBearing(R, L, C, MU, 1e7, 0.0)
    q = np.array([2e-6, 1e-6, 1e-4, 0.0])
    F0, _, Jd, act = b.force_and_jacobian(q, np.zeros(4), OM)
    assert act.all()
    qd = np.array([2e-3, -1e-3, 0.3, 0.1])
    F1 = b.force(q, qd, OM)
    np.testing.assert_allclose(F1 - F0, Jd @ qd, rtol=1e-10, atol=1e-12 * np.abs(F1).max())


def test_batch_matches_single_calls_and_warm_starts() -> None:
    b = FilmBearing(R, L, C, MU, 1e5, -1e5, texture=Texture("transverse", 0.2))
    nt = 16
    t = 2 * np.pi * np.arange(nt) / nt
    amp = 5e-6
    Q = np.stack([amp * np.cos(t), amp * np.sin(t), 1e-4 * np.cos(t), 0 * t], axis=1)
    Qd = OM * np.stack([-amp * np.sin(t), amp * np.cos(t), -1e-4 * np.sin(t), 0 * t], axis=1)
    res = b.batch_full(Q, Qd, OM)
    for i in (0, 5, 11):
        F, Jq, Jd, _ = b.force_and_jacobian(Q[i], Qd[i], OM)
        np.testing.assert_allclose(res.force[i], F, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(res.dF_dq[i], Jq, rtol=1e-9, atol=1e-9 * np.abs(Jq).max())
        np.testing.assert_allclose(res.dF_dqdot[i], Jd, rtol=1e-9, atol=1e-9 * np.abs(Jd).max())
    again = b.batch_full(Q, Qd, OM, active=res.active)
    assert np.all(again.iterations == 1)
    np.testing.assert_allclose(again.force, res.force, rtol=1e-12, atol=1e-14)
    F3, _, _ = b.batch(Q, Qd, OM)
    np.testing.assert_array_equal(F3, res.force)


@pytest.mark.parametrize("texture", TEXTURES, ids=lambda t: t.kind)
def test_lockstep_batch_equals_sequential(texture) -> None:
    b = FilmBearing(R, L, C, MU, 0.0, -1e5, texture=texture)
    nt = 12
    t = 2 * np.pi * np.arange(nt) / nt
    amp = 4e-6
    Q = np.stack([amp * np.cos(t), amp * np.sin(t), 1e-4 * np.cos(t), 5e-5 * np.sin(t)], 1)
    Qd = OM * np.stack([-amp * np.sin(t), amp * np.cos(t), -1e-4 * np.sin(t), 0 * t], 1)
    first = b.batch_full(Q, Qd, OM)
    Q2, Qd2 = 1.02 * Q, 0.98 * Qd  # the next Newton iterate, say
    lock = b.batch_full(Q2, Qd2, OM, active=first.active)
    assert lock.iterations.max() > 1  # some samples change their sets
    for i in range(nt):
        one = b.solve(Q2[i], Qd2[i], OM, first.active[i])
        assert one.iterations == lock.iterations[i]
        np.testing.assert_array_equal(one.active, lock.active[i])
        F, Jq, Jd, _ = b.force_and_jacobian(Q2[i], Qd2[i], OM, first.active[i])
        for a, c in zip((F, Jq, Jd), (lock.force[i], lock.dF_dq[i], lock.dF_dqdot[i]), strict=True):
            np.testing.assert_allclose(c, a, rtol=1e-12, atol=1e-12 * np.abs(a).max())
    with pytest.raises(FilmContactError, match="hr/C") as info:
        b.batch_full(Q2 * np.array([[300.0, 1, 1, 1]]), Qd2, OM, active=first.active)
    assert any("time sample 0" in note for note in info.value.__notes__)


def test_first_batch_starts_from_the_rotated_set_of_the_first_sample() -> None:
    """Axisymmetry: a journal whirling on a centred circle, sampled at multiples of the
    grid angle, has the same film at every sample rotated with it, so the rotated set of
    sample 0 is exact and every other sample converges in one solve; the forces rotate
    with the journal."""
    b = FilmBearing(R, L, C, MU, 1e5, 0.0, texture=Texture("transverse", 0.2))
    nt = b.n_theta
    t = 2 * np.pi * np.arange(nt) / nt
    amp = 5e-6
    Q = np.stack([amp * np.cos(t), amp * np.sin(t), 0 * t, 0 * t], 1)
    Qd = 0.3 * OM * np.stack([-amp * np.sin(t), amp * np.cos(t), 0 * t, 0 * t], 1)
    res = b.batch_full(Q, Qd, OM)
    assert res.iterations[0] > 2 and np.all(res.iterations[1:] == 1)
    cold = b.solve(Q[7], Qd[7], OM)
    np.testing.assert_allclose(res.force[7], cold.force, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(res.active[7], cold.active)
    c, s = np.cos(t), np.sin(t)
    radial = res.force[:, 0] * c + res.force[:, 1] * s
    np.testing.assert_allclose(radial, radial[0], rtol=1e-9)
    # a cache of one state's sets (e.g. from a harmonic balance's start at rest) is
    # replaced by the same rotated starts
    rest = b.batch_full(np.zeros_like(Q), np.zeros_like(Qd), OM)
    again = b.batch_full(Q, Qd, OM, active=rest.active)
    assert np.all(again.iterations[1:] == 1)
    np.testing.assert_allclose(again.force, res.force, rtol=1e-10, atol=1e-12)


def test_batch_of_one_repeated_state_is_solved_once() -> None:
    b = FilmBearing(R, L, C, MU, 1e5, 0.0)
    Q = np.tile([3e-6, -2e-6, 1e-4, 0.0], (16, 1))
    Qd = np.zeros_like(Q)
    res = b.batch_full(Q, Qd, OM)
    assert res.iterations[0] > 1 and np.all(res.iterations[1:] == 0)
    F, Jq, Jd, act = b.force_and_jacobian(Q[0], Qd[0], OM)
    np.testing.assert_allclose(res.force, np.tile(F, (16, 1)), rtol=1e-12)
    np.testing.assert_allclose(res.dF_dq[5], Jq, rtol=1e-12, atol=1e-12 * np.abs(Jq).max())
    np.testing.assert_allclose(res.dF_dqdot[11], Jd, rtol=1e-12, atol=1e-12 * np.abs(Jd).max())
    np.testing.assert_array_equal(res.active[9], act)
