"""Rotor-level criticality by time integration (texstab.system.criticality).

Independent references:

* the offset of the probing runs: a linear spectral radius in closed form;
* the Poincare map of the time integration against the Floquet analysis of the
  harmonic balance (a different algorithm): one revolution maps a small offset
  along the critical eigenvector of the flip onto ``mu`` times itself;
* (slow) the verdict on one rotor boundary, by the normal form fitted to a transient
  and by the settled runs, against a brute-force bifurcation diagram: a quasi-static
  sweep of the unbalance down through the boundary and back up, each step
  restarting from the previous end state, long runs; a
  supercritical boundary has no hysteresis (the same settled distances both ways,
  vanishing at the boundary), a subcritical one keeps the large motion on the way
  back.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from texstab.config import load_config
from texstab.system.criticality import (
    IntegrationSettings,
    RotorSection,
    WallContact,
    offset_for_growth,
    refine_offset,
    rotor_ns_criticality,
)
from texstab.system.model import RotorBearingSystem
from texstab.testing import record_validation


def test_offset_for_growth_on_a_linear_spectral_radius():
    # rho(u) = 1 + 2 (0.8 - u): boundary 0.8, unstable below, |mu| = 1.03 at 0.8 - 0.015
    p_star, side, delta = offset_for_growth(0.81, 1 - 0.02, 0.79, 1 + 0.02, 0.03)
    assert (p_star, side) == (pytest.approx(0.8), -1.0) and delta == pytest.approx(0.015)
    with pytest.raises(ValueError, match="no stability change"):
        offset_for_growth(0.81, 1.01, 0.79, 1.02, 0.03)


def test_refine_offset_past_a_jump_of_the_spectral_radius():
    """A narrow search bracket (0.1 %) across a jump of the spectral radius (0.999 ->
    1.002, then slope 2 per unit of the parameter: the discrete cavitation boundary)
    gives a bracket guess capped at 5 bracket widths, |mu| - 1 ten times too small;
    the secant steps on the true rho reach the aimed 1.03 (closed form: u* - 0.014)."""
    def rho(u):
        return 0.999 + 2.0 * (0.8 - u) if u > 0.8 else 1.002 + 2.0 * (0.8 - u)

    p_star, side, delta = offset_for_growth(0.8004, rho(0.8004), 0.7996, rho(0.7996), 0.03)
    assert delta == pytest.approx(5 * 0.0008) and rho(p_star + side * delta) < 1.012
    calls = []
    refined = refine_offset(lambda u: calls.append(u) or rho(u), p_star, side, delta, 0.03)
    assert abs(rho(p_star + side * refined) - 1.03) <= 0.3 * 0.03
    assert len(calls) <= 4
    # a side where rho never exceeds 1: pushed out by factors of 4, the last one returned
    assert refine_offset(rho, 0.8, 1.0, 1e-4, 0.03) == pytest.approx(1e-4 * 4.0**4)
    # and never past max_fraction |p*| (the verdict is local)
    assert refine_offset(rho, 0.8, 1.0, 1e-4, 0.03, max_fraction=0.01) == pytest.approx(0.008)


def quick_system():
    cfg = load_config(None, ["bearings[*].mesh={n_theta: 48, n_zeta: 12}"])  # coarse
    cfg = dataclasses.replace(cfg, solver=dataclasses.replace(
        cfg.solver, harmonics=3, samples=16, floquet_modes=8))
    return RotorBearingSystem.from_config(cfg)


def test_one_revolution_maps_the_critical_eigenvector_onto_its_multiplier():
    """The real part ``Re v`` of the critical eigenvector goes to ``Re(mu v)``."""
    system = quick_system()
    section = RotorSection(system, "unbalance", 2500.0, None, 64)
    u = 0.70e-6  # below the quick threshold (0.83 g mm): unstable
    op = section.orbit(u)
    assert op.stable is False
    mu, v = section.critical_mode(u)
    np.testing.assert_allclose(abs(mu), op.spectral_radius, rtol=0.02)
    z0 = section.fixed_point(u)
    kick = section.critical_kick(u, 1e-3)
    scale = kick[np.argmax(np.abs(kick))] / v.real[np.argmax(np.abs(kick))]
    # the map's own fixed point differs from the HBM one by its truncation: take half
    # the difference of two runs kicked either way, so that it cancels
    ends = [section.poincare(u, z0 + s * kick, 1)[-1] for s in (1.0, -1.0)]
    image = section.journals(np.array([(ends[0] - ends[1]) / 2]))[0]
    expected = section.journals(np.array([(mu * v).real * scale]))[0]
    err = np.linalg.norm(image - expected) / np.linalg.norm(expected)
    print("mu", mu, "image", image, "expected", expected, "relative error", err)
    assert err < 5e-3
    record_validation(err)


@pytest.mark.slow
def test_transverse_boundary_verdict_against_a_quasi_static_sweep_both_ways():
    """Transverse texture (hr 0.5) at 2500 rad/s, Fig. 5 settings: Neimark-Sacker."""
    cfg = load_config(None, ["bearings[*].mesh={n_theta: 48, n_zeta: 12}"])  # its numbers' mesh
    texture = dataclasses.replace(cfg.bearings[0].texture, kind="transverse", amplitude=0.5)
    cfg = dataclasses.replace(cfg, bearings=tuple(
        dataclasses.replace(b, texture=texture) for b in cfg.bearings))
    system = RotorBearingSystem.from_config(cfg)
    # the stored Fig. 5 bracket (docs/reproduction.md): 0.78893 (rho 1.00310), 0.79293 (0.99599)
    p_star, side, delta = offset_for_growth(0.792927e-6, 0.995993, 0.788931e-6, 1.003101, 0.03)
    section = RotorSection(system, "unbalance", 2500.0, None, 32)
    verdict = rotor_ns_criticality(section, p_star, side, delta, IntegrationSettings())
    settled = rotor_ns_criticality(section, p_star, side, delta,
                                   IntegrationSettings(fit=False))
    print(verdict.criticality, verdict.method, verdict.moduli, verdict.revolutions)
    print("settled runs:", settled.criticality, settled.result.distances)
    assert verdict.method == "normal form of the transient"
    fit = verdict.fit.fit  # its linear part is Floquet's (not fitted): no check of its own
    print("fit", fit.multiplier, abs(fit.multiplier), "Floquet", verdict.moduli, fit.coefficient,
          verdict.fit.predicted, verdict.fit.settled)
    assert settled.criticality == verdict.criticality
    # brute force: from the orbit at p* - delta down to p* - 4 delta, back up and across
    # the boundary to p* + delta (stable side), 200 revolutions a step from the end state
    offsets = np.array([1.0, 2.0, 4.0, 2.0, 1.0, -1.0])
    z = section.fixed_point(p_star - delta) + section.critical_kick(p_star - delta, 0.01)
    dist = []
    for u in p_star - delta * offsets:
        pts = section.poincare(u, z, 200)
        z = pts[-1]
        ref = section.journals(section.fixed_point(u)[None])
        dist.append(float(np.median(np.linalg.norm(section.journals(pts[-30:]) - ref, axis=1))))
    print("sweep offsets", offsets, "distances", dist)
    down, up = np.array(dist[0:3]), np.array(dist[2:5][::-1])
    persists = dist[5] > 0.3 * dist[0]  # the large motion survives on the stable side
    assert verdict.criticality == ("subcritical" if persists else "supercritical")
    if not persists:  # no hysteresis: the same small torus both ways, growing with delta
        np.testing.assert_allclose(down, up, rtol=0.25)
        assert dist[0] < dist[1] < dist[2]


class _TouchingSection:
    """Stand-in Poincare map whose every run touches the wall (the machinery only)."""

    parameter = "unbalance"
    revolutions = 0
    scale = np.ones(4)

    def __init__(self, margin):
        self.margin = margin

    def orbit(self, p):
        return type("Op", (), {"spectral_radius": 1.02, "multipliers": np.array([1.02, 0.5])})

    def critical_mode(self, p):
        return 1.02 + 0j, np.array([1.0, 0.0, 0.0, 0.0])

    def critical_kick(self, p, amplitude):
        return amplitude * np.array([1.0, 0.0, 0.0, 0.0])

    def fixed_point(self, p):
        return np.zeros(4)

    def poincare(self, p, z0, n):
        raise WallContact(p, "film contact")

    trajectory = poincare

    def contact_margin(self, p):
        return self.margin


@pytest.mark.parametrize(("margin", "verdict"), [(0.6, "subcritical"), (0.06, "undetermined")])
def test_a_wall_contact_is_a_distant_motion_only_far_from_the_orbit(margin, verdict):
    s = IntegrationSettings(fit=False)
    res = rotor_ns_criticality(_TouchingSection(margin), 1.0, -1.0, 0.01, s)
    assert res.criticality == verdict and "bearing wall" in res.note


def test_refine_offset_stays_short_of_a_collision_of_multipliers():
    """rho(u) = 1 + 2 (0.8 - u) with the critical multiplier changing kind (two real
    multipliers meeting, as below the plain-bearing flip at 2500 rad/s) at u < 0.785:
    the aimed 1.03 (u = 0.785) is past it; the offset is kept below half the first
    offset found past it, where the kind is the boundary's."""
    from texstab.system.criticality import critical_kind

    def rho(u):
        return 1.0 + 2.0 * (0.8 - u)

    kinds = []
    refined = refine_offset(rho, 0.8, -1.0, 0.02, 0.03,
                            same_kind=lambda u: kinds.append(u) or u > 0.79)
    assert 0.0 < refined <= 0.01 and 0.8 - refined > 0.79
    assert len(kinds) >= 2  # the first offset (0.02) was past the collision
    assert critical_kind(np.array([-1.02, 0.97])) == "flip"
    assert critical_kind(np.array([-1.02 + 0.03j, -1.02 - 0.03j, 0.5])) == "neimark-sacker"


