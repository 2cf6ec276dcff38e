"""Bearing forces with mass-conserving films in the harmonic balance's AFT.

A JFO bearing has memory: ``MemoryBearingForces.evaluate_periodic`` returns the
periodic films' forces with Jacobians dense in time, and ``texstab.hbm.aft.aft`` turns
them into the harmonic Jacobian (``texstab.hbm.memory.aft_memory``). References:
central finite differences of the AFT force harmonics, and the Reynolds film in a
full film.
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film import FilmBearing
from texstab.hbm.aft import aft
from texstab.hbm.fourier import FourierBasis
from texstab.hbm.memory import MemoryForce
from texstab.system.forces import BearingForces
from texstab.system.jfo import MemoryBearingForces
from texstab.testing import record_validation

R, L, C, MU, OM = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0


def bearing(p_amb: float) -> FilmBearing:
    return FilmBearing(R, L, C, MU, p_amb, -1e5, n_theta=24, n_zeta=6)


def orbit_harmonics(nh: int, scale: float) -> np.ndarray:
    """Harmonics (2 nh + 1, 8) of two journals: offset, synchronous ellipse, a little of
    the second harmonic, tilts."""
    x = np.zeros((2 * nh + 1, 8))
    c, cl = C * scale, C / L * scale
    x[0, :2] = [0.1 * c, -0.12 * c]
    x[0, 4:6] = [-0.05 * c, -0.1 * c]
    x[1, [0, 1, 2, 4, 5, 7]] = [0.4 * c, 0.0, 0.05 * cl, 0.3 * c, 0.1 * c, 0.03 * cl]
    x[2, [0, 1, 3, 4, 5, 6]] = [0.0, 0.35 * c, 0.04 * cl, -0.1 * c, 0.3 * c, 0.02 * cl]
    x[3, 0], x[4, 5] = 0.05 * c, 0.04 * c
    return x


def test_aft_jacobian_with_a_jfo_bearing_matches_finite_differences() -> None:
    """Bearing A Reynolds, bearing B JFO: the AFT Jacobian (dense in time through the JFO
    film's memory) and dF/dw at fixed harmonics against central differences."""
    basis = FourierBasis(3, 16)
    forces = MemoryBearingForces([bearing(0.0), bearing(0.0)], OM, ["A", "B"], ["reynolds", "jfo"])
    assert isinstance(forces, MemoryForce)
    x = orbit_harmonics(3, 1.0)
    w = OM
    res = aft(basis, x, w, forces)
    film_b = forces.last[1]
    assert film_b is not None and film_b.cavitated_fraction.min() > 0.1
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(3):
        dx = rng.normal(size=x.shape) * C * 1e-7
        dx[:, [2, 3, 6, 7]] /= L
        plus = aft(basis, x + dx, w, forces).force
        minus = aft(basis, x - dx, w, forces).force
        fd = (plus - minus).ravel() / 2
        exact = res.jacobian @ dx.ravel()
        worst = max(worst, np.abs(fd - exact).max() / np.abs(exact).max())
    dw = 1e-6 * w
    fd_w = (aft(basis, x, w + dw, forces).force - aft(basis, x, w - dw, forces).force) / (2 * dw)
    worst = max(worst, np.abs(fd_w - res.d_force_dw).max() / np.abs(res.d_force_dw).max())
    assert worst < 2.5e-7
    # memory: the JFO bearing's force harmonics depend on the Reynolds bearing's DOFs not
    # at all, and its Jacobian is not that of a memoryless force
    jac = res.jacobian.reshape(7, 8, 7, 8)
    assert np.abs(jac[:, 4:, :, :4]).max() == 0.0
    record_validation(worst)


def test_full_film_jfo_forces_equal_reynolds_in_the_aft() -> None:
    """A small orbit that never cavitates: the JFO bearing's AFT harmonics, Jacobian and
    dF/dw equal the Reynolds ones."""
    basis = FourierBasis(3, 16)
    x = orbit_harmonics(3, 0.1)
    rey = aft(basis, x, OM, BearingForces([bearing(0.0)] * 2, OM, ["A", "B"]))
    jfo = aft(basis, x, OM, MemoryBearingForces([bearing(0.0)] * 2, OM, ["A", "B"], ["jfo"] * 2))
    err = max(
        np.abs(jfo.force - rey.force).max() / np.abs(rey.force).max(),
        np.abs(jfo.jacobian - rey.jacobian).max() / np.abs(rey.jacobian).max(),
        np.abs(jfo.d_force_dw - rey.d_force_dw).max() / np.abs(rey.d_force_dw).max(),
    )
    assert err < 1e-10
    record_validation(err)


def test_bad_models_are_named() -> None:
    with pytest.raises(ValueError, match="bearing B: cavitation"):
        MemoryBearingForces([bearing(0.0)] * 2, OM, ["A", "B"], ["reynolds", "elrod"])
    with pytest.raises(ValueError, match="cavitation"):
        MemoryBearingForces([bearing(0.0)] * 2, OM, ["A", "B"], ["jfo"])


@pytest.mark.slow
def test_harmonic_balance_with_jfo_films_converges_quadratically(reference_system) -> None:
    """The reference rotor at 2500 rad/s with 1.5 g mm of unbalance (a cavitating orbit),
    both films mass-conserving: Newton on the harmonic balance with the exact dense-in-time
    film Jacobians converges quadratically from the Reynolds orbit, and the orbit moves
    (the radial film stiffness changes with the cavitation model)."""
    from texstab.hbm.solver import solve_hbm

    system, speed, unbalance = reference_system, 2500.0, 1.5e-6
    settings = system.config.solver
    args = (system.linear(speed), system.excitation(speed, unbalance, 1))
    kw = dict(nl_dofs=system.nl_dofs, tol=1e-12, max_iter=20)
    nh, nt = settings.harmonics, settings.samples
    films = list(system.films)
    centred = np.zeros((2 * nh + 1, system.nl_dofs.size))
    reynolds_forces = BearingForces(films, speed, system.bearing_names)
    rey = solve_hbm(*args, reynolds_forces, speed, nh, nt, centred, **kw)
    assert rey.success
    jfo_forces = MemoryBearingForces(films, speed, system.bearing_names, ["jfo"] * len(films))
    jfo = solve_hbm(*args, jfo_forces, speed, nh, nt, rey.harmonics_nl, **kw)
    assert jfo.success, jfo.message
    r = np.asarray(jfo.residual_norms)
    assert r[0] > 1e-6 and len(r) <= 6
    assert np.all(r[1:-1] < 1e3 * r[:-2] ** 2 / r[0])  # quadratic: r_k+1 ~ r_k^2 / r_0
    assert all(f.cavitated_fraction.max() > 0 for f in jfo_forces.last)
    moved = np.abs(jfo.harmonics - rey.harmonics).max() / np.abs(rey.harmonics).max()
    assert moved > 1e-3
