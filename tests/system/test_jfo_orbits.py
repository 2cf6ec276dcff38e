"""Periodic orbits and Floquet stability of the rotor on mass-conserving (JFO) films.

Independent references:

* a full film (no node cavitates anywhere on the orbit): the JFO film is exactly the
  Reynolds one, so the whole chain through the force with memory (periodic films,
  dense-in-time AFT Jacobian, hybrid rotor + film monodromy) must give the
  Reynolds chain's orbit and multipliers (block-diagonal AFT, exponential product),
  two different code paths;
* the exact Jacobian of the harmonic-balance residual with JFO films against
  central finite differences of the residual on a cavitating orbit;
* the film part of the hybrid monodromy (rotor frozen) against the film's own
  one-period memory computed by texstab.film.periodic_film's tangent march;
* the operating point with the films' cheaper starts against the same point with
  every film marched from the previous one or a full film (the starts change the
  work, never the orbit).
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.config import load_config
from texstab.hbm.fourier import nabla_matrix, sample_phases, synthesis_matrix
from texstab.hbm.solver import build_problem, residual
from texstab.system.jfo import MemoryBearingForces
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.testing import record_validation

FAST = ["solver.harmonics=3", "solver.samples=16", "solver.floquet_modes=8"]
SPEED = 2500.0


def _system(model: str) -> RotorBearingSystem:
    return RotorBearingSystem.from_config(
        load_config(None, [*FAST, f"bearings[*].cavitation={model}"])
    )


def test_full_film_jfo_orbit_and_multipliers_equal_reynolds():
    """0.001 g mm: the nearly centred journal never cavitates (film edges at +1 bar)."""
    points = {m: solve_operating_point(_system(m), SPEED, 1e-9) for m in ("reynolds", "jfo")}
    rey, jfo = points["reynolds"], points["jfo"]
    assert rey.success and jfo.success, (rey.message, jfo.message)
    err_h = np.max(np.abs(jfo.harmonics - rey.harmonics)) / np.max(np.abs(rey.harmonics))
    assert err_h < 1e-8
    err_rho = abs(jfo.spectral_radius - rey.spectral_radius) / rey.spectral_radius
    assert err_rho < 1e-8
    assert jfo.bifurcation == rey.bifurcation
    top = np.sort_complex(rey.multipliers[:6])
    assert np.sort_complex(jfo.multipliers[:6]) == pytest.approx(top, rel=1e-7, abs=1e-9)
    record_validation(max(err_h, err_rho))


@pytest.fixture(scope="module")
def cavitating():
    """A JFO orbit at 1 g mm (about 6 % of each film ruptured over the period)."""
    system = _system("jfo")
    op = solve_operating_point(system, SPEED, 1e-6, stability=False)
    assert op.success, op.message
    return system, op


def test_jfo_hbm_residual_jacobian_matches_finite_differences(cavitating):
    system, op = cavitating
    s = system.config.solver
    forces = system.forces(SPEED)
    assert isinstance(forces, MemoryBearingForces)
    problem = build_problem(
        system.linear(SPEED), system.excitation(SPEED, 1e-6), forces, SPEED,
        s.harmonics, s.samples, nl_dofs=system.nl_dofs,
    )
    x = op.harmonics[:, system.nl_dofs].ravel()
    res = residual(x, problem)
    rng = np.random.default_rng(5)
    errors = []
    for _ in range(2):
        # steps small enough not to move a node across the cavitation boundary at any
        # sample (larger ones see the kinks of the piecewise-smooth force: 4.5e-4 at
        # 1e-6, the same for the Reynolds film)
        d = rng.normal(size=x.size) * np.abs(x).max()
        h = 1e-7
        fd = (residual(x + h * d, problem).value - residual(x - h * d, problem).value) / (2 * h)
        exact = res.jacobian @ d
        errors.append(np.max(np.abs(fd.ravel() - exact)) / np.max(np.abs(exact)))
    assert max(errors) < 1e-8
    record_validation(max(errors))


def _periodic_films(system: RotorBearingSystem, op):
    """The film-force object at ``SPEED`` and its periodic evaluation on the samples of
    ``op``'s orbit."""
    forces = system.forces(SPEED)
    harm = op.harmonics[:, system.nl_dofs]
    nh = (harm.shape[0] - 1) // 2
    e = synthesis_matrix(nh, sample_phases(system.config.solver.samples))
    return forces, forces.evaluate_periodic(
        e @ harm, SPEED * (e @ nabla_matrix(nh)) @ harm, SPEED
    )


