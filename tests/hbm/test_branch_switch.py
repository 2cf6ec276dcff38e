"""Branch switching at a flip: the period-doubled branch and the criticality of the flip.

Oscillator: ``x'' + 0.02 x' + x + 0.5 x^2 = 0.5 cos(w t)`` (as in
``test_continuation.py``). The forced orbit modulates the stiffness at ``w``;
near ``w = 2`` two flips bound a parametric-resonance tongue. The quadratic
term acts on the subharmonic as a softening nonlinearity, so both doubled
branches bend towards lower ``w``: at the upper flip into the tongue
(supercritical), at the lower one out of it (subcritical, hysteresis).

References, independent of the harmonic balance (all from ``scipy.integrate.solve_ivp``):

* shooting: Newton on the ``T``- or ``2T``-periodicity of the integrated state
  with the integrated variational equation, whose monodromy gives the
  multipliers (flip where one is ``-1``; stability of doubled orbits, stable
  or not);
* brute-force Poincare sections sweeping ``w`` up and down (each ``w`` starting
  from the state reached at the previous one): the period-2 split
  ``(x(2kT) - x((2k+1)T)) / 2`` versus ``w``, its continuous birth at a
  supercritical flip, its jump at a subcritical one and the coexistence
  (hysteresis) of the two attractors.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from texstab.hbm import Excitation, LinearSystem, PolynomialForce
from texstab.hbm.branch_switch import embed_doubled, flip_direction, period_doubled_branch
from texstab.hbm.continuation import (
    continue_branch,
    hbm_floquet_stability,
    hbm_frequency_evaluator,
)
from texstab.testing import record_validation

DAMPING, QUAD, FORCE = 0.02, 0.5, 0.5
SYSTEM = LinearSystem([[1.0]], [[DAMPING]], [[1.0]])
SPRING = PolynomialForce([[-QUAD]], [[2]], [[0]])
NH, NT, NFLO = 6, 32, 128


def rhs(t, z, w):
    """State (x, v) and, if present, the variational matrix (4 entries, row-major)."""
    x, v = z[0], z[1]
    a = FORCE * np.cos(w * t) - DAMPING * v - x - QUAD * x * x
    if z.size == 2:
        return [v, a]
    phi = z[2:].reshape(2, 2)
    jac = np.array([[0.0, 1.0], [-1.0 - 2 * QUAD * x, -DAMPING]])
    return np.concatenate([[v, a], (jac @ phi).ravel()])


def flow(z0, w, periods, variational=True):
    t_end = periods * 2 * np.pi / w
    y0 = np.concatenate([z0, np.eye(2).ravel()]) if variational else np.asarray(z0, float)
    sol = solve_ivp(rhs, (0, t_end), y0, args=(w,), method="DOP853", rtol=1e-11, atol=1e-12)
    return sol.y[:2, -1], sol.y[2:, -1].reshape(2, 2) if variational else None


def shoot(z0, w, periods):
    """Periodic state at t = 0 (2,) and multipliers of the periods-T orbit."""
    z = np.array(z0, dtype=float)
    for _ in range(20):
        z1, phi = flow(z, w, periods)
        dz = np.linalg.solve(phi - np.eye(2), -(z1 - z))
        z = z + dz
        if np.max(np.abs(dz)) < 1e-12 * max(1.0, np.max(np.abs(z))):
            break
    _, phi = flow(z, w, periods)
    return z, np.linalg.eigvals(phi), phi


def state_at_zero(harmonics, w):
    """(x(0), x'(0)) of harmonics (2Nh+1,) at base frequency w."""
    h = np.asarray(harmonics).ravel()
    k = np.arange(1, (h.size - 1) // 2 + 1)
    return np.array([h[0] + h[1::2].sum(), w * (k * h[2::2]).sum()])


@pytest.fixture(scope="module")
def primary():
    exc = Excitation.from_components(1, cos={1: [FORCE]})
    ev = hbm_frequency_evaluator(SYSTEM, exc, SPRING, NH, NT)
    stab = hbm_floquet_stability(lambda w: (SYSTEM, SPRING, [0], w), NH, NFLO)
    x0 = np.zeros(2 * NH + 1)
    x0[1] = FORCE / (1 - 1.7**2)
    branch = continue_branch(ev, x0, 1.7, stability=stab, p_min=1.7, p_max=2.4, x_scale=1.0)
    assert branch.success and [b.kind for b in branch.bifurcations] == ["flip", "flip"]
    return branch


def doubled_evaluator():
    exc = Excitation.from_components(1, cos={2: [FORCE]})
    return hbm_frequency_evaluator(SYSTEM, exc, SPRING, 2 * NH, 2 * NT, subharmonic=2)


@pytest.fixture(scope="module")
def doublings(primary):
    stab = hbm_floquet_stability(lambda w: (SYSTEM, SPRING, [0], w / 2), 2 * NH, 2 * NFLO)
    return [
        period_doubled_branch(
            primary, flip, doubled_evaluator(), NH, stability=stab,
            p_min=1.6, p_max=2.4, ds=0.02, ds_max=0.3, max_points=150,
        )
        for flip in primary.bifurcations
    ]


def test_embedding_keeps_the_signal():
    rng = np.random.default_rng(0)
    h = rng.normal(size=(2 * 3 + 1, 2))
    tau = np.linspace(0, 2 * np.pi, 17)
    k = np.arange(1, 4)
    x = h[0] + np.cos(np.outer(tau, k)) @ h[1::2] + np.sin(np.outer(tau, k)) @ h[2::2]
    e = embed_doubled(h)
    k2 = np.arange(1, 7)
    x2 = e[0] + np.cos(np.outer(tau / 2, k2)) @ e[1::2] + np.sin(np.outer(tau / 2, k2)) @ e[2::2]
    np.testing.assert_allclose(x2, x, atol=1e-13)
    assert np.all(e[1::4] == 0) and np.all(e[2::4] == 0)  # odd orders of w/2


def test_flip_points_and_direction_match_shooting(primary):
    """Flip frequencies vs the solve_ivp monodromy (mu = -1); the odd null vector of the
    doubled Jacobian vs the monodromy eigenvector of the -1 multiplier."""
    errors = []
    for flip in primary.bifurcations:
        z_star = state_at_zero(flip.X, flip.p)

        def mu_plus_one(w, z=z_star):
            _, mu, _ = shoot(z, w, 1)
            return float(np.min(mu.real)) + 1.0

        ref = brentq(mu_plus_one, flip.p - 2e-3, flip.p + 2e-3, xtol=1e-12)
        errors.append(abs(flip.p / ref - 1))
        _, jac, _ = doubled_evaluator()(embed_doubled(flip.X.reshape(-1, 1)).ravel(), flip.p)
        direction = flip_direction(jac, 2 * NH, 1)
        assert direction.singular_ratio < 1e-5
        y0 = state_at_zero(direction.phi, flip.p / 2)
        _, _, phi = shoot(z_star, flip.p, 1)
        vals, vecs = np.linalg.eig(phi)
        v = vecs[:, np.argmin(vals.real)].real
        cos = abs(y0 @ v) / np.linalg.norm(y0) / np.linalg.norm(v)
        angle = np.sqrt(max(1 - cos**2, 0))
        print(f"flip HBM {flip.p:.9f} shooting {ref:.9f}; eigenvector angle {angle:.2e}")
        assert angle < 1e-3  # measured 2.4e-4, 1.9e-4
    print("relative error of the flip frequencies", errors)
    assert max(errors) < 1e-5  # Floquet Nt = 128 exponentials: O(dt^2) ~ 1e-6
    record_validation(max(errors))


def test_period_doubled_branch_and_its_stability_match_shooting(doublings):
    """Doubled-branch points (state at t = 0) and their stability vs 2T-periodic
    shooting; criticality: lower flip subcritical, upper supercritical."""
    lower, upper = doublings
    assert lower.criticality == "subcritical" and upper.criticality == "supercritical"
    assert lower.direction == -1 and upper.direction == -1
    assert lower.doubled_stable is False and upper.doubled_stable is True
    assert lower.consistent and upper.consistent
    worst = 0.0
    for pd in doublings:
        d = pd.branch
        assert d.n_points > 20
        for i in (pd.departure_index, d.n_points // 3, d.n_points // 2):
            w = d.p[i]
            z_hbm = state_at_zero(d.X[i], w / 2)
            z_ref, mu, _ = shoot(z_hbm, w, 2)
            err = np.max(np.abs(z_hbm - z_ref)) / np.max(np.abs(z_ref))
            worst = max(worst, err)
            stable_ref = bool(np.max(np.abs(mu)) < 1.0)
            assert d.stable[i] == stable_ref, (w, mu, d.multipliers[i][:2])
            # the 2T multipliers: HBM (exponentials, Nt = 256) vs shooting
            np.testing.assert_allclose(
                np.sort(np.abs(d.multipliers[i][:2])), np.sort(np.abs(mu)), rtol=2e-3
            )
            assert np.hypot(*d.X[i][1:3]) > 0.0  # a genuine subharmonic (odd order 1)
    print("doubled branch vs shooting, max relative state error", worst)
    assert worst < 9e-8  # truncation at 2Nh = 12 harmonics of w/2
    record_validation(worst)


def poincare_sweep(ws, z, periods=300, keep=8, kick=1e-4):
    """Brute-force bifurcation diagram: at each w (in order) integrate from the state
    reached at the previous one (kicked by ``kick`` in x), drop ``periods`` periods,
    return the period-2 split |mean x(2kT) - mean x((2k+1)T)| / 2 and the spread of the
    even Poincare points (large when the motion is not period 2)."""

    def f(t, y, w):
        return [y[1], FORCE * np.cos(w * t) - DAMPING * y[1] - y[0] - QUAD * y[0] * y[0]]

    split, spread = [], []
    for w in ws:
        period = 2 * np.pi / w
        t_eval = np.arange(periods, periods + keep + 1) * period
        sol = solve_ivp(
            f, (0, t_eval[-1]), np.asarray(z) + np.array([kick, 0.0]), args=(w,), method="DOP853",
            rtol=1e-9, atol=1e-11, t_eval=t_eval,
        )
        assert sol.success, (w, sol.message)
        x = sol.y[0]
        split.append(abs(x[0:-1:2].mean() - x[1::2].mean()) / 2)
        spread.append(np.ptp(x[0::2]))
        z = sol.y[:, -1]
    return np.array(split), np.array(spread)


@pytest.mark.slow
def test_flip_criticality_and_hysteresis_match_brute_force_sweeps(primary, doublings):
    """Sweeping w up through the lower flip, the period-2 motion appears by a jump to a
    finite amplitude (subcritical); sweeping down through the upper flip it grows
    continuously from zero (supercritical), along the HBM doubled branch, and persists
    below the lower flip down to the doubled branch's own flip (hysteresis)."""
    lower, upper = doublings
    w1, w2 = lower.flip.p, upper.flip.p
    d = upper.branch
    split_hbm = np.abs(d.X[:, 1::4].sum(axis=1))  # (x(0) - x(T)) / 2: odd cosines
    stable = d.stable & (np.arange(d.n_points) > 0)
    # sweep up from the primary orbit
    ws_up = np.arange(1.85, 1.9501, 0.01)
    z0 = state_at_zero(primary.X[0], primary.p[0])
    up, _ = poincare_sweep(ws_up, flow(z0, 1.7, 200, variational=False)[0])
    jump = int(np.argmax(up > 0.02))
    assert np.all(up[:jump] < 1e-3) and ws_up[jump - 1] < w1 < ws_up[jump]
    assert up[jump] > 0.02 and up[jump + 1] > 0.08  # finite amplitude right away
    # sweep down from above the tongue
    ws_down = np.arange(2.10, 1.7199, -0.02)
    down, spread = poincare_sweep(ws_down, [FORCE / (1 - 2.1**2), 0.0])
    born = int(np.argmax(down > 1e-3))
    assert ws_down[born] < w2 < ws_down[born - 1]
    assert down[born] < 0.04  # small at birth: continuous
    on = (ws_down < w2 - 0.01) & (ws_down > 1.735)
    ref = np.interp(ws_down[on], d.p[stable][::-1], split_hbm[stable][::-1])
    err = np.max(np.abs(down[on] / ref - 1))
    print("sweep up", np.c_[ws_up, up], "sweep down", np.c_[ws_down, down, spread], "err", err)
    assert err < 7.5e-4  # measured 7.9e-5: residual transients of the sweep
    # hysteresis: period 2 below w1 on the way down, the primary orbit on the way up
    both = (ws_down > 1.76) & (ws_down < 1.88)
    assert np.all(down[both] > 0.09)
    flips = [b.p for b in d.bifurcations if b.kind == "flip"]
    assert flips and 1.72 < flips[0] < 1.74  # period 4 below: the sweep's spread jumps
    assert spread[ws_down < 1.725].min() > 0.1 and spread[ws_down > 1.735].max() < 0.01
    record_validation(err)


@pytest.mark.parametrize(("w", "expected"), [(1.905, "subcritical"), (2.06, "supercritical")])
def test_flip_criticality_from_the_fitted_normal_form_of_a_transient(w, expected):
    """Just inside the tongue (unstable side) of the lower (subcritical) and upper
    (supercritical) flip, the cubic map fitted to a transient of the shooting-free
    ``solve_ivp`` flow, in the coordinate of the critical eigenvector (left
    eigenvector of the shooting monodromy), gives the verdict of the brute-force
    sweeps of :func:`test_flip_criticality_and_hysteresis_match_brute_force_sweeps`;
    at the supercritical one the check run settles on the period-2 orbit whose split
    the shooting of the 2T orbit gives."""
    from texstab.hbm.criticality import transient_criticality

    z_star, _, phi = shoot([FORCE / (1 - w**2), 0.0], w, 1)
    evals, right = np.linalg.eig(phi)
    i = int(np.argmin(evals.real))
    lvals, left = np.linalg.eig(phi.T)
    q = right[:, i].real
    p = left[:, int(np.argmin(np.abs(lvals - evals[i])))].real
    p = p / (p @ q)

    def trajectory(z0, n):
        pts = [np.asarray(z0, float)]
        for _ in range(n):
            pts.append(flow(pts[-1], w, 1, variational=False)[0])
        pts = np.array(pts)
        return ((pts - z_star) @ p)[:, None], pts[-1]

    res = transient_criticality(trajectory, z_star, 0.02 * q / np.abs(q).max(), "flip")
    print(w, res.criticality, res.fit.coefficient, res.fit.multiplier, evals[i], res.predicted,
          res.settled, res.note)
    assert res.criticality == expected
    # the stable multiplier (-0.91) decays slowly: the transient is not yet on the centre
    # manifold everywhere, the fitted multiplier is within 0.3 % (0.01 % at 1.905)
    assert res.fit.multiplier.real == pytest.approx(evals[i].real, abs=5e-3)
    if expected == "supercritical":  # the period-2 orbit by shooting 2T
        z2, _, _ = shoot(z_star + res.settled * q, w, 2)
        pair = np.array([z2, flow(z2, w, 1, variational=False)[0]])
        split = float(np.mean(np.abs((pair - z_star) @ p)))  # the two points' mean offset
        print("period-2 points", (pair - z_star) @ p)
        assert res.settled == pytest.approx(split, rel=0.1)
        record_validation(abs(res.settled / split - 1))
