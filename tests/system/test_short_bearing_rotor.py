"""The whole coupled path against an independent model: a rigid rotor on short bearings.

Reference (``tests/system/refs.py``, no texstab): the closed-form short-bearing
(Ocvirk, half-Sommerfeld with squeeze) film forces on a 4-DOF rigid rotor with
gyroscopic coupling, integrated by ``scipy.integrate.solve_ivp`` (DOP853); the
periodic unbalance orbit by shooting, the Floquet multipliers from the monodromy of
the integrated variational equation.  texstab: the same rotor built from YAML (a
shaft 1000 x stiffer than steel, so rigid to 1e-5 of the film compliance) on its
finite-volume LCP films, harmonic balance + Floquet (default Craig-Bampton model).

Why ambient = cavitation pressure: in the short-bearing limit the axial diffusion
dominates, so each circumferential line is a 1-D complementarity problem in z with
p = p_a at both ends; with p_cav = p_a its solution is the short-bearing parabola
where that is positive and p_a elsewhere: exactly half-Sommerfeld.  With p_a > p_cav
the film would also carry sub-ambient pressure that half-Sommerfeld ignores.  The
configuration requires p_cav < p_a, so p_cav = p_a - 1 Pa (1e-9 of the pressure scale).

The tolerance is the film's own departure from the closed form: the largest relative
force error of texstab's film against the short-bearing formula over the orbit's
states (finite length + mesh).  The coupled answer must not be worse than that, i.e.
the rotor assembly, harmonic balance and Floquet analysis add nothing beyond it; and
every error must shrink as L/D -> 0 (slow test).  The viscosity scales as (L/D)^-3,
so the short-bearing reference is the same rotor-bearing system at every L/D.
"""

from __future__ import annotations

import numpy as np
import pytest

from texstab.config import loads_config
from texstab.hbm.fourier import sample_phases, synthesis_matrix
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.testing import record_validation

from . import refs

RADIUS, CLEARANCE, SPAN = 0.01, 20e-6, 0.1
SPEED = 1500.0  # rad/s: stable whirl, critical pair |mu| = 0.77 (onset near 1800 rad/s)
UNBALANCE = 1e-6  # kg m (1 g mm) at the disk: orbit about 0.06 C about the mean
VISCOSITY_16 = 0.167  # Pa s at L/D = 1/16: static eccentricity about 0.45

ROTOR = """
name: rigid-rotor-on-short-bearings
materials:
  stiff: {{youngs_modulus: 2.11e14 Pa, poisson_ratio: 0.3, density: 7800 kg/m^3}}
shaft:
  max_element_length: 10 mm
  sections: [{{length: 100 mm, outer_radius: 10 mm, material: stiff}}]
disks:
  - {{position: 50 mm, mass: 1 kg, diametral_inertia: 2e-3 kg*m^2, polar_inertia: 1e-3 kg*m^2}}
bearings:
  - {{name: A, position: 2.5 mm, length: {length} m, clearance: 20 um, viscosity: {mu} Pa*s,
     ambient_pressure: 0 Pa, cavitation_pressure: -1 Pa, mesh: {{n_theta: {nt}, n_zeta: {nz}}}}}
  - {{name: B, position: 97.5 mm, length: {length} m, clearance: 20 um, viscosity: {mu} Pa*s,
     ambient_pressure: 0 Pa, cavitation_pressure: -1 Pa, mesh: {{n_theta: {nt}, n_zeta: {nz}}}}}
unbalance:
  - {{position: 50 mm, magnitude: 1 g*mm}}
gravity: 9.81 m/s^2
"""


def bearing_data(l_over_d: float) -> tuple[float, float]:
    """Bearing length (m) and viscosity (Pa s): mu L^3 fixed, so the reference is too."""
    length = 2 * RADIUS * l_over_d
    return length, VISCOSITY_16 * (2 * RADIUS / 16 / length) ** 3


def reference_rotor(l_over_d: float) -> refs.RigidRotorOnShortBearings:
    """The YAML rotor as a rigid body, mass properties by hand from the YAML numbers."""
    shaft = 7800 * np.pi * RADIUS**2 * SPAN
    length, mu = bearing_data(l_over_d)
    return refs.RigidRotorOnShortBearings(
        mass=shaft + 1.0,
        diametral_inertia=shaft * (3 * RADIUS**2 + SPAN**2) / 12 + 2e-3,
        polar_inertia=shaft * RADIUS**2 / 2 + 1e-3,
        bearing_z=(-0.0475, 0.0475),
        radius=RADIUS,
        length=length,
        clearance=CLEARANCE,
        viscosity=mu,
        gravity=9.81,
        unbalance=UNBALANCE,
    )