def test_modal_coordinates_diagonalise_one_revolution_of_the_time_integration():
    """The modal coordinates of the normal-form fit (left-eigenvector projections of the
    full state, from the harmonic balance's monodromy) against the time integration: one
    revolution maps a small offset along the critical eigenvector onto the block
    ``[[Re mu, Im mu], [-Im mu, Re mu]]`` (or ``mu``) applied to its coordinates, and
    leaves the slow coordinates (the modes next in modulus) at zero, to the integrator's
    difference from the Floquet analysis (two runs kicked either way cancel the
    fixed-point offset)."""
    system = quick_system()
    section = RotorSection(system, "unbalance", 2500.0, None, 64)
    u = 0.70e-6
    kind = section.orbit(u).bifurcation
    project, direction, linear = section.modal_coordinates(
        u, kind, dataclasses.replace(IntegrationSettings(), slow_decay=1e-4))
    n_crit = 2 if kind == "neimark-sacker" else 1
    assert project.shape[0] > n_crit  # slow coordinates are there
    z0 = section.fixed_point(u)
    eps = 1e-3
    kick = eps * direction
    np.testing.assert_allclose(project @ kick, np.eye(project.shape[0])[0] * eps, atol=1e-12)
    ends = [section.poincare(u, z0 + s * kick, 1)[-1] for s in (1.0, -1.0)]
    image = project @ (ends[0] - ends[1]) / 2
    expected = linear @ (project @ kick)
    err = np.linalg.norm(image - expected) / np.linalg.norm(expected)
    print(kind, "image", image / eps, "expected", expected / eps, "relative error", err)
    assert err < 5e-3
    record_validation(err)