def test_film_part_of_the_hybrid_monodromy_is_the_films_memory(cavitating):
    system, op = cavitating
    nt = system.config.solver.samples
    forces, out = _periodic_films(system, op)
    steps = out.steps
    support = steps.support()
    assert 0 < support.size < steps.n_states  # the void lives on the ruptured nodes only
    y = np.zeros((steps.n_states, support.size))
    y[support, np.arange(support.size)] = 1.0
    still = np.zeros((steps.n_dofs, support.size))
    for j in range(nt):
        y = steps.advance(j, still, still, y)
    rho = np.max(np.abs(np.linalg.eigvals(y[support])))
    memory = max(film.memory for film in forces.last)
    assert rho == pytest.approx(memory, rel=1e-8)
    assert rho < 0.05  # short memory: transported liquid is absorbed where the film reforms


def test_film_steps_equal_the_step_tangents(cavitating):
    """The Floquet analysis's film steps (compressed step maps) against the step tangent
    of ``texstab.film.transient.tangent`` on full vectors: the force of previous-content
    perturbations and the new state after a step with journal motion, for random
    perturbations on the ruptured nodes of the two previous steps (the state holds the
    void contents on the nodes that rupture at some step: ``FilmSteps.nodes``)."""
    from texstab.film.transient import tangent

    system, op = cavitating
    nt = system.config.solver.samples
    forces, out = _periodic_films(system, op)
    steps, films = out.steps, forces.last
    rng = np.random.default_rng(2)
    k = 3
    worst = 0.0
    for j in (0, 5, nt - 1):
        dy = np.zeros((steps.n_states, k))
        offset = 0
        for film, nodes in zip(films, steps.nodes, strict=True):
            n, m = film.steps[0].h.size, nodes.size
            position = np.full(n, -1)
            position[nodes] = np.arange(m)
            r1 = np.flatnonzero(~film.steps[j - 1].solved.active)
            r2 = np.flatnonzero(~film.steps[(j - 2) % nt].solved.active)
            assert (position[r1] >= 0).all() and (position[r2] >= 0).all()
            dy[offset + position[r1]] = rng.standard_normal((r1.size, k))
            dy[offset + m + position[r2]] = rng.standard_normal((r2.size, k))
            offset += 2 * m
        dx = rng.standard_normal((steps.n_dofs, k)) * 1e-7
        dv = rng.standard_normal((steps.n_dofs, k)) * 1e-4
        f = steps.memory_force(j, dy)
        y = steps.advance(j, dx, dv, dy)
        fx, fv = steps.instantaneous(j)
        offset = 0
        for i, (bearing, film) in enumerate(zip(forces.bearings, films, strict=True)):
            n, sl = film.steps[0].h.size, slice(4 * i, 4 * i + 4)
            nodes = steps.nodes[i]
            m = nodes.size
            sq, unit = bearing.state_scale, bearing.force_unit(SPEED)
            dv1, dv2 = np.zeros((n, k)), np.zeros((n, k))  # full vectors of the state
            dv1[nodes], dv2[nodes] = dy[offset : offset + m], dy[offset + m : offset + 2 * m]
            new = np.zeros((n, k))
            new[nodes] = y[offset : offset + m]
            df, dnew = tangent(bearing, film.steps[j], dv1, dv2, k, de=dx[sl] * sq[:, None],
                               dedot=dv[sl] * (sq / SPEED)[:, None])  # fmt: skip
            df_mem, _ = tangent(bearing, film.steps[j], dv1, dv2, k)
            ref_f = unit[:, None] * df_mem
            worst = max(
                worst,
                np.abs(f[sl] - ref_f).max() / np.abs(ref_f).max(),
                np.abs(f[sl] + fx[sl, sl] @ dx[sl] + fv[sl, sl] @ dv[sl] - unit[:, None] * df).max()
                / np.abs(unit[:, None] * df).max(),
                np.abs(new - dnew).max() / np.abs(dnew).max(),
            )
            assert np.array_equal(y[offset + m : offset + 2 * m], dy[offset : offset + m])
            offset += 2 * m
    assert worst < 1e-10


def _contract_state(steps, films, j: int, k: int, rng) -> np.ndarray:
    """A random state (n_states, k) entering step ``j``: its ``v^{j-1}`` part on the
    nodes ruptured at step ``j - 1``, its ``v^{j-2}`` part on those of step ``j - 2``."""
    nt = len(films[0].steps)
    dy = np.zeros((steps.n_states, k))
    offset = 0
    for film, nodes in zip(films, steps.nodes, strict=True):
        m = nodes.size
        r1 = np.flatnonzero(~film.steps[j - 1].solved.active)
        r2 = np.flatnonzero(~film.steps[(j - 2) % nt].solved.active)
        dy[offset + np.searchsorted(nodes, r1)] = rng.standard_normal((r1.size, k))
        dy[offset + m + np.searchsorted(nodes, r2)] = rng.standard_normal((r2.size, k))
        offset += 2 * m
    return dy