def compare(l_over_d: float, mesh: tuple[int, int]) -> dict[str, float]:
    """Errors of texstab against the reference at one L/D and film mesh.

    ``orbit``: max over the period and both journals of |u_texstab - u_ref| / max |u_ref|;
    ``vibration``: the same for the vibration about the mean, / its amplitude;
    ``rho``: |spectral radius difference| / reference radius; ``mu``: |critical
    multiplier difference| / its modulus; ``film``: largest relative film-force error
    of texstab's film against the closed form over the reference orbit's states.
    """
    rotor = reference_rotor(l_over_d)
    y_start = np.zeros(8)
    y_start[1] = -0.3 * CLEARANCE
    orbit = refs.periodic_orbit(rotor, SPEED, y_start, settle=3)
    n = 32
    times = sample_phases(n) / SPEED
    states = refs.orbit_states(rotor, orbit, SPEED, times)  # (n, 8)
    u_ref, v_ref = rotor.journals(states)  # (n, 2, 2)

    length, mu = bearing_data(l_over_d)
    cfg = loads_config(ROTOR.format(length=length, mu=mu, nt=mesh[0], nz=mesh[1]))
    system = RotorBearingSystem.from_config(cfg)
    point = solve_operating_point(system, SPEED)
    assert point.success, point.message
    nh = (point.harmonics.shape[0] - 1) // 2
    x = synthesis_matrix(nh, sample_phases(n)) @ point.harmonics
    u_tex = np.stack([x[:, 4 * k : 4 * k + 2] for k in system.bearing_nodes], axis=1)

    def vib(u):
        return u - u.mean(axis=0)

    radius_ref = np.linalg.norm(u_ref, axis=-1).max()
    amp_ref = np.linalg.norm(vib(u_ref), axis=-1).max()
    film = system.films[0]
    f_err = 0.0
    for u, v in zip(u_ref[:, 0], v_ref[:, 0], strict=True):
        f_tex = film.force([u[0], u[1], 0, 0], [v[0], v[1], 0, 0], SPEED)[:2]
        f_ref = refs.short_bearing_force(
            u / CLEARANCE, v / CLEARANCE, SPEED, mu, RADIUS, length, CLEARANCE
        )
        f_err = max(f_err, np.linalg.norm(f_tex - f_ref) / np.linalg.norm(f_ref))
    mu_ref = orbit.multipliers[0]
    mu_tex = point.multipliers[np.argmin(np.abs(point.multipliers - mu_ref))]
    out = {
        "orbit": float(np.linalg.norm(u_tex - u_ref, axis=-1).max() / radius_ref),
        "vibration": float(np.linalg.norm(vib(u_tex) - vib(u_ref), axis=-1).max() / amp_ref),
        "rho": abs(point.spectral_radius / orbit.spectral_radius - 1),
        "mu": float(abs(mu_tex - mu_ref) / abs(mu_ref)),
        "film": float(f_err),
    }
    print(
        f"L/D = 1/{1 / l_over_d:.0f}, mesh {mesh[0]} x {mesh[1]}: "
        + ", ".join(f"{k} {v:.2g}" for k, v in out.items())
        + f"; rho texstab {point.spectral_radius:.5f}, reference {orbit.spectral_radius:.5f}"
    )
    return out


def test_closed_form_short_bearing_force_matches_quadrature():
    """The reference itself: closed-form arc integrals against quadrature of max(p, 0)."""
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(8):
        e = rng.uniform(-0.6, 0.6, 2)
        v = rng.uniform(-1000.0, 1000.0, 2)
        args = (SPEED, 0.1, RADIUS, 1.25e-3, CLEARANCE)
        closed = refs.short_bearing_force(e, v, *args)
        quad = refs.short_bearing_force_quadrature(e, v, *args)
        worst = max(worst, np.linalg.norm(closed - quad) / np.linalg.norm(quad))
    assert worst < 1e-10


def test_rigid_rotor_on_short_bearings_matches_time_integration():
    """L/D = 1/16, 48 x 12 films: orbit and multipliers within the film's own error."""
    err = compare(1 / 16, (48, 12))
    film_error = err["film"]
    assert max(err["orbit"], err["vibration"], err["rho"], err["mu"]) < film_error
    record_validation(max(err["orbit"], err["rho"]))


@pytest.mark.slow
def test_coupled_errors_shrink_with_length_over_diameter():
    """L/D = 1/4, 1/8, 1/16 on 192 x 24 films: orbit, vibration and critical multiplier
    errors shrink with the film's; all stay below it.  The spectral radius alone is not
    monotone (0.2 %, 0.015 %, 0.05 %: its finite-length errors nearly cancel at 1/8),
    so it is only held below the film error."""
    errs = [compare(ld, (192, 24)) for ld in (1 / 4, 1 / 8, 1 / 16)]
    for key in ("orbit", "vibration", "mu", "film"):
        values = [e[key] for e in errs]
        assert values[0] > values[1] > values[2], (key, values)
    for e in errs:
        film_error = e["film"]
        assert max(e["orbit"], e["vibration"], e["rho"], e["mu"]) < film_error
    record_validation(max(errs[-1]["orbit"], errs[-1]["rho"]))
