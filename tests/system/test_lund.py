"""A rigid rotor on two short bearings loses stability where Lund's criterion says.

Lund's classical criterion (Lund 1966; Childs 1993, ch. 3) for a rigid symmetric
rotor of mass 2 m_b on two identical bearings: with the bearing's 8 linear
coefficients (F = -K x - C x'), the equivalent stiffness and whirl frequency at
the stability limit are

    K_eq = (kxx cyy + kyy cxx - kxy cyx - kyx cxy) / (cxx + cyy)
    w^2  = ((K_eq - kxx)(K_eq - kyy) - kxy kyx) / (cxx cyy - cxy cyx)

and the journal is stable while m_b < m_crit = K_eq / w^2.  Here the coefficients
come from the film model at the rotor's own equilibrium; the stability of the
full finite-element rotor comes from its eigenvalues.  The two onset speeds must
agree: an independent check of the linearisation, the assembly of the film
coefficients into the rotor, and the eigen-solution.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from texstab.config import loads_config
from texstab.system.equilibrium import static_equilibrium, whirl_onset
from texstab.system.model import RotorBearingSystem
from texstab.testing import record_validation

RIGID_ROTOR = """
name: rigid-rotor-short-bearings
materials:
  rigid: {youngs_modulus: 2.11e14 Pa, poisson_ratio: 0.3, density: 7800 kg/m^3}
shaft:
  max_element_length: 10 mm
  sections: [{length: 100 mm, outer_radius: 10 mm, material: rigid}]
disks:
  - {position: 50 mm, mass: 1 kg, diametral_inertia: 1e-6 kg*m^2, polar_inertia: 1e-6 kg*m^2}
bearings:
  - {name: A, position: 2.5 mm, length: 5 mm, clearance: 20 um, viscosity: 0.01 Pa*s,
     ambient_pressure: 0 Pa, cavitation_pressure: -1 Pa, mesh: {n_theta: 96, n_zeta: 12}}
  - {name: B, position: 97.5 mm, length: 5 mm, clearance: 20 um, viscosity: 0.01 Pa*s,
     ambient_pressure: 0 Pa, cavitation_pressure: -1 Pa, mesh: {n_theta: 96, n_zeta: 12}}
gravity: 9.81 m/s^2
"""


def lund_margin(system: RotorBearingSystem, speed: float) -> float:
    """m_crit - m_b (kg) for bearing A at the rotor's equilibrium at ``speed``."""
    eq = static_equilibrium(system, speed)
    k = eq.stiffness[0, :2, :2]
    c = eq.damping[0, :2, :2]
    k_eq = (k[0, 0] * c[1, 1] + k[1, 1] * c[0, 0] - k[0, 1] * c[1, 0] - k[1, 0] * c[0, 1]) / (
        c[0, 0] + c[1, 1]
    )
    w2 = ((k_eq - k[0, 0]) * (k_eq - k[1, 1]) - k[0, 1] * k[1, 0]) / (
        c[0, 0] * c[1, 1] - c[0, 1] * c[1, 0]
    )
    m_bearing = system.rotor.total_mass / 2
    return k_eq / w2 - m_bearing


def test_rigid_rotor_onset_matches_lund_criterion():
    system = RotorBearingSystem.from_config(loads_config(RIGID_ROTOR))
    speeds = np.geomspace(100.0, 3000.0, 8)
    margins = np.array([lund_margin(system, w) for w in speeds])
    assert margins[0] > 0 > margins[-1], margins  # stable at low speed, whirls at high speed
    i = int(np.flatnonzero(np.sign(margins[:-1]) != np.sign(margins[1:]))[0])
    lund = brentq(lambda w: lund_margin(system, w), speeds[i], speeds[i + 1], xtol=1e-6)
    onset = whirl_onset(system, speeds[i : i + 2], xtol=1e-6).onset_speeds
    assert onset.size == 1
    eq = static_equilibrium(system, lund)
    print(
        f"onset: Lund criterion {lund:.3f} rad/s, FE eigenvalues {onset[0]:.3f} rad/s, "
        f"eccentricity there {eq.eccentricity[0]:.3f}"
    )
    assert onset[0] == pytest.approx(lund, rel=5e-5)
    record_validation(abs(onset[0] / lund - 1))