def test_film_steps_memory_force_equals_the_two_maps_products(cavitating):
    """Regression against the previous formulation (2026-12-18): the memory force of
    every step, now one product of the step map's columns on the union of the two
    previous ruptured zones with the combined right-hand side ``vol (a1 dv^{j-1} + a2
    dv^{j-2})``, against the two products of the map's responses to ``dv^{j-1}`` and
    ``dv^{j-2}`` (``StepMap.previous``) that it replaced; and the new state of
    ``advance`` zero off the step's ruptured nodes."""
    system, op = cavitating
    nt = system.config.solver.samples
    forces, out = _periodic_films(system, op)
    steps, films = out.steps, forces.last
    rng = np.random.default_rng(7)
    worst = 0.0
    for j in range(nt):
        dy = _contract_state(steps, films, j, 4, rng)
        f = steps.memory_force(j, dy)
        new = steps.advance(j, np.zeros((steps.n_dofs, 4)), np.zeros((steps.n_dofs, 4)), dy)
        offset = 0
        for i, (bearing, film) in enumerate(zip(forces.bearings, films, strict=True)):
            maps, nodes = film.step_maps, steps.nodes[i]
            m = nodes.size
            r1, r2 = maps[j - 1].rows, maps[(j - 2) % nt].rows
            g1, g2 = maps[j].previous(r1, r2)
            y = g1 @ dy[offset + np.searchsorted(nodes, r1)]
            y += g2 @ dy[offset + m + np.searchsorted(nodes, r2)]
            ref = bearing.force_unit(SPEED)[:, None] * y[maps[j].rows.size :]
            worst = max(worst, np.abs(f[4 * i : 4 * i + 4] - ref).max() / np.abs(ref).max())
            off = np.setdiff1d(np.arange(m), np.searchsorted(nodes, maps[j].rows))
            assert np.all(new[offset + off] == 0.0)
            offset += 2 * m
    assert worst < 1e-12


def test_jfo_orbit_is_stable_with_its_multipliers_and_differs_from_reynolds(cavitating):
    """Regression (values of this run's first implementation, 2026-12-18, Nh 3, Nt 16):
    the JFO orbit at 1 g mm is stable and its orbit differs from Reynolds' by a few %."""
    system, _ = cavitating
    jfo = solve_operating_point(system, SPEED, 1e-6)
    rey = solve_operating_point(_system("reynolds"), SPEED, 1e-6)
    assert jfo.success and rey.success
    assert jfo.stable and rey.stable
    # the dominant multipliers of rotor + film states, as many as the rotor has states
    assert jfo.multipliers.size == rey.multipliers.size
    diff = abs(jfo.amplitudes.orbit_max / rey.amplitudes.orbit_max - 1)
    assert 0.005 < diff < 0.2


def test_operating_point_is_independent_of_the_film_starts(cavitating, monkeypatch, jfo_lus):
    """The JFO point (harmonic balance + Floquet) with the starts of this code (the
    journals at rest as one steady step, the first cavitating film from the whirling
    frame with turned zones) against the same point with those starts switched off
    (every film marched, the first cavitating one from a full film): the same orbit
    and multipliers to 1e-10, and no more banded LUs."""
    import texstab.film.periodic as periodic

    system, _ = cavitating
    new = solve_operating_point(system, SPEED, 1e-6)
    n_new, jfo_lus[0] = jfo_lus[0], 0
    monkeypatch.setattr(periodic, "_static_step", lambda *a: None)
    monkeypatch.setattr(periodic, "whirl_start", lambda *a: None)
    old = solve_operating_point(system, SPEED, 1e-6)
    assert new.success and old.success and new.nit == old.nit
    err_h = np.abs(new.harmonics - old.harmonics).max() / np.abs(old.harmonics).max()
    mu_new, mu_old = np.sort_complex(new.multipliers), np.sort_complex(old.multipliers)
    err_mu = np.abs(mu_new - mu_old).max() / np.abs(mu_old).max()
    assert err_h < 1e-10 and err_mu < 1e-10
    assert abs(new.spectral_radius - old.spectral_radius) < 1e-10 * old.spectral_radius
    assert n_new < jfo_lus[0]