@pytest.mark.slow
def test_plain_flip_at_2500_verdict_against_a_quasi_static_sweep_both_ways():
    """Plain bearings at 2500 rad/s, Fig. 5 at the default 48 x 24 mesh: the flip whose
    period-doubled branch (born at a jump of the discrete film's multiplier) said
    subcritical.  The normal form at the offset short of the multipliers' collision says
    supercritical; the brute force: from the orbit kicked at u* - 2.5 %, the unbalance
    stepped up through the boundary to u* + 0.5 % and back down, 200 revolutions a step
    from the previous end state.  A supercritical flip: the period-2 motion shrinks
    towards the boundary, decays on the stable side and grows again on the way back; a
    subcritical one would keep a large motion on the stable side."""
    from pathlib import Path

    from texstab.config import TextureConfig
    from texstab.studies.runner import with_texture
    from texstab.system.criticality import critical_kind

    yaml = Path(__file__).resolve().parents[2] / "studies" / "paper-fig5.yaml"
    cfg = with_texture(dataclasses.replace(load_config(yaml), study=None),
                       TextureConfig(kind="smooth", amplitude=0.0))
    system = RotorBearingSystem.from_config(cfg)
    # the stored Fig. 5 bracket at 48 x 24 / 0.1 % (docs/reproduction.md)
    p_star, side, delta = offset_for_growth(8.254107e-07, 0.999109, 8.249940e-07, 1.000385, 0.03)
    section = RotorSection(system, "unbalance", 2500.0, None, 32, newton_tol=1e-7)
    delta = refine_offset(lambda p: section.orbit(p).spectral_radius, p_star, side, delta, 0.03,
                          same_kind=lambda p: critical_kind(section.orbit(p).multipliers)
                          == "flip")
    assert delta < 0.035 * p_star  # short of the collision (3-4 % below the threshold)
    verdict = rotor_ns_criticality(section, p_star, side, delta, IntegrationSettings(),
                                   kind="flip", settle=False)
    print(verdict.criticality, verdict.note, verdict.fit.predicted, verdict.fit.settled)
    steps = np.array([-2.5, -1.25, -0.5, 0.5, -0.5]) / 100
    z = section.fixed_point(p_star * (1 + steps[0]))
    z = z + section.critical_kick(p_star * (1 + steps[0]), 0.04)
    start, end = [], []
    for f in steps:
        u = p_star * (1 + f)
        pts = section.poincare(u, z, 200)
        z = pts[-1]
        off = section.journals(pts) - section.journals(section.fixed_point(u)[None])
        d = np.linalg.norm(off, axis=1)
        start.append(float(np.median(d[:5])))
        end.append(float(np.median(d[-20:])))
    print("sweep", steps, "start", start, "end", end)
    assert verdict.criticality == "supercritical"
    assert end[0] > end[1] > end[2]  # shrinking towards the boundary (up)
    assert end[3] < 0.6 * start[3]  # decaying on the stable side: no coexisting motion
    assert end[4] > 1.5 * start[4]  # growing again from the orbit (down)
    assert end[4] < 1.3 * end[2]  # and no larger than on the way up
